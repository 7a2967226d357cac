//! `nik ik --targets`: the batch form of `nik ik` (its own file: the
//! single form's solver choice is reused from the parent module, the
//! reading, solving and writing are `nik_eval`'s).

use std::path::Path;

use anyhow::{Context, Result, bail};
use nik_kinematics::{Kinematics, Solver};

use super::{IkArgs, chain_kind, dh_kind, dh_position_solver, pose_solver};
use crate::args::AnyRobot;
use crate::cmd::print_json;
use crate::joints::rest;

/// `nik ik --targets FILE --out ANSWERS`: every target solved once, the
/// answers written (all or nothing) and a summary printed. Bad input is
/// refused before anything is solved; missed targets are rows with
/// `converged = false`, not errors.
pub(super) fn ik_batch(args: &IkArgs, targets_file: &Path, out: &Path) -> Result<()> {
    let inputs = [
        crate::files::robot_file(&args.robot.robot),
        Some(targets_file),
        args.model.file(),
    ];
    let mut set = crate::files::outputs(inputs.into_iter().flatten())?;
    set.check(out).context("--out")?;
    let read =
        |arm: &dyn Kinematics| nik_eval::read_targets(targets_file, arm).context("--targets");
    let (mut solver, targets, home): (Box<dyn Solver>, _, _) = match args.robot.load()? {
        AnyRobot::Dh(robot) => {
            let targets = read(&robot)?;
            let pose = targets.iter().any(|t| t.orientation.is_some());
            let kind = dh_kind(args, &robot, pose);
            let solver = if pose {
                if !kind.solves_poses() {
                    bail!(
                        "--targets {}: pose targets (columns qx,qy,qz,qw) need a pose solver \
                         (--solver dls or global); {kind} solves for tool positions only",
                        targets_file.display()
                    );
                }
                if args.model.model.is_some() {
                    bail!("--model is used by net, net+refine and cascade, not by {kind}");
                }
                pose_solver(args, &robot, kind)?
            } else {
                dh_position_solver(args, &robot, kind)?
            };
            (solver, targets, robot.home().to_vec())
        }
        AnyRobot::Urdf(chain) => {
            let kind = chain_kind(args)?;
            let targets = read(&chain)?;
            (pose_solver(args, &chain, kind)?, targets, rest(&chain))
        }
    };
    let answers = nik_eval::solve_batch(solver.as_mut(), &targets, &home);
    let failed: Vec<(usize, &str)> = answers
        .iter()
        .enumerate()
        .filter_map(|(k, a)| a.error.as_deref().map(|e| (k, e)))
        .collect();
    if let Some(&(k, error)) = failed.first() {
        tracing::warn!(
            "{} of {} targets got no joints from {} (empty joints in their rows); the first, on \
             line {} of {}: {error}",
            failed.len(),
            answers.len(),
            solver.name(),
            targets[k].line,
            targets_file.display()
        );
    }
    nik_eval::write_answers_into(&mut set, &answers, solver.dof(), out)?;
    set.commit()
        .with_context(|| format!("cannot write {}", out.display()))?;
    let summary = nik_eval::BatchSummary::of(&answers);
    if args.json {
        print_json(&serde_json::to_value(summary)?);
    } else {
        println!(
            "{} of {} targets solved ({:.2} %), median {:.1} µs, p99 {:.1} µs per solve ({}) -> {}",
            summary.solved,
            summary.n,
            100.0 * summary.success_rate,
            summary.median_us,
            summary.p99_us,
            solver.name(),
            out.display()
        );
    }
    Ok(())
}
