//! `nik view`: the arm in 3-D as one self-contained HTML file (nik-view),
//! tracking a path with one or more solvers, or playing a recording.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use nik_infer::{DEFAULT_REFINE, SolverKind, SolverOptions, Target};
use tracing::info;

use crate::args::{ModelArgs, RobotArg};
use crate::solvers;

#[derive(Debug, Args)]
pub struct ViewArgs {
    #[command(flatten)]
    robot: RobotArg,
    #[command(flatten)]
    model: ModelArgs,
    /// circle, ellipse, star (the default) or a CSV file with header x,y,z
    /// (m). With --recording: drawn as the target, not tracked (no
    /// default).
    #[arg(long, value_name = "PATH")]
    path: Option<String>,
    #[arg(long, value_delimiter = ',', conflicts_with = "recording", help = crate::solvers::solver_help(
        "net,net+refine with --model, else the exact solver. Comma-separated: the solvers \
         side by side on the path (a selector picks the one drawn in full, the others are \
         ghost arms); each with the settings `nik ik` gives it by default"
    ))]
    solver: Vec<SolverKind>,
    /// Refinement steps of net+refine (and of the cascade's network).
    #[arg(long, default_value_t = DEFAULT_REFINE)]
    refine: usize,
    /// Play the joint states an arm reported (`nik ros2 draw --record`;
    /// CSV: t_s, then one column per joint) instead of tracking a path.
    #[arg(long, value_name = "FILE.csv")]
    recording: Option<PathBuf>,
    /// Obstacles to draw: a world file (TOML; docs/WORLD.md).
    #[arg(long, value_name = "FILE.toml")]
    world: Option<PathBuf>,
    /// Where `package://NAME/...` meshes (a URDF's, a world's) live: NAME=DIR
    /// (repeatable; then ROS_PACKAGE_PATH and the folders above the URDF
    /// are searched).
    #[arg(long, value_name = "NAME=DIR")]
    package_path: Vec<String>,
    /// Draw a URDF arm from its kinematics only (links and joints), not
    /// its visual meshes.
    #[arg(long)]
    no_meshes: bool,
    /// The HTML file to write.
    #[arg(long, value_name = "FILE.html")]
    out: PathBuf,
}

pub fn run(args: ViewArgs) -> Result<()> {
    let robot = args.robot.load()?;
    let packages = crate::args::package_paths(&args.package_path)?;
    let world = args
        .world
        .as_deref()
        .map(|w| nik_view::World::load_with(w, &packages))
        .transpose()?;
    let inputs = [
        args.robot.file(),
        args.model.file(),
        args.path.as_deref().map(std::path::Path::new),
        args.recording.as_deref(),
        args.world.as_deref(),
    ];
    let mut out = crate::files::outputs(inputs.into_iter().flatten())?;
    out.check(&args.out)?;
    let (title, target, tracks) = match &args.recording {
        Some(file) => {
            let rec = nik_view::Recording::load(file, robot.dof())?;
            let target = match &args.path {
                Some(p) => {
                    let mut paths = nik_eval::paths_named(&robot, p).context("--path")?;
                    if paths.len() != 1 {
                        bail!("--path must name one path (circle, ellipse, star or a CSV file)");
                    }
                    paths.remove(0).points
                }
                None => Vec::new(),
            };
            let title = format!(
                "{} · recording {} ({} joint states, {:.2} s)",
                robot.name(),
                file.display(),
                rec.times_s.len(),
                rec.times_s.last().copied().unwrap_or(0.0)
            );
            let track = nik_view::Track {
                solver: "recording".into(),
                joints: rec.joints,
                times_s: rec.times_s,
                ..nik_view::Track::default()
            };
            (title, target, vec![track])
        }
        None => track_path(&args, &robot)?,
    };
    let mut scene = nik_view::Scene::new(&robot, &title, &target, &tracks, world.as_ref())?;
    if crate::args::is_urdf(&args.robot.robot) && !args.no_meshes {
        let visuals =
            nik_view::urdf_visuals(&robot, std::path::Path::new(&args.robot.robot), &packages)
                .context("the URDF's visuals (--no-meshes draws the arm without them)")?;
        let triangles: usize = visuals.iter().map(|v| v.mesh.triangles.len()).sum();
        if !visuals.is_empty() {
            info!(
                "visual geometry: {} frames, {triangles} triangles (at most {})",
                visuals.len(),
                nik_view::VISUAL_TRIANGLES
            );
        }
        scene.add_visuals(&robot, &visuals, &tracks)?;
    }
    nik_view::stage_into(&mut out, &scene, &title, &args.out)?;
    out.commit()?;
    info!(
        "wrote {} ({} track{}, {} steps)",
        args.out.display(),
        tracks.len(),
        if tracks.len() == 1 { "" } else { "s" },
        tracks[0].joints.len()
    );
    Ok(())
}

/// Tracks the one path of `--path` (default: the star) with every solver.
fn track_path(
    args: &ViewArgs,
    robot: &nik_kinematics::Robot,
) -> Result<(String, Vec<nik_kinematics::Vec3>, Vec<nik_view::Track>)> {
    let model = args.model.load(robot, &args.robot)?;
    let pose = model.as_ref().is_some_and(|m| m.target() == Target::Pose);
    let target = if pose { Target::Pose } else { Target::Position };
    let kinds = super::eval::solvers_or_default(&args.solver, robot, model.is_some());
    let options = SolverOptions {
        refine: Some(args.refine),
        ..SolverOptions::default()
    };
    let mut built = kinds
        .iter()
        .map(|&kind| {
            solvers::build(
                robot,
                model.as_ref(),
                &solvers::settings(kind, target, &options)?,
            )
        })
        .collect::<Result<Vec<_>>>()?;
    let spec = args.path.as_deref().unwrap_or("star");
    let tolerance = nik_eval::FAILURE_TOLERANCE_M;
    let (paths, evaluations) = if pose {
        let (paths, r, _) = nik_eval::pose_paths_named(robot, spec).context("--path")?;
        let e = nik_eval::evaluate_all_poses(robot, &mut built, &paths, &r, tolerance)?;
        (paths, e)
    } else {
        let paths = nik_eval::paths_named(robot, spec).context("--path")?;
        let e = nik_eval::evaluate_all(robot, &mut built, &paths, tolerance)?;
        (paths, e)
    };
    if paths.len() != 1 {
        bail!("--path must name one path (circle, ellipse, star or a CSV file), got `{spec}`");
    }
    let tracks: Vec<nik_view::Track> = evaluations
        .iter()
        .map(|e| crate::pictures::view_track(&e.metrics.solver, &e.tracking))
        .collect();
    for e in &evaluations {
        info!(
            "{} on {}: mean {} mm, max {} mm, {} failures",
            e.metrics.solver,
            paths[0].name,
            nik_eval::format_value(e.metrics.mean_mm),
            nik_eval::format_value(e.metrics.max_mm),
            e.tracking.failures
        );
    }
    let solvers: Vec<&str> = tracks.iter().map(|t| t.solver.as_str()).collect();
    let title = format!(
        "{} · {} · {}",
        robot.name(),
        paths[0].name,
        solvers.join(", ")
    );
    let points = paths.into_iter().next().expect("one path").points;
    Ok((title, points, tracks))
}
