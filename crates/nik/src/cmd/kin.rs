use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use nik_infer::{DEFAULT_REFINE, SolverKind, SolverSettings};
use nik_kinematics::{ClosedForm, DlsConfig, Solution, Solver, distance};
use serde_json::json;

use super::print_json;
use crate::args::{ModelArgs, RobotArg};
use crate::joints::{format_joints, joints_from_user, joints_to_user, parse_point};

#[derive(Debug, Args)]
pub struct FkArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// Joint values, one per joint (radians, or degrees with --deg).
    #[arg(required = true, num_args = 1.., allow_negative_numbers = true, value_name = "Q")]
    joints: Vec<f64>,
    /// Joint values are in degrees.
    #[arg(long)]
    deg: bool,
    /// Print `{"position": [x, y, z]}`.
    #[arg(long)]
    json: bool,
}

pub fn fk(args: FkArgs) -> Result<()> {
    let robot = args.robot.load()?;
    let q = joints_from_user(&robot, &args.joints, args.deg, "joints")?;
    let p = robot.fk(&q)?;
    if args.json {
        print_json(&json!({ "position": p }));
    } else {
        println!("position [{:.6}, {:.6}, {:.6}] m", p[0], p[1], p[2]);
        if let Some((i, v)) = robot.limit_violation(&q, 0.0) {
            eprintln!(
                "note: joint {} ({}) = {} is outside its limits",
                i + 1,
                robot.joint_names()[i],
                format_joints(&[v], args.deg)
            );
        }
    }
    Ok(())
}

#[derive(Debug, Args)]
pub struct IkArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// Target tool position x,y,z in metres.
    #[arg(long, allow_hyphen_values = true, value_name = "X,Y,Z")]
    target: String,
    /// Current joints (start / branch choice); default the robot's home.
    /// Space- or comma-separated.
    #[arg(long, num_args = 1.., value_delimiter = ',', allow_negative_numbers = true, value_name = "Q")]
    current: Option<Vec<f64>>,
    /// Solver: analytic, dls, net, net+refine or cascade (what the ROS 2
    /// node runs: net+refine, stepped to far targets, DLS last). Default:
    /// net with --model (net+refine with --refine), else analytic where it
    /// applies, else dls.
    #[arg(long)]
    solver: Option<SolverKind>,
    /// Print every closed-form branch inside the limits.
    #[arg(long, conflicts_with = "model")]
    all: bool,
    /// Joints (input and output) in degrees.
    #[arg(long)]
    deg: bool,
    /// Print one JSON object: `{"joints": [...], "residual_m": r}`, or
    /// `{"solutions": [[...], ...]}` with --all.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    model: ModelArgs,
    /// With --model: refine the network's answer by K damped Gauss-Newton
    /// steps (`--refine` alone means 2; also the cascade's network).
    #[arg(long, value_name = "K", num_args = 0..=1, default_missing_value = "2", requires = "model")]
    refine: Option<usize>,
    /// DLS: stop below this position error, m (finite, > 0, at most 1).
    #[arg(long, default_value_t = DlsConfig::default().tolerance)]
    tolerance: f64,
    /// DLS: most iterations.
    #[arg(long, default_value_t = DlsConfig::default().max_iterations)]
    max_iterations: usize,
}

pub fn ik(args: IkArgs) -> Result<()> {
    let robot = args.robot.load()?;
    let target = parse_point(&args.target, "--target")?;
    let current = match &args.current {
        Some(values) => {
            let mut q = joints_from_user(&robot, values, args.deg, "--current")?;
            // Outside the limits is refused, not clamped (README: "Current
            // joints"); within LIMIT_SLACK_RAD it is rounding, clamped in.
            robot.check_joints(&q).context("--current")?;
            robot.clamp(&mut q);
            q
        }
        None => robot.home().to_vec(),
    };
    let dls_config = DlsConfig {
        tolerance: args.tolerance,
        max_iterations: args.max_iterations,
        ..DlsConfig::default()
    };
    dls_config
        .validate()
        .context("--tolerance / --max-iterations")?;
    // Beyond the summed reach no joints put the tool at the target: that
    // is an error whatever a solver answers.
    let reach = robot.check_target(target);
    let kind = match (args.solver, &args.model.model) {
        (Some(kind), _) => kind,
        (None, Some(_)) if args.refine.is_some() => SolverKind::NetRefine,
        (None, Some(_)) => SolverKind::Net,
        (None, None) => SolverKind::exact_for(&robot),
    };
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
    let model = match (&args.model.model, kind.needs_model()) {
        (Some(_), true) => args.model.load(&robot)?,
        (Some(_), false) => bail!("--model is used by net, net+refine and cascade, not by {kind}"),
        (None, true) => bail!("--solver {kind} needs --model"),
        (None, false) => None,
    };
    let settings = SolverSettings {
        refine: args.refine.unwrap_or(DEFAULT_REFINE),
        dls: dls_config,
        ..SolverSettings::default()
    };
    let mut solver = nik_infer::build(kind, &robot, model.as_ref(), &settings)?;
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
        return report(&args, solver.name(), &sol);
    }
    let result = solver.solve(target, &current);
    let tolerance = if kind == SolverKind::Cascade {
        settings.cascade_max_error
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
    report(&args, solver.name(), &sol)
}

fn report(args: &IkArgs, solver: &str, sol: &Solution) -> Result<()> {
    if args.json {
        print_json(&json!({
            "joints": joints_to_user(&sol.joints, args.deg),
            "residual_m": sol.info.residual,
        }));
    } else {
        println!(
            "joints {}  residual {:.2e} m  ({}{})",
            format_joints(&sol.joints, args.deg),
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
