//! The one interface the pose solvers need from an arm: joint count,
//! limits, the full-pose FK and the 6×n Jacobian. [`Robot`] answers it
//! (on its DH fast path or its chain), [`Chain`] on the general joint
//! model.

use crate::chain::Chain;
use crate::error::IkError;
use crate::robot::Robot;
use crate::transform::Pose;

/// A serial arm's forward kinematics, as the solvers use it.
pub trait Kinematics {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// `(min, max)` of joint `i` (0-based), rad or m.
    fn limits(&self, i: usize) -> (f64, f64);
    /// The tip pose for joints `q`.
    fn fk_pose(&self, q: &[f64]) -> Result<Pose, IkError>;
    /// The tip pose and the 6×n world Jacobian at the tip, row-major
    /// (rows 0–2 linear, 3–5 angular).
    fn fk_pose_jacobian(&self, q: &[f64], jac: &mut [f64]) -> Result<Pose, IkError>;
    /// The first joint of `q` outside its limits by more than `tol` (or
    /// NaN), as `(index, value)`.
    fn limit_violation(&self, q: &[f64], tol: f64) -> Option<(usize, f64)> {
        (0..self.dof().min(q.len())).find_map(|i| {
            let (lo, hi) = self.limits(i);
            let v = q[i];
            (v.is_nan() || v < lo - tol || v > hi + tol).then_some((i, v))
        })
    }
    /// Clamps each joint into its limits in place.
    fn clamp(&self, q: &mut [f64]) {
        for (i, v) in q.iter_mut().enumerate() {
            let (lo, hi) = self.limits(i);
            *v = v.clamp(lo, hi);
        }
    }
}

impl Kinematics for Robot {
    fn dof(&self) -> usize {
        Robot::dof(self)
    }
    fn limits(&self, i: usize) -> (f64, f64) {
        Robot::limit(self, i)
    }
    fn fk_pose(&self, q: &[f64]) -> Result<Pose, IkError> {
        Robot::fk_pose(self, q)
    }
    fn fk_pose_jacobian(&self, q: &[f64], jac: &mut [f64]) -> Result<Pose, IkError> {
        Robot::fk_pose_jacobian(self, q, jac)
    }
}

impl Kinematics for Chain {
    fn dof(&self) -> usize {
        Chain::dof(self)
    }
    fn limits(&self, i: usize) -> (f64, f64) {
        let j = &self.joints()[i];
        (j.min, j.max)
    }
    fn fk_pose(&self, q: &[f64]) -> Result<Pose, IkError> {
        Chain::fk_pose(self, q)
    }
    fn fk_pose_jacobian(&self, q: &[f64], jac: &mut [f64]) -> Result<Pose, IkError> {
        Chain::fk_pose_jacobian(self, q, jac)
    }
}
