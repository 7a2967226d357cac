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

/// A tracking as the viewer's track of `solver`.
pub fn view_track(solver: &str, tracking: &nik_eval::Tracking) -> nik_view::Track {
    nik_view::Track {
        solver: solver.to_string(),
        joints: tracking.joints.clone(),
        errors_m: tracking.errors_m.clone(),
        orientation_errors_rad: tracking.orientation_errors_rad.clone(),
        stages: tracking.stages.clone(),
        times_s: Vec::new(),
    }
}

/// The views of an evaluation (`nik eval --out`, `nik demo`): every
/// solver side by side on each path, `view-<path>.html` per path, and
/// `view.html` — the star's view when the star was tracked, else the last
/// path's; and each tracking's joints as `joints-<path>-<solver>.csv`, a
/// recording (`t_s`, the steps evenly spaced over the 10 s a view plays
/// them in; `nik view --recording`, `nik plot light-painting --from`).
pub fn stage_views(
    set: &mut nik_fs::OutputSet,
    robot: &nik_kinematics::Robot,
    paths: &[EvalPath],
    evaluations: &[Evaluation],
    dir: &Path,
) -> Result<()> {
    let main = paths
        .iter()
        .position(|p| p.name == "star")
        .unwrap_or(paths.len().saturating_sub(1));
    for (k, path) in paths.iter().enumerate() {
        let tracks: Vec<nik_view::Track> = evaluations
            .iter()
            .filter(|e| e.path == k)
            .map(|e| view_track(&e.metrics.solver, &e.tracking))
            .collect();
        if tracks.is_empty() {
            continue;
        }
        for t in &tracks {
            let n = t.joints.len();
            let dt = nik_view::PLAY_SECONDS / n.max(2).saturating_sub(1) as f64;
            let rec = nik_view::Recording {
                times_s: (0..n).map(|k| k as f64 * dt).collect(),
                joints: t.joints.clone(),
            };
            let file = dir.join(format!(
                "joints-{}-{}.csv",
                path.name,
                t.solver.replace('+', "-")
            ));
            set.stage(file, rec.to_csv(robot.joint_names()).as_bytes())?;
        }
        let solvers: Vec<&str> = tracks.iter().map(|t| t.solver.as_str()).collect();
        let title = format!("{} · {} · {}", robot.name(), path.name, solvers.join(", "));
        let scene = nik_view::Scene::new(robot, &title, &path.points, &tracks, None)?;
        let page = nik_view::html(&scene, &title);
        if paths.len() > 1 {
            set.stage(
                dir.join(format!("view-{}.html", path.name)),
                page.as_bytes(),
            )?;
        }
        if k == main {
            set.stage(dir.join("view.html"), page.as_bytes())?;
        }
    }
    Ok(())
}
