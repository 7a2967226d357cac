//! Parsing joint vectors and points from the command line.

use anyhow::{Context, Result, bail};
use nik_kinematics::{MAX_ANGLE_RAD, Robot, Vec3};

/// Parses `x,y,z` (metres) into a finite point.
pub fn parse_point(text: &str, what: &str) -> Result<Vec3> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        bail!("{what} `{text}` must be three comma-separated numbers x,y,z (metres)");
    }
    let mut p = [0.0; 3];
    for (v, s) in p.iter_mut().zip(&parts) {
        *v = s
            .parse::<f64>()
            .with_context(|| format!("{what} `{text}`: `{s}` is not a number"))?;
        if !v.is_finite() {
            bail!("{what} `{text}`: `{s}` is not a finite number");
        }
    }
    Ok(p)
}

/// Converts user joint values (radians, or degrees with `deg`) to radians,
/// checking the count, finiteness and plausibility (|q| ≤ 4π).
pub fn joints_from_user(robot: &Robot, values: &[f64], deg: bool, what: &str) -> Result<Vec<f64>> {
    if values.len() != robot.dof() {
        bail!(
            "{what}: robot `{}` has {} joints ({}), got {} values",
            robot.name(),
            robot.dof(),
            robot.joint_names().join(", "),
            values.len()
        );
    }
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        bail!("{what}: {v} is not a finite joint value");
    }
    let q: Vec<f64> = values
        .iter()
        .map(|&v| if deg { v.to_radians() } else { v })
        .collect();
    if let Some(i) = q.iter().position(|v| v.abs() > MAX_ANGLE_RAD) {
        bail!(
            "{what}: joint {} = {} is not a plausible joint value: |value| must be at most 4π rad (720°)",
            i + 1,
            values[i]
        );
    }
    Ok(q)
}

/// Joint values for output: radians, or degrees with `deg`.
pub fn joints_to_user(q: &[f64], deg: bool) -> Vec<f64> {
    q.iter()
        .map(|&v| if deg { v.to_degrees() } else { v })
        .collect()
}

/// Formats joints for people: `[0.1000, 1.5708, ...] rad`.
pub fn format_joints(q: &[f64], deg: bool) -> String {
    let unit = if deg { "deg" } else { "rad" };
    let vals: Vec<String> = joints_to_user(q, deg)
        .iter()
        .map(|v| format!("{v:.6}"))
        .collect();
    format!("[{}] {unit}", vals.join(", "))
}
