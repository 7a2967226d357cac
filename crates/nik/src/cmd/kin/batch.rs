//! `nik ik --targets`: the batch form of `nik ik` (its own file: the
//! single form's solver choice is reused from the parent module, the
//! reading, solving and writing are `nik_eval`'s).

use std::path::Path;

use anyhow::{Context, Result, bail};

use super::{IkArgs, Tolerances, settings, solver_kind, solver_model};
use crate::cmd::print_json;

/// `nik ik --targets FILE --out ANSWERS`: every target solved once, the
/// answers written (all or nothing) and a summary printed. Bad input is
/// refused before anything is solved; missed targets (outside the
/// tolerances, by FK) are rows with `converged = false`, not errors.
pub(super) fn ik_batch(args: &IkArgs, targets_file: &Path, out: &Path) -> Result<()> {
    let inputs = [
        crate::files::robot_file(&args.robot.robot),
        Some(targets_file),
        args.model.file(),
    ];
    let mut set = crate::files::outputs(inputs.into_iter().flatten())?;
    set.check(out).context("--out")?;
    let robot = args.robot.load()?;
    let targets = nik_eval::read_targets(targets_file, &robot).context("--targets")?;
    let pose = targets.iter().any(|t| t.orientation.is_some());
    let kind = solver_kind(args, &robot, pose);
    let settings = settings(args, kind, pose)?;
    let tol = Tolerances::of(&settings);
    if pose && !kind.solves_poses() {
        bail!(
            "--targets {}: pose targets (columns qx,qy,qz,qw) need a pose solver (--solver {}); \
             {kind} solves for tool positions only",
            targets_file.display(),
            crate::solvers::pose_solvers()
        );
    }
    // One solver per worker thread (--threads), the batch split between
    // them: the answers are those of one solver, in order.
    let model = solver_model(args, &robot, &settings)?;
    let mut solvers = crate::solvers::build_copies(
        &robot,
        model.as_ref(),
        &settings,
        rayon::current_num_threads(),
    )?;
    // Every row is judged by FK against the same tolerances as the single
    // form: the summary's `solved` counts exactly the converged rows.
    let answers = nik_eval::solve_batch_parallel(
        &mut solvers,
        &targets,
        robot.home(),
        &robot,
        tol.m,
        tol.rad,
    );
    let solver = &solvers[0];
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
