use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use nik_eval::{Path as EvalPath, Shape};
use nik_kinematics::{ClosedForm, Robot};
use nik_plot::Series;
use tracing::info;

use super::load_robot;
use super::solvers::{self, DEFAULT_REFINE};

#[derive(Debug, Args)]
pub struct PathArgs {
    /// Preset name or TOML robot file.
    robot: String,
    /// circle, ellipse or star.
    name: String,
    /// Output CSV file (header x,y,z; metres).
    #[arg(long, value_name = "FILE.csv")]
    out: PathBuf,
}

pub fn path(args: PathArgs) -> Result<()> {
    let robot = load_robot(&args.robot)?;
    let shape: Shape = args.name.parse().map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut out = crate::files::outputs(crate::files::robot_file(&args.robot))?;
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
    /// Preset name or TOML robot file.
    robot: String,
    /// Model file (needed for the net solvers).
    #[arg(long)]
    model: Option<String>,
    /// circle, ellipse, star, all, or a CSV file with header x,y,z.
    #[arg(long, default_value = "all")]
    path: String,
    /// Solvers to compare, comma-separated: net, net+refine, dls, analytic.
    /// Default: net,net+refine with --model, else the exact solver.
    #[arg(long, value_delimiter = ',')]
    solver: Vec<String>,
    /// Refinement steps of net+refine.
    #[arg(long, default_value_t = DEFAULT_REFINE)]
    refine: usize,
    /// An answer missing its point by more than this counts as a failure,
    /// for every solver, m.
    #[arg(long, default_value_t = nik_eval::FAILURE_TOLERANCE_M, value_name = "M")]
    tolerance: f64,
    /// Use a model trained for an arm of other geometry (refused
    /// otherwise); errors are always measured on ROBOT.
    #[arg(long, requires = "model")]
    allow_other_robot: bool,
    /// Print one JSON object per path and solver instead of the table.
    #[arg(long)]
    json: bool,
    /// Also write the pictures (tracked paths, error along the path) and
    /// metrics.json into this folder.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// The paths named by `--path`.
pub fn paths_for(robot: &Robot, spec: &str) -> Result<Vec<EvalPath>> {
    if spec == "all" {
        return Shape::ALL
            .iter()
            .map(|&s| nik_eval::path_for(robot, s).map_err(Into::into))
            .collect();
    }
    if let Ok(shape) = spec.parse::<Shape>() {
        return Ok(vec![nik_eval::path_for(robot, shape)?]);
    }
    let file = std::path::Path::new(spec);
    if file.exists() {
        return Ok(vec![nik_eval::load_csv(file)?]);
    }
    bail!("--path `{spec}` is not circle, ellipse, star, all or an existing CSV file")
}

pub fn eval(args: EvalArgs) -> Result<()> {
    let robot = load_robot(&args.robot)?;
    let model = args
        .model
        .as_deref()
        .map(|m| solvers::load_model(m, Some(&robot), args.allow_other_robot))
        .transpose()?;
    let names: Vec<String> = if !args.solver.is_empty() {
        args.solver.clone()
    } else if model.is_some() {
        vec!["net".into(), "net+refine".into()]
    } else if ClosedForm::new(&robot).is_ok() {
        vec!["analytic".into()]
    } else {
        vec!["dls".into()]
    };
    let paths = paths_for(&robot, &args.path)?;
    let inputs = [
        crate::files::robot_file(&args.robot),
        args.model.as_deref().map(std::path::Path::new),
        Some(std::path::Path::new(&args.path)),
    ];
    let mut out = crate::files::outputs(inputs.into_iter().flatten())?;
    if let Some(dir) = &args.out {
        out.create_dir_all(dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let rows = evaluate_all(
        &robot,
        model.as_ref(),
        &names,
        args.refine,
        &paths,
        args.tolerance,
        args.out.as_deref().map(|d| (&mut out, d)),
    )?;
    if args.json {
        for m in &rows {
            super::print_json(&serde_json::to_value(m)?);
        }
    } else {
        print!("{}", nik_eval::table(&rows));
    }
    if let Some(dir) = &args.out {
        nik_eval::write_metrics_json_into(&mut out, &rows, &dir.join("metrics.json"))?;
        out.commit()?;
    }
    Ok(())
}

/// Tracks every path with every solver (an answer missing its point by
/// more than `failure_tolerance` m is a failure); with `pictures`, stages
/// a drawing of each tracked path and one error-along-path chart per path
/// into the output set, in the directory given.
pub fn evaluate_all(
    robot: &Robot,
    model: Option<&nik_infer::Model>,
    solver_names: &[String],
    refine: usize,
    paths: &[EvalPath],
    failure_tolerance: f64,
    mut pictures: Option<(&mut nik_fs::OutputSet, &std::path::Path)>,
) -> Result<Vec<nik_eval::Metrics>> {
    let mut rows = Vec::new();
    for path in paths {
        let mut errors = Vec::new();
        for name in solver_names {
            let mut solver = solvers::build(name, robot, model, refine)?;
            let (tracking, metrics) =
                nik_eval::evaluate_with(robot, solver.as_mut(), path, failure_tolerance)
                    .with_context(|| format!("cannot track {} with {name}", path.name))?;
            if let Some((set, dir)) = pictures.as_mut() {
                let title = format!(
                    "{} {}: {} (mean {} mm, max {} mm)",
                    robot.name(),
                    path.name,
                    name,
                    nik_eval::format_value(metrics.mean_mm),
                    nik_eval::format_value(metrics.max_mm)
                );
                let stem = format!("track-{}-{}", path.name, name.replace('+', "-"));
                nik_plot::tracking_into(set, &path.points, &tracking.achieved, &title, dir, &stem)?;
                let pts = tracking
                    .errors_m
                    .iter()
                    .enumerate()
                    .map(|(k, e)| (k as f64, e * 1e3))
                    .collect();
                errors.push(Series::new(name.clone(), pts));
            }
            rows.push(metrics);
        }
        if let Some((set, dir)) = pictures.as_mut() {
            let title = format!(
                "{} {}: position error along the path",
                robot.name(),
                path.name
            );
            nik_plot::lines_into(
                set,
                &errors,
                &title,
                "point k",
                "error [mm] (log)",
                true,
                dir,
                &format!("error-{}", path.name),
            )?;
        }
    }
    Ok(rows)
}
