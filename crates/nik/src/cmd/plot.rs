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
    /// Light painting (seed Figure 5.3): a long exposure of the tool's path
    /// — a glowing trail on a dark background, the arm faint at a few
    /// poses — from a camera in front of the arm, slightly turned.
    LightPainting(LightArgs),
}

#[derive(Debug, Args)]
pub struct LightArgs {
    #[command(flatten)]
    robot: crate::args::RobotArg,
    /// What the arm did: an evaluation folder (`nik eval --out`, `nik
    /// demo`: its joints-<path>-<solver>.csv) or a recording (`nik ros2
    /// draw --record`; any CSV of t_s and the joints).
    #[arg(long, value_name = "DIR|FILE.csv")]
    from: PathBuf,
    /// In a folder: the path.
    #[arg(long, default_value = "star")]
    path: String,
    /// In a folder: the solver (default: net+refine where it was tracked,
    /// else the first in name order).
    #[arg(long, value_name = "SOLVER")]
    solver: Option<String>,
    /// Where the camera stands, degrees: azimuth about the base's z axis
    /// from +x, elevation above the x-y plane; it looks at the trail's
    /// centre, orthographic (default: in front of the arm — on the line
    /// from the base through the trail's centre — turned 20° in azimuth,
    /// 15° up).
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        value_name = "AZ,EL"
    )]
    camera: Vec<f64>,
    /// How many arm poses are drawn, faint (evenly along the path, the
    /// first at its start).
    #[arg(long, default_value_t = 5, value_name = "N")]
    poses: usize,
    /// The picture (PNG; the SVG is written beside it).
    #[arg(long, value_name = "FILE.png")]
    out: PathBuf,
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
        PlotCommand::LightPainting(args) => light_painting(args),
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

/// The recording `--from` names: the file itself, or in an evaluation
/// folder `joints-<path>-<solver>.csv`.
fn light_source(args: &LightArgs) -> Result<PathBuf> {
    if !args.from.is_dir() {
        return Ok(args.from.clone());
    }
    let prefix = format!("joints-{}-", args.path);
    let mut found: Vec<String> = std::fs::read_dir(&args.from)
        .with_context(|| format!("cannot read folder {}", args.from.display()))?
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n.starts_with(&prefix) && n.ends_with(".csv"))
        .collect();
    found.sort();
    let solver_of = |n: &str| n[prefix.len()..n.len() - 4].to_string();
    let pick = match &args.solver {
        Some(s) => {
            let want = format!("{prefix}{}.csv", s.replace('+', "-"));
            found.iter().find(|n| **n == want).cloned()
        }
        None => found
            .iter()
            .find(|n| solver_of(n) == "net-refine")
            .or(found.first())
            .cloned(),
    };
    match pick {
        Some(name) => Ok(args.from.join(name)),
        None => bail!(
            "{}: no joints-{}-{}.csv (written by `nik eval --out` and `nik demo`); found {}",
            args.from.display(),
            args.path,
            args.solver.as_deref().unwrap_or("<solver>"),
            if found.is_empty() {
                "none for that path".to_string()
            } else {
                found.join(", ")
            }
        ),
    }
}

fn light_painting(args: LightArgs) -> Result<()> {
    let robot = args.robot.load()?;
    let png = &args.out;
    let stem = match (png.extension(), png.file_stem()) {
        (Some(e), Some(s)) if e.eq_ignore_ascii_case("png") => s.to_string_lossy().into_owned(),
        _ => bail!(
            "--out {}: the picture must be a .png file (its .svg is written beside it)",
            png.display()
        ),
    };
    let dir = match png.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if args.poses > 100 {
        bail!("--poses {}: at most 100 arm poses", args.poses);
    }
    // (0 draws no arm.)
    let source = light_source(&args)?;
    let rec = nik_view::Recording::load(&source, robot.dof())?;
    let trail: Vec<[f64; 3]> = rec
        .joints
        .iter()
        .map(|q| robot.fk(q))
        .collect::<Result<_, _>>()
        .with_context(|| format!("{}: forward kinematics", source.display()))?;
    let n = trail.len();
    let arms = (0..args.poses)
        .map(|i| {
            // Evenly along the path from its start; a closed path's end
            // (its start again) is not drawn twice.
            robot.joint_positions(&rec.joints[i * n / args.poses])
        })
        .collect::<Result<Vec<_>, _>>()?;
    let centre = {
        let mut c = [0.0; 3];
        for p in &trail {
            for i in 0..3 {
                c[i] += p[i] / n as f64;
            }
        }
        c
    };
    let camera = match args.camera.as_slice() {
        [] => nik_plot::Camera {
            azimuth_deg: centre[1].atan2(centre[0]).to_degrees() + 20.0,
            elevation_deg: 15.0,
        },
        &[a, e] if a.is_finite() && e.is_finite() && e.abs() <= 90.0 => nik_plot::Camera {
            azimuth_deg: a,
            elevation_deg: e,
        },
        other => bail!(
            "--camera takes azimuth,elevation in degrees (finite, elevation within ±90), got {:?}",
            other
        ),
    };
    let caption = vec![
        format!(
            "{}: light painting of {} ({} points{}), the arm at {} poses",
            robot.name(),
            source
                .file_name()
                .map_or_else(String::new, |f| f.to_string_lossy().into_owned()),
            n,
            rec.times_s
                .last()
                .map_or(String::new(), |t| format!(", {t:.1} s")),
            args.poses
        ),
        format!(
            "camera: azimuth {:.1}°, elevation {:.1}° (base frame, from +x about z), orthographic, looking at the trail's centre ({:.3}, {:.3}, {:.3}) m",
            camera.azimuth_deg, camera.elevation_deg, centre[0], centre[1], centre[2]
        ),
    ];
    let inputs = [args.robot.file(), Some(source.as_path())];
    let mut out = crate::files::outputs(inputs.into_iter().flatten())?;
    out.create_dir_all(&dir)
        .with_context(|| format!("cannot create output directory {}", dir.display()))?;
    let written =
        nik_plot::light_painting_into(&mut out, &trail, &arms, camera, &caption, &dir, &stem)
            .context("cannot draw the light painting")?;
    out.commit()?;
    info!("{}", caption[1]);
    println!("{}", written.png.display());
    println!("{}", written.svg.display());
    Ok(())
}
