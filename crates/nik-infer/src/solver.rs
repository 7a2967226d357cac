//! The network as an IK solver, optionally refined by damped Gauss–Newton.

use nik_kinematics::{
    Dls, DlsConfig, IkError, MAX_JOINTS, Pose, PoseDls, PoseDlsConfig, PoseSolveInfo, Robot,
    SolveInfo, Solver, Vec3, check_pose_query, check_query, distance, transform::angle_between,
};

use crate::model::{ERROR_LEVER_M, Model, SCALED_POSE_FEATURES, Target, encode_pose};
use crate::network::{Network, Scratch};

/// Tolerance of the refinement, m: far below what a few steps reach from
/// a network answer, so `converged` means "at floating-point precision".
pub const REFINE_TOLERANCE: f64 = 1e-13;
/// Initial damping of the refinement steps, m² (tiny: near Gauss–Newton).
pub const REFINE_DAMPING: f64 = 1e-9;
/// Largest joint change of one refinement step, rad.
pub const REFINE_MAX_STEP: f64 = 0.2;
/// Tolerances of a pose network's refinement, m and rad: a tenth of the
/// 1e-9 a warm solve is held to, where FK still resolves steps (a pose's
/// position and orientation both met; 1e-13 m would rarely be met in both
/// and every solve would spend all its steps).
pub const REFINE_POSE_TOLERANCE_M: f64 = 1e-10;
pub const REFINE_ORIENTATION_TOLERANCE: f64 = 1e-10;
/// Iterations of the exact pose solver a pose refinement falls back to,
/// from the current joints, when the network's answer did not converge.
pub const POSE_FALLBACK_ITERATIONS: usize = 100;
/// Most passes of a pose network alone (`net`): each pass starts from the
/// last one's answer, as a tracking arm starts each step from where it is;
/// the passes stop at the first that does not shrink the error. Measured
/// on the derived paths (docs/BENCHMARKS.md): one pass of a scaled UR5
/// network misses by 0.35-0.72 mm mean, four by 0.10-0.18 mm; Panda's
/// star path, which runs a joint into its limit for a stretch the network
/// leaves only slowly, needs eight to come under 1 mm mean.
pub const POSE_NET_PASSES: usize = 8;
/// Tolerances of the network alone (`net`), m and rad: its answer is
/// `converged` within them. The ROS 2 node's default acceptance (1 mm,
/// 0.01 rad): a trained network's typical miss is well inside, a network
/// asked from far joints well outside.
pub const NET_TOLERANCE_M: f64 = 1e-3;
pub const NET_ORIENTATION_TOLERANCE_RAD: f64 = 1e-2;

/// The learned solver: one network query from `(target, current joints)`
/// (up to [`POSE_NET_PASSES`] for a pose network alone), clamped to the
/// limits, then `refine_steps` limit-aware damped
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
    /// The refinement of a pose network's answer, and the exact solver it
    /// falls back to from the current joints.
    refine_pose: Option<(PoseDls<Robot>, PoseDls<Robot>)>,
    target: Target,
    refine_steps: usize,
    /// Most passes of a pose network alone ([`POSE_NET_PASSES`] unless set).
    passes: usize,
    /// An answer is `converged` when it misses by at most these, m and rad
    /// (the orientation for pose targets only).
    tolerance_m: f64,
    tolerance_rad: f64,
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
    /// If the network's sizes do not fit `robot` (`target.width(mode) + dof`
    /// in, `dof` out).
    pub fn from_network(network: Network, robot: &Robot, refine_steps: usize) -> NetSolver {
        let n = robot.dof();
        let target = network.target();
        assert!(
            network.inputs() == target.width(network.output_mode()) + n && network.outputs() == n,
            "NetSolver: a {} -> {} network does not fit robot `{}` with {n} joints",
            network.inputs(),
            network.outputs(),
            robot.name()
        );
        let refine_pose = (refine_steps > 0 && target == Target::Pose).then(|| {
            let tight = PoseDlsConfig {
                position_tolerance: REFINE_POSE_TOLERANCE_M,
                orientation_tolerance: REFINE_ORIENTATION_TOLERANCE,
                ..PoseDlsConfig::default()
            };
            (
                PoseDls::new(
                    robot.clone(),
                    PoseDlsConfig {
                        max_iterations: refine_steps,
                        damping: REFINE_DAMPING,
                        max_step: REFINE_MAX_STEP,
                        limit_kicks: 0,
                        ..tight
                    },
                ),
                PoseDls::new(
                    robot.clone(),
                    PoseDlsConfig {
                        max_iterations: POSE_FALLBACK_ITERATIONS,
                        ..tight
                    },
                ),
            )
        });
        let refine = (refine_steps > 0 && target == Target::Position).then(|| {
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
        // Alone, the network's precision; refined, the refinement's.
        let (tolerance_m, tolerance_rad) = match (refine_steps, target) {
            (0, _) => (NET_TOLERANCE_M, NET_ORIENTATION_TOLERANCE_RAD),
            (_, Target::Position) => (REFINE_TOLERANCE, REFINE_ORIENTATION_TOLERANCE),
            (_, Target::Pose) => (REFINE_POSE_TOLERANCE_M, REFINE_ORIENTATION_TOLERANCE),
        };
        NetSolver {
            scratch: Scratch::new(&network),
            input: vec![0.0; network.inputs()],
            output: vec![0.0; network.outputs()],
            network,
            robot: robot.clone(),
            refine,
            refine_pose,
            target,
            refine_steps,
            passes: POSE_NET_PASSES,
            tolerance_m,
            tolerance_rad,
        }
    }

    /// The same solver reporting `converged` only for answers within
    /// `position_m` and (pose targets) `orientation_rad`. By default
    /// [`NET_TOLERANCE_M`] and [`NET_ORIENTATION_TOLERANCE_RAD`] alone,
    /// the refinement's tolerances with refinement steps. The refinement
    /// still stops at its own tolerances; these only judge the answer.
    ///
    /// # Errors
    /// A tolerance that is not finite and > 0.
    pub fn with_tolerances(
        mut self,
        position_m: f64,
        orientation_rad: f64,
    ) -> Result<NetSolver, IkError> {
        for (field, value) in [
            ("position_tolerance", position_m),
            ("orientation_tolerance", orientation_rad),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(IkError::Config {
                    solver: self.name().to_string(),
                    field,
                    value,
                    message: "a tolerance must be a finite number > 0".into(),
                });
            }
        }
        (self.tolerance_m, self.tolerance_rad) = (position_m, orientation_rad);
        Ok(self)
    }

    /// The tolerances `converged` is judged by: (m, rad).
    pub fn tolerances(&self) -> (f64, f64) {
        (self.tolerance_m, self.tolerance_rad)
    }

    /// Whether a miss of `m` metres and `rad` radians meets the tolerances
    /// (false for NaN).
    fn within(&self, m: f64, rad: f64) -> bool {
        m <= self.tolerance_m && rad <= self.tolerance_rad
    }

    /// The same solver with at most `passes` passes of a pose network
    /// alone (at least 1; a position network and `net+refine` always run
    /// one).
    pub fn with_passes(mut self, passes: usize) -> NetSolver {
        self.passes = passes.max(1);
        self
    }

    /// What the network reaches: positions or full poses.
    pub fn target(&self) -> Target {
        self.target
    }

    /// The network's answer for the encoded target `features` (its
    /// [`Target::width`] values) from `current`, clamped to the limits.
    fn predict(&mut self, features: &[f64], current: &[f64], out: &mut [f64]) {
        for (dst, &v) in self.input.iter_mut().zip(features.iter().chain(current)) {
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

    /// `converged` means the answer is within the position tolerance
    /// ([`NetSolver::with_tolerances`]), measured by FK.
    fn solve_into(
        &mut self,
        target: Vec3,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<SolveInfo, IkError> {
        let n = self.robot.dof();
        if self.target == Target::Pose {
            return Err(IkError::NotApplicable {
                solver: self.name().to_string(),
                reason: "its network was trained on full poses: give the target's orientation too"
                    .into(),
            });
        }
        check_query(n, target, current, out.len())?;
        self.predict(&target, current, out);
        let info = match &mut self.refine {
            Some(dls) => {
                let mut start = [0.0; MAX_JOINTS];
                start[..n].copy_from_slice(out);
                dls.solve_into(target, &start[..n], out)?
            }
            None => SolveInfo {
                residual: distance(self.robot.fk(out)?, target),
                iterations: 0,
                converged: false,
            },
        };
        Ok(SolveInfo {
            converged: self.within(info.residual, 0.0),
            ..info
        })
    }

    /// A pose network's answer (refined by [`PoseDls`] with
    /// `refine_steps`); a position network refuses (it never saw an
    /// orientation).
    fn solve_pose_into(
        &mut self,
        target: &Pose,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<PoseSolveInfo, IkError> {
        let n = self.robot.dof();
        if self.target == Target::Position {
            return Err(IkError::NotApplicable {
                solver: self.name().to_string(),
                reason: "its network was trained on tool positions only, not orientations \
                         (train one on a pose dataset: nik dataset --pose)"
                    .into(),
            });
        }
        check_pose_query(n, target, current, out.len())?;
        let mut features = [0.0; SCALED_POSE_FEATURES];
        let mode = self.network.output_mode();
        let width = encode_pose(target, &self.robot.fk_pose(current)?, mode, &mut features);
        self.predict(&features[..width], current, out);
        let Some((refine, exact)) = &mut self.refine_pose else {
            return self.more_passes(target, out);
        };
        let mut start = [0.0; MAX_JOINTS];
        start[..n].copy_from_slice(out);
        let info = refine.solve_pose_into(target, &start[..n], out)?;
        let (tm, tr) = (self.tolerance_m, self.tolerance_rad);
        let judged = |i: PoseSolveInfo| PoseSolveInfo {
            converged: i.residual_m <= tm && i.residual_rad <= tr,
            ..i
        };
        if info.converged {
            return Ok(judged(info));
        }
        // A network answer the steps did not bring home (near a
        // limit or a singular pose): the exact solver from the
        // current joints, kept only when it does better.
        let mut other = [0.0; MAX_JOINTS];
        let second = exact.solve_pose_into(target, current, &mut other[..n])?;
        let iterations = info.iterations + second.iterations;
        let merit = |i: &PoseSolveInfo| i.residual_m.powi(2) + i.residual_rad.powi(2);
        let best = if second.converged || merit(&second) < merit(&info) {
            out.copy_from_slice(&other[..n]);
            second
        } else {
            info
        };
        Ok(judged(PoseSolveInfo { iterations, ..best }))
    }
}

impl NetSolver {
    /// Passes of the network alone after its first answer (in `out`), each
    /// from the last answer, while they shrink the tool's error (position
    /// and orientation weighed by [`ERROR_LEVER_M`]); `out` ends as the
    /// best answer.
    fn more_passes(&mut self, target: &Pose, out: &mut [f64]) -> Result<PoseSolveInfo, IkError> {
        let n = out.len();
        let error = |reached: &Pose| {
            (
                distance(reached.translation, target.translation),
                angle_between(&target.rotation, &reached.rotation),
            )
        };
        let size = |(m, rad): (f64, f64)| m.hypot(ERROR_LEVER_M * rad);
        let mut reached = self.robot.fk_pose(out)?;
        let mut best = error(&reached);
        let mut passes = 1;
        let (mut from, mut next) = ([0.0; MAX_JOINTS], [0.0; MAX_JOINTS]);
        let mut features = [0.0; SCALED_POSE_FEATURES];
        while passes < self.passes && size(best) > 0.0 {
            from[..n].copy_from_slice(out);
            let width = encode_pose(target, &reached, self.network.output_mode(), &mut features);
            self.predict(&features[..width], &from[..n], &mut next[..n]);
            let tried = self.robot.fk_pose(&next[..n])?;
            let err = error(&tried);
            passes += 1;
            // A NaN error (a non-finite answer) ends the passes too.
            if size(err).partial_cmp(&size(best)) != Some(std::cmp::Ordering::Less) {
                break;
            }
            out.copy_from_slice(&next[..n]);
            (reached, best) = (tried, err);
        }
        Ok(PoseSolveInfo {
            residual_m: best.0,
            residual_rad: best.1,
            iterations: passes,
            converged: self.within(best.0, best.1),
        })
    }
}
