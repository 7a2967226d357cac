//! Trains on the default sim dataset (or a smaller grid) and prints the
//! history and the validation metrics: the experiment driver behind the
//! crate's measured defaults.
//!
//! `cargo run --release -p nik-train --example train_sim -- [key=value ...]`
//! keys: grid, samples, robot, epochs, schedule, mode, optimizer, loss,
//! activation, lr, patience, threads, seed, batch, quiet.

use nik_data::{DatasetConfig, Sampling, generate};
use nik_infer::Model;
use nik_kinematics::{ClosedForm, Robot, Vec3};
use nik_train::{TrainConfig, train};

/// SPEC 4 sim paths (N = 400, closed).
fn sim_paths() -> Vec<(&'static str, Vec<Vec3>)> {
    use std::f64::consts::PI;
    let n = 400;
    let conic = |c: Vec3, a: f64, u: Vec3, b: f64, v: Vec3| -> Vec<Vec3> {
        (0..n)
            .map(|k| {
                let s = 2.0 * PI * k as f64 / n as f64;
                std::array::from_fn(|i| c[i] + a * s.cos() * u[i] + b * s.sin() * v[i])
            })
            .collect()
    };
    let (ex, ez) = ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
    let circle = conic([0.0, 0.30, 0.0], 0.08, ex, 0.08, ez);
    let ellipse = conic(
        [0.0, 0.28, 0.05],
        0.10,
        [0.8, 0.36, 0.48],
        0.05,
        [-0.6, 0.48, 0.64],
    );
    // Star: ten vertices, sampled by arc length from vertex 0.
    let c = [0.02, 0.26, 0.02];
    let verts: Vec<[f64; 2]> = (0..10)
        .map(|j| {
            let r = if j % 2 == 0 { 0.10 } else { 0.0382 };
            let a = PI / 2.0 + j as f64 * PI / 5.0;
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    let seg = |j: usize| {
        let (a, b) = (verts[j], verts[(j + 1) % 10]);
        ((b[0] - a[0]).hypot(b[1] - a[1]), a, b)
    };
    let total: f64 = (0..10).map(|j| seg(j).0).sum();
    let star = (0..n)
        .map(|k| {
            let mut d = total * k as f64 / n as f64;
            let mut j = 0;
            while d > seg(j).0 {
                d -= seg(j).0;
                j += 1;
            }
            let (len, a, b) = seg(j);
            let t = d / len;
            let (x, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
            [
                c[0] + x * ex[0] + y * ez[0],
                c[1],
                c[2] + x * ex[2] + y * ez[2],
            ]
        })
        .collect();
    vec![("circle", circle), ("ellipse", ellipse), ("star", star)]
}

/// Closed-loop tracking (SPEC 4): mean and max position error, mm.
fn track(model: &Model, robot: &Robot, path: &[Vec3]) -> (f64, f64) {
    let exact = ClosedForm::new(robot).expect("closed form");
    let mut q = exact
        .nearest(path[0], robot.home())
        .expect("reachable")
        .to_vec();
    let (mut sum, mut max) = (0.0, 0.0f64);
    for (k, p) in path.iter().enumerate() {
        if k > 0 {
            let mut input = p.to_vec();
            input.extend(&q);
            q = model.forward_reference(&input);
            robot.clamp(&mut q);
        }
        let e = nik_kinematics::distance(robot.fk(&q).unwrap(), *p) * 1000.0;
        sum += e;
        max = max.max(e);
    }
    (sum / path.len() as f64, max)
}

fn main() {
    let mut cfg = TrainConfig::default();
    let (mut grid, mut samples, mut robot, mut quiet) = (30usize, 5usize, "sim".to_string(), false);
    let mut save: Option<String> = None;
    for arg in std::env::args().skip(1) {
        let (k, v) = arg.split_once('=').expect("key=value");
        match k {
            "grid" => grid = v.parse().unwrap(),
            "samples" => samples = v.parse().unwrap(),
            "robot" => robot = v.to_string(),
            "epochs" => cfg.epochs = v.parse().unwrap(),
            "schedule" => cfg.schedule = v.parse().unwrap(),
            "mode" => cfg.output_mode = v.parse().unwrap(),
            "optimizer" => cfg.optimizer = v.parse().unwrap(),
            "loss" => cfg.loss = v.parse().unwrap(),
            "activation" => cfg.activation = v.parse().unwrap(),
            "lr" => cfg.lr = Some(v.parse().unwrap()),
            "patience" => cfg.patience = v.parse().unwrap(),
            "min_delta" => cfg.min_delta = v.parse().unwrap(),
            "threads" => cfg.threads = v.parse().unwrap(),
            "seed" => cfg.seed = v.parse().unwrap(),
            "batch" => cfg.batch = v.parse().unwrap(),
            "quiet" => quiet = v == "1",
            "save" => save = Some(v.to_string()),
            _ => panic!("unknown key {k}"),
        }
    }
    let robot = nik_kinematics::preset(&robot).expect("preset");
    let data = generate(
        &robot,
        &DatasetConfig {
            sampling: Sampling::Grid {
                points_per_joint: grid,
                samples,
            },
            eps: 0.2,
            seed: 0,
        },
    )
    .expect("dataset");
    eprintln!(
        "{} rows, config {}",
        data.rows(),
        serde_json::to_string(&cfg).unwrap()
    );
    let out = train(&robot, &data, &cfg, &mut |r| {
        if !quiet {
            eprintln!(
                "epoch {:3} loss {:.3e} val {:.3e} mae {:.6} rad lr {:.2e} {:.3}s",
                r.epoch, r.train_loss, r.val_loss, r.val_mae_rad, r.lr, r.seconds
            )
        }
    })
    .expect("train");
    if let Some(path) = &save {
        out.model.save(std::path::Path::new(path)).expect("save");
    }
    if robot.name() == "sim" {
        for (name, path) in sim_paths() {
            let (mean, max) = track(&out.model, &robot, &path);
            println!("PATH {name}: mean {mean:.3} mm, max {max:.3} mm");
        }
    }
    let h = &out.history;
    let mean_s = h.iter().map(|r| r.seconds).sum::<f64>() / h.len() as f64;
    println!(
        "RESULT schedule={} mode={} epochs_run={} best_epoch={} stopped_early={} s_per_epoch={:.3} total_s={:.1} metrics={}",
        cfg.schedule,
        cfg.output_mode,
        h.len(),
        out.best_epoch,
        out.stopped_early,
        mean_s,
        out.seconds,
        serde_json::to_string(&out.model.meta.metrics).expect("metrics serialise")
    );
}
