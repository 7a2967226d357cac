//! Batches of configurations: a joints CSV in, a verdicts CSV out (`nik
//! check --joints FILE --out FILE`).

use std::path::{Path, PathBuf};

use crate::Verdict;

/// A joints file refused.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    #[error("cannot read joints file {}: {message}", file.display())]
    Read { file: PathBuf, message: String },
    #[error("joints file {}: the header must be {want} (got `{got}`)", file.display())]
    Header {
        file: PathBuf,
        want: String,
        got: String,
    },
    #[error("joints file {}, row {row}, column `{column}`: `{value}` {reason}", file.display())]
    Value {
        file: PathBuf,
        /// 1-based, the header not counted.
        row: usize,
        column: String,
        value: String,
        reason: &'static str,
    },
    #[error("joints file {}: no rows", file.display())]
    Empty { file: PathBuf },
}

/// The header a joints file of `dof` joints has: `q1,…,qn`.
pub fn joints_header(dof: usize) -> Vec<String> {
    (1..=dof).map(|i| format!("q{i}")).collect()
}

/// Reads a joints CSV (header `q1,…,qn`, one configuration a row, finite
/// numbers) as written; units and ranges are the caller's to check.
pub fn read_joints(file: &Path, dof: usize) -> Result<Vec<Vec<f64>>, BatchError> {
    let text = std::fs::read_to_string(file).map_err(|e| BatchError::Read {
        file: file.to_path_buf(),
        message: e.to_string(),
    })?;
    let want = joints_header(dof);
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header = lines.next().unwrap_or("");
    let got: Vec<&str> = header.split(',').map(str::trim).collect();
    if got != want {
        return Err(BatchError::Header {
            file: file.to_path_buf(),
            want: want.join(","),
            got: header.to_string(),
        });
    }
    let mut rows = Vec::new();
    for (r, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let bad = |column: usize, value: &str, reason| BatchError::Value {
            file: file.to_path_buf(),
            row: r + 1,
            column: want
                .get(column)
                .cloned()
                .unwrap_or_else(|| format!("{}", column + 1)),
            value: value.to_string(),
            reason,
        };
        if cells.len() != dof {
            let k = cells.len().min(dof);
            return Err(bad(k, line, "has the wrong number of cells"));
        }
        let row = cells
            .iter()
            .enumerate()
            .map(|(c, s)| match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(bad(c, s, "is not a finite number")),
                Err(_) => Err(bad(c, s, "is not a number")),
            })
            .collect::<Result<Vec<f64>, _>>()?;
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(BatchError::Empty {
            file: file.to_path_buf(),
        });
    }
    Ok(rows)
}

/// The verdicts as CSV: `in_collision,min_distance_m,pair`, a row each;
/// `pair` is the closest pair `A|B` (empty, like the distance, when
/// nothing was checked).
pub fn verdicts_csv(verdicts: &[Verdict]) -> String {
    let mut out = String::from("in_collision,min_distance_m,pair\n");
    for v in verdicts {
        let d = if v.min_distance_m.is_finite() {
            format!("{:?}", v.min_distance_m)
        } else {
            String::new()
        };
        let pair = v
            .closest_pair
            .as_ref()
            .map_or(String::new(), |p| format!("{}|{}", p.0, p.1));
        out += &format!("{},{d},{pair}\n", v.in_collision);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joints_files_are_read_or_refused_by_row_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("j.csv");
        std::fs::write(&f, "q1,q2\n0.1,-0.2\n\n1,2\n").unwrap();
        assert_eq!(read_joints(&f, 2).unwrap(), [[0.1, -0.2], [1.0, 2.0]]);
        let e = read_joints(&f, 3).unwrap_err().to_string();
        assert!(e.contains("header must be q1,q2,q3"), "{e}");
        for (body, want) in [
            ("q1,q2\n0.1,x\n", "row 1, column `q2`: `x` is not a number"),
            (
                "q1,q2\n0.1,0\n0.1,NaN\n",
                "row 2, column `q2`: `NaN` is not a finite number",
            ),
            (
                "q1,q2\n0.1\n",
                "row 1, column `q2`: `0.1` has the wrong number of cells",
            ),
            ("q1,q2\n", "no rows"),
        ] {
            std::fs::write(&f, body).unwrap();
            let e = read_joints(&f, 2).unwrap_err().to_string();
            assert!(e.contains(want), "{body:?}: {e}");
        }
        let v = Verdict {
            in_collision: true,
            min_distance_m: -0.01,
            closest_pair: Some(("a".into(), "b".into())),
            colliding: vec![("a".into(), "b".into())],
        };
        let none = Verdict {
            in_collision: false,
            min_distance_m: f64::INFINITY,
            closest_pair: None,
            colliding: Vec::new(),
        };
        assert_eq!(
            verdicts_csv(&[v, none]),
            "in_collision,min_distance_m,pair\ntrue,-0.01,a|b\nfalse,,\n"
        );
    }
}
