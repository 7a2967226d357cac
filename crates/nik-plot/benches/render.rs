//! Time to draw and write each figure (both files), at the sizes nik uses:
//! the default data set's 135,000 end-effector points, a 400-point path,
//! 170-epoch curves and a grid search's heat maps (four optimizers, each a
//! 4x4 panel of activation x loss, as `nik search report` draws them).

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nik_plot::{HeatCell, HeatPanel, HeatPanels, Series, Vec3};

fn figures(c: &mut Criterion) {
    let robot = nik_kinematics::preset("sim").unwrap();
    let lim: Vec<(f64, f64)> = robot.limits().collect();
    let n = 30;
    let at = |k: usize, (lo, hi): (f64, f64)| lo + (hi - lo) * k as f64 / (n - 1) as f64;
    let mut cloud = Vec::with_capacity(n * n * n * 5);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let p = robot
                    .fk(&[at(i, lim[0]), at(j, lim[1]), at(k, lim[2])])
                    .unwrap();
                // Seed Algorithm 1 repeats each target point `samples` (5) times.
                cloud.extend([p; 5]);
            }
        }
    }
    let arm = robot.joint_positions(robot.home()).unwrap();
    let circle: Vec<Vec3> = (0..400)
        .map(|k| {
            let s = 2.0 * PI * k as f64 / 400.0;
            [0.08 * s.cos(), 0.30, 0.08 * s.sin()]
        })
        .collect();
    let achieved: Vec<Vec3> = circle
        .iter()
        .map(|p| [p[0] * 1.01, p[1] + 0.001, p[2] * 0.99])
        .collect();
    let curve = |a: f64| {
        (1..=170)
            .map(|e| (e as f64, a * (-(e as f64) / 20.0).exp() + 1e-4))
            .collect::<Vec<_>>()
    };
    let series = [
        Series::new("train", curve(0.05)),
        Series::new("validation", curve(0.06)),
    ];
    let names = |v: &[&str]| v.iter().map(|s| (*s).to_owned()).collect::<Vec<_>>();
    let rows = names(&["relu", "tanh", "swish", "sigmoid"]);
    let cols = names(&["mse", "mae", "huber", "log_cosh"]);
    let panels: Vec<HeatPanel> = (0..4)
        .map(|p| HeatPanel {
            title: format!("optimizer {p}"),
            cells: (0..4)
                .map(|r| {
                    (0..4)
                        .map(|c| {
                            let v = 1e-6 * (1 + p * 16 + r * 4 + c) as f64;
                            HeatCell::new(v, vec![format!("{v:.1e}"), "1.23 mm".to_owned()])
                        })
                        .collect()
                })
                .collect(),
        })
        .collect();
    let mut heat = HeatPanels::new("ISE", &rows, &cols, &panels);
    heat.log_colour = true;

    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut g = c.benchmark_group("figure");
    g.sample_size(10);
    g.bench_function("workspace_135k", |b| {
        b.iter(|| nik_plot::workspace(black_box(&cloud), &arm, "workspace", d, "ws").unwrap())
    });
    g.bench_function("tracking_400", |b| {
        b.iter(|| nik_plot::tracking(black_box(&circle), &achieved, "circle", d, "tr").unwrap())
    });
    g.bench_function("lines_2x170_log", |b| {
        b.iter(|| {
            nik_plot::lines(black_box(&series), "loss", "epoch", "loss", true, d, "l").unwrap()
        })
    });
    g.bench_function("heat_panels_4x4x4", |b| {
        b.iter(|| nik_plot::heat_panels(black_box(&heat), d, "h").unwrap())
    });
    g.finish();
}

criterion_group!(benches, figures);
criterion_main!(benches);
