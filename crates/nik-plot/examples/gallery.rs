//! Writes one of every nik figure with made-up but realistic data, for
//! looking at: `cargo run --release -p nik-plot --example gallery -- <dir>`.

use std::f64::consts::PI;
use std::path::PathBuf;

use nik_plot::{HeatCell, HeatPanel, HeatPanels, Outline, Series, Vec3};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "gallery".to_owned()),
    );
    std::fs::create_dir_all(&dir)?;
    let robot = nik_kinematics::preset("sim").ok_or("no sim preset")?;

    // Workspace: FK over a 40^3 joint grid inside the limits.
    let n = 40;
    let mut points = Vec::with_capacity(n * n * n);
    let lim: Vec<(f64, f64)> = robot.limits().collect();
    let at = |k: usize, (lo, hi): (f64, f64)| lo + (hi - lo) * k as f64 / (n - 1) as f64;
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                points.push(robot.fk(&[at(i, lim[0]), at(j, lim[1]), at(k, lim[2])])?);
            }
        }
    }
    let arm = robot.joint_positions(robot.home())?;
    let w = nik_plot::workspace(
        &points,
        &arm,
        "Workspace of the sim arm (64,000 FK samples)",
        &dir,
        "workspace",
    )?;
    println!("{}\n{}", w.png.display(), w.svg.display());

    // Tracking: the sim circle (SPEC 4) against a wobbling copy.
    let circle: Vec<Vec3> = (0..400)
        .map(|k| {
            let s = 2.0 * PI * k as f64 / 400.0;
            [0.08 * s.cos(), 0.30, 0.08 * s.sin()]
        })
        .collect();
    let achieved: Vec<Vec3> = circle
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let e = 0.004 * (7.0 * 2.0 * PI * k as f64 / 400.0).sin();
            [
                p[0] * (1.0 + e / 0.08),
                p[1] + 0.5 * e,
                p[2] * (1.0 + e / 0.08),
            ]
        })
        .collect();
    let w = nik_plot::tracking(
        &circle,
        &achieved,
        "Circle: target vs achieved (adam, swish, mse)",
        &dir,
        "tracking",
    )?;
    println!("{}", w.png.display());

    // Training curves.
    let epochs = 120;
    let loss: Vec<(f64, f64)> = (1..=epochs)
        .map(|e| (e as f64, 0.05 * (-(e as f64) / 18.0).exp() + 2e-4))
        .collect();
    let val: Vec<(f64, f64)> = (1..=epochs)
        .map(|e| {
            (
                e as f64,
                0.06 * (-(e as f64) / 20.0).exp() + 3e-4 + 1e-5 * (e as f64 * 0.7).sin(),
            )
        })
        .collect();
    let err: Vec<(f64, f64)> = (1..=epochs)
        .map(|e| (e as f64, 0.2 * (-(e as f64) / 25.0).exp() + 0.004))
        .collect();
    let series = [
        Series::new("train loss", loss.clone()),
        Series::new("validation loss", val.clone()),
    ];
    let w = nik_plot::lines(
        &series,
        "Training: ellipse, nadam, swish, mae",
        "epoch",
        "loss",
        true,
        &dir,
        "lines",
    )?;
    println!("{}", w.png.display());
    let panels = vec![
        ("loss".to_owned(), series.to_vec(), true),
        (
            "val joint error [rad]".to_owned(),
            vec![Series::new("validation MAE", err)],
            false,
        ),
    ];
    let w = nik_plot::line_panels(&panels, "Training history", "epoch", &dir, "panels")?;
    println!("{}", w.png.display());

    // Grid-search heat map (seed Figure 4.4 shape), as `nik search report`
    // draws it: one panel per optimizer on one log colour scale, the best
    // cell outlined, a failed one hatched.
    let rows: Vec<String> = ["relu", "tanh", "swish", "sigmoid"]
        .map(String::from)
        .to_vec();
    let cols: Vec<String> = ["mse", "mae", "huber", "log_cosh"]
        .map(String::from)
        .to_vec();
    let ise = [
        [2.1e-5, 8.4e-6, 1.9e-5, 3.3e-5],
        [4.5e-5, 1.2e-5, f64::NAN, 2.2e-5],
        [6.1e-6, 3.9e-6, 7.7e-6, 5.0e-6],
        [3.1e-4, 1.1e-4, 2.6e-4, 1.9e-4],
    ];
    let panels: Vec<HeatPanel> = [("adam", 1.0), ("nadam", 0.7)]
        .iter()
        .map(|&(opt, f)| HeatPanel {
            title: format!("optimizer: {opt}"),
            cells: ise
                .iter()
                .map(|row| {
                    row.iter()
                        .map(|&v| {
                            if v.is_finite() {
                                let v = v * f;
                                let mm = 1e3 * (v / 400.0).sqrt();
                                HeatCell::new(v, vec![format!("{v:.2e}"), format!("{mm:.2} mm")])
                            } else {
                                HeatCell::marked(vec!["failed".to_owned()])
                            }
                        })
                        .collect()
                })
                .collect(),
        })
        .collect();
    let outlines = [Outline {
        panel: 1,
        row: 2,
        col: 1,
        colour: (230, 30, 30),
        legend: "lowest mean ISE".to_owned(),
    }];
    let mut fig = HeatPanels::new(
        "Circle: mean ISE by activation and loss",
        &rows,
        &cols,
        &panels,
    );
    fig.row_title = "activation";
    fig.col_title = "loss";
    fig.colour_label = "mean ISE [m^2]";
    fig.log_colour = true;
    fig.outlines = &outlines;
    fig.hatch_legend = "failed";
    let w = nik_plot::heat_panels(&fig, &dir, "heatmap")?;
    println!("{}", w.png.display());

    // Long column labels turn vertical instead of overlapping; a linear scale.
    let cols: Vec<String> = [
        "sgd, lr 0.01, constant",
        "rmsprop, lr 1e-3, cosine",
        "adam, lr 1e-3, cosine",
        "nadam, lr 1e-3, step decay every 20 epochs",
    ]
    .map(String::from)
    .to_vec();
    let errors_mm = [[120.0, 31.0, 10.2, 9.5], [200.0, 50.0, 12.0, f64::NAN]];
    let cells = errors_mm
        .iter()
        .map(|row| {
            row.iter()
                .map(|&v| {
                    if v.is_finite() {
                        HeatCell::new(v, vec![format!("{v:.1}")])
                    } else {
                        HeatCell::marked(vec!["-".to_owned()])
                    }
                })
                .collect()
        })
        .collect();
    let panels = [HeatPanel {
        title: String::new(),
        cells,
    }];
    let rows: Vec<String> = ["ellipse", "star"].map(String::from).to_vec();
    let mut fig = HeatPanels::new(
        "Mean tracking error [mm] by optimizer",
        &rows,
        &cols,
        &panels,
    );
    fig.row_title = "path";
    fig.colour_label = "mean error [mm]";
    let w = nik_plot::heat_panels(&fig, &dir, "heatmap-long")?;
    println!("{}", w.png.display());
    Ok(())
}
