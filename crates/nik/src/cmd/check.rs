//! `nik check`: is a URDF arm at these joints clear of itself and of a
//! world, and by how much (nik-collide)? One configuration on the command
//! line, or a batch from a CSV file into another.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use nik_collide::{CollisionModel, DEFAULT_MARGIN_M, Verdict};
use serde_json::json;
use tracing::{info, warn};

use crate::args::RobotArg;
use crate::joints::joints_from_user;

#[derive(Debug, Args)]
pub struct CheckArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// Joint values, one per joint (radians, or degrees with --deg; metres
    /// for prismatic joints); put them after `--` when the first is
    /// negative, or write them as they come.
    #[arg(
        num_args = 1..,
        allow_negative_numbers = true,
        value_name = "Q",
        required_unless_present = "joints",
        conflicts_with = "joints"
    )]
    q: Vec<f64>,
    /// A batch: a CSV file with header q1,…,qn, one configuration a row
    /// (radians, or degrees with --deg; metres for prismatic joints).
    #[arg(long, value_name = "FILE.csv", requires = "out")]
    joints: Option<PathBuf>,
    /// The batch's verdicts: a CSV file, one row per configuration:
    /// in_collision,min_distance_m,pair (the closest pair, `A|B`).
    #[arg(long, value_name = "FILE.csv", requires = "joints")]
    out: Option<PathBuf>,
    /// Obstacles in the base frame: a world file (TOML; docs/WORLD.md).
    #[arg(long, value_name = "FILE.toml")]
    world: Option<PathBuf>,
    /// Self-collision pairs to leave out: an SRDF file's
    /// <disable_collisions> elements.
    #[arg(long, value_name = "FILE.srdf")]
    srdf: Option<PathBuf>,
    /// Safety margin, m: two bodies closer than this collide.
    #[arg(long, value_name = "M", default_value_t = DEFAULT_MARGIN_M, allow_negative_numbers = true)]
    collision_margin: f64,
    /// Where `package://NAME/...` meshes (the URDF's, the world's) live:
    /// NAME=DIR (repeatable; then ROS_PACKAGE_PATH and the folders above
    /// the URDF are searched).
    #[arg(long, value_name = "NAME=DIR")]
    package_path: Vec<String>,
    /// Joint values are in degrees.
    #[arg(long)]
    deg: bool,
    /// Print one JSON object: {"in_collision", "min_distance_m",
    /// "closest_pair", "colliding", "margin_m"} (a batch: {"n",
    /// "in_collision"}).
    #[arg(long)]
    json: bool,
}

pub fn run(args: CheckArgs) -> Result<()> {
    if !crate::args::is_urdf(&args.robot.robot) {
        bail!(
            "nik check needs a URDF robot (a `.urdf` file with <collision> elements); `{}` is a \
             DH robot, which has no collision geometry",
            args.robot.robot
        );
    }
    let robot = args.robot.load()?;
    let chain = robot.chain().context("a URDF robot has a chain")?;
    let urdf = Path::new(&args.robot.robot);
    let packages = crate::args::package_paths(&args.package_path)?;
    let mut model = CollisionModel::from_urdf(chain, urdf, &packages)?
        .with_margin(args.collision_margin)
        .context("--collision-margin")?;
    if let Some(srdf) = &args.srdf {
        model.disable_srdf(srdf)?;
    }
    if model.links().is_empty() {
        warn!(
            "{}: no link of the chain has <collision> geometry; only a world can be hit",
            urdf.display()
        );
    }
    if let Some(w) = &args.world {
        model = model.with_world(&nik_scene::World::load_with(w, &packages)?)?;
    }
    match (&args.joints, &args.out) {
        (Some(joints), Some(out)) => batch(&args, &robot, &model, joints, out),
        _ => {
            let q = joints_from_user(&robot, &args.q, args.deg, "joints")?;
            let v = model.check(&q)?;
            print_verdict(&v, model.margin(), args.json);
            Ok(())
        }
    }
}

fn batch(
    args: &CheckArgs,
    robot: &nik_kinematics::Robot,
    model: &CollisionModel,
    joints: &Path,
    out: &Path,
) -> Result<()> {
    let inputs = [
        args.robot.file(),
        Some(joints),
        args.world.as_deref(),
        args.srdf.as_deref(),
    ];
    let mut set = crate::files::outputs(inputs.into_iter().flatten())?;
    set.check(out)?;
    let rows = nik_collide::read_joints(joints, robot.dof())?;
    let verdicts = rows
        .iter()
        .enumerate()
        .map(|(r, row)| {
            let what = format!("{} row {}", joints.display(), r + 1);
            let q = joints_from_user(robot, row, args.deg, &what)?;
            Ok(model.check(&q)?)
        })
        .collect::<Result<Vec<Verdict>>>()?;
    set.stage(out, nik_collide::verdicts_csv(&verdicts).as_bytes())?;
    set.commit()?;
    let hits = verdicts.iter().filter(|v| v.in_collision).count();
    if args.json {
        crate::cmd::print_json(&json!({ "n": verdicts.len(), "in_collision": hits }));
    }
    info!(
        "wrote {} ({} configurations, {hits} in collision at margin {} m)",
        out.display(),
        verdicts.len(),
        model.margin()
    );
    Ok(())
}

fn print_verdict(v: &Verdict, margin: f64, as_json: bool) {
    let finite = v.min_distance_m.is_finite().then_some(v.min_distance_m);
    if as_json {
        crate::cmd::print_json(&json!({
            "in_collision": v.in_collision,
            "min_distance_m": finite,
            "closest_pair": v.closest_pair.as_ref().map(|p| [&p.0, &p.1]),
            "colliding": v.colliding.iter().map(|p| [&p.0, &p.1]).collect::<Vec<_>>(),
            "margin_m": margin,
        }));
        return;
    }
    let pair = |p: &(String, String)| format!("{} – {}", p.0, p.1);
    if v.in_collision {
        println!(
            "in collision (margin {margin} m): {} pair{}",
            v.colliding.len(),
            if v.colliding.len() == 1 { "" } else { "s" }
        );
        for p in &v.colliding {
            println!("  {}", pair(p));
        }
    } else {
        println!("collision-free (margin {margin} m)");
    }
    match (&v.closest_pair, finite) {
        (Some(p), Some(d)) => println!("smallest distance {d:.6} m: {}", pair(p)),
        _ => println!("no pairs to check"),
    }
}
