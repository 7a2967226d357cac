//! Physical sanity: the bounds nik puts on robots and queries, and the
//! checks that keep absurd numbers (1e308 link lengths, a target 17 m from
//! a 0.45 m arm, current joints of 100 rad) out of every solver.

use crate::error::IkError;
use crate::robot::Robot;
use crate::{MAX_JOINTS, Vec3};

/// Largest |a|, |d| of a joint and largest tool offset a robot file may
/// give, m. Far beyond any arm (the largest industrial arms reach ~4 m),
/// small enough that every FK result stays finite and precise.
pub const MAX_LENGTH_M: f64 = 100.0;

/// Largest |min|, |max|, |offset|, |alpha| and |home| of a joint, rad
/// (4π: two full turns either way, more than any revolute joint has).
pub const MAX_ANGLE_RAD: f64 = 4.0 * std::f64::consts::PI;

/// Largest coordinate of any point nik reads from a file (dataset rows,
/// path points), m: more than the summed reach of any robot nik accepts
/// (16 joints × 200 m + the tool ≈ 3,400 m).
pub const MAX_POSITION_M: f64 = 10_000.0;

/// How far current joints may lie outside the limits and still be taken
/// (then clamped in), rad: encoder noise and rounding, not a real pose.
pub const LIMIT_SLACK_RAD: f64 = 1e-6;

// Every robot nik accepts reaches less than MAX_POSITION_M.
const _: () =
    assert!((MAX_JOINTS as f64) * 2.0 * MAX_LENGTH_M + 2.0 * MAX_LENGTH_M < MAX_POSITION_M);

/// `|v|` without overflow for finite components up to `f64::MAX`.
pub(crate) fn norm(v: Vec3) -> f64 {
    let m = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    let s = v.map(|x| x / m);
    m * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt()
}

/// Checks a length field of a robot file: finite and within
/// [`MAX_LENGTH_M`]; the message for `field` otherwise.
pub(crate) fn check_length(v: f64) -> Result<(), String> {
    if !v.is_finite() {
        Err(format!("{v} is not a finite number"))
    } else if v.abs() > MAX_LENGTH_M {
        Err(format!(
            "{v} m is not a plausible length: |value| must be at most {MAX_LENGTH_M} m"
        ))
    } else {
        Ok(())
    }
}

/// Checks an angle field of a robot file: finite and within [`MAX_ANGLE_RAD`].
pub(crate) fn check_angle(v: f64) -> Result<(), String> {
    if !v.is_finite() {
        Err(format!("{v} is not a finite number"))
    } else if v.abs() > MAX_ANGLE_RAD {
        Err(format!(
            "{v} rad is not a plausible angle: |value| must be at most 4π ({MAX_ANGLE_RAD:.4}) rad"
        ))
    } else {
        Ok(())
    }
}

impl Robot {
    /// Checks an IK target: finite, and no farther from the base (the world
    /// origin) than the arm's [`Robot::summed_reach`]. A target beyond
    /// that is [`IkError::OutOfReach`], an error: no joint values put the
    /// tool there, whatever a solver answers.
    pub fn check_target(&self, target: Vec3) -> Result<(), IkError> {
        if target.iter().any(|v| !v.is_finite()) {
            return Err(IkError::NonFiniteTarget { target });
        }
        let distance_m = norm(target);
        let reach_m = self.summed_reach();
        if distance_m > reach_m * (1.0 + 1e-12) + 1e-12 {
            return Err(IkError::OutOfReach {
                target,
                distance_m,
                reach_m,
            });
        }
        Ok(())
    }

    /// Checks current joints given by a user or a joint state: the right
    /// count, finite, and inside the limits up to [`LIMIT_SLACK_RAD`].
    /// nik refuses joints outside the limits (it does not clamp them
    /// silently): they mean a wrong unit, a wrong robot or a broken
    /// encoder, and every answer from there would be misleading.
    pub fn check_joints(&self, q: &[f64]) -> Result<(), IkError> {
        self.check_dof(q)?;
        if q.iter().any(|v| !v.is_finite()) {
            return Err(IkError::NonFiniteJoints {
                current: q.to_vec(),
            });
        }
        if let Some((i, value)) = self.limit_violation(q, LIMIT_SLACK_RAD) {
            let j = &self.joints()[i];
            return Err(IkError::OutsideLimits {
                joint: i + 1,
                name: self.joint_names()[i].clone(),
                value,
                min: j.min,
                max: j.max,
            });
        }
        Ok(())
    }

    /// The first difference between the kinematic geometry of two robots —
    /// joint count, DH parameters `a, alpha, d, offset, sign`, base
    /// rotation, tool — as words; `None` when they move alike. Names, joint
    /// names, limits and home are not geometry and are not compared.
    pub fn geometry_difference(&self, other: &Robot) -> Option<String> {
        const TOL: f64 = 1e-12;
        let close = |a: f64, b: f64| (a - b).abs() <= TOL * (1.0 + a.abs().max(b.abs()));
        if self.dof() != other.dof() {
            return Some(format!("{} joints vs {}", self.dof(), other.dof()));
        }
        for (i, (a, b)) in self.joints().iter().zip(other.joints()).enumerate() {
            for (field, x, y) in [
                ("a", a.a, b.a),
                ("alpha", a.alpha, b.alpha),
                ("d", a.d, b.d),
                ("offset", a.offset, b.offset),
                ("sign", a.sign, b.sign),
            ] {
                if !close(x, y) {
                    return Some(format!("joint[{}].{field} is {x} vs {y}", i + 1));
                }
            }
        }
        let (ra, rb) = (self.base_rotation(), other.base_rotation());
        if ra
            .iter()
            .flatten()
            .zip(rb.iter().flatten())
            .any(|(&x, &y)| !close(x, y))
        {
            return Some(format!("base_rotation is {ra:?} vs {rb:?}"));
        }
        let (ta, tb) = (self.tool(), other.tool());
        if ta.iter().zip(&tb).any(|(&x, &y)| !close(x, y)) {
            return Some(format!("tool is {ta:?} vs {tb:?}"));
        }
        None
    }
}
