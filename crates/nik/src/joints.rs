//! Parsing joint vectors and points from the command line.

use anyhow::{Context, Result, bail};
use nik_kinematics::{
    Chain, IkError, Kinematics, LIMIT_SLACK_RAD, MAX_ANGLE_RAD, MAX_LENGTH_M, Robot, Vec3,
};

/// What the command line needs to know of an arm's joints beyond its
/// [`Kinematics`]: names for messages, and which joints turn (rad, or deg
/// with `--deg`) and which slide (m, whatever `--deg` says).
pub trait Arm: Kinematics {
    fn arm_name(&self) -> &str;
    fn joint_name(&self, i: usize) -> &str;
    /// Whether joint `i` turns (revolute, continuous) rather than slides.
    fn turns(&self, i: usize) -> bool;
}

impl Arm for Robot {
    fn arm_name(&self) -> &str {
        self.name()
    }
    fn joint_name(&self, i: usize) -> &str {
        &self.joint_names()[i]
    }
    fn turns(&self, _: usize) -> bool {
        true
    }
}

impl Arm for Chain {
    fn arm_name(&self) -> &str {
        self.name()
    }
    fn joint_name(&self, i: usize) -> &str {
        &self.joints()[i].name
    }
    fn turns(&self, i: usize) -> bool {
        self.joints()[i].kind.is_rotation()
    }
}

/// The joint names of an arm, comma-separated.
fn joint_list<A: Arm + ?Sized>(arm: &A) -> String {
    (0..arm.dof())
        .map(|i| arm.joint_name(i))
        .collect::<Vec<_>>()
        .join(", ")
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
pub fn joints_from_user<A: Arm + ?Sized>(
    arm: &A,
    values: &[f64],
    deg: bool,
    what: &str,
) -> Result<Vec<f64>> {
    if values.len() != arm.dof() {
        bail!(
            "{what}: robot `{}` has {} joints ({}), got {} values",
            arm.arm_name(),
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
                arm.joint_name(i),
                values[i]
            );
        }
    }
    Ok(q)
}

/// Checks current joints against the limits (up to [`LIMIT_SLACK_RAD`],
/// rounding): outside them they are refused, not clamped, as
/// [`Robot::check_joints`] refuses them for DH robots.
pub fn check_current<A: Arm + ?Sized>(arm: &A, q: &[f64]) -> Result<()> {
    let Some((i, value)) = arm.limit_violation(q, LIMIT_SLACK_RAD) else {
        return Ok(());
    };
    let (min, max) = arm.limits(i);
    if arm.turns(i) {
        return Err(IkError::OutsideLimits {
            joint: i + 1,
            name: arm.joint_name(i).to_string(),
            value,
            min,
            max,
        }
        .into());
    }
    bail!(
        "joint {} ({}, prismatic) = {value:?} m is outside its limits [{min}, {max}] m",
        i + 1,
        arm.joint_name(i)
    )
}

/// The arm's joints at rest: zero clamped into the limits.
pub fn rest<A: Arm + ?Sized>(arm: &A) -> Vec<f64> {
    let mut q = vec![0.0; arm.dof()];
    arm.clamp(&mut q);
    q
}

/// Joint values of `arm` for output: radians (degrees with `deg`) and
/// metres for prismatic joints.
pub fn arm_joints_to_user<A: Arm + ?Sized>(arm: &A, q: &[f64], deg: bool) -> Vec<f64> {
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
pub fn format_arm_joints<A: Arm + ?Sized>(arm: &A, q: &[f64], deg: bool) -> String {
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
