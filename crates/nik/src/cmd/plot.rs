use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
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
    /// A robot (preset, TOML or URDF file: its grid is sampled) or a
    /// dataset file (.parquet / .csv: its positions are drawn).
    source: String,
    #[command(flatten)]
    ends: crate::args::ChainEnds,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// For a dataset: the robot to draw at its home pose.
    #[arg(long)]
    robot: Option<String>,
    /// For a robot: grid values per joint (default 30).
    #[arg(long, conflicts_with = "random")]
    grid: Option<usize>,
    /// For a robot: draw N random joint vectors inside the limits instead
    /// of a grid (for arms of many joints, where a grid is too large).
    #[arg(long, value_name = "N")]
    random: Option<usize>,
}

/// Most workspace points generated for a picture (each costs the dataset
/// row and its position: ~128 bytes for 5 joints); the picture itself
/// draws at most 60,000.
const MAX_WORKSPACE_POINTS: u128 = 2_000_000;

/// The sampling for a robot's workspace, refusing sizes the picture cannot use.
fn workspace_sampling(robot: &Robot, args: &WorkspaceArgs) -> Result<(Sampling, String)> {
    let dof = robot.dof() as u32;
    let (sampling, points, what) = match (args.random, args.grid) {
        (Some(n), _) => (
            Sampling::Random {
                targets: n,
                samples: 1,
            },
            n as u128,
            format!("{n} random joint vectors"),
        ),
        (None, grid) => {
            let m = grid.unwrap_or(nik_data::SPEC_GRID);
            let points = (m as u128).checked_pow(dof).unwrap_or(u128::MAX);
            (
                Sampling::Grid {
                    points_per_joint: m,
                    samples: 1,
                },
                points,
                format!("{m}^{dof} grid"),
            )
        }
    };
    if points > MAX_WORKSPACE_POINTS {
        let bytes = points as f64 * ((3 + 2 * dof as u64) * 8 + 24) as f64;
        bail!(
            "the {what} of robot `{}` is {points} points and needs about {:.1} GiB, but the picture \
             draws at most 60,000 points and nik generates at most {MAX_WORKSPACE_POINTS} for it: \
             use --random 200000 (random joint vectors inside the limits){}",
            robot.name(),
            bytes / (1u64 << 30) as f64,
            if args.random.is_none() {
                " or a smaller --grid"
            } else {
                ""
            }
        );
    }
    Ok((sampling, what))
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
        let data = nik_data::load(Path::new(&args.source))
            .with_context(|| format!("cannot read dataset {}", args.source))?;
        let robot = (args.robot.as_deref())
            .map(|r| load_robot(r, &args.ends))
            .transpose()?;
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
        let robot = load_robot(&args.source, &args.ends)?;
        let (sampling, what) = workspace_sampling(&robot, &args)?;
        let cfg = DatasetConfig {
            sampling,
            eps: 0.0,
            seed: 0,
        };
        let data = nik_data::generate(&robot, &cfg)?;
        let title = format!("workspace of {} ({what})", robot.name());
        (data.positions().collect(), Some(robot), title)
    };
    let inputs = [
        Some(Path::new(&args.source)),
        args.robot.as_deref().and_then(crate::files::robot_file),
    ];
    let mut out = crate::files::outputs(inputs.into_iter().flatten())?;
    out.create_dir_all(&args.out)
        .with_context(|| format!("cannot create output directory {}", args.out.display()))?;
    let arm = match &robot {
        Some(r) => r.joint_positions(r.home())?,
        None => Vec::new(),
    };
    let written = nik_plot::workspace_into(&mut out, &points, &arm, &title, &args.out, "workspace")
        .context("cannot draw the workspace")?;
    out.commit()?;
    info!(
        "wrote {} and {}",
        written.png.display(),
        written.svg.display()
    );
    println!("{}", written.png.display());
    println!("{}", written.svg.display());
    Ok(())
}
