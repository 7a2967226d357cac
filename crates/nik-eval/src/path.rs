//! Evaluation paths: the SPEC 4 shapes, their construction, and user CSV paths.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nik_kinematics::{MAX_POSITION_M, Vec3, distance};
use serde::{Deserialize, Serialize};

use crate::error::EvalError;

/// Points per SPEC path.
pub const SPEC_POINTS: usize = 400;
/// The star's inner radius as a fraction of its outer radius (SPEC 4).
pub const STAR_INNER_RATIO: f64 = 0.382;
/// SPEC 4's oblique plane for the ellipses (orthonormal).
pub const U3: Vec3 = [0.8, 0.36, 0.48];
/// See [`U3`].
pub const V3: Vec3 = [-0.6, 0.48, 0.64];

const EX: Vec3 = [1.0, 0.0, 0.0];
const EY: Vec3 = [0.0, 1.0, 0.0];
const EZ: Vec3 = [0.0, 0.0, 1.0];

/// A sequence of tool targets in world coordinates, metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Path {
    pub name: String,
    pub points: Vec<Vec3>,
    /// Whether the path returns from the last point to the first (drawing
    /// only: tracking always visits `points` in order, once).
    pub closed: bool,
}

/// The three built-in path shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    Circle,
    Ellipse,
    Star,
}

nik_names::named!(Shape, "path shape" {
    Circle => "circle",
    Ellipse => "ellipse",
    Star => "star",
});

/// `c + x u + y v`.
pub(crate) fn in_plane(c: Vec3, u: Vec3, v: Vec3, x: f64, y: f64) -> Vec3 {
    std::array::from_fn(|i| c[i] + x * u[i] + y * v[i])
}

/// `p(s) = c + a cos(2 pi s) u + b sin(2 pi s) v` at `s = k / n`, k = 0..n-1.
pub fn ellipse_points(c: Vec3, a: f64, b: f64, u: Vec3, v: Vec3, n: usize) -> Vec<Vec3> {
    (0..n)
        .map(|k| {
            let t = TAU * (k as f64 / n as f64);
            in_plane(c, u, v, a * t.cos(), b * t.sin())
        })
        .collect()
}

/// The star's ten vertices: angle `pi/2 + j pi/5` in the (u, v) plane,
/// radius `outer` for even j and `inner` for odd j.
pub fn star_vertices(c: Vec3, outer: f64, inner: f64, u: Vec3, v: Vec3) -> [Vec3; 10] {
    std::array::from_fn(|j| {
        let angle = FRAC_PI_2 + j as f64 * PI / 5.0;
        let r = if j.is_multiple_of(2) { outer } else { inner };
        in_plane(c, u, v, r * angle.cos(), r * angle.sin())
    })
}

/// `n` points uniformly spaced by arc length along the closed polygon
/// `vertices`, starting at vertex 0: point k sits at arc length `k L / n`.
pub fn closed_polygon_points(vertices: &[Vec3], n: usize) -> Vec<Vec3> {
    let m = vertices.len();
    if m == 0 {
        return Vec::new();
    }
    let lengths: Vec<f64> = (0..m)
        .map(|i| distance(vertices[i], vertices[(i + 1) % m]))
        .collect();
    let total: f64 = lengths.iter().sum();
    let mut out = Vec::with_capacity(n);
    let (mut seg, mut seg_start) = (0usize, 0.0f64);
    for k in 0..n {
        let s = k as f64 * total / n as f64;
        // Advance while s lies past the current segment (the last segment
        // absorbs rounding at the very end).
        while seg + 1 < m && s >= seg_start + lengths[seg] {
            seg_start += lengths[seg];
            seg += 1;
        }
        let (a, b) = (vertices[seg], vertices[(seg + 1) % m]);
        let t = if lengths[seg] > 0.0 {
            ((s - seg_start) / lengths[seg]).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push(std::array::from_fn(|i| a[i] + t * (b[i] - a[i])));
    }
    out
}

/// A path of `shape` in the plane `(u, v)` (orthonormal) around `c`, sized
/// by `size` (circle radius, ellipse major semi-axis along u with the minor
/// one half of it along v, star outer radius), `n` points, closed.
pub fn shape_path(shape: Shape, c: Vec3, size: f64, u: Vec3, v: Vec3, n: usize) -> Path {
    let points = match shape {
        Shape::Circle => ellipse_points(c, size, size, u, v, n),
        Shape::Ellipse => ellipse_points(c, size, 0.5 * size, u, v, n),
        Shape::Star => {
            closed_polygon_points(&star_vertices(c, size, STAR_INNER_RATIO * size, u, v), n)
        }
    };
    Path {
        name: shape.name().to_string(),
        points,
        closed: true,
    }
}

/// The SPEC 4 path for a built-in robot (`"sim"` or `"real"`), else `None`.
pub fn spec_path(robot_name: &str, shape: Shape) -> Option<Path> {
    let n = SPEC_POINTS;
    let points = match (robot_name, shape) {
        ("sim", Shape::Circle) => ellipse_points([0.0, 0.30, 0.0], 0.08, 0.08, EX, EZ, n),
        ("sim", Shape::Ellipse) => ellipse_points([0.0, 0.28, 0.05], 0.10, 0.05, U3, V3, n),
        ("sim", Shape::Star) => closed_polygon_points(
            &star_vertices([0.02, 0.26, 0.02], 0.10, STAR_INNER_RATIO * 0.10, EX, EZ),
            n,
        ),
        ("real", Shape::Circle) => ellipse_points([0.06, -0.06, 0.25], 0.05, 0.05, EX, EY, n),
        ("real", Shape::Ellipse) => ellipse_points([0.06, -0.06, 0.25], 0.06, 0.03, U3, V3, n),
        ("real", Shape::Star) => closed_polygon_points(
            &star_vertices([0.06, -0.06, 0.25], 0.06, STAR_INNER_RATIO * 0.06, EX, EY),
            n,
        ),
        _ => return None,
    };
    Some(Path {
        name: shape.name().to_string(),
        points,
        closed: true,
    })
}

/// A CSV file with a header, its rows allowed ragged (the readers say
/// which row is short, naming its line).
pub(crate) fn open_csv(
    file: &std::path::Path,
    action: &'static str,
) -> Result<csv::Reader<std::io::BufReader<std::fs::File>>, EvalError> {
    let handle = std::fs::File::open(file).map_err(|source| EvalError::Io {
        action,
        path: file.to_path_buf(),
        source,
    })?;
    Ok(csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(std::io::BufReader::new(handle)))
}

/// Reads a user path: header exactly `x,y,z`, metres, one point a row.
/// The path is named after the file stem and is not closed.
pub fn read_csv(file: &std::path::Path) -> Result<Path, EvalError> {
    let bad = |line: Option<u64>, message: String| EvalError::Csv {
        path: file.to_path_buf(),
        line,
        message,
    };
    let mut reader = open_csv(file, "read path file")?;
    let header = reader
        .headers()
        .map_err(|e| bad(Some(1), e.to_string()))?
        .clone();
    if header.is_empty() {
        return Err(bad(
            Some(1),
            "the file is empty; expected header `x,y,z`".into(),
        ));
    }
    if header.iter().collect::<Vec<_>>() != ["x", "y", "z"] {
        return Err(bad(
            Some(1),
            format!(
                "header is `{}`; expected exactly `x,y,z`",
                header.iter().collect::<Vec<_>>().join(",")
            ),
        ));
    }
    let mut points = Vec::new();
    let mut record = csv::StringRecord::new();
    loop {
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => {
                let line = e.position().map(|p| p.line());
                return Err(bad(line, e.to_string()));
            }
        }
        let line = record.position().map(|p| p.line());
        if record.len() != 3 {
            return Err(bad(
                line,
                format!("{} values; expected 3 (x,y,z)", record.len()),
            ));
        }
        let mut p = [0.0; 3];
        for (i, (field, name)) in record.iter().zip(["x", "y", "z"]).enumerate() {
            let text = field.trim();
            if text.is_empty() {
                return Err(bad(line, format!("`{name}` is missing")));
            }
            let v: f64 = text
                .parse()
                .map_err(|_| bad(line, format!("`{name}` = {text:?} is not a number")))?;
            if !v.is_finite() {
                return Err(bad(line, format!("`{name}` = {text} is not finite")));
            }

            p[i] = v;
        }
        points.push(p);
    }
    if points.is_empty() {
        return Err(bad(None, "no points after the header".into()));
    }
    let name = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "path".into());
    Ok(Path {
        name,
        points,
        closed: false,
    })
}

/// Reads a user path to track it: [`read_csv`] (which reads any finite
/// point, so that files round-trip), then physical sanity: every
/// coordinate within [`MAX_POSITION_M`] (no robot nik accepts reaches
/// farther). Errors name the file, line and coordinate.
pub fn load_csv(file: &std::path::Path) -> Result<Path, EvalError> {
    let path = read_csv(file)?;
    for (k, p) in path.points.iter().enumerate() {
        if let Some((v, name)) = p
            .iter()
            .zip(["x", "y", "z"])
            .find(|(v, _)| v.abs() > MAX_POSITION_M)
        {
            return Err(EvalError::Csv {
                path: file.to_path_buf(),
                // The header is line 1; point k is on line k + 2.
                line: Some(k as u64 + 2),
                message: format!(
                    "`{name}` = {v:?} m is implausible: |value| must be at most \
                     {MAX_POSITION_M} m (no robot nik accepts reaches that far)"
                ),
            });
        }
    }
    Ok(path)
}

/// Writes `path` as CSV (header `x,y,z`) through nik-fs (atomically,
/// fsynced; a path that is not a regular file is refused). Rust's `{}`
/// formatting of f64 is the shortest text that parses back to the same
/// value, so [`read_csv`] returns identical points.
pub fn write_csv(path: &Path, file: &std::path::Path) -> Result<(), EvalError> {
    let mut set = nik_fs::OutputSet::new();
    write_csv_into(&mut set, path, file)?;
    set.commit()?;
    Ok(())
}

/// [`write_csv`] staged into an output set (written when `set` is
/// committed, with the command's other outputs, or not at all).
pub fn write_csv_into(
    set: &mut nik_fs::OutputSet,
    path: &Path,
    file: &std::path::Path,
) -> Result<(), EvalError> {
    let mut text = String::with_capacity(16 + path.points.len() * 64);
    text.push_str("x,y,z\n");
    for (index, p) in path.points.iter().enumerate() {
        if p.iter().any(|v| !v.is_finite()) {
            return Err(EvalError::NonFinitePoint {
                path: path.name.clone(),
                index,
                point: *p,
            });
        }
        text.push_str(&format!("{},{},{}\n", p[0], p[1], p[2]));
    }
    set.stage(file, text.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_names_round_trip() {
        for s in Shape::ALL {
            assert_eq!(s.to_string().parse::<Shape>().unwrap(), s);
            assert_eq!(serde_json::to_value(s).unwrap(), s.name(), "serde agrees");
        }
        assert_eq!(" Star ".parse::<Shape>().unwrap(), Shape::Star);
        let err = "square".parse::<Shape>().unwrap_err().to_string();
        assert!(err.contains("square"), "{err}");
    }

    #[test]
    fn polygon_sampling_of_a_unit_square() {
        // Perimeter 4, 8 points: every half unit, corners on samples 0, 2, 4, 6.
        let sq = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let pts = closed_polygon_points(&sq, 8);
        let want = [
            [0.0, 0.0],
            [0.5, 0.0],
            [1.0, 0.0],
            [1.0, 0.5],
            [1.0, 1.0],
            [0.5, 1.0],
            [0.0, 1.0],
            [0.0, 0.5],
        ];
        for (p, w) in pts.iter().zip(want) {
            assert!(
                (p[0] - w[0]).abs() < 1e-15 && (p[1] - w[1]).abs() < 1e-15,
                "{p:?} vs {w:?}"
            );
        }
        // 6 points: corners cut, spacing 2/3 along the perimeter.
        let pts = closed_polygon_points(&sq, 6);
        assert!(distance(pts[1], [2.0 / 3.0, 0.0, 0.0]) < 1e-15);
        assert!(distance(pts[2], [1.0, 1.0 / 3.0, 0.0]) < 1e-15);
    }
}
