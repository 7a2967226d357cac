use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use tracing::info;

use crate::args::GridDataArgs;
use crate::args::RobotArg;

#[derive(Debug, Args)]
pub struct DatasetArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// Output file: `.parquet` or `.csv`.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    #[command(flatten)]
    data: GridDataArgs,
    /// Draw N target joint vectors uniformly inside the limits instead of a
    /// grid (for chains where grid^joints is too large).
    #[arg(long, value_name = "N", conflicts_with = "grid")]
    random: Option<usize>,
    /// Full-pose targets: the tool orientation as a unit quaternion in
    /// columns qx, qy, qz, qw after z (for pose networks, `nik train` on
    /// this file; URDF arms with 5 or more joints).
    #[arg(long)]
    pose: bool,
    /// Random seed; the same seed gives the same file bit for bit.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

pub fn run(args: DatasetArgs, quiet: bool) -> Result<()> {
    let robot = args.robot.load()?;
    if args.out.is_dir() {
        bail!(
            "--out {} is a directory; give a dataset file name ending in .parquet or .csv \
             (e.g. {})",
            args.out.display(),
            args.out.join("dataset.parquet").display()
        );
    }
    // Checked before generating: a bad output fails at once.
    let mut out = crate::files::outputs(args.robot.file())?;
    out.check(&args.out)?;
    nik_data::Format::from_path(&args.out)?;
    let cfg = args.data.config(args.random, args.seed);
    let spinner = crate::progress::spinner(quiet, "generating dataset");
    let start = Instant::now();
    let generated = if args.pose {
        nik_data::generate_pose(&robot, &cfg)
    } else {
        nik_data::generate(&robot, &cfg)
    };
    let dataset = generated.with_context(|| match args.random {
        None => "cannot generate the dataset (for long chains use --random N)",
        Some(_) => "cannot generate the dataset",
    })?;
    let generated = start.elapsed();
    spinner.set_message(format!("writing {}", args.out.display()));
    nik_data::write_into(&mut out, &dataset, &args.out)
        .with_context(|| format!("cannot write the dataset to {}", args.out.display()))?;
    out.commit()?;
    spinner.finish_and_clear();
    info!(
        "wrote {} rows x {} columns to {} (generated in {:.3} s, total {:.3} s)",
        dataset.rows(),
        dataset.width(),
        args.out.display(),
        generated.as_secs_f64(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
