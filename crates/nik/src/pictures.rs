//! The pictures of an evaluation (`nik eval --out`, `nik demo`): each
//! tracked path and one error-along-the-path chart per path, staged into
//! the command's output set.

use std::path::Path;

use anyhow::Result;
use nik_eval::{Evaluation, Path as EvalPath};
use nik_plot::Series;

pub fn draw_evaluations(
    set: &mut nik_fs::OutputSet,
    robot_name: &str,
    paths: &[EvalPath],
    evaluations: &[Evaluation],
    dir: &Path,
) -> Result<()> {
    for (k, path) in paths.iter().enumerate() {
        let mut errors = Vec::new();
        for e in evaluations.iter().filter(|e| e.path == k) {
            let solver = &e.metrics.solver;
            let title = format!(
                "{robot_name} {}: {solver} (mean {} mm, max {} mm)",
                path.name,
                nik_eval::format_value(e.metrics.mean_mm),
                nik_eval::format_value(e.metrics.max_mm)
            );
            let stem = format!("track-{}-{}", path.name, solver.replace('+', "-"));
            nik_plot::tracking_into(set, &path.points, &e.tracking.achieved, &title, dir, &stem)?;
            let points = e
                .tracking
                .errors_m
                .iter()
                .enumerate()
                .map(|(i, err)| (i as f64, err * 1e3))
                .collect();
            errors.push(Series::new(solver.clone(), points));
        }
        let title = format!("{robot_name} {}: position error along the path", path.name);
        nik_plot::lines_into(
            set,
            &errors,
            &title,
            "point k",
            "error [mm] (log)",
            true,
            dir,
            &format!("error-{}", path.name),
        )?;
    }
    Ok(())
}
