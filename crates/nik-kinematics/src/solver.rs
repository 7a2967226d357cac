use crate::Vec3;
use crate::error::IkError;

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
}

/// Checks the common preconditions of a query.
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
