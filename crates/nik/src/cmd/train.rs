use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use tracing::info;

use crate::args::RobotArg;
use crate::training::{TrainOptions, outcome_paths, save_outcome, train_with_progress};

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
}

pub fn run(args: TrainArgs, threads: usize, quiet: bool) -> Result<()> {
    let robot = args.robot.load()?;
    let cfg = args.options.config(threads);
    cfg.validate()?;
    // The outputs must not be the inputs, nor anything but files: checked
    // now, before minutes of training, and again when they are written.
    let inputs = [Some(args.data.as_path()), args.robot.file()];
    let mut out = crate::files::outputs(inputs.into_iter().flatten())?;
    for p in outcome_paths(&args.out) {
        out.check(&p)?;
    }
    let data = nik_data::load(&args.data)
        .with_context(|| format!("cannot read {}", args.data.display()))?;
    let outcome = train_with_progress(&robot, &data, &cfg, quiet)?;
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
