use crate::args::RobotArg;
use anyhow::Result;
use clap::{Args, Subcommand};
use nik_kinematics::{ClosedForm, PRESETS};

#[derive(Debug, Subcommand)]
pub enum RobotCommand {
    /// List the built-in robots.
    List,
    /// Show a robot's DH table, limits, home pose and available solvers.
    Show(ShowArgs),
}

#[derive(Debug, Args)]
pub struct ShowArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// Print the robot file (TOML) instead of the summary.
    #[arg(long, conflicts_with = "json")]
    toml: bool,
    /// Print the robot definition as one JSON object.
    #[arg(long)]
    json: bool,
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
                        .joints()
                        .iter()
                        .map(|j| format!(
                            "[{:.0}°, {:.0}°]",
                            j.min.to_degrees(),
                            j.max.to_degrees()
                        ))
                        .collect::<Vec<_>>()
                        .join(" ")
                );
            }
            println!("Any other arm: pass the path of a TOML robot file (see README).");
            Ok(())
        }
        RobotCommand::Show(args) => show(args),
    }
}

fn show(args: ShowArgs) -> Result<()> {
    let robot = args.robot.load()?;
    if args.toml {
        print!("{}", robot.to_toml());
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
        "{:>3} {:w$} {:>9} {:>9} {:>9} {:>9} {:>4} {:>9} {:>9}",
        "#", "name", "a [m]", "alpha", "d [m]", "offset", "sign", "min°", "max°"
    );
    for (i, (j, name)) in robot.joints().iter().zip(robot.joint_names()).enumerate() {
        println!(
            "{:>3} {:w$} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>4} {:>9.2} {:>9.2}",
            i + 1,
            name,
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
    println!("base rotation (rows) {:?}", robot.base_rotation());
    println!("tool point in last frame {:?} m", robot.tool());
    match ClosedForm::new(&robot) {
        Ok(_) => println!("solvers: analytic (closed form, every branch), dls"),
        Err(e) => println!("solvers: dls ({e})"),
    }
    Ok(())
}
