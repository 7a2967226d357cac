use crate::args::RobotArg;
use crate::joints::format_arm_joints;
use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use nik_infer::{SolverKind, SolverSettings, Target};
use nik_kinematics::transform::to_rpy;
use nik_kinematics::{Chain, ClosedForm, DhTable, PRESETS, Pose, Robot};
use serde_json::json;

#[derive(Debug, Subcommand)]
pub enum RobotCommand {
    /// List the built-in robots.
    List,
    /// Show a robot's DH table (a URDF robot's joints), limits, home pose
    /// and available solvers.
    Show(ShowArgs),
}

#[derive(Debug, Args)]
pub struct ShowArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// Print the robot file (TOML) instead of the summary (DH robots).
    #[arg(long, conflicts_with = "json")]
    toml: bool,
    /// Print the robot definition as one JSON object.
    #[arg(long)]
    json: bool,
    /// Print the robot as a URDF file (its chain, DH robots too).
    #[arg(long, conflicts_with_all = ["toml", "json"])]
    urdf: bool,
}

pub fn run(cmd: RobotCommand) -> Result<()> {
    match cmd {
        RobotCommand::List => {
            for name in PRESETS {
                let robot = nik_kinematics::preset(name).expect("listed presets exist");
                println!(
                    "{name:6} {} joints, limits {}",
                    robot.dof(),
                    robot
                        .limits()
                        .map(|(min, max)| format!(
                            "[{:.0}°, {:.0}°]",
                            min.to_degrees(),
                            max.to_degrees()
                        ))
                        .collect::<Vec<_>>()
                        .join(" ")
                );
            }
            println!(
                "Any other arm: pass the path of a TOML robot file or a URDF file (see README)."
            );
            Ok(())
        }
        RobotCommand::Show(args) => show(args),
    }
}

fn show(args: ShowArgs) -> Result<()> {
    let robot = args.robot.load()?;
    if args.urdf {
        print!("{}", robot.to_chain().to_urdf());
        return Ok(());
    }
    let Some(dh) = robot.dh() else {
        let chain = robot.chain().expect("a robot is DH or a chain");
        return show_chain(&args, &robot, chain);
    };
    if args.toml {
        print!("{}", robot.to_toml().expect("a DH robot has a robot file"));
        return Ok(());
    }
    if args.json {
        super::print_json(&serde_json::to_value(&robot)?);
        return Ok(());
    }
    println!("robot {} ({} joints)", robot.name(), robot.dof());
    let w = robot
        .joint_names()
        .iter()
        .map(|n| n.len())
        .max()
        .unwrap_or(4)
        .max(4);
    println!(
        "{:>3} {} {:>9} {:>9} {:>9} {:>9} {:>4} {:>9} {:>9}",
        "#",
        pad("name", w),
        "a [m]",
        "alpha",
        "d [m]",
        "offset",
        "sign",
        "min°",
        "max°"
    );
    for (i, (j, name)) in dh.joints().iter().zip(robot.joint_names()).enumerate() {
        println!(
            "{:>3} {} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>4} {:>9.2} {:>9.2}",
            i + 1,
            pad(name, w),
            j.a,
            j.alpha,
            j.d,
            j.offset,
            j.sign,
            j.min.to_degrees(),
            j.max.to_degrees()
        );
    }
    let home = robot.home();
    let p = robot.fk(home)?;
    println!(
        "home {} -> tool at [{:.4}, {:.4}, {:.4}] m",
        crate::joints::format_joints(home, false),
        p[0],
        p[1],
        p[2]
    );
    print_dh_frame(dh);
    if let Err(e) = ClosedForm::new(&robot) {
        println!("no closed form: {e}");
    }
    print_solvers(&robot);
    Ok(())
}

/// The solvers that apply to `robot` (the closed form only where it
/// exists), in the registry's order.
fn solvers_for(robot: &Robot) -> Vec<SolverKind> {
    let analytic = ClosedForm::new(robot).is_ok();
    SolverKind::ALL
        .into_iter()
        .filter(|&k| k != SolverKind::Analytic || analytic)
        .collect()
}

/// One line per solver with its default settings for position and pose
/// targets, from the registry (what every command runs by that name).
fn print_solvers(robot: &Robot) {
    println!(
        "solvers (their defaults, as every command runs them; {} need a model trained for \
         the arm, nik train):",
        crate::solvers::model_solvers()
    );
    let w = SolverKind::ALL
        .iter()
        .map(|k| k.name().len())
        .max()
        .unwrap_or(0);
    for kind in solvers_for(robot) {
        let position = SolverSettings::defaults(kind, Target::Position).summary();
        let pose = if kind.solves_poses() {
            SolverSettings::defaults(kind, Target::Pose).summary()
        } else {
            "-".to_string()
        };
        println!(
            "  {} positions: {position}; poses: {pose}",
            pad(kind.name(), w)
        );
    }
}

/// The solver list of `--json`: names and default settings.
fn solvers_json(robot: &Robot) -> serde_json::Value {
    let list: Vec<_> = solvers_for(robot)
        .into_iter()
        .map(|kind| {
            let defaults = |target| {
                let s = SolverSettings::defaults(kind, target);
                json!({ "tolerance_m": s.tolerance_m, "tolerance_rad": s.tolerance_rad,
                        "summary": s.summary() })
            };
            json!({
                "name": kind.name(),
                "needs_model": kind.needs_model(),
                "position": defaults(Target::Position),
                "pose": if kind.solves_poses() { defaults(Target::Pose) } else { serde_json::Value::Null },
            })
        })
        .collect();
    serde_json::Value::Array(list)
}

/// `s` padded with spaces to `w` characters, as `{:w$}` would, for any
/// `w` (a format width must be below 65,536).
fn pad(s: &str, w: usize) -> String {
    let mut out = s.to_string();
    out.extend(std::iter::repeat_n(
        ' ',
        w.saturating_sub(s.chars().count()),
    ));
    out
}

fn print_dh_frame(dh: &DhTable) {
    println!("base rotation (rows) {:?}", dh.base_rotation());
    println!("tool point in last frame {:?} m", dh.tool());
}

/// `nik robot show` of a URDF chain.
fn show_chain(args: &ShowArgs, robot: &Robot, chain: &Chain) -> Result<()> {
    if args.toml {
        bail!(
            "--toml: `{}` is a URDF robot; a URDF chain has no DH table to write as a TOML robot \
             file; use --urdf",
            args.robot.robot
        );
    }
    let home = robot.home();
    let tool = robot.fk_pose(home)?;
    if args.json {
        let pose = |p: &Pose| {
            let (r, pi, y) = to_rpy(&p.rotation);
            json!({ "xyz": p.translation, "rpy": [r, pi, y] })
        };
        let joints: Vec<_> = chain
            .joints()
            .iter()
            .map(|j| {
                json!({
                    "name": j.name,
                    "type": j.kind.as_str(),
                    "origin": pose(&j.origin),
                    "axis": j.axis,
                    "min": j.min,
                    "max": j.max,
                })
            })
            .collect();
        super::print_json(&json!({
            "name": chain.name(),
            "base_link": chain.base_link(),
            "tip_link": chain.tip_link(),
            "joints": joints,
            "tip": pose(chain.tip()),
            "home": home,
            "home_tool": { "position": tool.translation, "orientation": tool.quaternion() },
            "solvers": solvers_json(robot),
        }));
        return Ok(());
    }
    println!(
        "robot {} ({} joints, URDF chain from link `{}` to link `{}`)",
        chain.name(),
        chain.dof(),
        chain.base_link(),
        chain.tip_link()
    );
    let w = chain
        .joints()
        .iter()
        .map(|j| j.name.len())
        .max()
        .unwrap_or(4)
        .max(4);
    println!(
        "{:>3} {} {:10} {:>26} {:>9} {:>9} unit",
        "#",
        pad("name", w),
        "type",
        "axis",
        "min",
        "max"
    );
    for (i, j) in chain.joints().iter().enumerate() {
        let (min, max, unit) = if robot.turns(i) {
            (j.min.to_degrees(), j.max.to_degrees(), "deg")
        } else {
            (j.min, j.max, "m")
        };
        let axis = format!("[{:.4}, {:.4}, {:.4}]", j.axis[0], j.axis[1], j.axis[2]);
        println!(
            "{:>3} {} {:10} {axis:>26} {min:>9.2} {max:>9.2} {unit}",
            i + 1,
            pad(&j.name, w),
            j.kind.as_str(),
        );
    }
    let (p, o) = (tool.translation, tool.quaternion());
    println!(
        "home {} (zero clamped into the limits) -> tool at [{:.4}, {:.4}, {:.4}] m, \
         orientation [{:.6}, {:.6}, {:.6}, {:.6}] (qx, qy, qz, qw)",
        format_arm_joints(robot, home, false),
        p[0],
        p[1],
        p[2],
        o[0],
        o[1],
        o[2],
        o[3]
    );
    print_solvers(robot);
    Ok(())
}
