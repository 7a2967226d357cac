use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use nik_data::DatasetConfig;
use tracing::info;

use super::load_robot;

#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Robot to run on.
    #[arg(long, default_value = "sim")]
    robot: String,
    /// Output folder (created if missing).
    #[arg(long, default_value = "nik-demo")]
    out: PathBuf,
    /// Dataset seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

/// The end-to-end job on one arm: dataset and workspace picture, with a
/// Markdown report of what was done.
pub fn run(args: DemoArgs, quiet: bool) -> Result<()> {
    let robot = load_robot(&args.robot)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create output folder {}", args.out.display()))?;
    let mut report = String::new();
    writeln!(report, "# nik demo: robot `{}`\n", robot.name())?;

    let spinner = crate::progress::spinner(quiet, "1/2 generating the SPEC 2 dataset");
    let start = Instant::now();
    let cfg = DatasetConfig {
        seed: args.seed,
        ..DatasetConfig::default()
    };
    let data = nik_data::generate(&robot, &cfg)?;
    let data_path = args.out.join("dataset.parquet");
    nik_data::write(&data, &data_path)?;
    let data_secs = start.elapsed().as_secs_f64();
    spinner.finish_and_clear();
    info!(
        "dataset: {} rows in {:.2} s -> {}",
        data.rows(),
        data_secs,
        data_path.display()
    );
    writeln!(
        report,
        "## Dataset\n\n{} rows ({:?}, eps {}, seed {}), generated and written in {:.2} s: `dataset.parquet`.\n",
        data.rows(),
        cfg.sampling,
        cfg.eps,
        cfg.seed,
        data_secs
    )?;

    let spinner = crate::progress::spinner(quiet, "2/2 drawing the workspace");
    let points: Vec<[f64; 3]> = data.positions().collect();
    let arm = robot.joint_positions(robot.home())?;
    let title = format!(
        "{} workspace: {} dataset points, arm at home",
        robot.name(),
        points.len()
    );
    let pics = nik_plot::workspace(&points, &arm, &title, &args.out, "workspace")?;
    spinner.finish_and_clear();
    writeln!(report, "## Workspace\n\n![workspace](workspace.png)\n")?;

    let report_path = args.out.join("report.md");
    crate::files::write_atomic(&report_path, report.as_bytes())?;
    println!("results in {}/", args.out.display());
    for p in [&data_path, &pics.png, &pics.svg, &report_path] {
        println!("  {}", p.display());
    }
    Ok(())
}
