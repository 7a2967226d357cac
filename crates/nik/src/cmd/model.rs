use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use nik_infer::Network;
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
            println!(
                "  layers {:?}, activation {}, output {}",
                meta.layer_sizes, meta.activation, meta.output_mode
            );
            println!("  seed {}", meta.seed);
            // Models from before SPEC 3.1 were all trained with nik's protocol.
            let protocol = meta.training.get("protocol").and_then(|v| v.as_str());
            println!("  protocol {}", protocol.unwrap_or("nik"));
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
    /// Dataset (.parquet or .csv with the SPEC 2 columns): the inputs x, y,
    /// z, q_in are used; the targets, when present, are compared.
    #[arg(long, value_name = "FILE")]
    data: PathBuf,
    /// Output (.parquet or .csv): the dataset's columns, q1_pred..qn_pred,
    /// and err_m = |FK(q_pred) - (x, y, z)|.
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
    let n = robot.dof();
    let inputs: Vec<f32> = data
        .iter_rows()
        .flat_map(|r| r[..3 + n].iter().map(|&v| v as f32))
        .collect();
    let mut outputs = vec![0f32; data.rows() * n];
    let net = Network::new(&model);
    let start = std::time::Instant::now();
    net.forward_batch(&inputs, &mut outputs);
    let secs = start.elapsed().as_secs_f64();
    let width = data.width() + n + 1;
    let mut table = Vec::with_capacity(data.rows() * width);
    let mut q = vec![0.0; n];
    let mut sum_err = 0.0;
    for (row, out) in data.iter_rows().zip(outputs.chunks_exact(n)) {
        for (qi, &o) in q.iter_mut().zip(out) {
            *qi = o as f64;
        }
        robot.clamp(&mut q);
        let p = robot.fk(&q)?;
        let err = nik_kinematics::distance(p, [row[0], row[1], row[2]]);
        sum_err += err;
        table.extend_from_slice(row);
        table.extend_from_slice(&q);
        table.push(err);
    }
    let mut names = data.column_names();
    names.extend((1..=n).map(|j| format!("q{j}_pred")));
    names.push("err_m".into());
    nik_data::write_table_into(&mut out, &args.out, &names, &table)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    out.commit()?;
    info!(
        "{} rows in {:.1} ms ({:.2} M rows/s); mean position error {:.4} mm -> {}",
        data.rows(),
        secs * 1e3,
        data.rows() as f64 / secs / 1e6,
        sum_err / data.rows() as f64 * 1e3,
        args.out.display()
    );
    Ok(())
}
