use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use nik_eval::Shape;
use nik_infer::{DEFAULT_REFINE, SolverKind, SolverOptions, SolverSettings, Target};
use tracing::info;

use crate::args::{ModelArgs, RobotArg};
use crate::solvers;

#[derive(Debug, Args)]
pub struct PathArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// circle, ellipse or star.
    name: String,
    /// Output CSV file (header x,y,z; metres).
    #[arg(long, value_name = "FILE.csv")]
    out: PathBuf,
}

pub fn path(args: PathArgs) -> Result<()> {
    let robot = args.robot.load()?;
    let shape: Shape = args.name.parse().map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut out = crate::files::outputs(args.robot.file())?;
    out.check(&args.out)?;
    let path = nik_eval::path_for(&robot, shape)?;
    nik_eval::write_csv_into(&mut out, &path, &args.out)?;
    out.commit()?;
    info!(
        "wrote {} points of {} to {}",
        path.points.len(),
        path.name,
        args.out.display()
    );
    Ok(())
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    #[command(flatten)]
    robot: RobotArg,
    #[command(flatten)]
    model: ModelArgs,
    /// circle, ellipse, star, all, or a CSV file with header x,y,z.
    #[arg(long, default_value = "all")]
    path: String,
    #[arg(long, value_delimiter = ',', help = crate::solvers::solver_help(
        "net,net+refine with --model, else the exact solver. Comma-separated to compare \
         several; each runs with the settings `nik ik` gives it by default (`nik robot show` \
         lists them). A pose network (trained on `nik dataset --pose`) tracks poses: the \
         path's points with the home pose's tool orientation, and the table shows the \
         orientation errors"
    ))]
    solver: Vec<SolverKind>,
    /// Refinement steps of net+refine (and of the cascade's network).
    #[arg(long, default_value_t = DEFAULT_REFINE)]
    refine: usize,
    /// Most passes of a pose network alone (`net`), each from the last
    /// answer, stopping at the first that does not shrink the error.
    #[arg(long, value_name = "N", default_value_t = nik_infer::POSE_NET_PASSES,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1000))]
    net_passes: usize,
    /// An answer missing its point by more than this counts as a failure,
    /// for every solver, m.
    #[arg(long, default_value_t = nik_eval::FAILURE_TOLERANCE_M, value_name = "M")]
    tolerance: f64,
    /// Print one JSON object per path and solver instead of the table.
    #[arg(long)]
    json: bool,
    /// Also write the pictures (tracked paths, error along the path),
    /// metrics.json and the 3-D views (view.html: the star's, or the last
    /// path's; view-<path>.html each with several paths) into this folder.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// The registry's settings of `kind` with this command's flags (its
/// --tolerance judges the answers; the solvers keep their own tolerances).
pub(crate) fn settings_of(
    args: &EvalArgs,
    kind: SolverKind,
    target: Target,
) -> Result<SolverSettings> {
    let options = SolverOptions {
        refine: Some(args.refine),
        net_passes: Some(args.net_passes),
        ..SolverOptions::default()
    };
    solvers::settings(kind, target, &options)
}

/// The solvers asked for, or by default net and net+refine with a model,
/// else the robot's exact solver (`nik eval`, `nik view`).
pub(crate) fn solvers_or_default(
    asked: &[SolverKind],
    robot: &nik_kinematics::Robot,
    model: bool,
) -> Vec<SolverKind> {
    if !asked.is_empty() {
        asked.to_vec()
    } else if model {
        vec![SolverKind::Net, SolverKind::NetRefine]
    } else {
        vec![SolverKind::default_for(
            robot,
            Target::Position,
            false,
            false,
        )]
    }
}

pub fn eval(args: EvalArgs) -> Result<()> {
    let robot = args.robot.load()?;
    let model = args.model.load(&robot, &args.robot)?;
    // A pose network tracks poses: the path points with one tool
    // orientation, on paths the exact pose solver tracks.
    let pose = model
        .as_ref()
        .is_some_and(|m| m.target() == nik_infer::Target::Pose);
    let target = if pose { Target::Pose } else { Target::Position };
    let kinds = solvers_or_default(&args.solver, &robot, model.is_some());
    let mut solvers = kinds
        .iter()
        .map(|&kind| solvers::build(&robot, model.as_ref(), &settings_of(&args, kind, target)?))
        .collect::<Result<Vec<_>>>()?;
    let (paths, pose_orientation) = if pose {
        let (paths, r, centre) =
            nik_eval::pose_paths_named(&robot, &args.path).context("--path")?;
        let which = if centre == robot.home() {
            "home"
        } else {
            "a seeded joint vector (paths around home's were not all trackable)"
        };
        tracing::info!(
            "pose paths around the tool pose of {which}: joints [{}] rad",
            centre
                .iter()
                .map(|v| format!("{v:.6}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        (paths, Some(r))
    } else {
        (
            nik_eval::paths_named(&robot, &args.path).context("--path")?,
            None,
        )
    };
    let inputs = [
        args.robot.file(),
        args.model.file(),
        Some(std::path::Path::new(&args.path)),
    ];
    let mut out = crate::files::outputs(inputs.into_iter().flatten())?;
    if let Some(dir) = &args.out {
        out.create_dir_all(dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let evaluations = match &pose_orientation {
        Some(r) => nik_eval::evaluate_all_poses(&robot, &mut solvers, &paths, r, args.tolerance)?,
        None => nik_eval::evaluate_all(&robot, &mut solvers, &paths, args.tolerance)?,
    };
    let rows: Vec<nik_eval::Metrics> = evaluations.iter().map(|e| e.metrics.clone()).collect();
    if args.json {
        for m in &rows {
            super::print_json(&serde_json::to_value(m)?);
        }
    } else {
        print!("{}", nik_eval::table(&rows));
    }
    if let Some(dir) = &args.out {
        crate::pictures::draw_evaluations(&mut out, robot.name(), &paths, &evaluations, dir)?;
        crate::pictures::stage_views(&mut out, &robot, &paths, &evaluations, dir)?;
        nik_eval::write_metrics_json_into(&mut out, &rows, &dir.join("metrics.json"))?;
        out.commit()?;
    }
    Ok(())
}
