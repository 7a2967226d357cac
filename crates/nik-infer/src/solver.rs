//! The network as an IK solver, optionally refined by damped Gauss–Newton.

use nik_kinematics::{
    Dls, DlsConfig, IkError, MAX_JOINTS, Robot, SolveInfo, Solver, Vec3, check_query, distance,
};

use crate::model::Model;
use crate::network::{Network, Scratch};

/// Tolerance of the refinement, m: far below what a few steps reach from
/// a network answer, so `converged` means "at floating-point precision".
pub const REFINE_TOLERANCE: f64 = 1e-13;
/// Initial damping of the refinement steps, m² (tiny: near Gauss–Newton).
pub const REFINE_DAMPING: f64 = 1e-9;
/// Largest joint change of one refinement step, rad.
pub const REFINE_MAX_STEP: f64 = 0.2;

/// The learned solver: one network query from `(target, current joints)`,
/// clamped to the limits, then `refine_steps` limit-aware damped
/// Gauss–Newton steps on the analytic Jacobian (nik-kinematics' [`Dls`],
/// started from the network's answer). `solve_into` allocates nothing.
#[derive(Debug, Clone)]
pub struct NetSolver {
    network: Network,
    scratch: Scratch,
    robot: Robot,
    input: Vec<f32>,
    output: Vec<f32>,
    refine: Option<Dls>,
    refine_steps: usize,
}

impl NetSolver {
    /// A solver for `model`'s robot; `refine_steps = 0` is the bare network
    /// (`net`), more is `net+refine`.
    ///
    /// # Panics
    /// If the model is invalid (see [`Network::new`]).
    pub fn new(model: &Model, refine_steps: usize) -> NetSolver {
        NetSolver::from_network(Network::new(model), model.robot(), refine_steps)
    }

    /// A solver of `model`'s network answering for `robot`: the answer is
    /// clamped to `robot`'s limits, refined on `robot`'s Jacobian and its
    /// residual measured on `robot` — the requested arm, never the one the
    /// model file names. Only the joint count is checked here; whether the
    /// geometry must match is the caller's decision ([`Model::check_robot`]).
    pub fn for_robot(
        model: &Model,
        robot: &Robot,
        refine_steps: usize,
    ) -> Result<NetSolver, crate::ModelError> {
        if model.robot().dof() != robot.dof() {
            return Err(crate::ModelError::OtherRobot {
                trained: model.robot().name().to_string(),
                robot: robot.name().to_string(),
                difference: format!("{} joints vs {}", model.robot().dof(), robot.dof()),
            });
        }
        Ok(NetSolver::from_network(
            Network::new(model),
            robot,
            refine_steps,
        ))
    }

    /// A solver over an already prepared network (e.g. on a chosen kernel).
    ///
    /// # Panics
    /// If the network's sizes do not fit `robot` (`3 + dof` in, `dof` out).
    pub fn from_network(network: Network, robot: &Robot, refine_steps: usize) -> NetSolver {
        let n = robot.dof();
        assert!(
            network.inputs() == 3 + n && network.outputs() == n,
            "NetSolver: a {} -> {} network does not fit robot `{}` with {n} joints",
            network.inputs(),
            network.outputs(),
            robot.name()
        );
        let refine = (refine_steps > 0).then(|| {
            Dls::new(
                robot,
                DlsConfig {
                    tolerance: REFINE_TOLERANCE,
                    max_iterations: refine_steps,
                    damping: REFINE_DAMPING,
                    max_step: REFINE_MAX_STEP,
                },
            )
        });
        NetSolver {
            scratch: Scratch::new(&network),
            input: vec![0.0; network.inputs()],
            output: vec![0.0; network.outputs()],
            network,
            robot: robot.clone(),
            refine,
            refine_steps,
        }
    }

    pub fn network(&self) -> &Network {
        &self.network
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    pub fn refine_steps(&self) -> usize {
        self.refine_steps
    }
}

impl Solver for NetSolver {
    fn name(&self) -> &str {
        if self.refine_steps == 0 {
            "net"
        } else {
            "net+refine"
        }
    }

    fn dof(&self) -> usize {
        self.robot.dof()
    }

    /// With `refine_steps = 0` the network is a direct solver: `converged`
    /// is true and `residual` says how good the answer is. With refinement,
    /// `converged` means the residual reached [`REFINE_TOLERANCE`].
    fn solve_into(
        &mut self,
        target: Vec3,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<SolveInfo, IkError> {
        let n = self.robot.dof();
        check_query(n, target, current, out.len())?;
        for (dst, &v) in self.input.iter_mut().zip(target.iter().chain(current)) {
            *dst = v as f32;
        }
        self.network
            .forward(&self.input, &mut self.output, &mut self.scratch);
        for (o, &v) in out.iter_mut().zip(&self.output) {
            *o = v as f64;
        }
        // Only absurd inputs (beyond f32 range) make the output non-finite;
        // the current joints are then the best answer there is.
        if out.iter().any(|v| !v.is_finite()) {
            out.copy_from_slice(current);
        }
        self.robot.clamp(out);
        match &mut self.refine {
            Some(dls) => {
                let mut start = [0.0; MAX_JOINTS];
                start[..n].copy_from_slice(out);
                dls.solve_into(target, &start[..n], out)
            }
            None => Ok(SolveInfo {
                residual: distance(self.robot.fk(out)?, target),
                iterations: 0,
                converged: true,
            }),
        }
    }
}
