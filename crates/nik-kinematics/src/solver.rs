use crate::Vec3;
use crate::error::IkError;
use crate::transform::Pose;

/// How a solve went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveInfo {
    /// `|FK(q) - target|` of the answer, m.
    pub residual: f64,
    /// Iterations spent (0 for direct solvers).
    pub iterations: usize,
    /// Whether the solver met its tolerance. Direct solvers that return an
    /// answer always converge; iterative ones may not, and still return
    /// their best joints so a caller can decide.
    pub converged: bool,
}

/// How a full-pose solve went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSolveInfo {
    /// Distance between the target position and the answer's, m.
    pub residual_m: f64,
    /// Rotation angle between the target orientation and the answer's, rad.
    pub residual_rad: f64,
    /// Iterations spent (summed over restarts).
    pub iterations: usize,
    /// Whether the answer meets the solver's position *and* orientation
    /// tolerances (only the position one when the orientation weight is 0).
    pub converged: bool,
}

impl PoseSolveInfo {
    /// The report of a position solve: the position residual, the
    /// iterations and `converged` as they are (what the pose solvers give
    /// for a position target).
    pub(crate) fn position(self) -> SolveInfo {
        SolveInfo {
            residual: self.residual_m,
            iterations: self.iterations,
            converged: self.converged,
        }
    }
}

/// An answer with its joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub joints: Vec<f64>,
    pub info: SolveInfo,
}

/// Inverse kinematics: joints that put the tool at `target`, chosen near
/// `current` (the arm's present joints, or the previous answer on a path).
///
/// Every solver in nik — closed form, damped least squares, the network,
/// the network with refinement — implements this, so tracking, evaluation
/// and the ROS 2 node treat them alike. `solve_into` must not allocate;
/// `&mut self` lets solvers keep scratch buffers.
pub trait Solver {
    /// Short name for tables (`analytic`, `dls`, `net`, `net+refine`).
    fn name(&self) -> &str;

    /// Number of joints this solver answers for.
    fn dof(&self) -> usize;

    /// Which stage of a staged solver produced the last answer (`None` for
    /// a one-stage solver, or before the first answer): [`Cascade`]'s
    /// `primary`, `stepped`, `fallback`; [`Global`]'s `current`,
    /// `restart`; the learned cold start's `warm`, `table`, `fallback`.
    /// For reports and logs; the answer does not depend on it.
    ///
    /// [`Cascade`]: crate::Cascade
    /// [`Global`]: crate::Global
    fn stage(&self) -> Option<&'static str> {
        None
    }

    /// Writes the answer into `out` (length `dof`).
    fn solve_into(
        &mut self,
        target: Vec3,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<SolveInfo, IkError>;

    /// Allocating convenience over [`Solver::solve_into`].
    fn solve(&mut self, target: Vec3, current: &[f64]) -> Result<Solution, IkError> {
        let mut joints = vec![0.0; self.dof()];
        let info = self.solve_into(target, current, &mut joints)?;
        Ok(Solution { joints, info })
    }

    /// Joints that put the tool at the full pose `target` (position and
    /// orientation), written into `out`. Solvers for positions only keep
    /// this default, which refuses with [`IkError::NotApplicable`].
    fn solve_pose_into(
        &mut self,
        target: &Pose,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<PoseSolveInfo, IkError> {
        let _ = (target, current, out);
        Err(IkError::NotApplicable {
            solver: self.name().to_string(),
            reason: "it solves for tool positions only, not orientations".into(),
        })
    }

    /// Allocating convenience over [`Solver::solve_pose_into`].
    fn solve_pose(
        &mut self,
        target: &Pose,
        current: &[f64],
    ) -> Result<(Vec<f64>, PoseSolveInfo), IkError> {
        let mut joints = vec![0.0; self.dof()];
        let info = self.solve_pose_into(target, current, &mut joints)?;
        Ok((joints, info))
    }
}

/// [`check_query`] for a pose target: also a finite, orthonormal,
/// right-handed rotation (what [`Pose::from_quaternion`] makes).
pub fn check_pose_query(
    dof: usize,
    target: &Pose,
    current: &[f64],
    out_len: usize,
) -> Result<(), IkError> {
    check_query(dof, target.translation, current, out_len)?;
    let r = &target.rotation;
    let ok = r.iter().flatten().all(|v| v.is_finite())
        && (0..3).all(|i| {
            (0..3).all(|k| {
                let dot: f64 = (0..3).map(|c| r[i][c] * r[k][c]).sum();
                (dot - if i == k { 1.0 } else { 0.0 }).abs() <= 1e-6
            })
        })
        && crate::transform::det(r) > 0.0;
    if !ok {
        return Err(IkError::BadRotation { rotation: *r });
    }
    Ok(())
}

/// Checks the preconditions every solver shares: a finite target, finite
/// current joints and the right lengths.
pub fn check_query(
    dof: usize,
    target: Vec3,
    current: &[f64],
    out_len: usize,
) -> Result<(), IkError> {
    if target.iter().any(|v| !v.is_finite()) {
        return Err(IkError::NonFiniteTarget { target });
    }
    if current.len() != dof {
        return Err(IkError::WrongJointCount {
            expected: dof,
            got: current.len(),
        });
    }
    if out_len != dof {
        return Err(IkError::WrongJointCount {
            expected: dof,
            got: out_len,
        });
    }
    if current.iter().any(|v| !v.is_finite()) {
        return Err(IkError::NonFiniteJoints {
            current: current.to_vec(),
        });
    }
    Ok(())
}
