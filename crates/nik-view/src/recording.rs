//! Recordings: the joint states an arm reported, as CSV (`nik ros2 draw
//! --record FILE`, played by `nik view ROBOT --recording FILE`).
//!
//! The header is `t_s` then one column per joint of the chain, in chain
//! order, named by the robot's joint names; each row is one joint state:
//! seconds since the first, then the joint values (rad, m for a
//! prismatic joint). Times never decrease.

use std::path::{Path, PathBuf};

/// Largest joint value a recording may hold (4π limits plus a turn), as
/// nik's data files.
pub const MAX_RECORDED_JOINT: f64 = 5.0 * std::f64::consts::PI;

/// A recording refused.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error("cannot read recording {}: {message}", file.display())]
    Read { file: PathBuf, message: String },
    #[error("recording {}: {message}", file.display())]
    Invalid { file: PathBuf, message: String },
}

/// Joint states over time.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Seconds since the first state, non-decreasing.
    pub times_s: Vec<f64>,
    /// One joint vector per time.
    pub joints: Vec<Vec<f64>>,
}

impl Recording {
    /// The CSV text (see the module doc); `names` are the column names of
    /// the joints.
    pub fn to_csv(&self, names: &[String]) -> String {
        let mut out = String::from("t_s");
        for n in names {
            out.push(',');
            out.push_str(n);
        }
        out.push('\n');
        for (t, q) in self.times_s.iter().zip(&self.joints) {
            out.push_str(&format!("{t:.6}"));
            for v in q {
                out.push_str(&format!(",{v}"));
            }
            out.push('\n');
        }
        out
    }

    /// Reads a recording of an arm of `dof` joints: a header of `t_s` and
    /// `dof` more columns, at least one row, finite values, joints within
    /// [`MAX_RECORDED_JOINT`], times non-decreasing.
    pub fn load(file: &Path, dof: usize) -> Result<Recording, RecordingError> {
        let invalid = |message: String| RecordingError::Invalid {
            file: file.to_owned(),
            message,
        };
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_path(file)
            .map_err(|e| RecordingError::Read {
                file: file.to_owned(),
                message: e.to_string(),
            })?;
        let header = reader
            .headers()
            .map_err(|e| invalid(e.to_string()))?
            .clone();
        if header.get(0) != Some("t_s") || header.len() != dof + 1 {
            return Err(invalid(format!(
                "the header must be `t_s` and {dof} joint columns (the robot's joints), got `{}`",
                header.iter().collect::<Vec<_>>().join(",")
            )));
        }
        let mut rec = Recording {
            times_s: Vec::new(),
            joints: Vec::new(),
        };
        for (i, row) in reader.records().enumerate() {
            let line = i + 2;
            let row = row.map_err(|e| invalid(format!("line {line}: {e}")))?;
            let mut values = Vec::with_capacity(row.len());
            for (c, cell) in row.iter().enumerate() {
                let v: f64 = cell.trim().parse().map_err(|_| {
                    invalid(format!(
                        "line {line}, column `{}`: {cell:?} is not a number",
                        &header[c]
                    ))
                })?;
                let bound = if c == 0 { 1e9 } else { MAX_RECORDED_JOINT };
                if !v.is_finite() || v.abs() > bound {
                    return Err(invalid(format!(
                        "line {line}, column `{}`: {v} is not finite or beyond {bound:.4}",
                        &header[c]
                    )));
                }
                values.push(v);
            }
            if rec.times_s.last().is_some_and(|&t| values[0] < t) {
                return Err(invalid(format!(
                    "line {line}: time {} s is before the previous row's",
                    values[0]
                )));
            }
            rec.times_s.push(values[0]);
            rec.joints.push(values[1..].to_vec());
        }
        if rec.times_s.is_empty() {
            return Err(invalid("no joint states (only a header)".into()));
        }
        Ok(rec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_refusals() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("r.csv");
        let rec = Recording {
            times_s: vec![0.0, 0.01, 0.02],
            joints: vec![vec![0.1, -0.2], vec![0.15, -0.25], vec![0.2, -0.3]],
        };
        std::fs::write(&file, rec.to_csv(&["a".into(), "b".into()])).unwrap();
        assert_eq!(Recording::load(&file, 2).unwrap(), rec);
        let e = Recording::load(&file, 3).unwrap_err().to_string();
        assert!(e.contains("3 joint columns"), "{e}");
        for (text, want) in [
            ("t_s,a,b\n0,1,x\n", "column `b`: \"x\" is not a number"),
            ("t_s,a,b\n0,1,NaN\n", "line 2, column `b`"),
            ("t_s,a,b\n1,1,1\n0,1,1\n", "line 3: time 0 s"),
            ("t_s,a,b\n", "no joint states"),
        ] {
            std::fs::write(&file, text).unwrap();
            let e = Recording::load(&file, 2).unwrap_err().to_string();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }
}
