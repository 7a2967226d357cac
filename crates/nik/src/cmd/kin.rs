use anyhow::{Context, Result, anyhow, bail};
use std::path::PathBuf;

use clap::{ArgGroup, Args};
use nik_infer::{Model, SolverKind, SolverOptions, SolverSettings, Target};
use nik_kinematics::{
    ClosedForm, Pose, PoseSolveInfo, Robot, Solution, Solver, Vec3, distance,
    transform::angle_between,
};
use serde_json::json;

use super::print_json;

mod batch;
use crate::args::{ModelArgs, RobotArg};
use crate::joints::{
    arm_joints_to_user, format_arm_joints, format_joints, joints_from_user, joints_to_user,
    parse_point,
};

#[derive(Debug, Args)]
pub struct FkArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// Joint values, one per joint (radians, or degrees with --deg; metres
    /// for prismatic joints).
    #[arg(required = true, num_args = 1.., allow_negative_numbers = true, value_name = "Q")]
    joints: Vec<f64>,
    /// Joint values are in degrees.
    #[arg(long)]
    deg: bool,
    /// Print `{"position": [x, y, z], "orientation": [qx, qy, qz, qw]}`.
    #[arg(long)]
    json: bool,
}

pub fn fk(args: FkArgs) -> Result<()> {
    let robot = args.robot.load()?;
    let q = joints_from_user(&robot, &args.joints, args.deg, "joints")?;
    // A DH robot's position is its DH fast path's (what datasets are made with).
    let pose = robot.fk_pose(&q)?;
    print_fk(&args, &robot, &q, pose.translation, pose.quaternion());
    Ok(())
}

fn print_fk(args: &FkArgs, arm: &Robot, q: &[f64], p: Vec3, o: [f64; 4]) {
    if args.json {
        print_json(&json!({ "position": p, "orientation": o }));
    } else {
        println!("position [{:.6}, {:.6}, {:.6}] m", p[0], p[1], p[2]);
        println!(
            "orientation [{:.6}, {:.6}, {:.6}, {:.6}] (qx, qy, qz, qw)",
            o[0], o[1], o[2], o[3]
        );
        if let Some((i, v)) = arm.limit_violation(q, 0.0) {
            eprintln!(
                "note: joint {} ({}) = {} is outside its limits",
                i + 1,
                arm.joint_names()[i],
                if arm.turns(i) {
                    format_joints(&[v], args.deg)
                } else {
                    format!("{v:.6} m")
                }
            );
        }
    }
}

#[derive(Debug, Args)]
#[command(group(ArgGroup::new("pose_input").args(["orientation", "targets"]).multiple(true)))]
pub struct IkArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// Target tool position x,y,z in metres.
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "X,Y,Z",
        required_unless_present = "targets"
    )]
    target: Option<String>,
    /// Solve a batch: a CSV file of targets with header `x,y,z`, then
    /// optionally `qx,qy,qz,qw` (pose targets), then optionally `q1_in` …
    /// `qn_in` (each target's current joints, rad / m; default the home
    /// joints). Needs --out; prints a summary.
    #[arg(
        long,
        value_name = "FILE",
        requires = "out",
        conflicts_with_all = ["target", "orientation", "current", "all", "deg"]
    )]
    targets: Option<PathBuf>,
    /// With --targets: the answers CSV, a row per target in order
    /// (`q1…qn,residual_m,residual_rad,converged,us`), written all or
    /// nothing.
    #[arg(
        long,
        value_name = "FILE",
        requires = "targets",
        conflicts_with_all = ["target", "orientation", "current", "all"]
    )]
    out: Option<PathBuf>,
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "QX,QY,QZ,QW",
        help = format!(
            "Target tool orientation as a quaternion qx,qy,qz,qw (normalised; what `nik fk \
             --json` prints): solve for the full pose with --solver {} (dls is the default then)",
            crate::solvers::pose_solvers()
        )
    )]
    orientation: Option<String>,
    /// Current joints (start / branch choice); default the robot's home
    /// (a URDF robot's: zero clamped into the limits).
    /// Space- or comma-separated.
    #[arg(long, num_args = 1.., value_delimiter = ',', allow_negative_numbers = true, value_name = "Q")]
    current: Option<Vec<f64>>,
    #[arg(long, help = crate::solvers::solver_help(
        "net with --model (net+refine with --refine), else dls with --orientation, else \
         analytic where it applies, else dls. With a pose network the model's solvers answer \
         full poses only (--orientation), with a position network positions only"
    ))]
    solver: Option<SolverKind>,
    /// Print every closed-form branch inside the limits (position targets
    /// only).
    #[arg(long, conflicts_with = "model")]
    all: bool,
    /// Joints (input and output) in degrees.
    #[arg(long)]
    deg: bool,
    /// Print one JSON object: `{"joints": [...], "residual_m": r}` (and
    /// `"residual_rad": a` with --orientation), or `{"solutions": [[...],
    /// ...]}` with --all, or with --targets `{"n", "solved",
    /// "success_rate", "median_us", "p99_us"}`.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    model: ModelArgs,
    /// With --model: refine the network's answer by K damped Gauss-Newton
    /// steps (`--refine` alone means 2; also the cascade's network).
    #[arg(long, value_name = "K", num_args = 0..=1, default_missing_value = "2", requires = "model")]
    refine: Option<usize>,
    /// An answer within this position error, m, is a solution (a finite
    /// number above 0, at most 1): any other is a miss (exit 1;
    /// `converged` false in --targets rows), whatever the solver. dls,
    /// global and cold also stop there. Default 1e-3 for net and for
    /// cascade on position targets (the network's precision, the
    /// cascade's acceptance), else 1e-10.
    #[arg(long)]
    tolerance: Option<f64>,
    /// With --orientation (or pose rows in --targets): the same for the
    /// orientation error, rad (finite, > 0, at most pi). Default 1e-2 for
    /// net, else 1e-10.
    #[arg(long, requires = "pose_input")]
    orientation_tolerance: Option<f64>,
    #[arg(long, value_name = "N", help = format!(
        "dls: most iterations (default {})",
        nik_infer::SolverSettings::defaults(SolverKind::Dls, Target::Position).dls.max_iterations
    ))]
    max_iterations: Option<usize>,
}

/// What makes an answer a solution: position error (m) and, for a pose,
/// orientation error (rad) at most these (the solver's tolerances).
#[derive(Debug, Clone, Copy)]
struct Tolerances {
    m: f64,
    rad: f64,
}

impl Tolerances {
    fn of(settings: &SolverSettings) -> Tolerances {
        Tolerances {
            m: settings.tolerance_m,
            rad: settings.tolerance_rad,
        }
    }

    fn met(&self, m: f64, rad: Option<f64>) -> bool {
        m <= self.m && rad.is_none_or(|r| r <= self.rad)
    }
}

/// The registry's settings of `kind` for this kind of target, with the
/// command's flags (--tolerance, --orientation-tolerance, --refine,
/// --max-iterations).
pub(crate) fn settings(args: &IkArgs, kind: SolverKind, pose: bool) -> Result<SolverSettings> {
    let target = if pose { Target::Pose } else { Target::Position };
    crate::solvers::settings(
        kind,
        target,
        &SolverOptions {
            tolerance_m: args.tolerance,
            tolerance_rad: args.orientation_tolerance,
            refine: args.refine,
            max_iterations: args.max_iterations,
            net_passes: None,
        },
    )
}

/// Parses `--orientation qx,qy,qz,qw` into a pose at `position`: the
/// quaternion normalised; non-numbers, NaN, infinities and zero norm
/// refused with the flag and the value in the message.
fn parse_pose(position: [f64; 3], text: &str) -> Result<Pose> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 4 {
        bail!(
            "--orientation `{text}` must be four comma-separated numbers qx,qy,qz,qw (a quaternion)"
        );
    }
    let mut q = [0.0; 4];
    for (v, s) in q.iter_mut().zip(&parts) {
        *v = s
            .parse::<f64>()
            .with_context(|| format!("--orientation `{text}`: `{s}` is not a number"))?;
    }
    Pose::from_quaternion(position, q).with_context(|| format!("--orientation `{text}`"))
}

pub fn ik(args: IkArgs) -> Result<()> {
    match (&args.targets, &args.out) {
        (Some(targets), Some(out)) => return batch::ik_batch(&args, targets, out),
        (Some(_), None) => bail!("--targets needs --out FILE (the answers CSV)"),
        (None, Some(_)) => bail!("--out is for the answers of --targets FILE"),
        (None, None) => {}
    }
    ik_one(&args, args.robot.load()?)
}

/// The single form's `--target` (clap makes it present without --targets).
fn target_arg(args: &IkArgs) -> Result<Vec3> {
    let text = args
        .target
        .as_deref()
        .ok_or_else(|| anyhow!("--target X,Y,Z (or --targets FILE) is required"))?;
    parse_point(text, "--target")
}

/// The full pose of `--orientation` at `target`, if one is given.
fn pose_arg(args: &IkArgs, target: Vec3) -> Result<Option<Pose>> {
    args.orientation
        .as_deref()
        .map(|text| parse_pose(target, text))
        .transpose()
}

/// `--current`, or `home` without it. Outside the limits is refused, not
/// clamped (README: "Current joints"); within LIMIT_SLACK_RAD it is
/// rounding, clamped in.
fn current_arg(args: &IkArgs, robot: &Robot) -> Result<Vec<f64>> {
    let Some(values) = &args.current else {
        return Ok(robot.home().to_vec());
    };
    let mut q = joints_from_user(robot, values, args.deg, "--current")?;
    robot.check_joints(&q).context("--current")?;
    robot.clamp(&mut q);
    Ok(q)
}

/// The solver named by --solver, or the registry's default for this
/// command's inputs ([`SolverKind::default_for`]).
pub(crate) fn solver_kind(args: &IkArgs, robot: &Robot, pose: bool) -> SolverKind {
    args.solver.unwrap_or_else(|| {
        let target = if pose { Target::Pose } else { Target::Position };
        SolverKind::default_for(
            robot,
            target,
            args.model.model.is_some(),
            args.refine.is_some(),
        )
    })
}

/// The one rule for a model's solvers: they answer the kind of target
/// its network was trained on (a pose network full poses, a position
/// network positions); `dls` and `global` answer both without a model.
fn check_model_target(args: &IkArgs, model: &Model, kind: SolverKind, pose: bool) -> Result<()> {
    let file = args.model.model.as_deref().unwrap_or_default();
    match (model.target(), pose) {
        (Target::Pose, false) => bail!(
            "{kind} needs the target's orientation with model {file} (a pose network: its \
             solvers answer full poses only): give --orientation (or qx,qy,qz,qw columns in \
             --targets), or solve for the position alone with --solver dls or global and no \
             --model"
        ),
        (Target::Position, true) => bail!(
            "{kind} solves for tool positions only with model {file} (a position network; train \
             a pose network on a `nik dataset --pose` file, or use --solver dls or global and no \
             --model)"
        ),
        _ => Ok(()),
    }
}

/// The model of --model for `kind` (which must need one), bound to
/// `robot` and checked against the kind of target.
fn model_for(args: &IkArgs, robot: &Robot, kind: SolverKind, pose: bool) -> Result<Model> {
    let Some(model) = args.model.load(robot, &args.robot)? else {
        bail!("--solver {kind} needs --model");
    };
    check_model_target(args, &model, kind, pose)?;
    Ok(model)
}

/// Refuses --model for a solver that does not use one.
fn check_model_used(args: &IkArgs, kind: SolverKind) -> Result<()> {
    if args.model.model.is_some() && !kind.needs_model() {
        bail!(
            "--model is used by {}, not by {kind}",
            crate::solvers::model_solvers()
        );
    }
    Ok(())
}

/// The solver of `settings` for `robot`, with the model of --model where
/// it needs one (checked against the kind of target).
fn solver(
    args: &IkArgs,
    robot: &Robot,
    settings: &SolverSettings,
) -> Result<Box<dyn Solver + Send>> {
    let model = solver_model(args, robot, settings)?;
    crate::solvers::build(robot, model.as_ref(), settings)
}

/// The model the solver of `settings` answers with (`None` for the
/// solvers without one); --model given to one of those is refused.
fn solver_model(args: &IkArgs, robot: &Robot, settings: &SolverSettings) -> Result<Option<Model>> {
    let kind = settings.kind;
    check_model_used(args, kind)?;
    if !kind.needs_model() {
        return Ok(None);
    }
    model_for(args, robot, kind, settings.target == Target::Pose).map(Some)
}

/// The one message of a miss, every solver alike: the errors reached,
/// the tolerances and what to try. `rad` is the orientation error of a
/// pose target.
fn miss_message(
    solver: &str,
    kind: SolverKind,
    m: f64,
    rad: Option<f64>,
    iterations: usize,
    tol: Tolerances,
) -> String {
    let errors = match rad {
        None => format!("best position error residual_m = {m:.3e} m"),
        Some(r) => format!(
            "best position error residual_m = {m:.3e} m and orientation error residual_rad = \
             {r:.3e} rad"
        ),
    };
    let after = if iterations > 0 {
        format!(" after {iterations} iterations")
    } else {
        String::new()
    };
    let limits = match rad {
        None => format!("tolerance {:.1e} m", tol.m),
        Some(_) => format!("tolerances {:.1e} m, {:.1e} rad", tol.m, tol.rad),
    };
    let what = if rad.is_some() { "pose" } else { "target" };
    let hint = match kind {
        SolverKind::Net | SolverKind::NetRefine => "the network is trained for current joints \
             near the answer: start nearer, add --refine steps or use --solver cascade"
            .to_string(),
        SolverKind::Dls => format!(
            "the {what} is probably unreachable from this start (--solver global tries restarts)"
        ),
        _ => format!("the {what} is probably unreachable"),
    };
    format!("{solver} did not converge: {errors}{after} ({limits}); {hint}")
}

/// `nik ik` for one target: every solver. A miss (an answer outside the
/// tolerances) is an error for every solver.
fn ik_one(args: &IkArgs, robot: Robot) -> Result<()> {
    let target = target_arg(args)?;
    let pose = pose_arg(args, target)?;
    if args.all && pose.is_some() {
        bail!(
            "--all lists the closed-form branches of a position target; no solver lists every \
             solution of a full pose (--orientation): leave out --all, or --orientation"
        );
    }
    let current = current_arg(args, &robot)?;
    // Beyond the summed reach no joints put the tool at the target: that
    // is an error whatever a solver answers.
    let reach = robot.check_target(target);
    let kind = solver_kind(args, &robot, pose.is_some());
    let settings = settings(args, kind, pose.is_some())?;
    let tol = Tolerances::of(&settings);
    if let Some(pose) = &pose {
        if !kind.solves_poses() {
            bail!(
                "--orientation needs a pose solver (--solver {}); {kind} solves for tool \
                 positions only",
                crate::solvers::pose_solvers()
            );
        }
        check_model_used(args, kind)?;
        reach?;
        return ik_pose(args, &robot, &settings, pose, &current);
    }
    if args.all {
        if kind != SolverKind::Analytic {
            bail!("--all lists closed-form branches; it needs --solver analytic");
        }
        let cf = ClosedForm::new(&robot)?;
        reach?;
        let all = cf.solve_all(target, &current);
        if all.is_empty() {
            let mut solver = cf;
            // The solver's own error says why (and how far away).
            solver.solve(target, &current)?;
            bail!("no branch reaches {target:?} inside the joint limits");
        }
        if args.json {
            let sols: Vec<Vec<f64>> = all.iter().map(|q| joints_to_user(q, args.deg)).collect();
            print_json(&json!({ "solutions": sols }));
        } else {
            for (k, q) in all.iter().enumerate() {
                let r = distance(robot.fk(q)?, target);
                println!(
                    "branch {}: {}  residual {r:.2e} m",
                    k + 1,
                    format_joints(q, args.deg)
                );
            }
        }
        return Ok(());
    }
    let mut solver = solver(args, &robot, &settings)?;
    let result = solver.solve(target, &current);
    // FK of the answer is the judge, whatever the solver claims.
    let miss = |sol: &Solution| -> Result<Option<String>> {
        let m = distance(robot.fk(&sol.joints)?, target);
        Ok((!(sol.info.converged && tol.met(m, None)))
            .then(|| miss_message(solver.name(), kind, m, None, sol.info.iterations, tol)))
    };
    if let Err(far) = reach {
        return Err(match &result {
            Ok(sol) => match miss(sol)? {
                Some(message) => anyhow!("{message}: {far}"),
                None => far.into(),
            },
            Err(_) => far.into(),
        });
    }
    let sol = result?;
    if let Some(message) = miss(&sol)? {
        bail!("{message}");
    }
    report(args, &robot, solver.name(), &sol)
}

/// A full pose (`nik ik --orientation`) with any pose solver. A miss is
/// an error that gives both residuals.
fn ik_pose(
    args: &IkArgs,
    kin: &Robot,
    settings: &SolverSettings,
    pose: &Pose,
    current: &[f64],
) -> Result<()> {
    let (kind, tol) = (settings.kind, Tolerances::of(settings));
    let mut solver = solver(args, kin, settings)?;
    let (joints, info): (Vec<f64>, PoseSolveInfo) = solver.solve_pose(pose, current)?;
    // FK of the answer is the judge, whatever the solver claims.
    let reached = kin.fk_pose(&joints)?;
    let m = distance(reached.translation, pose.translation);
    let rad = angle_between(&pose.rotation, &reached.rotation);
    if !(info.converged && tol.met(m, Some(rad))) {
        bail!(
            "{}",
            miss_message(solver.name(), kind, m, Some(rad), info.iterations, tol)
        );
    }
    if args.json {
        print_json(&json!({
            "joints": arm_joints_to_user(kin, &joints, args.deg),
            "residual_m": info.residual_m,
            "residual_rad": info.residual_rad,
        }));
    } else {
        println!(
            "joints {}  residual {:.2e} m, {:.2e} rad  ({}, {} iterations)",
            format_arm_joints(kin, &joints, args.deg),
            info.residual_m,
            info.residual_rad,
            solver.name(),
            info.iterations
        );
    }
    Ok(())
}

fn report(args: &IkArgs, arm: &Robot, solver: &str, sol: &Solution) -> Result<()> {
    if args.json {
        print_json(&json!({
            "joints": arm_joints_to_user(arm, &sol.joints, args.deg),
            "residual_m": sol.info.residual,
        }));
    } else {
        println!(
            "joints {}  residual {:.2e} m  ({}{})",
            format_arm_joints(arm, &sol.joints, args.deg),
            sol.info.residual,
            solver,
            if sol.info.iterations > 0 {
                format!(", {} iterations", sol.info.iterations)
            } else {
                String::new()
            }
        );
    }
    Ok(())
}
