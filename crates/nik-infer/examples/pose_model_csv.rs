//! nik's learned pose IK on the pose-IK peer benchmark's poses
//! (scripts/bench-pose-ik.sh), one JSON line per run:
//!
//!   cargo run --release -p nik-infer --example pose_model_csv -- \
//!       ARM.urdf TIP POSES.csv LABEL (MODEL.nikm | --grow ROWS)
//!
//! The CSV is pose_csv's (nik-kinematics' example): `x,y,z,qx,qy,qz,qw`,
//! then `warm_<joint>` and `cold_<joint>` per joint. Runs:
//!
//! - `nik-cold` (cold, 1e-5 m / 1e-4 rad): the learned cold start
//!   ([`ColdStart`]: the model's table, or one grown here with `--grow`)
//!   from the `cold_*` joints, fallback included; also the share the table
//!   alone solved (`table_share`).
//! - with a pose network, `nik-net+refine` (warm, 1e-9 / 1e-9): the
//!   network from `warm_*`, then [`PoseDls`] steps (the refinement
//!   `nik ik --solver net+refine` runs, more steps allowed so that a rare
//!   slow one still counts: `refine` in the line), and `nik-net` (warm, the
//!   network alone: mean and max position (mm) and orientation (deg)
//!   errors; its success is the share within 1 mm and 0.5°).
//!
//! Every solve is timed alone; success is judged by nik's FK (position and
//! orientation within the tolerances, joints inside the limits).

use std::time::Instant;

use nik_infer::{ColdStage, ColdStart, ColdTable, Model, NetSolver, TableConfig, grow_table};
use nik_kinematics::transform::angle_between;
use nik_kinematics::{GlobalConfig, Pose, Robot, Solver, distance};

struct Row {
    target: Pose,
    warm: Vec<f64>,
    cold: Vec<f64>,
}

fn read(path: &str, robot: &Robot) -> Vec<Row> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{path}: no column {name}"))
    };
    let pose_cols: Vec<usize> = ["x", "y", "z", "qx", "qy", "qz", "qw"]
        .iter()
        .map(|c| col(c))
        .collect();
    let joint_cols = |prefix: &str| -> Vec<usize> {
        robot
            .joint_names()
            .iter()
            .map(|j| col(&format!("{prefix}_{j}")))
            .collect()
    };
    let (warm_cols, cold_cols) = (joint_cols("warm"), joint_cols("cold"));
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|s| s.trim().parse().unwrap()).collect();
            let p = |i: usize| v[pose_cols[i]];
            Row {
                target: Pose::from_quaternion([p(0), p(1), p(2)], [p(3), p(4), p(5), p(6)])
                    .unwrap(),
                warm: warm_cols.iter().map(|&c| v[c]).collect(),
                cold: cold_cols.iter().map(|&c| v[c]).collect(),
            }
        })
        .collect()
}

fn percentile(times: &mut [f64], p: usize) -> f64 {
    times.sort_by(f64::total_cmp);
    times[(times.len() * p / 100).min(times.len() - 1)]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 6 {
        panic!("usage: pose_model_csv ARM.urdf TIP POSES.csv LABEL (MODEL.nikm | --grow ROWS)");
    }
    let robot = Robot::from_urdf_file(std::path::Path::new(&args[1]), None, Some(&args[2]))
        .unwrap_or_else(|e| panic!("{}: {e}", args[1]));
    let label = &args[4];
    let rows = read(&args[3], &robot);
    let n = robot.dof();
    let (model, mut cold) = if args[5] == "--grow" {
        let size: usize = args[6].parse().expect("ROWS");
        let t0 = Instant::now();
        let grown = grow_table(
            &robot,
            &TableConfig {
                rows: size,
                probes_per_round: size / 4,
                ..TableConfig::default()
            },
            &mut |rows, failures| eprintln!("table {rows} rows: {failures} probes failed"),
        )
        .unwrap();
        eprintln!(
            "grown in {:.1} s, held-out table success {:.4}",
            t0.elapsed().as_secs_f64(),
            grown.held_out_success
        );
        let table = ColdTable::new(&robot, &grown.joints).unwrap();
        let cold = ColdStart::new(
            &robot,
            table,
            nik_infer::COLD_CANDIDATES,
            GlobalConfig::default(),
        )
        .unwrap();
        (None, cold)
    } else {
        let model = Model::load(std::path::Path::new(&args[5])).unwrap();
        model.check_robot(&robot).unwrap();
        let cold = ColdStart::from_model(&model, &robot, GlobalConfig::default()).unwrap();
        (Some(model), cold)
    };
    let inside = |q: &[f64]| robot.within_limits(q, 1e-9);
    let hit = |q: &[f64], target: &Pose, tol: (f64, f64)| {
        let got = robot.fk_pose(q).unwrap();
        distance(got.translation, target.translation) <= tol.0
            && angle_between(&got.rotation, &target.rotation) <= tol.1
            && inside(q)
    };
    let line =
        |name: &str, mode: &str, tol: (f64, f64), ok: usize, times: &mut [f64], extra: String| {
            let m = times.len();
            let median = percentile(times, 50);
            let p99 = percentile(times, 99);
            println!(
                "{{\"arm\": \"{label}\", \"solver\": \"{name}\", \"mode\": \"{mode}\", \"n\": {m}, \
             \"tol_m\": {:e}, \"tol_rad\": {:e}, \"solved\": {ok}, \"success_rate\": {}, \
             \"median_us\": {median:.3}, \"p99_us\": {p99:.3}{extra}}}",
                tol.0,
                tol.1,
                ok as f64 / m as f64,
            );
        };
    let mut out = vec![0.0; n];

    let cold_tol = (1e-5, 1e-4);
    let (mut times, mut ok, mut table, mut iterations) = (Vec::new(), 0usize, 0usize, 0usize);
    for r in &rows {
        let t0 = Instant::now();
        let info = cold.solve_pose_into(&r.target, &r.cold, &mut out).unwrap();
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        let good = hit(&out, &r.target, cold_tol);
        assert_eq!(good, info.converged, "cold: {info:?}");
        ok += good as usize;
        table += (cold.last_stage() == Some(ColdStage::Table)) as usize;
        iterations += info.iterations;
    }
    let share = table as f64 / rows.len() as f64;
    line(
        "nik-cold",
        "cold",
        cold_tol,
        ok,
        &mut times,
        format!(
            ", \"table_share\": {share}, \"table_rows\": {}, \"mean_iterations\": {:.2}",
            cold.table().rows(),
            iterations as f64 / rows.len() as f64
        ),
    );

    let Some(model) = model.filter(|m| m.target() == nik_infer::Target::Pose) else {
        return;
    };
    let warm_tol = (1e-9, 1e-9);
    let refine = 8;
    let mut net = NetSolver::for_robot(&model, &robot, refine).unwrap();
    let (mut times, mut ok) = (Vec::new(), 0usize);
    for r in &rows {
        let t0 = Instant::now();
        net.solve_pose_into(&r.target, &r.warm, &mut out).unwrap();
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        ok += hit(&out, &r.target, warm_tol) as usize;
    }
    line(
        "nik-net+refine",
        "warm",
        warm_tol,
        ok,
        &mut times,
        format!(", \"refine\": {refine}"),
    );

    let mut alone = NetSolver::for_robot(&model, &robot, 0).unwrap();
    let (mut times, mut mm, mut deg) = (Vec::new(), Vec::new(), Vec::new());
    for r in &rows {
        let t0 = Instant::now();
        alone.solve_pose_into(&r.target, &r.warm, &mut out).unwrap();
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        let got = robot.fk_pose(&out).unwrap();
        mm.push(distance(got.translation, r.target.translation) * 1e3);
        deg.push(angle_between(&got.rotation, &r.target.rotation).to_degrees());
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
    let within = mm
        .iter()
        .zip(&deg)
        .filter(|&(&e, &a)| e <= 1.0 && a <= 0.5)
        .count();
    line(
        "nik-net",
        "warm",
        (1e-3, 0.5f64.to_radians()),
        within,
        &mut times,
        format!(
            ", \"mean_mm\": {:.4}, \"max_mm\": {:.4}, \"mean_deg\": {:.4}, \"max_deg\": {:.4}",
            mean(&mm),
            max(&mm),
            mean(&deg),
            max(&deg)
        ),
    );
}
