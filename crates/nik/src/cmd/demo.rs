use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use nik_data::{DatasetConfig, Sampling};
use tracing::info;

use super::load_robot;
use crate::training::{TrainOptions, save_outcome, train_with_progress};

#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Robot to run on: preset name, TOML robot file or URDF file.
    #[arg(long, default_value = "sim")]
    robot: String,
    #[command(flatten)]
    ends: crate::args::ChainEnds,
    /// Output folder (created if missing).
    #[arg(long, default_value = "nik-demo")]
    out: PathBuf,
    /// Dataset grid values per joint (SPEC 2: 30).
    #[arg(long, default_value_t = nik_data::SPEC_GRID, conflicts_with = "random")]
    grid: usize,
    /// Draw N random targets inside the limits instead of the grid (for
    /// arms of many joints, where a grid is too large).
    #[arg(long, value_name = "N")]
    random: Option<usize>,
    /// Dataset seed.
    #[arg(long, default_value_t = 0)]
    data_seed: u64,
    /// Training options (default: adam/swish/mse under nik's protocol).
    #[command(flatten)]
    train: TrainOptions,
}

/// The end-to-end job on one arm: dataset and workspace picture, training
/// with its curve, tracking of the three paths by the network with and
/// without refinement (and the exact solver for reference), pictures, and
/// a Markdown report.
pub fn run(args: DemoArgs, threads: usize, quiet: bool) -> Result<()> {
    let robot = load_robot(&args.robot, &args.ends)?;
    let out = &args.out;
    // Everything goes into one output set, committed at the end: a demo
    // that fails at any step leaves no partial results (and no new folder).
    let mut set = crate::files::outputs(crate::files::robot_file(&args.robot))?;
    set.create_dir_all(out)
        .with_context(|| format!("cannot create output folder {}", out.display()))?;
    let total = Instant::now();
    let mut report = String::new();
    writeln!(report, "# nik demo: robot `{}`\n", robot.name())?;

    // 1. Dataset and workspace.
    let spinner = crate::progress::spinner(quiet, "1/4 generating the SPEC 2 dataset");
    let start = Instant::now();
    let (sampling, targets) = match args.random {
        Some(targets) => (
            Sampling::Random {
                targets,
                samples: nik_data::SPEC_SAMPLES,
            },
            format!("{targets} random targets"),
        ),
        None => (
            Sampling::Grid {
                points_per_joint: args.grid,
                samples: nik_data::SPEC_SAMPLES,
            },
            format!("grid {} per joint", args.grid),
        ),
    };
    let cfg = DatasetConfig {
        sampling,
        seed: args.data_seed,
        ..DatasetConfig::default()
    };
    let data = nik_data::generate(&robot, &cfg)?;
    let data_path = out.join("dataset.parquet");
    nik_data::write_into(&mut set, &data, &data_path)?;
    let data_secs = start.elapsed().as_secs_f64();
    spinner.set_message("1/4 drawing the workspace");
    let points: Vec<[f64; 3]> = data.positions().collect();
    let arm = robot.joint_positions(robot.home())?;
    let title = format!(
        "{} workspace: {} dataset points, arm at home",
        robot.name(),
        points.len()
    );
    nik_plot::workspace_into(&mut set, &points, &arm, &title, out, "workspace")?;
    spinner.finish_and_clear();
    info!(
        "1/4 dataset: {} rows in {:.2} s -> {}",
        data.rows(),
        data_secs,
        data_path.display()
    );
    writeln!(
        report,
        "## 1. Dataset\n\n{} rows ({targets}, 5 samples, eps {}, seed {}), generated and written in {:.2} s: `dataset.parquet`.\n\n![workspace](workspace.png)\n",
        data.rows(),
        cfg.eps,
        cfg.seed,
        data_secs
    )?;

    // 2. Training.
    info!(
        "2/4 training {}/{}/{}",
        args.train.optimizer, args.train.activation, args.train.loss
    );
    let train_cfg = args.train.config(threads);
    let outcome = train_with_progress(&robot, &data, &train_cfg, quiet)?;
    let model_path = out.join("model.nikm");
    save_outcome(&mut set, &outcome, &model_path)?;
    let best = outcome
        .history
        .iter()
        .find(|r| r.epoch == outcome.best_epoch);
    writeln!(
        report,
        "## 2. Training\n\nProtocol `{}`: {} / {} / {}, schedule {}, output {}, training rows {} (perturbations {:?} rad), position loss weight {}, early stopping {}; {} epochs run in {:.1} s ({:.2} s/epoch), best epoch {} (validation joint MAE {:.5} rad): `model.nikm`.\n\n![training](model-training.png)\n",
        train_cfg.protocol,
        train_cfg.optimizer,
        train_cfg.activation,
        train_cfg.loss,
        train_cfg.schedule,
        train_cfg.output_mode,
        train_cfg.rows,
        train_cfg.fresh_eps,
        train_cfg.position_loss,
        if train_cfg.early_stopping {
            "on"
        } else {
            "off"
        },
        outcome.history.len(),
        outcome.seconds,
        outcome.seconds / outcome.history.len().max(1) as f64,
        outcome.best_epoch,
        best.map_or(f64::NAN, |r| r.val_mae_rad),
    )?;

    // 3. Tracking.
    let spinner = crate::progress::spinner(quiet, "3/4 tracking the paths");
    let paths = nik_eval::paths_named(&robot, "all")?;
    let kinds = [
        nik_infer::SolverKind::Net,
        nik_infer::SolverKind::NetRefine,
        nik_infer::SolverKind::default_for(&robot, nik_infer::Target::Position, false, false),
    ];
    let mut solvers = kinds
        .iter()
        .map(|&kind| crate::solvers::build(&robot, Some(&outcome.model), &settings_of(kind)))
        .collect::<Result<Vec<_>>>()?;
    let evaluations =
        nik_eval::evaluate_all(&robot, &mut solvers, &paths, nik_eval::FAILURE_TOLERANCE_M)?;
    crate::pictures::draw_evaluations(&mut set, robot.name(), &paths, &evaluations, out)?;
    crate::pictures::stage_views(&mut set, &robot, &paths, &evaluations, out)?;
    let rows: Vec<nik_eval::Metrics> = evaluations.iter().map(|e| e.metrics.clone()).collect();
    nik_eval::write_metrics_json_into(&mut set, &rows, &out.join("metrics.json"))?;
    spinner.finish_and_clear();
    let table = nik_eval::table(&rows);
    writeln!(report, "## 3. Tracking (SPEC 4, closed loop)\n\n{table}")?;
    writeln!(
        report,
        "The arm in 3-D: [view.html](view.html) (the star; every solver side by side, \
         play it in a browser), and `view-<path>.html` for each path.\n"
    )?;
    for p in &paths {
        writeln!(
            report,
            "![{0}](track-{0}-net.png) ![{0} error](error-{0}.png)\n",
            p.name
        )?;
    }

    // 4. Report.
    writeln!(report, "Total time {:.1} s.", total.elapsed().as_secs_f64())?;
    let report_path = out.join("report.md");
    set.stage(&report_path, report.as_bytes())?;
    set.commit()?;
    print!("{table}");
    println!(
        "results in {}/ (report.md, pictures, view.html, model.nikm, dataset.parquet)",
        out.display()
    );
    Ok(())
}

/// The settings the demo runs `kind` with: the registry's defaults for
/// position targets (the demo takes no solver flags).
pub(crate) fn settings_of(kind: nik_infer::SolverKind) -> nik_infer::SolverSettings {
    nik_infer::SolverSettings::defaults(kind, nik_infer::Target::Position)
}
