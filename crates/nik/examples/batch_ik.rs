//! The Rust side of the Python benchmark (scripts/bench-python.py): a
//! batch of targets solved by the library exactly as `Robot.ik` solves it
//! from Python — `nik_infer::build_copies_over`, one solver per thread,
//! then `nik_eval::solve_batch_parallel` on a pool of `--threads` threads
//! — timed as a whole (the solvers' construction included, as in a
//! Python call), `--reps` times. As a `nik.Model` does, the indexed
//! cold-start table is kept from one rep to the next.
//!
//!   batch_ik URDF TIP TARGETS.csv --solver S [--model M] [--threads N] [--reps R]
//!            [--tolerance M] [--orientation-tolerance RAD]
//!
//! Prints one JSON line: `{"n", "solved", "threads", "seconds": [...]}`.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use nik_infer::{Model, SolverKind, SolverOptions, SolverSettings, Target};
use nik_kinematics::Robot;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [urdf, tip, targets_file, ..] = args.as_slice() else {
        bail!(
            "usage: batch_ik URDF TIP TARGETS.csv --solver S [--model M] [--threads N] [--reps R] \
             [--tolerance M] [--orientation-tolerance RAD]"
        );
    };
    let flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .map(String::as_str)
    };
    let robot = Robot::from_urdf_file(Path::new(urdf), None, Some(tip))?;
    let targets = nik_eval::read_targets(Path::new(targets_file), &robot)?;
    let pose = targets.iter().any(|t| t.orientation.is_some());
    let target = if pose { Target::Pose } else { Target::Position };
    let kind: SolverKind = flag("--solver").context("--solver")?.parse()?;
    let model = flag("--model")
        .map(|m| Model::load(Path::new(m)))
        .transpose()?;
    let options = SolverOptions {
        tolerance_m: flag("--tolerance").map(str::parse).transpose()?,
        tolerance_rad: flag("--orientation-tolerance")
            .map(str::parse)
            .transpose()?,
        ..SolverOptions::default()
    };
    let settings = SolverSettings::new(kind, target, &options)?;
    let threads: usize = flag("--threads").unwrap_or("1").parse()?;
    let reps: usize = flag("--reps").unwrap_or("3").parse()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let mut seconds = Vec::new();
    let mut solved = 0;
    let mut table = None;
    for _ in 0..reps {
        let started = Instant::now();
        let answers = pool.install(|| -> Result<_> {
            let mut solvers = nik_infer::build_copies_over(
                &robot,
                model.as_ref(),
                &settings,
                threads,
                &mut table,
            )?;
            Ok(nik_eval::solve_batch_parallel(
                &mut solvers,
                &targets,
                robot.home(),
                &robot,
                settings.tolerance_m,
                settings.tolerance_rad,
            ))
        })?;
        seconds.push(started.elapsed().as_secs_f64());
        solved = answers.iter().filter(|a| a.converged).count();
    }
    println!(
        "{}",
        serde_json::json!({
            "n": targets.len(),
            "solved": solved,
            "threads": threads,
            "seconds": seconds,
        })
    );
    Ok(())
}
