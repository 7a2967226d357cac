//! Parsing joint vectors and points from the command line.

use anyhow::{Context, Result, bail};
use nik_kinematics::{MAX_ANGLE_RAD, MAX_LENGTH_M, Robot, Vec3};

/// The joint names of a robot, comma-separated.
fn joint_list(robot: &Robot) -> String {
    robot.joint_names().join(", ")
}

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

/// Converts user joint values (radians, or degrees with `deg`; metres for
/// prismatic joints) to radians and metres, checking the count, finiteness
/// and plausibility (|q| ≤ 4π rad, or 100 m for prismatic joints).
pub fn joints_from_user(arm: &Robot, values: &[f64], deg: bool, what: &str) -> Result<Vec<f64>> {
    if values.len() != arm.dof() {
        bail!(
            "{what}: robot `{}` has {} joints ({}), got {} values",
            arm.name(),
            arm.dof(),
            joint_list(arm),
            values.len()
        );
    }
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        bail!("{what}: {v} is not a finite joint value");
    }
    let q: Vec<f64> = values
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            if deg && arm.turns(i) {
                v.to_radians()
            } else {
                v
            }
        })
        .collect();
    for (i, v) in q.iter().enumerate() {
        if arm.turns(i) && v.abs() > MAX_ANGLE_RAD {
            bail!(
                "{what}: joint {} = {} is not a plausible joint value: |value| must be at most 4π rad (720°)",
                i + 1,
                values[i]
            );
        }
        if !arm.turns(i) && v.abs() > MAX_LENGTH_M {
            bail!(
                "{what}: joint {} ({}, prismatic) = {} m is not a plausible joint value: |value| \
                 must be at most {MAX_LENGTH_M} m",
                i + 1,
                arm.joint_names()[i],
                values[i]
            );
        }
    }
    Ok(q)
}

/// Joint values of `arm` for output: radians (degrees with `deg`) and
/// metres for prismatic joints.
pub fn arm_joints_to_user(arm: &Robot, q: &[f64], deg: bool) -> Vec<f64> {
    q.iter()
        .enumerate()
        .map(|(i, &v)| {
            if deg && arm.turns(i) {
                v.to_degrees()
            } else {
                v
            }
        })
        .collect()
}

/// [`format_joints`] for `arm`: with a unit per value when some joints
/// slide (`[0.100000 rad, 0.050000 m]`).
pub fn format_arm_joints(arm: &Robot, q: &[f64], deg: bool) -> String {
    if (0..arm.dof()).all(|i| arm.turns(i)) {
        return format_joints(q, deg);
    }
    let angle = if deg { "deg" } else { "rad" };
    let vals: Vec<String> = arm_joints_to_user(arm, q, deg)
        .iter()
        .enumerate()
        .map(|(i, v)| format!("{v:.6} {}", if arm.turns(i) { angle } else { "m" }))
        .collect();
    format!("[{}]", vals.join(", "))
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
