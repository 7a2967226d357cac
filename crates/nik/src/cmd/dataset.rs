use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use nik_data::{DatasetConfig, Sampling};
use tracing::info;

use super::load_robot;

#[derive(Debug, Args)]
pub struct DatasetArgs {
    /// Preset name or TOML robot file.
    robot: String,
    /// Output file: `.parquet` or `.csv`.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Grid values per joint, both limits included (SPEC 2).
    #[arg(long, default_value_t = nik_data::SPEC_GRID, conflicts_with = "random")]
    grid: usize,
    /// Draw N target joint vectors uniformly inside the limits instead of a
    /// grid (for chains where grid^joints is too large).
    #[arg(long, value_name = "N")]
    random: Option<usize>,
    /// Perturbed rows per target (each gives a different current-joint input).
    #[arg(long, default_value_t = nik_data::SPEC_SAMPLES)]
    samples: usize,
    /// Perturbation width: q_in = q + eps * (U(0,1) - 0.5) per joint, rad.
    /// Larger values train the network for larger jumps.
    #[arg(long, default_value_t = nik_data::SPEC_EPS)]
    eps: f64,
    /// Random seed; the same seed gives the same file bit for bit.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

pub fn run(args: DatasetArgs, quiet: bool) -> Result<()> {
    let robot = load_robot(&args.robot)?;
    if args.out.is_dir() {
        bail!(
            "--out {} is a directory; give a dataset file name ending in .parquet or .csv \
             (e.g. {})",
            args.out.display(),
            args.out.join("dataset.parquet").display()
        );
    }
    // Checked before generating: a bad output fails at once.
    let mut out = crate::files::outputs(crate::files::robot_file(&args.robot))?;
    out.check(&args.out)?;
    nik_data::Format::from_path(&args.out)?;
    let sampling = match args.random {
        Some(targets) => Sampling::Random {
            targets,
            samples: args.samples,
        },
        None => Sampling::Grid {
            points_per_joint: args.grid,
            samples: args.samples,
        },
    };
    let cfg = DatasetConfig {
        sampling,
        eps: args.eps,
        seed: args.seed,
    };
    let spinner = crate::progress::spinner(quiet, "generating dataset");
    let start = Instant::now();
    let dataset = nik_data::generate(&robot, &cfg).with_context(|| match args.random {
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
