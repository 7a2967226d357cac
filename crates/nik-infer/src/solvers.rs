//! Every IK solver nik has, by name: the one registry the CLI (`nik ik`,
//! `nik eval`) and the ROS 2 node build their solvers from.

use nik_kinematics::{
    CASCADE_MAX_ERROR_M, Cascade, ClosedForm, Dls, DlsConfig, Global, GlobalConfig, IkError, Pose,
    PoseDls, PoseDlsConfig, PoseSolveInfo, Robot, SolveInfo, Solver, Vec3,
};

use crate::cold::{COLD_CANDIDATES, ColdStart, ColdTable};
use crate::model::{Model, ModelError, Target};
use crate::solver::NetSolver;

/// Refinement steps of `net+refine` (and of the cascade's primary) unless
/// the user says otherwise.
pub const DEFAULT_REFINE: usize = 2;

/// An IK solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SolverKind {
    /// The closed form (3-joint arms with a perpendicular first axis).
    Analytic,
    /// Damped least squares, any chain.
    Dls,
    /// Damped least squares from the current joints, then from a seeded,
    /// stratified set of starts until one converges ([`Global`]): for
    /// targets with no good start. Solves full poses too.
    Global,
    /// The learned cold start: the model's table of joint vectors nearest
    /// the target pose, refined, then the restarts of [`Global`]
    /// ([`ColdStart`]). Needs a model trained with `--cold-start`.
    Cold,
    /// The network alone.
    Net,
    /// The network, then damped Gauss–Newton steps.
    NetRefine,
    /// The robot's cascade. Position targets: net+refine, stepped along
    /// the line to a far target, DLS with restarts last ([`Cascade`]).
    /// With a pose network: net+refine from the current joints, then the
    /// learned cold start ([`ColdStart`] with its warm stage).
    Cascade,
}

nik_names::named!(SolverKind, "solver" {
    Analytic => "analytic",
    Dls => "dls",
    Global => "global",
    Cold => "cold",
    Net => "net",
    NetRefine => "net+refine",
    Cascade => "cascade",
});

impl SolverKind {
    /// Whether it needs a trained model.
    pub fn needs_model(self) -> bool {
        matches!(
            self,
            SolverKind::Cold | SolverKind::Net | SolverKind::NetRefine | SolverKind::Cascade
        )
    }

    /// Whether `nik ik --orientation` can use it: the exact pose solvers
    /// ([`nik_kinematics::PoseDls`] for `dls`, [`Global`]), and with a
    /// pose network (or a cold-start table) the learned ones.
    pub fn solves_poses(self) -> bool {
        !matches!(self, SolverKind::Analytic)
    }

    /// The exact solver for `robot`: the closed form where it applies,
    /// else damped least squares. (The one place that question is asked.)
    pub fn exact_for(robot: &Robot) -> SolverKind {
        if ClosedForm::new(robot).is_ok() {
            SolverKind::Analytic
        } else {
            SolverKind::Dls
        }
    }
}

/// Why a solver could not be built.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error("solver `{0}` needs a trained model")]
    NeedsModel(SolverKind),
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Kinematics(#[from] nik_kinematics::IkError),
}

/// How to build a solver beyond its kind.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// Refinement steps of `net+refine` and of the cascade's primary.
    pub refine: usize,
    /// Damped least squares (`dls`).
    pub dls: DlsConfig,
    /// The restarted solver (`global`). Position targets use its position
    /// rows alone, whatever the orientation weight.
    pub global: GlobalConfig,
    /// The cascade accepts an answer this close to the target, m.
    pub cascade_max_error: f64,
    /// Most passes of a pose network alone (`net`, [`NetSolver::with_passes`]).
    pub net_passes: usize,
    /// `(m, rad)`: `net` and `net+refine` report `converged` only within
    /// these ([`NetSolver::with_tolerances`]); `None`, their own defaults.
    pub net_tolerances: Option<(f64, f64)>,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            refine: DEFAULT_REFINE,
            dls: DlsConfig::default(),
            global: GlobalConfig::default(),
            cascade_max_error: CASCADE_MAX_ERROR_M,
            net_passes: crate::POSE_NET_PASSES,
            net_tolerances: None,
        }
    }
}

/// `dls` for both kinds of target: [`Dls`] for positions (SPEC's
/// limit-aware damped least squares), [`PoseDls`] for full poses.
struct DampedLeastSquares {
    position: Dls,
    pose: PoseDls<Robot>,
}

impl Solver for DampedLeastSquares {
    fn name(&self) -> &str {
        "dls"
    }
    fn dof(&self) -> usize {
        self.position.dof()
    }
    fn solve_into(
        &mut self,
        target: Vec3,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<SolveInfo, IkError> {
        self.position.solve_into(target, current, out)
    }
    fn solve_pose_into(
        &mut self,
        target: &Pose,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<PoseSolveInfo, IkError> {
        self.pose.solve_pose_into(target, current, out)
    }
}

/// The solver `kind` answering for `robot` (the network of `model`, which
/// must have `robot`'s joint count; whether its geometry must match is the
/// caller's decision, [`Model::check_robot`]).
pub fn build(
    kind: SolverKind,
    robot: &Robot,
    model: Option<&Model>,
    settings: &SolverSettings,
) -> Result<Box<dyn Solver + Send>, BuildError> {
    let net = |refine: usize| -> Result<NetSolver, BuildError> {
        let model = model.ok_or(BuildError::NeedsModel(kind))?;
        Ok(NetSolver::for_robot(model, robot, refine)?)
    };
    // The solvers answering with the network itself judge by these.
    let judged = |net: NetSolver| -> Result<NetSolver, BuildError> {
        Ok(match settings.net_tolerances {
            Some((m, rad)) => net.with_tolerances(m, rad)?,
            None => net,
        })
    };
    Ok(match kind {
        SolverKind::Analytic => Box::new(ClosedForm::new(robot)?),
        SolverKind::Dls => {
            settings.dls.validate()?;
            settings.global.local.validate()?;
            Box::new(DampedLeastSquares {
                position: Dls::new(robot, settings.dls),
                pose: PoseDls::new(
                    robot.clone(),
                    PoseDlsConfig {
                        max_iterations: settings.dls.max_iterations,
                        ..PoseDlsConfig {
                            position_tolerance: settings.global.local.position_tolerance,
                            orientation_tolerance: settings.global.local.orientation_tolerance,
                            ..PoseDlsConfig::default()
                        }
                    },
                ),
            })
        }
        SolverKind::Global => Box::new(Global::new(robot.clone(), settings.global)?),
        SolverKind::Cold => {
            let model = model.ok_or(BuildError::NeedsModel(kind))?;
            Box::new(ColdStart::from_model(model, robot, settings.global)?)
        }
        SolverKind::Net => Box::new(judged(net(0)?.with_passes(settings.net_passes))?),
        SolverKind::NetRefine => Box::new(judged(net(settings.refine.max(1))?)?),
        SolverKind::Cascade if model.is_some_and(|m| m.target() == Target::Pose) => {
            let model = model.ok_or(BuildError::NeedsModel(kind))?;
            // Without a cold-start table the restarts follow the network.
            let cold = match model.cold_start_joints {
                Some(_) => ColdStart::from_model(model, robot, settings.global)?,
                None => ColdStart::new(
                    robot,
                    ColdTable::new(robot, &[])?,
                    COLD_CANDIDATES,
                    settings.global,
                )?,
            };
            Box::new(cold.with_warm(net(settings.refine.max(1))?))
        }
        SolverKind::Cascade => Box::new(Cascade::new(
            robot,
            Box::new(net(settings.refine)?),
            settings.cascade_max_error,
        )?),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for k in SolverKind::ALL {
            assert_eq!(k.name().parse::<SolverKind>().unwrap(), k);
        }
        let e = "adamw".parse::<SolverKind>().unwrap_err();
        assert!(e.to_string().contains("cascade"), "{e}");
    }

    #[test]
    fn exact_solver_is_the_closed_form_where_it_applies() {
        let sim = nik_kinematics::preset("sim").unwrap();
        assert_eq!(SolverKind::exact_for(&sim), SolverKind::Analytic);
        // A four-joint arm has no closed form here.
        let four = Robot::from_toml_str(
            include_str!("../../../robots/four-link.toml"),
            "robots/four-link.toml",
        )
        .unwrap();
        assert_eq!(SolverKind::exact_for(&four), SolverKind::Dls);
        let net = build(SolverKind::Net, &sim, None, &SolverSettings::default());
        assert!(matches!(net, Err(BuildError::NeedsModel(SolverKind::Net))));
    }
}
