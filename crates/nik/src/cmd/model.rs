use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use tracing::info;

use crate::solvers;

#[derive(Debug, Subcommand)]
pub enum ModelCommand {
    /// Print a model file's metadata (robot, layers, training, metrics).
    Show(ShowArgs),
    /// Export a model for other runtimes.
    Export(ExportArgs),
}

#[derive(Debug, Args)]
pub struct ShowArgs {
    model: String,
    /// Print the metadata as one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    model: String,
    /// ONNX output file (Gemm + activation nodes, normalisation folded in).
    #[arg(long, value_name = "FILE")]
    onnx: PathBuf,
}

pub fn run(cmd: ModelCommand) -> Result<()> {
    match cmd {
        ModelCommand::Show(args) => {
            let model = solvers::load_model(&args.model, None, false)?;
            let meta = &model.meta;
            if args.json {
                super::print_json(&serde_json::to_value(meta)?);
                return Ok(());
            }
            println!("model {}", args.model);
            println!(
                "  format {} written by nik {}",
                meta.format_version, meta.nik_version
            );
            println!(
                "  robot {} ({} joints)",
                meta.robot.name(),
                meta.robot.dof()
            );
            if let Some(chain) = meta.robot.chain() {
                println!(
                    "  chain {} -> {} of a URDF file of SHA-256 {}",
                    chain.base_link(),
                    chain.tip_link(),
                    meta.urdf_sha256.as_deref().unwrap_or("(not recorded)")
                );
            }
            println!(
                "  layers {:?}, activation {}, output {}",
                meta.layer_sizes, meta.activation, meta.output_mode
            );
            println!(
                "  target {} (inputs: {})",
                meta.target,
                meta.target
                    .encoding(meta.output_mode)
                    .trim_end_matches("...")
            );
            if let Some(cold) = &meta.cold_start {
                println!(
                    "  cold-start table {} rows (seed {}; its candidates solved {:.2} % of held-out poses)",
                    cold.rows,
                    cold.seed,
                    100.0 * cold.held_out_success
                );
            }
            println!("  seed {}", meta.seed);
            // A model from before SPEC 3.1 reads as nik's protocol (the
            // record's default); a random initialisation has no record.
            let protocol = meta.training.as_ref().map(|t| t.protocol.name());
            println!("  protocol {}", protocol.unwrap_or("none (untrained)"));
            println!(
                "  training {}",
                serde_json::to_string_pretty(&meta.training)?
            );
            println!("  metrics {}", serde_json::to_string_pretty(&meta.metrics)?);
            Ok(())
        }
        ModelCommand::Export(args) => {
            let model = solvers::load_model(&args.model, None, false)?;
            let mut out = crate::files::outputs([&args.model])?;
            nik_infer::export_onnx_into(&mut out, &model, &args.onnx).with_context(|| {
                format!("cannot export {} to {}", args.model, args.onnx.display())
            })?;
            out.commit()?;
            info!("wrote {}", args.onnx.display());
            Ok(())
        }
    }
}

#[derive(Debug, Args)]
pub struct PredictArgs {
    /// Model file.
    model: String,
    /// Dataset (.parquet or .csv with the SPEC 2 columns) of the model's
    /// kind of target: the inputs x, y, z (then qx, qy, qz, qw for a pose
    /// network: a `nik dataset --pose` file), q_in are used.
    #[arg(long, value_name = "FILE")]
    data: PathBuf,
    /// Output (.parquet or .csv): the dataset's columns, q1_pred..qn_pred,
    /// and err_m = |FK(q_pred) - (x, y, z)| (and err_rad, the orientation
    /// error, for a pose network).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

pub fn predict(args: PredictArgs) -> Result<()> {
    let model = solvers::load_model(&args.model, None, false)?;
    let robot = model.robot().clone();
    let mut out = crate::files::outputs([Path::new(&args.model), &args.data])?;
    out.check(&args.out)?;
    nik_data::Format::from_path(&args.out)?;
    let data = nik_data::load(&args.data)
        .with_context(|| format!("cannot read {}", args.data.display()))?;
    anyhow::ensure!(
        data.dof() == robot.dof(),
        "dataset {} has {} joints but model {} is for {} joints",
        args.data.display(),
        data.dof(),
        args.model,
        robot.dof()
    );
    let rows_target = if data.is_pose() {
        nik_infer::Target::Pose
    } else {
        nik_infer::Target::Position
    };
    let predictions = nik_infer::predict_rows(&model, data.values(), data.width(), rows_target)
        .with_context(|| {
            format!(
                "cannot predict dataset {} with model {}{}",
                args.data.display(),
                args.model,
                match model.target() {
                    nik_infer::Target::Pose => " (make pose rows with `nik dataset --pose`)",
                    nik_infer::Target::Position => "",
                }
            )
        })?;
    let mut names = data.column_names();
    names.extend(predictions.column_names());
    let table = predictions.append_to(data.values(), data.width());
    nik_data::write_table_into(&mut out, &args.out, &names, &table)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    out.commit()?;
    let secs = predictions.forward_seconds;
    info!(
        "{} rows in {:.1} ms ({:.2} M rows/s); mean position error {:.4} mm{} -> {}",
        data.rows(),
        secs * 1e3,
        data.rows() as f64 / secs / 1e6,
        predictions.mean_error_m() * 1e3,
        predictions
            .mean_error_rad()
            .map(|r| format!(", orientation {:.4}°", r.to_degrees()))
            .unwrap_or_default(),
        args.out.display()
    );
    Ok(())
}
