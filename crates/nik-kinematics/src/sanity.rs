//! Physical sanity: the checks that keep absurd numbers (1e308 link
//! lengths, a target 17 m from a 0.45 m arm, current joints of 100 rad)
//! out of every solver. The bounds themselves live in `bounds`.

use crate::bounds::{LIMIT_SLACK_RAD, MAX_LENGTH_M, MAX_POSITION_M, norm};
use crate::chain::Chain;
use crate::error::IkError;
use crate::robot::{DhTable, Robot};
use crate::transform::Pose;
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
            let (min, max) = self.limit(i);
            let (name, unit) = match self.turns(i) {
                true => (self.joint_names()[i].clone(), "rad"),
                false => (format!("{}, prismatic", self.joint_names()[i]), "m"),
            };
            return Err(IkError::OutsideLimits {
                joint: i + 1,
                name,
                value,
                min,
                max,
                unit,
            });
        }
        Ok(())
    }

    /// The first difference between the kinematic geometry of two robots —
    /// joint count, DH parameters `a, alpha, d, offset, sign`, base
    /// rotation, tool; for chains joint kinds, axes, origins and the tip —
    /// as words; `None` when they move alike. Names, joint names, limits
    /// and home are not geometry and are not compared. A DH robot and a
    /// chain robot always differ (they were described differently, and a
    /// model of one is not meant for the other).
    pub fn geometry_difference(&self, other: &Robot) -> Option<String> {
        const TOL: f64 = 1e-12;
        let close = |a: f64, b: f64| (a - b).abs() <= TOL * (1.0 + a.abs().max(b.abs()));
        let all_close = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(&x, &y)| close(x, y))
        };
        if self.dof() != other.dof() {
            return Some(format!("{} joints vs {}", self.dof(), other.dof()));
        }
        match (self.dh(), other.dh(), self.chain(), other.chain()) {
            (Some(a), Some(b), _, _) => dh_difference(a, b, close, all_close),
            (_, _, Some(a), Some(b)) => {
                for (i, (x, y)) in a.joints().iter().zip(b.joints()).enumerate() {
                    let at = |f: &str| format!("joint {} (\"{}\").{f}", i + 1, x.name);
                    if x.kind != y.kind {
                        return Some(format!(
                            "{} is {} vs {}",
                            at("kind"),
                            x.kind.as_str(),
                            y.kind.as_str()
                        ));
                    }
                    if !all_close(&x.axis, &y.axis) {
                        return Some(format!("{} is {:?} vs {:?}", at("axis"), x.axis, y.axis));
                    }
                    if !pose_close(&x.origin, &y.origin, all_close) {
                        return Some(format!(
                            "{} is {:?} vs {:?}",
                            at("origin"),
                            x.origin,
                            y.origin
                        ));
                    }
                }
                (!pose_close(a.tip(), b.tip(), all_close))
                    .then(|| format!("tip is {:?} vs {:?}", a.tip(), b.tip()))
            }
            _ => Some(
                "one is a DH robot (a TOML robot file or preset), the other a URDF chain".into(),
            ),
        }
    }
}

fn pose_close(a: &Pose, b: &Pose, all_close: impl Fn(&[f64], &[f64]) -> bool) -> bool {
    all_close(&a.translation, &b.translation)
        && all_close(a.rotation.as_flattened(), b.rotation.as_flattened())
}

fn dh_difference(
    a: &DhTable,
    b: &DhTable,
    close: impl Fn(f64, f64) -> bool,
    all_close: impl Fn(&[f64], &[f64]) -> bool,
) -> Option<String> {
    for (i, (a, b)) in a.joints().iter().zip(b.joints()).enumerate() {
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
    let (ra, rb) = (a.base_rotation(), b.base_rotation());
    if !all_close(ra.as_flattened(), rb.as_flattened()) {
        return Some(format!("base_rotation is {ra:?} vs {rb:?}"));
    }
    let (ta, tb) = (a.tool(), b.tool());
    (!all_close(&ta, &tb)).then(|| format!("tool is {ta:?} vs {tb:?}"))
}
