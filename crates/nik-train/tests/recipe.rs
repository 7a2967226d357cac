//! nik's recipe (SPEC 3.1 `nik`) against the pre-protocol default
//! (`TrainConfig::spec3`: plateau schedule, SPEC 3 early stopping, the
//! dataset's rows) for the same epochs and rows per epoch, judged where a
//! tracking arm works: inputs a small step (eps 0.02) from the answer.

use nik_data::{Dataset, DatasetConfig, Sampling, generate};
use nik_infer::{Model, Network};
use nik_kinematics::{Robot, preset};
use nik_train::{TrainConfig, train};

fn data(robot: &Robot, grid: usize, samples: usize, eps: f64, seed: u64) -> Dataset {
    let cfg = DatasetConfig {
        sampling: Sampling::Grid {
            points_per_joint: grid,
            samples,
        },
        eps,
        seed,
    };
    generate(robot, &cfg).unwrap()
}

/// Mean absolute joint error (rad) and mean position error (mm) of `model` on `rows`.
fn errors(robot: &Robot, model: &Model, rows: &Dataset) -> (f64, f64) {
    let net = Network::new(model);
    let dof = robot.dof();
    let (mut joint, mut pos) = (0.0, 0.0);
    let mut out = vec![0f32; dof];
    for r in rows.iter_rows() {
        let input: Vec<f32> = r[..3 + dof].iter().map(|&v| v as f32).collect();
        net.forward_batch(&input, &mut out);
        let q: Vec<f64> = out.iter().map(|&v| v as f64).collect();
        joint += q
            .iter()
            .zip(&r[3 + dof..])
            .map(|(a, b)| (a - b).abs())
            .sum::<f64>()
            / dof as f64;
        let p = robot.fk(&q).unwrap();
        pos += nik_kinematics::distance(p, [r[0], r[1], r[2]]) * 1000.0;
    }
    let n = rows.rows() as f64;
    (joint / n, pos / n)
}

#[test]
fn nik_recipe_beats_the_old_default_in_the_same_epochs() {
    let robot = preset("sim").unwrap();
    let train_rows = data(&robot, 20, 5, 0.2, 1);
    // Held out: other targets (a shifted grid), small steps.
    let tracking = data(&robot, 13, 1, 0.02, 7);
    let epochs = 10;
    let old = TrainConfig {
        epochs,
        threads: 2,
        ..TrainConfig::spec3()
    };
    let nik = TrainConfig {
        epochs,
        threads: 2,
        ..TrainConfig::nik()
    };
    let old = train(&robot, &train_rows, &old, &mut |_| {}).unwrap();
    let nik = train(&robot, &train_rows, &nik, &mut |_| {}).unwrap();
    let (old_rad, old_mm) = errors(&robot, &old.model, &tracking);
    let (nik_rad, nik_mm) = errors(&robot, &nik.model, &tracking);
    eprintln!("old: {old_rad:.5} rad {old_mm:.3} mm; nik: {nik_rad:.5} rad {nik_mm:.3} mm");
    // Measured (2 threads, this seed): nik 0.0057 rad / 1.8 mm, the old
    // default 0.0077 rad / 2.9 mm; the bound sits between them.
    const BOUND_RAD: f64 = 0.0066;
    assert!(nik_rad < BOUND_RAD, "nik's recipe: {nik_rad} rad");
    assert!(old_rad > BOUND_RAD, "the old default reached {old_rad} rad");
    assert!(
        nik_mm < 0.8 * old_mm,
        "position: nik {nik_mm} mm, old {old_mm} mm"
    );
}
