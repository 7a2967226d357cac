use anyhow::{Context, Result, anyhow, bail};
use std::path::PathBuf;

use clap::{ArgGroup, Args};
use nik_infer::{DEFAULT_REFINE, SolverKind, SolverSettings, Target};
use nik_kinematics::{
    ClosedForm, DlsConfig, Global, GlobalConfig, Pose, PoseDls, PoseDlsConfig, PoseSolveInfo,
    Robot, Solution, Solver, Vec3, distance,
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
    /// Target tool orientation as a quaternion qx,qy,qz,qw (normalised;
    /// what `nik fk --json` prints): solve for the full pose with
    /// --solver dls (the default then) or global.
    #[arg(long, allow_hyphen_values = true, value_name = "QX,QY,QZ,QW")]
    orientation: Option<String>,
    /// Current joints (start / branch choice); default the robot's home
    /// (a URDF robot's: zero clamped into the limits).
    /// Space- or comma-separated.
    #[arg(long, num_args = 1.., value_delimiter = ',', allow_negative_numbers = true, value_name = "Q")]
    current: Option<Vec<f64>>,
    /// Solver: analytic, dls, global (dls from the current joints, then
    /// from seeded, stratified restarts), net, net+refine or cascade (what
    /// the ROS 2 node runs: net+refine, stepped to far targets, DLS last).
    /// Default: net with --model (net+refine with --refine), else dls with
    /// --orientation, else analytic where it applies, else dls.
    #[arg(long)]
    solver: Option<SolverKind>,
    /// Print every closed-form branch inside the limits.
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
    /// DLS / global: stop below this position error, m (finite, > 0, at
    /// most 1).
    #[arg(long, default_value_t = DlsConfig::default().tolerance)]
    tolerance: f64,
    /// With --orientation (or pose rows in --targets): stop below this
    /// orientation error, rad (finite, > 0, at most pi).
    #[arg(long, default_value_t = ORIENTATION_TOLERANCE_RAD, requires = "pose_input")]
    orientation_tolerance: f64,
    /// DLS: most iterations.
    #[arg(long, default_value_t = DlsConfig::default().max_iterations)]
    max_iterations: usize,
}

/// `nik ik --orientation`'s default orientation tolerance, rad.
const ORIENTATION_TOLERANCE_RAD: f64 = 1e-10;

/// Parses `--orientation qx,qy,qz,qw` into a pose at `position`: the
/// quaternion normalised; non-numbers, NaN, infinities and zero norm
/// refused with the flag and the value in the message.
fn parse_pose(position: [f64; 3], text: &str) -> Result<Pose> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 4 {
        bail!(
            "--orientation `{text}` must be four comma-separated numbers qx,qy,qz,qw              (a quaternion)"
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

/// The solver when none is named: net with --model (net+refine with
/// --refine), else dls for pose targets, else the exact one (the closed
/// form where it applies).
fn solver_kind(args: &IkArgs, robot: &Robot, pose: bool) -> SolverKind {
    match (args.solver, &args.model.model) {
        (Some(kind), _) => kind,
        (None, Some(_)) if args.refine.is_some() => SolverKind::NetRefine,
        (None, Some(_)) => SolverKind::Net,
        (None, None) if pose => SolverKind::Dls,
        (None, None) => SolverKind::exact_for(robot),
    }
}

/// --tolerance and --max-iterations as a DLS configuration, checked.
fn dls_config(args: &IkArgs) -> Result<DlsConfig> {
    let config = DlsConfig {
        tolerance: args.tolerance,
        max_iterations: args.max_iterations,
        ..DlsConfig::default()
    };
    config
        .validate()
        .context("--tolerance / --max-iterations")?;
    Ok(config)
}

/// The solver `kind` for position targets, with the command's settings
/// (--model, --refine, --tolerance, --max-iterations).
fn position_solver(
    args: &IkArgs,
    robot: &Robot,
    kind: SolverKind,
) -> Result<Box<dyn Solver + Send>> {
    let dls = dls_config(args)?;
    let model = match (&args.model.model, kind.needs_model()) {
        (Some(_), true) => args.model.load(robot, &args.robot)?,
        (Some(_), false) => {
            bail!("--model is used by cold, net, net+refine and cascade, not by {kind}")
        }
        (None, true) => bail!("--solver {kind} needs --model"),
        (None, false) => None,
    };
    if let Some(m) = &model
        && m.target() == Target::Pose
        && matches!(kind, SolverKind::Net | SolverKind::NetRefine)
    {
        bail!(
            "{kind} needs the target's orientation with model {} (a pose network): give \
             --orientation (or qx,qy,qz,qw columns), or use --solver cascade or cold",
            args.model.model.as_deref().unwrap_or_default()
        );
    }
    let defaults = SolverSettings::default();
    let settings = SolverSettings {
        refine: args.refine.unwrap_or(DEFAULT_REFINE),
        dls,
        // A position target: the position rows alone, to --tolerance.
        global: GlobalConfig {
            local: PoseDlsConfig {
                position_tolerance: args.tolerance,
                orientation_weight: 0.0,
                ..defaults.global.local
            },
            ..defaults.global
        },
        ..defaults
    };
    Ok(nik_infer::build(kind, robot, model.as_ref(), &settings)?)
}

/// The pose solvers on any arm: [`PoseDls`] (`dls`) and [`Global`]
/// (`global`), and with --model the learned ones (`cold`, `net`,
/// `net+refine`, `cascade`), to --tolerance and --orientation-tolerance
/// (dls: at most --max-iterations).
fn pose_solver(args: &IkArgs, kin: &Robot, kind: SolverKind) -> Result<Box<dyn Solver>> {
    let tolerances = |local: PoseDlsConfig| PoseDlsConfig {
        position_tolerance: args.tolerance,
        orientation_tolerance: args.orientation_tolerance,
        ..local
    };
    if kind.needs_model() {
        let Some(model) = args.model.load(kin, &args.robot)? else {
            bail!("--solver {kind} needs --model");
        };
        if model.target() == Target::Position && kind != SolverKind::Cold {
            bail!(
                "{kind} solves for tool positions only with model {} (a position network; \
                 train a pose network on a `nik dataset --pose` file, or use --solver cold \
                 with a cold-start table, dls or global)",
                args.model.model.as_deref().unwrap_or_default()
            );
        }
        let defaults = SolverSettings::default();
        let settings = SolverSettings {
            refine: args.refine.unwrap_or(DEFAULT_REFINE),
            global: GlobalConfig {
                local: tolerances(defaults.global.local),
                ..defaults.global
            },
            ..defaults
        };
        settings
            .global
            .local
            .validate()
            .context("--tolerance / --orientation-tolerance")?;
        return Ok(nik_infer::build(kind, kin, Some(&model), &settings)
            .with_context(|| format!("cannot build solver {kind}"))?);
    }
    Ok(if kind == SolverKind::Global {
        let defaults = GlobalConfig::default();
        let config = GlobalConfig {
            local: tolerances(defaults.local),
            ..defaults
        };
        config
            .local
            .validate()
            .context("--tolerance / --orientation-tolerance")?;
        Box::new(Global::new(kin.clone(), config)?)
    } else {
        let config = tolerances(PoseDlsConfig {
            max_iterations: args.max_iterations,
            ..PoseDlsConfig::default()
        });
        config
            .validate()
            .context("--tolerance / --orientation-tolerance / --max-iterations")?;
        Box::new(PoseDls::new(kin.clone(), config))
    })
}

/// `nik ik` for one target: every solver.
fn ik_one(args: &IkArgs, robot: Robot) -> Result<()> {
    let target = target_arg(args)?;
    let pose = pose_arg(args, target)?;
    let current = current_arg(args, &robot)?;
    dls_config(args)?;
    // Beyond the summed reach no joints put the tool at the target: that
    // is an error whatever a solver answers.
    let reach = robot.check_target(target);
    let kind = solver_kind(args, &robot, pose.is_some());
    if let Some(pose) = &pose {
        if !kind.solves_poses() {
            bail!(
                "--orientation needs a pose solver (--solver dls, global, or with a pose \
                 model cold, net, net+refine or cascade); {kind} solves for tool positions only"
            );
        }
        if args.model.model.is_some() && !kind.needs_model() {
            bail!("--model is used by cold, net, net+refine and cascade, not by {kind}");
        }
        reach?;
        return ik_pose(args, &robot, kind, target, Some(pose), &current);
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
    let mut solver = position_solver(args, &robot, kind)?;
    if matches!(kind, SolverKind::Net | SolverKind::NetRefine) {
        reach?;
        let sol = solver.solve(target, &current)?;
        if sol.info.residual > 1e-3 {
            tracing::warn!(
                "the answer misses the target by {:.2} mm: the network is trained for current joints \
                 near the answer (SPEC 2 perturbs by ±eps/2); start nearer, add --refine steps or \
                 use --solver cascade",
                sol.info.residual * 1e3
            );
        }
        return report(args, &robot, solver.name(), &sol);
    }
    let result = solver.solve(target, &current);
    let tolerance = if kind == SolverKind::Cascade {
        SolverSettings::default().cascade_max_error
    } else {
        args.tolerance
    };
    let not_converged = |sol: &Solution| {
        format!(
            "{} did not converge: best position error {:.3e} m after {} iterations \
             (tolerance {:.1e} m)",
            solver.name(),
            sol.info.residual,
            sol.info.iterations,
            tolerance,
        )
    };
    if let Err(far) = reach {
        return Err(match result {
            Ok(sol) if !sol.info.converged => anyhow!("{}: {far}", not_converged(&sol)),
            _ => far.into(),
        });
    }
    let sol = result?;
    if !sol.info.converged {
        bail!(
            "{}; the target is probably unreachable from this start \
             (about {:.4} m from the nearest point found)",
            not_converged(&sol),
            sol.info.residual
        );
    }
    report(args, &robot, solver.name(), &sol)
}

/// The pose solvers [`PoseDls`] (`dls`) and [`Global`] (`global`) on any
/// arm: the full `pose` (`nik ik --orientation`), or the position
/// `target` alone without one. A miss is an error that gives the
/// residuals.
fn ik_pose(
    args: &IkArgs,
    kin: &Robot,
    kind: SolverKind,
    target: Vec3,
    pose: Option<&Pose>,
    current: &[f64],
) -> Result<()> {
    let mut solver = pose_solver(args, kin, kind)?;
    let Some(pose) = pose else {
        // A position target: the position rows alone, to --tolerance.
        let sol = solver.solve(target, current)?;
        if !sol.info.converged {
            bail!(
                "{} did not converge: best position error residual_m = {:.3e} m after {} \
                 iterations (tolerance {:.1e} m); the target is probably unreachable{}",
                solver.name(),
                sol.info.residual,
                sol.info.iterations,
                args.tolerance,
                if kind == SolverKind::Global {
                    ""
                } else {
                    " from this start (--solver global tries restarts)"
                }
            );
        }
        return report(args, kin, solver.name(), &sol);
    };
    let (joints, info): (Vec<f64>, PoseSolveInfo) = solver.solve_pose(pose, current)?;
    let direct = matches!(kind, SolverKind::Net | SolverKind::NetRefine);
    if direct && (info.residual_m > 1e-3 || info.residual_rad > 0.5f64.to_radians()) {
        tracing::warn!(
            "the answer misses the pose by {:.2} mm and {:.2}°: the network is trained for \
             current joints near the answer; start nearer, add --refine steps or use --solver \
             cascade",
            info.residual_m * 1e3,
            info.residual_rad.to_degrees()
        );
    }
    if !info.converged && !direct {
        bail!(
            "{} did not converge: best position error residual_m = {:.3e} m and orientation \
             error residual_rad = {:.3e} rad after {} iterations (tolerances {:.1e} m, {:.1e} \
             rad); the pose is probably unreachable{}",
            solver.name(),
            info.residual_m,
            info.residual_rad,
            info.iterations,
            args.tolerance,
            args.orientation_tolerance,
            if kind == SolverKind::Dls {
                " from this start (--solver global tries restarts)"
            } else {
                ""
            }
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
