use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use tracing::info;

use crate::args::RobotArg;
use crate::training::{
    TrainOptions, grow_cold_start, outcome_paths, save_outcome, train_with_progress,
};

#[derive(Debug, Args)]
pub struct TrainArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// Training data (.parquet or .csv, from `nik dataset`).
    #[arg(long, value_name = "FILE")]
    data: PathBuf,
    /// Model file to write (e.g. sim.nikm); history CSV and training-curve
    /// pictures are written beside it.
    #[arg(long, value_name = "MODEL")]
    out: PathBuf,
    #[command(flatten)]
    options: TrainOptions,
    /// Also learn a cold-start table (`nik ik --solver cold`, and the pose
    /// cascade's second stage): joint vectors covering the workspace, grown
    /// where the table failed on random probe poses.
    #[arg(long)]
    cold_start: bool,
    /// Rows of the cold-start table (4 bytes per joint each in the file).
    #[arg(long, value_name = "N", default_value_t = nik_train::DEFAULT_COLD_START_ROWS, requires = "cold_start")]
    cold_start_rows: usize,
}

pub fn run(args: TrainArgs, threads: usize, quiet: bool) -> Result<()> {
    let robot = args.robot.load()?;
    args.options.config(threads).validate()?;
    if args.cold_start && !(1..=nik_train::MAX_COLD_START_ROWS).contains(&args.cold_start_rows) {
        anyhow::bail!(
            "--cold-start-rows {}: must be 1 to {}",
            args.cold_start_rows,
            nik_train::MAX_COLD_START_ROWS
        );
    }
    // The outputs must not be the inputs, nor anything but files: checked
    // now, before minutes of training, and again when they are written.
    let inputs = [Some(args.data.as_path()), args.robot.file()];
    let mut out = crate::files::outputs(inputs.into_iter().flatten())?;
    for p in outcome_paths(&args.out) {
        out.check(&p)?;
    }
    let data = nik_data::load(&args.data)
        .with_context(|| format!("cannot read {}", args.data.display()))?;
    let target = if data.is_pose() {
        nik_infer::Target::Pose
    } else {
        nik_infer::Target::Position
    };
    let cfg = args.options.config_for(threads, target);
    let mut outcome = train_with_progress(&robot, &data, &cfg, quiet)?;
    if args.cold_start {
        grow_cold_start(
            &mut outcome.model,
            &robot,
            args.cold_start_rows,
            cfg.seed,
            quiet,
        )?;
    }
    if crate::args::is_urdf(&args.robot.robot) {
        let urdf = std::path::Path::new(&args.robot.robot);
        outcome
            .model
            .record_urdf(urdf)
            .with_context(|| format!("cannot read {}", urdf.display()))?;
    }
    let written = save_outcome(&mut out, &outcome, &args.out)?;
    out.commit()?;
    info!(
        "wrote {}",
        written
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}
