//! Physical sanity: the checks that keep absurd numbers (1e308 link
//! lengths, a target 17 m from a 0.45 m arm, current joints of 100 rad)
//! out of every solver. The bounds themselves live in `bounds`.

use crate::bounds::{LIMIT_SLACK_RAD, MAX_LENGTH_M, MAX_POSITION_M, norm};
use crate::chain::Chain;
use crate::error::IkError;
use crate::robot::Robot;
use crate::{MAX_JOINTS, Vec3};

// Every robot nik accepts reaches less than MAX_POSITION_M.
const _: () =
    assert!((MAX_JOINTS as f64) * 2.0 * MAX_LENGTH_M + 2.0 * MAX_LENGTH_M < MAX_POSITION_M);

/// A target is finite and no farther from the base than `reach_m`.
fn check_reach(target: Vec3, reach_m: f64) -> Result<(), IkError> {
    if target.iter().any(|v| !v.is_finite()) {
        return Err(IkError::NonFiniteTarget { target });
    }
    let distance_m = norm(target);
    if distance_m > reach_m * (1.0 + 1e-12) + 1e-12 {
        return Err(IkError::OutOfReach {
            target,
            distance_m,
            reach_m,
        });
    }
    Ok(())
}

impl Chain {
    /// [`Robot::check_target`] for a chain: finite, and no farther from
    /// the base link than [`Chain::summed_reach`].
    pub fn check_target(&self, target: Vec3) -> Result<(), IkError> {
        check_reach(target, self.summed_reach())
    }
}

impl Robot {
    /// Checks an IK target: finite, and no farther from the base (the world
    /// origin) than the arm's [`Robot::summed_reach`]. A target beyond
    /// that is [`IkError::OutOfReach`], an error: no joint values put the
    /// tool there, whatever a solver answers.
    pub fn check_target(&self, target: Vec3) -> Result<(), IkError> {
        check_reach(target, self.summed_reach())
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
