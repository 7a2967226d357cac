use crate::args::RobotArg;
use crate::joints::format_arm_joints;
use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use nik_infer::SolverKind;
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
    match ClosedForm::new(&robot) {
        Ok(_) => {
            println!(
                "solvers: analytic (closed form, every branch), dls, global; {}",
                net_solvers()
            )
        }
        Err(e) => println!("solvers: dls, global; {} ({e})", net_solvers()),
    }
    Ok(())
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

/// The solvers that need a trained network, for the solver lines: named
/// by the registry, so a new learned solver cannot be left out.
fn net_solvers() -> String {
    let names: Vec<&str> = SolverKind::ALL
        .into_iter()
        .filter(|k| k.needs_model())
        .map(|k| k.name())
        .collect();
    format!(
        "{} with a model trained for it (nik train)",
        names.join(", ")
    )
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
            "solvers": ["dls", "global", "net", "net+refine", "cascade"],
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
    println!(
        "solvers: dls, global (pose and position targets); {}; analytic needs a \
         3-joint DH robot",
        net_solvers()
    );
    Ok(())
}
