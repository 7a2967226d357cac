use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use nik_data::{DatasetConfig, Sampling};
use nik_kinematics::Robot;
use tracing::{info, warn};

use super::load_robot;

#[derive(Debug, Subcommand)]
pub enum PlotCommand {
    /// The reachable workspace (seed Figure 2.1): end-effector points in
    /// three projections and 3-D, with the arm at its home pose.
    Workspace(WorkspaceArgs),
}

#[derive(Debug, Args)]
pub struct WorkspaceArgs {
    /// A robot (preset or TOML file: its grid is sampled) or a dataset file
    /// (.parquet / .csv: its positions are drawn).
    source: String,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// For a dataset: the robot to draw at its home pose.
    #[arg(long)]
    robot: Option<String>,
    /// For a robot: grid values per joint.
    #[arg(long, default_value_t = 30)]
    grid: usize,
}

pub fn run(cmd: PlotCommand) -> Result<()> {
    match cmd {
        PlotCommand::Workspace(args) => workspace(args),
    }
}

fn is_dataset(source: &str) -> bool {
    let ext = Path::new(source)
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    matches!(ext.as_deref(), Some("parquet" | "csv"))
}

fn workspace(args: WorkspaceArgs) -> Result<()> {
    let (points, robot, title): (Vec<[f64; 3]>, Option<Robot>, String) = if is_dataset(&args.source)
    {
        let data = nik_data::read(Path::new(&args.source))
            .with_context(|| format!("cannot read dataset {}", args.source))?;
        let robot = args.robot.as_deref().map(load_robot).transpose()?;
        if let Some(r) = &robot {
            anyhow::ensure!(
                r.dof() == data.dof(),
                "dataset {} has {} joints but robot `{}` has {}",
                args.source,
                data.dof(),
                r.name(),
                r.dof()
            );
        } else {
            warn!("no --robot given: drawing the points without the arm");
        }
        let title = format!("workspace of {} ({} rows)", args.source, data.rows());
        (data.positions().collect(), robot, title)
    } else {
        let robot = load_robot(&args.source)?;
        let cfg = DatasetConfig {
            sampling: Sampling::Grid {
                points_per_joint: args.grid,
                samples: 1,
            },
            eps: 0.0,
            seed: 0,
        };
        let data = nik_data::generate(&robot, &cfg)?;
        let title = format!(
            "workspace of {} ({}^{} grid)",
            robot.name(),
            args.grid,
            robot.dof()
        );
        (data.positions().collect(), Some(robot), title)
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create output directory {}", args.out.display()))?;
    let arm = match &robot {
        Some(r) => r.joint_positions(r.home())?,
        None => Vec::new(),
    };
    let written = nik_plot::workspace(&points, &arm, &title, &args.out, "workspace")
        .context("cannot draw the workspace")?;
    info!(
        "wrote {} and {}",
        written.png.display(),
        written.svg.display()
    );
    println!("{}", written.png.display());
    println!("{}", written.svg.display());
    Ok(())
}
