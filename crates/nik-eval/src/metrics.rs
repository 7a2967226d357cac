//! The SPEC 4 figures of one tracking run, and a table of many.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::error::EvalError;
use crate::track::Tracking;

/// The figures of one (robot, path, solver) run. Lengths in the names'
/// units: `ise` in m², `*_mm` in millimetres, `max_step_rad` in radians.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    pub robot: String,
    pub path: String,
    pub solver: String,
    /// `(1/N) sum e_k^2`, m².
    pub ise: f64,
    /// `sqrt(ise)`, mm.
    pub rmse_mm: f64,
    pub mean_mm: f64,
    pub max_mm: f64,
    /// Fraction (0..1) of points with `e_k < 1 mm`.
    pub success_1mm: f64,
    /// Fraction (0..1) of points with `e_k < 0.01 mm`.
    pub success_0_01mm: f64,
    /// `max_{k>=1} max_i |q_k,i - q_{k-1},i|`, rad.
    pub max_step_rad: f64,
    /// Mean wall time of one solver call, µs.
    pub us_per_solve: f64,
    pub failures: usize,
    /// A pose path's mean and largest orientation error, degrees (absent
    /// for a position path).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_deg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_deg: Option<f64>,
}

/// The SPEC 4 metrics over every point k = 0..N-1 of `tracking` (the start
/// included). With no points the error figures are NaN.
pub fn metrics(
    robot_name: &str,
    path_name: &str,
    solver_name: &str,
    tracking: &Tracking,
) -> Metrics {
    let e = &tracking.errors_m;
    let turns = &tracking.orientation_errors_rad;
    let n = e.len() as f64;
    let ise = e.iter().map(|v| v * v).sum::<f64>() / n;
    let mean = e.iter().sum::<f64>() / n;
    let max = if e.is_empty() {
        f64::NAN
    } else {
        max_keeping_nan(e)
    };
    let fraction = |limit: f64| e.iter().filter(|&&v| v < limit).count() as f64 / n;
    let max_step = tracking
        .joints
        .windows(2)
        .flat_map(|w| w[0].iter().zip(&w[1]).map(|(a, b)| (b - a).abs()))
        .fold(0.0, f64::max);
    let us_per_solve = if tracking.solves == 0 {
        0.0
    } else {
        tracking.solve_seconds / tracking.solves as f64 * 1e6
    };
    Metrics {
        robot: robot_name.to_string(),
        path: path_name.to_string(),
        solver: solver_name.to_string(),
        ise,
        rmse_mm: ise.sqrt() * 1e3,
        mean_mm: mean * 1e3,
        max_mm: max * 1e3,
        success_1mm: fraction(1e-3),
        success_0_01mm: fraction(1e-5),
        max_step_rad: max_step,
        us_per_solve,
        failures: tracking.failures,
        mean_deg: (!turns.is_empty())
            .then(|| turns.iter().sum::<f64>() / turns.len() as f64 * 180.0 / PI),
        max_deg: (!turns.is_empty()).then(|| max_keeping_nan(turns) * 180.0 / PI),
    }
}

/// The largest of non-negative `values` (0 for none); a NaN among them is
/// the answer (`f64::max` would drop it, and a NaN error must show).
fn max_keeping_nan(values: &[f64]) -> f64 {
    values
        .iter()
        .copied()
        .fold(0.0, |m: f64, v| if v.is_nan() || v > m { v } else { m })
}

/// Formats a figure: scientific notation outside `[1e-3, 1e6)`, else four
/// significant digits.
pub fn format_value(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{v:.2e}");
    }
    let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}

/// A Markdown table of `rows`, one row each, for terminals and reports.
pub fn table(rows: &[Metrics]) -> String {
    // Pose paths add their orientation errors after the position ones.
    let poses = rows.iter().any(|m| m.mean_deg.is_some());
    let mut header = vec![
        "robot", "path", "solver", "ISE m²", "RMSE mm", "mean mm", "max mm",
    ];
    if poses {
        header.extend(["mean °", "max °"]);
    }
    header.extend([
        "≤1 mm %",
        "≤0.01 mm %",
        "max step rad",
        "µs/solve",
        "failures",
    ]);
    let percent = |f: f64| {
        if f.is_finite() {
            format!("{:.1}", f * 100.0)
        } else {
            format!("{f}")
        }
    };
    let mut cells: Vec<Vec<String>> = vec![header.iter().map(|s| s.to_string()).collect()];
    let degrees = |d: Option<f64>| d.map_or_else(|| "-".to_string(), format_value);
    for m in rows {
        let mut row = vec![
            m.robot.clone(),
            m.path.clone(),
            m.solver.clone(),
            format_value(m.ise),
            format_value(m.rmse_mm),
            format_value(m.mean_mm),
            format_value(m.max_mm),
        ];
        if poses {
            row.extend([degrees(m.mean_deg), degrees(m.max_deg)]);
        }
        row.extend([
            percent(m.success_1mm),
            percent(m.success_0_01mm),
            format_value(m.max_step_rad),
            format!("{:.2}", m.us_per_solve),
            m.failures.to_string(),
        ]);
        cells.push(row);
    }
    let cols = header.len();
    let widths: Vec<usize> = (0..cols)
        .map(|c| {
            cells
                .iter()
                .map(|r| r[c].chars().count())
                .max()
                .unwrap_or(0)
                .max(3)
        })
        .collect();
    let line = |row: &[String]| {
        let mut s = String::from("|");
        for (c, cell) in row.iter().enumerate() {
            let pad = widths[c] - cell.chars().count();
            // Text columns left, numbers right, as readers expect.
            if c < 3 {
                s.push_str(&format!(" {cell}{} |", " ".repeat(pad)));
            } else {
                s.push_str(&format!(" {}{cell} |", " ".repeat(pad)));
            }
        }
        s.push('\n');
        s
    };
    let mut out = line(&cells[0]);
    out.push('|');
    for (c, w) in widths.iter().enumerate() {
        if c < 3 {
            out.push_str(&format!(" {} |", "-".repeat(*w)));
        } else {
            out.push_str(&format!(" {}: |", "-".repeat(w - 1)));
        }
    }
    out.push('\n');
    for row in &cells[1..] {
        out.push_str(&line(row));
    }
    out
}

/// Writes `rows` as a pretty JSON array through nik-fs (atomically, fsynced).
pub fn write_metrics_json(rows: &[Metrics], file: &std::path::Path) -> Result<(), EvalError> {
    let mut set = nik_fs::OutputSet::new();
    write_metrics_json_into(&mut set, rows, file)?;
    set.commit()?;
    Ok(())
}

/// [`write_metrics_json`] staged into an output set.
pub fn write_metrics_json_into(
    set: &mut nik_fs::OutputSet,
    rows: &[Metrics],
    file: &std::path::Path,
) -> Result<(), EvalError> {
    let mut text = serde_json::to_string_pretty(rows)?;
    text.push('\n');
    set.stage(file, text.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_formatting() {
        assert_eq!(format_value(0.0), "0");
        assert_eq!(format_value(1.234e-21), "1.23e-21");
        assert_eq!(format_value(0.012346), "0.01235");
        assert_eq!(format_value(12.3456), "12.35");
        assert_eq!(format_value(1234.4), "1234");
        assert_eq!(format_value(2.5e7), "2.50e7");
        assert_eq!(format_value(f64::NAN), "NaN");
    }
}
