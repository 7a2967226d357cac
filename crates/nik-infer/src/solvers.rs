//! Every IK solver nik has, by name, and the one place that builds them:
//! `nik ik` (single and batch), `nik eval`, `nik demo`, the ROS 2 node and
//! the benchmark programs all turn a [`SolverKind`], the kind of target
//! ([`Target`]) and the caller's [`SolverOptions`] into [`SolverSettings`]
//! here, and [`build`] makes the solver from them. So a solver's name
//! means one solver: the same settings from every entry point, given the
//! same options (the defaults printed by `nik robot show` come from
//! [`SolverSettings::new`] too).

use nik_kinematics::{
    CASCADE_MAX_ERROR_M, Cascade, ClosedForm, Dls, DlsConfig, Global, GlobalConfig, IkError, Pose,
    PoseDls, PoseDlsConfig, PoseSolveInfo, Robot, SolveInfo, Solver, Vec3,
};

use crate::cold::{COLD_CANDIDATES, ColdStart, ColdTable};
use crate::model::{Model, ModelError, Target};
use crate::solver::{NET_ORIENTATION_TOLERANCE_RAD, NET_TOLERANCE_M, NetSolver};

/// Refinement steps of `net+refine` (and of the cascade's network) unless
/// the caller says otherwise.
pub const DEFAULT_REFINE: usize = 2;

/// Default tolerance of the exact and refined solvers, m and rad: where
/// double-precision FK still resolves a step, so `converged` means "as
/// exact as the arm's kinematics".
pub const EXACT_TOLERANCE_M: f64 = 1e-10;
pub const EXACT_TOLERANCE_RAD: f64 = 1e-10;
/// Largest position tolerance accepted, m: above it any answer "converges".
pub const MAX_TOLERANCE_M: f64 = DlsConfig::MAX_TOLERANCE_M;
/// Most passes of a pose network alone a caller may ask for.
pub const MAX_NET_PASSES: usize = 1000;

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
    /// ([`ColdStart`]). Needs a model with a cold-start table.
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
    /// What it is, in a few words (help texts list these).
    pub fn about(self) -> &'static str {
        match self {
            SolverKind::Analytic => {
                "the closed form (3-joint arms with a perpendicular first axis)"
            }
            SolverKind::Dls => "damped least squares from the current joints",
            SolverKind::Global => {
                "damped least squares from the current joints, then from seeded, stratified \
                 restarts"
            }
            SolverKind::Cold => "the model's cold-start table, refined; restarts last",
            SolverKind::Net => "the network alone",
            SolverKind::NetRefine => "the network, then damped Gauss-Newton steps",
            SolverKind::Cascade => {
                "what the ROS 2 node runs: net+refine, stepped to far targets, damped least \
                 squares with restarts last (with a pose network: net+refine, the cold-start \
                 table, restarts)"
            }
        }
    }

    /// Whether it needs a trained model.
    pub fn needs_model(self) -> bool {
        matches!(
            self,
            SolverKind::Cold | SolverKind::Net | SolverKind::NetRefine | SolverKind::Cascade
        )
    }

    /// Whether it can answer full poses: the exact pose solvers
    /// ([`PoseDls`] for `dls`, [`Global`]), and with a pose network (or a
    /// cold-start table) the learned ones.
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

    /// The solver an entry point runs when the caller names none: the
    /// network with a model (`net+refine` when refinement steps are asked
    /// for), else the exact one — `dls` for a full pose, else
    /// [`SolverKind::exact_for`]. (The one place that default is decided.)
    pub fn default_for(robot: &Robot, target: Target, model: bool, refine: bool) -> SolverKind {
        match (model, refine, target) {
            (true, true, _) => SolverKind::NetRefine,
            (true, false, _) => SolverKind::Net,
            (false, _, Target::Pose) => SolverKind::Dls,
            (false, _, Target::Position) => SolverKind::exact_for(robot),
        }
    }

    /// Default tolerances (m, rad) for `target`: an answer within them is
    /// `converged`, and the iterative solvers stop there. The network
    /// alone answers to its own precision ([`NET_TOLERANCE_M`],
    /// [`NET_ORIENTATION_TOLERANCE_RAD`]); the position cascade accepts at
    /// [`CASCADE_MAX_ERROR_M`]; every other solver works to
    /// [`EXACT_TOLERANCE_M`] / [`EXACT_TOLERANCE_RAD`].
    pub fn default_tolerances(self, target: Target) -> (f64, f64) {
        match (self, target) {
            (SolverKind::Net, _) => (NET_TOLERANCE_M, NET_ORIENTATION_TOLERANCE_RAD),
            (SolverKind::Cascade, Target::Position) => (CASCADE_MAX_ERROR_M, EXACT_TOLERANCE_RAD),
            _ => (EXACT_TOLERANCE_M, EXACT_TOLERANCE_RAD),
        }
    }
}

/// A choice a caller may make about a solver ([`SolverOptions`]), named
/// in errors so each entry point can say which of its flags was wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverOption {
    PositionTolerance,
    OrientationTolerance,
    MaxIterations,
    NetPasses,
}

impl std::fmt::Display for SolverOption {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SolverOption::PositionTolerance => "position tolerance",
            SolverOption::OrientationTolerance => "orientation tolerance",
            SolverOption::MaxIterations => "most iterations",
            SolverOption::NetPasses => "passes of the network alone",
        })
    }
}

/// Why a solver could not be built.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error("solver `{0}` needs a trained model")]
    NeedsModel(SolverKind),
    #[error("solver `{0}` needs a model with a cold-start table; this model has none")]
    NoColdStartTable(SolverKind),
    #[error("the {option} {value} is out of range: {range}")]
    BadOption {
        option: SolverOption,
        value: f64,
        range: &'static str,
    },
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Kinematics(#[from] nik_kinematics::IkError),
}

/// What a caller may set; `None` is the registry's default for the
/// solver and the kind of target. Every entry point maps its flags here
/// and nowhere else.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolverOptions {
    /// `converged` within this position error, m; the iterative solvers
    /// stop there and the position cascade accepts there.
    pub tolerance_m: Option<f64>,
    /// The same for the orientation error of a pose target, rad.
    pub tolerance_rad: Option<f64>,
    /// Refinement steps of `net+refine` and of the cascade's network.
    pub refine: Option<usize>,
    /// Most iterations of `dls`.
    pub max_iterations: Option<usize>,
    /// Most passes of a pose network alone (`net`).
    pub net_passes: Option<usize>,
}

/// Everything that makes a solver: the one value per solver name and kind
/// of target ([`SolverSettings::new`]) that [`build`] turns into a solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    pub kind: SolverKind,
    /// Position or full-pose targets.
    pub target: Target,
    /// An answer within these (m, rad) is `converged`; the position
    /// cascade accepts its network's answer within `tolerance_m`.
    pub tolerance_m: f64,
    pub tolerance_rad: f64,
    /// Refinement steps of `net+refine` and of the cascade's network.
    pub refine: usize,
    /// `dls` on position targets.
    pub dls: DlsConfig,
    /// `dls` on full poses.
    pub pose_dls: PoseDlsConfig,
    /// The restarted solver (`global`, and the fallback of `cold` and of
    /// the pose cascade). Position targets use its position rows alone.
    pub global: GlobalConfig,
    /// Most passes of a pose network alone (`net`).
    pub net_passes: usize,
}

impl SolverSettings {
    /// The settings of `kind` answering `target`s: the registry's defaults
    /// ([`SolverKind::default_tolerances`], [`DEFAULT_REFINE`], the solver
    /// configs' own defaults), then `options`.
    ///
    /// # Errors
    /// An option out of range ([`BuildError::BadOption`]): a tolerance not
    /// finite and > 0 (position at most [`MAX_TOLERANCE_M`], orientation
    /// at most pi), no iterations, passes outside 1..=[`MAX_NET_PASSES`].
    pub fn new(
        kind: SolverKind,
        target: Target,
        options: &SolverOptions,
    ) -> Result<SolverSettings, BuildError> {
        let (default_m, default_rad) = kind.default_tolerances(target);
        let m = options.tolerance_m.unwrap_or(default_m);
        let rad = options.tolerance_rad.unwrap_or(default_rad);
        let bad = |option, value: f64, range| BuildError::BadOption {
            option,
            value,
            range,
        };
        if !(m.is_finite() && m > 0.0 && m <= MAX_TOLERANCE_M) {
            return Err(bad(
                SolverOption::PositionTolerance,
                m,
                "a finite number > 0 and at most 1 m",
            ));
        }
        if !(rad.is_finite() && rad > 0.0 && rad <= std::f64::consts::PI) {
            return Err(bad(
                SolverOption::OrientationTolerance,
                rad,
                "a finite number > 0 and at most pi rad",
            ));
        }
        let dls = DlsConfig {
            tolerance: m,
            max_iterations: options
                .max_iterations
                .unwrap_or(DlsConfig::default().max_iterations),
            ..DlsConfig::default()
        };
        if dls.max_iterations == 0 {
            return Err(bad(SolverOption::MaxIterations, 0.0, "at least 1"));
        }
        let net_passes = options.net_passes.unwrap_or(crate::POSE_NET_PASSES);
        if !(1..=MAX_NET_PASSES).contains(&net_passes) {
            return Err(bad(SolverOption::NetPasses, net_passes as f64, "1 to 1000"));
        }
        let within = |c: PoseDlsConfig| PoseDlsConfig {
            position_tolerance: m,
            orientation_tolerance: rad,
            ..c
        };
        let global = GlobalConfig::default();
        let settings = SolverSettings {
            kind,
            target,
            tolerance_m: m,
            tolerance_rad: rad,
            refine: options.refine.unwrap_or(DEFAULT_REFINE),
            dls,
            pose_dls: within(PoseDlsConfig {
                max_iterations: dls.max_iterations,
                ..PoseDlsConfig::default()
            }),
            global: GlobalConfig {
                local: within(global.local),
                ..global
            },
            net_passes,
        };
        settings.dls.validate()?;
        settings.pose_dls.validate()?;
        settings.global.local.validate()?;
        Ok(settings)
    }

    /// The registry's defaults for `kind` on `target`s.
    pub fn defaults(kind: SolverKind, target: Target) -> SolverSettings {
        SolverSettings::new(kind, target, &SolverOptions::default())
            .expect("the registry's defaults are valid")
    }

    /// The settings in a few words, for `nik robot show` and logs:
    /// tolerances, and the refinement steps where the solver has them.
    pub fn summary(&self) -> String {
        let tolerance = match (self.kind, self.target) {
            (SolverKind::Analytic, _) => "exact (closed form)".to_string(),
            (_, Target::Position) => format!("tolerance {:e} m", self.tolerance_m),
            (_, Target::Pose) => {
                format!(
                    "tolerances {:e} m, {:e} rad",
                    self.tolerance_m, self.tolerance_rad
                )
            }
        };
        match self.kind {
            SolverKind::NetRefine | SolverKind::Cascade => {
                format!("{tolerance}, {} refinement steps", self.refine.max(1))
            }
            SolverKind::Dls => format!(
                "{tolerance}, at most {} iterations",
                self.dls.max_iterations
            ),
            SolverKind::Global | SolverKind::Cold => format!(
                "{tolerance}, {} seeded restarts (seed {})",
                self.global.restarts, self.global.seed
            ),
            SolverKind::Net if self.target == Target::Pose => {
                format!("{tolerance}, at most {} passes", self.net_passes)
            }
            _ => tolerance,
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

/// The solver of `settings` answering for `robot` (the network of
/// `model`, which must have `robot`'s joint count; whether its geometry
/// must match is the caller's decision, [`Model::check_robot`]). The one
/// place any entry point builds a solver.
pub fn build(
    robot: &Robot,
    model: Option<&Model>,
    settings: &SolverSettings,
) -> Result<Box<dyn Solver + Send>, BuildError> {
    build_over(robot, model, settings, None)
}

/// `copies` solvers of `settings` (at least one), the same as [`build`]
/// makes, for a batch split over threads: the cold-start table is
/// indexed once and copied, which is most of the cost of building `cold`
/// and the pose cascade.
pub fn build_copies(
    robot: &Robot,
    model: Option<&Model>,
    settings: &SolverSettings,
    copies: usize,
) -> Result<Vec<Box<dyn Solver + Send>>, BuildError> {
    build_copies_over(robot, model, settings, copies, &mut None)
}

/// [`build_copies`] with a caller's cache of the indexed cold-start
/// table: an empty `table` is filled by the first build that indexes one,
/// a filled one is copied instead of indexed again (tens of ms for the
/// default 65,536 rows). It must hold the table of this `robot` and
/// `model`, or nothing.
pub fn build_copies_over(
    robot: &Robot,
    model: Option<&Model>,
    settings: &SolverSettings,
    copies: usize,
    table: &mut Option<ColdTable>,
) -> Result<Vec<Box<dyn Solver + Send>>, BuildError> {
    (0..copies.max(1))
        .map(|_| build_over(robot, model, settings, Some(table)))
        .collect()
}

/// [`build`], keeping the indexed cold-start table in `cache` when one is
/// given (filled by the first build that indexes one, copied by the rest).
fn build_over(
    robot: &Robot,
    model: Option<&Model>,
    settings: &SolverSettings,
    mut cache: Option<&mut Option<ColdTable>>,
) -> Result<Box<dyn Solver + Send>, BuildError> {
    let kind = settings.kind;
    let model_or = || model.ok_or(BuildError::NeedsModel(kind));
    let net = |refine: usize| -> Result<NetSolver, BuildError> {
        Ok(NetSolver::for_robot(model_or()?, robot, refine)?)
    };
    // The solvers answering with the network itself judge by the settings'
    // tolerances.
    let judged = |net: NetSolver| -> Result<NetSolver, BuildError> {
        Ok(net.with_tolerances(settings.tolerance_m, settings.tolerance_rad)?)
    };
    let mut cold_table = |model: &Model| -> Result<ColdStart, BuildError> {
        let Some(joints) = &model.cold_start_joints else {
            return Err(BuildError::NoColdStartTable(kind));
        };
        let indexed = match cache.as_deref().and_then(Option::as_ref) {
            Some(t) => t.clone(),
            None => {
                let joints: Vec<f64> = joints.iter().map(|&v| v as f64).collect();
                let t = ColdTable::new(robot, &joints)?;
                if let Some(cache) = cache.as_deref_mut() {
                    *cache = Some(t.clone());
                }
                t
            }
        };
        cold_start(robot, indexed, settings)
    };
    Ok(match kind {
        SolverKind::Analytic => Box::new(ClosedForm::new(robot)?),
        SolverKind::Dls => Box::new(DampedLeastSquares {
            position: Dls::new(robot, settings.dls),
            pose: PoseDls::new(robot.clone(), settings.pose_dls),
        }),
        SolverKind::Global => Box::new(Global::new(robot.clone(), settings.global)?),
        SolverKind::Cold => Box::new(cold_table(model_or()?)?),
        SolverKind::Net => Box::new(judged(net(0)?.with_passes(settings.net_passes))?),
        SolverKind::NetRefine => Box::new(judged(net(settings.refine.max(1))?)?),
        SolverKind::Cascade if model.is_some_and(|m| m.target() == Target::Pose) => {
            let model = model_or()?;
            // Without a cold-start table the restarts follow the network.
            let cold = match model.cold_start_joints {
                Some(_) => cold_table(model)?,
                None => cold_start(robot, ColdTable::new(robot, &[])?, settings)?,
            };
            Box::new(cold.with_warm(net(settings.refine.max(1))?))
        }
        SolverKind::Cascade => Box::new(Cascade::new(
            robot,
            Box::new(net(settings.refine)?),
            settings.tolerance_m,
        )?),
    })
}

/// The cold start of `settings` over `table` (a model's, or one learned
/// apart from a model): what `cold` is, for [`build`] and the benchmark
/// programs alike.
pub fn cold_start(
    robot: &Robot,
    table: ColdTable,
    settings: &SolverSettings,
) -> Result<ColdStart, BuildError> {
    Ok(ColdStart::new(
        robot,
        table,
        COLD_CANDIDATES,
        settings.global,
    )?)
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
        let net = build(
            &sim,
            None,
            &SolverSettings::defaults(SolverKind::Net, Target::Position),
        );
        assert!(matches!(net, Err(BuildError::NeedsModel(SolverKind::Net))));
    }

    #[test]
    fn options_reach_every_config_and_bad_ones_are_named() {
        let options = SolverOptions {
            tolerance_m: Some(1e-6),
            tolerance_rad: Some(1e-5),
            refine: Some(5),
            max_iterations: Some(7),
            net_passes: Some(3),
        };
        let s = SolverSettings::new(SolverKind::Global, Target::Pose, &options).unwrap();
        assert_eq!(
            (s.dls.tolerance, s.pose_dls.position_tolerance),
            (1e-6, 1e-6)
        );
        assert_eq!(
            (
                s.global.local.position_tolerance,
                s.global.local.orientation_tolerance
            ),
            (1e-6, 1e-5)
        );
        assert_eq!((s.refine, s.net_passes, s.tolerance_m), (5, 3, 1e-6));
        assert_eq!((s.dls.max_iterations, s.pose_dls.max_iterations), (7, 7));
        // The defaults: the global runs keep their own short iteration cap.
        let d = SolverSettings::defaults(SolverKind::Global, Target::Pose);
        assert_eq!(
            d.global.local.max_iterations,
            GlobalConfig::default().local.max_iterations
        );
        assert_eq!(
            (d.tolerance_m, d.tolerance_rad),
            (EXACT_TOLERANCE_M, EXACT_TOLERANCE_RAD)
        );
        let c = SolverSettings::defaults(SolverKind::Cascade, Target::Position);
        assert_eq!(c.tolerance_m, CASCADE_MAX_ERROR_M);
        for (options, option) in [
            (
                SolverOptions {
                    tolerance_m: Some(f64::NAN),
                    ..SolverOptions::default()
                },
                SolverOption::PositionTolerance,
            ),
            (
                SolverOptions {
                    tolerance_rad: Some(4.0),
                    ..SolverOptions::default()
                },
                SolverOption::OrientationTolerance,
            ),
            (
                SolverOptions {
                    max_iterations: Some(0),
                    ..SolverOptions::default()
                },
                SolverOption::MaxIterations,
            ),
            (
                SolverOptions {
                    net_passes: Some(0),
                    ..SolverOptions::default()
                },
                SolverOption::NetPasses,
            ),
        ] {
            match SolverSettings::new(SolverKind::Dls, Target::Pose, &options) {
                Err(BuildError::BadOption { option: got, .. }) => assert_eq!(got, option),
                other => panic!("{option}: {other:?}"),
            }
        }
    }
}
