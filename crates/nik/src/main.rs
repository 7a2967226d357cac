//! `nik`: the command-line interface of nik, neural inverse kinematics for
//! serial robot arms.
//!
//! This crate only parses arguments, wires the library crates together and
//! reports: kinematics in `nik-kinematics`, datasets in `nik-data`, pictures
//! in `nik-plot`, training in `nik-train`, inference in `nik-infer`,
//! evaluation in `nik-eval`, the grid search in `nik-search`, the ROS 2 node
//! in `nik-ros2`, the 3-D view in `nik-view`. No kinematics, learning, file-format or DDS logic lives
//! here.

mod args;
mod cmd;
mod files;
mod joints;
mod pictures;
mod progress;
mod solvers;
mod training;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use tracing_subscriber::filter::Targets;
use tracing_subscriber::layer::SubscriberExt;
use tracing_subscriber::util::SubscriberInitExt;

/// Neural inverse kinematics for serial robot arms.
///
/// ROBOT is a built-in preset (`sim`, `real`; see `nik robot list`), the
/// path of a TOML robot file, or a URDF file (`.urdf`, with
/// `--base`/`--tip`); every command that takes a robot takes all three. Joint values are radians unless
/// `--deg` is given; positions are metres; orientations are quaternions
/// qx,qy,qz,qw.
#[derive(Debug, Parser)]
#[command(name = "nik", version, about, long_about)]
struct Cli {
    /// Worker threads for parallel work (default: all cores).
    #[arg(long, global = true, value_name = "N")]
    threads: Option<usize>,
    /// Only print errors on stderr.
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// List and inspect robots.
    #[command(subcommand)]
    Robot(cmd::robot::RobotCommand),
    /// Forward kinematics: joints -> tool position.
    Fk(cmd::kin::FkArgs),
    /// Inverse kinematics: tool position -> joints.
    Ik(cmd::kin::IkArgs),
    /// Generate a training dataset (SPEC 2) as Parquet or CSV.
    Dataset(cmd::dataset::DatasetArgs),
    /// Train the IK network on a dataset (SPEC 3).
    Train(cmd::train::TrainArgs),
    /// The seed's grid search: optimizers x activations x losses x repeats.
    Search(Box<cmd::search::SearchCommand>),
    /// Write an evaluation path (SPEC 4) as CSV.
    Path(cmd::eval::PathArgs),
    /// Track paths with solvers and report the SPEC 4 metrics.
    Eval(cmd::eval::EvalArgs),
    /// Inspect or export model files.
    #[command(subcommand)]
    Model(cmd::model::ModelCommand),
    /// Run a model on every row of a dataset.
    Predict(cmd::model::PredictArgs),
    /// The end-to-end job on the default `sim` arm, results in one folder.
    Demo(cmd::demo::DemoArgs),
    /// Draw pictures (PNG and SVG).
    #[command(subcommand)]
    Plot(cmd::plot::PlotCommand),
    /// The ROS 2 node: IK, drawing, a mock arm (no ROS install needed).
    #[command(subcommand)]
    Ros2(cmd::ros2::Ros2Command),
    /// Collision check of a URDF arm: colliding pairs and the smallest
    /// distance, against itself and a world.
    Check(Box<cmd::check::CheckArgs>),
    /// The arm moving in 3-D: one self-contained HTML file (a path tracked
    /// by solvers side by side, or a recording).
    View(Box<cmd::view::ViewArgs>),
}

fn main() -> ExitCode {
    restore_sigpipe();
    let cli = Cli::parse_from(args::join_negative_lists(std::env::args_os()));
    let level = if cli.quiet { "error" } else { "info" };
    // The DDS stack (RustDDS, ros2-client) logs protocol chatter at info
    // and warn; only its errors reach the user unless NIK_LOG says more.
    // NIK_LOG: `level` or `target=level,...` (tracing-subscriber's
    // `Targets`: the directives nik documents, without pulling in a regex
    // engine for span and field filters no one uses here); unset or
    // unreadable, the default.
    let default = format!("{level},rustdds=off,ros2_client=error");
    let filter: Targets = std::env::var("NIK_LOG")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| default.parse().expect("the default log filter parses"));
    tracing_subscriber::registry()
        .with(
            tracing_subscriber::fmt::layer()
                .with_writer(std::io::stderr)
                .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
                .with_target(false)
                .without_time(),
        )
        .with(filter)
        .init();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Rust ignores SIGPIPE, so `println!` into a closed pipe (`nik robot show
/// ... | head`) panics; the default action ends the process quietly, as
/// every Unix filter does.
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists;
    // SIG_DFL is a valid disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    // The kernels read NIK_KERNEL on first use and cannot return an error
    // from there: a bad value is refused here, before any work.
    nik_infer::Kernel::from_env()?;
    if let Some(n) = cli.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| anyhow::anyhow!("cannot start {n} worker threads: {e}"))?;
    }
    match cli.command {
        Command::Robot(c) => cmd::robot::run(c),
        Command::Fk(a) => cmd::kin::fk(a),
        Command::Ik(a) => cmd::kin::ik(a),
        Command::Dataset(a) => cmd::dataset::run(a, cli.quiet),
        Command::Plot(c) => cmd::plot::run(c),
        Command::Train(a) => cmd::train::run(a, cli.threads.unwrap_or(0), cli.quiet),
        Command::Search(c) => cmd::search::run(*c, cli.quiet),
        Command::Path(a) => cmd::eval::path(a),
        Command::Eval(a) => cmd::eval::eval(a),
        Command::Model(c) => cmd::model::run(c),
        Command::Predict(a) => cmd::model::predict(a),
        Command::Demo(a) => cmd::demo::run(a, cli.threads.unwrap_or(0), cli.quiet),
        Command::Ros2(c) => cmd::ros2::run(c),
        Command::View(a) => cmd::view::run(*a),
        Command::Check(a) => cmd::check::run(*a),
    }
}
