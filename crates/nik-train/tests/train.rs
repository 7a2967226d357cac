//! End-to-end behaviour of `nik_train::train` on small sim datasets.

use nik_data::{Dataset, DatasetConfig, Sampling, generate};
use nik_infer::{Activation, FORMAT_VERSION, Model, OutputMode};
use nik_kinematics::{Robot, preset};
use nik_train::{
    EpochRecord, HISTORY_HEADER, LossKind, OptimizerKind, Schedule, TrainConfig, TrainDevice,
    TrainError, train, write_history_csv,
};

fn sim_data(grid: usize, samples: usize, seed: u64) -> (Robot, Dataset) {
    let robot = preset("sim").unwrap();
    let data = generate(
        &robot,
        &DatasetConfig {
            sampling: Sampling::Grid {
                points_per_joint: grid,
                samples,
            },
            eps: 0.2,
            seed,
        },
    )
    .unwrap();
    (robot, data)
}

/// A quick config: small batches so that a 1,536-row set gets enough
/// steps; SPEC 3's setup (the dataset's rows, early stopping), whose
/// mechanics these tests check.
fn quick(epochs: usize) -> TrainConfig {
    TrainConfig {
        epochs,
        batch: 64,
        threads: 2,
        ..TrainConfig::spec3()
    }
}

fn bits(m: &Model) -> Vec<u32> {
    m.layers
        .iter()
        .flat_map(|l| l.weight.iter().chain(&l.bias))
        .map(|v| v.to_bits())
        .collect()
}

#[test]
fn short_training_learns_the_inverse_kinematics() {
    let (robot, data) = sim_data(12, 3, 1);
    let cfg = TrainConfig {
        patience: 1000,
        lr: Some(0.003),
        ..quick(30)
    };
    let mut seen = Vec::new();
    let out = train(&robot, &data, &cfg, &mut |r| seen.push(r.clone())).unwrap();
    assert_eq!(seen, out.history);
    assert_eq!(out.history.len(), 30);
    assert!(!out.stopped_early);
    let first = out.history[0].val_mae_rad;
    let best = out.history[out.best_epoch - 1].val_mae_rad;
    // Predicting q = q_in (a zero residual) errs by E|U(-0.1, 0.1)| = 0.05
    // rad on average; 30 epochs on 4,666 rows reach 0.0122-0.0133 rad
    // (measured, seeds 0-4); the bound leaves a margin of 1.5x.
    assert!(
        best < 0.02,
        "best validation MAE {best} rad (first epoch {first})"
    );
    assert!(best < 0.5 * first, "{best} vs first epoch {first}");
    // The kept model is the one of the lowest validation error.
    let lowest = out
        .history
        .iter()
        .map(|r| r.val_mae_rad)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(best, lowest);
    let m = out.model.meta.metrics.as_ref().unwrap();
    assert_eq!(m.best_epoch, out.best_epoch);
    assert_eq!(m.best_val_mae_rad, lowest);
    assert_eq!(m.epochs_run, 30);
    // Position error through the robot's FK, consistent with the joint error.
    let mean_mm = m.val_position_error_mm_mean;
    let max_mm = m.val_position_error_mm_max;
    assert!(mean_mm > 0.0 && mean_mm <= max_mm, "{mean_mm} / {max_mm}");
    // Measured 3.1-3.7 mm; a joint error of `best` on each joint moves the
    // tool by at most (0.25 + 0.20) m * 3 * best.
    assert!(mean_mm < 6.0, "{mean_mm} mm");
    assert!(
        mean_mm < 1000.0 * 0.45 * 3.0 * best,
        "{mean_mm} mm vs {best} rad"
    );
}

#[test]
fn same_seed_and_threads_give_identical_weights() {
    let (robot, data) = sim_data(6, 3, 2);
    let cfg = quick(3);
    let a = train(&robot, &data, &cfg, &mut |_| {}).unwrap();
    let b = train(&robot, &data, &cfg, &mut |_| {}).unwrap();
    assert_eq!(bits(&a.model), bits(&b.model));
    let h = |o: &nik_train::TrainOutcome| o.history.iter().map(|r| r.val_loss).collect::<Vec<_>>();
    assert_eq!(h(&a), h(&b));
    let c = train(
        &robot,
        &data,
        &TrainConfig {
            seed: 1,
            ..cfg.clone()
        },
        &mut |_| {},
    )
    .unwrap();
    assert_ne!(bits(&a.model), bits(&c.model));
    let single = TrainConfig { threads: 1, ..cfg };
    let d = train(&robot, &data, &single, &mut |_| {}).unwrap();
    let e = train(&robot, &data, &single, &mut |_| {}).unwrap();
    assert_eq!(bits(&d.model), bits(&e.model));
}

#[test]
fn early_stopping_counts_only_min_delta_improvements() {
    // With min_delta 1 rad nothing after the first epoch counts, so a
    // patience of 2 stops after epoch 3.
    let (robot, data) = sim_data(6, 2, 3);
    let cfg = TrainConfig {
        patience: 2,
        min_delta: 1.0,
        ..quick(50)
    };
    let out = train(&robot, &data, &cfg, &mut |_| {}).unwrap();
    assert_eq!(out.history.len(), 3);
    assert!(out.stopped_early);
    assert!(out.model.meta.metrics.as_ref().unwrap().stopped_early);
}

/// The validation joint error of the untrained network: one epoch at a
/// learning rate so small that no step moves a weight (same seed, so the
/// same initial weights and split as `cfg`).
fn untrained_val_mae(robot: &Robot, data: &Dataset, cfg: &TrainConfig) -> f64 {
    let frozen = TrainConfig {
        lr: Some(1e-30),
        epochs: 1,
        ..cfg.clone()
    };
    train(robot, data, &frozen, &mut |_| {}).unwrap().history[0].val_mae_rad
}

/// Most of the untrained validation error each optimizer (with each loss)
/// may keep after [`LEARN_EPOCHS`] epochs. Measured (1,536 rows, batch 16,
/// absolute outputs, untrained 0.83 rad): best 0.05-0.07 for every
/// optimizer and loss, last epoch at most 0.09; an optimizer whose step
/// does nothing keeps 1.0.
const LEARN_FRACTION: f64 = 0.2;
const LEARN_EPOCHS: usize = 6;

#[test]
fn every_optimizer_loss_and_activation_trains() {
    let (robot, data) = sim_data(8, 3, 4);
    for optimizer in OptimizerKind::ALL {
        for loss in LossKind::ALL {
            let cfg = TrainConfig {
                optimizer,
                loss,
                schedule: Schedule::Constant,
                // Absolute outputs: the untrained network is far off
                // (~1 rad), so every working optimizer cuts it quickly.
                output_mode: OutputMode::Absolute,
                // Plain SGD at Keras's 0.01 needs far more steps than
                // a quick test has.
                lr: (optimizer == OptimizerKind::Sgd).then_some(0.1),
                patience: 100,
                batch: 16,
                ..quick(LEARN_EPOCHS)
            };
            let untrained = untrained_val_mae(&robot, &data, &cfg);
            let out = train(&robot, &data, &cfg, &mut |_| {}).unwrap();
            let best = out.history[out.best_epoch - 1].val_mae_rad;
            let last = out.history.last().unwrap().val_mae_rad;
            eprintln!(
                "{optimizer}/{loss}: untrained {untrained:.4} rad, best {best:.4} ({:.2}), last {last:.4}",
                best / untrained
            );
            assert!(
                untrained.is_finite() && untrained > 0.0,
                "{optimizer}/{loss}: {untrained}"
            );
            assert!(
                best < LEARN_FRACTION * untrained,
                "{optimizer}/{loss}: {LEARN_EPOCHS} epochs keep {best} of the untrained {untrained} rad"
            );
            // Learning, not luck at one epoch: the last epoch is good too.
            assert!(
                last < 0.3 * untrained,
                "{optimizer}/{loss}: last epoch {last} vs untrained {untrained}"
            );
            let record = out.model.meta.training.as_ref().unwrap();
            assert_eq!(record.optimizer, optimizer);
            assert_eq!(record.loss, loss);
            assert_eq!(record.lr, cfg.resolved_lr());
        }
    }
    for activation in Activation::ALL {
        for (schedule, output_mode) in Schedule::ALL.into_iter().zip([
            OutputMode::Absolute,
            OutputMode::Residual,
            OutputMode::Absolute,
            OutputMode::Residual,
        ]) {
            let cfg = TrainConfig {
                activation,
                schedule,
                output_mode,
                hidden: vec![16, 8],
                ..quick(3)
            };
            let out = train(&robot, &data, &cfg, &mut |_| {}).unwrap();
            assert_eq!(out.model.meta.activation, activation);
            assert_eq!(out.model.meta.output_mode, output_mode);
            assert_eq!(out.model.meta.layer_sizes, vec![6, 16, 8, 3]);
            assert!(out.history.iter().all(|r| r.val_mae_rad.is_finite()));
        }
    }
}

#[test]
fn the_model_file_holds_the_metadata_and_round_trips() {
    let (robot, data) = sim_data(6, 2, 5);
    let cfg = TrainConfig {
        seed: 42,
        ..quick(2)
    };
    let out = train(&robot, &data, &cfg, &mut |_| {}).unwrap();
    let meta = &out.model.meta;
    assert_eq!(meta.format_version, FORMAT_VERSION);
    assert_eq!(meta.nik_version, env!("CARGO_PKG_VERSION"));
    assert_eq!(meta.robot, robot);
    assert_eq!(meta.layer_sizes, vec![6, 128, 128, 64, 3]);
    assert_eq!(meta.seed, 42);
    let training = meta.training.as_ref().unwrap();
    // The record is the configuration as run: its lr and threads resolved.
    assert_eq!(
        *training,
        cfg.record(cfg.resolved_lr(), 2, training.train_rows, training.val_rows)
    );
    assert_eq!(training.schedule, cfg.schedule);
    assert_eq!((training.epochs, training.threads), (2, 2));
    let (train_rows, val_rows) = (training.train_rows, training.val_rows);
    assert_eq!(train_rows + val_rows, data.rows());
    assert_eq!(val_rows, (data.rows() as f64 * 0.1).round() as usize);
    let metrics = meta.metrics.as_ref().unwrap();
    assert_eq!(metrics.epochs_run, 2);
    assert!(metrics.best_epoch >= 1 && metrics.best_epoch <= 2);
    for v in [
        metrics.best_val_mae_rad,
        metrics.final_train_loss,
        metrics.final_val_loss,
        metrics.seconds,
        metrics.val_position_error_mm_mean,
        metrics.val_position_error_mm_max,
    ] {
        assert!(v.is_finite() && v >= 0.0, "{metrics:?}");
    }
    let n = &meta.normalisation;
    assert!(n.input_std.iter().chain(&n.output_std).all(|&s| s > 0.0));
    // Residual targets q - q_in are centred and spread like U(-0.1, 0.1) (std 0.058).
    assert!(
        n.output_mean.iter().all(|m| m.abs() < 0.01),
        "{:?}",
        n.output_mean
    );
    assert!(
        n.output_std.iter().all(|s| (s - 0.0577).abs() < 0.01),
        "{:?}",
        n.output_std
    );

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.nikm");
    out.model.save(&path).unwrap();
    let back = Model::load(&path).unwrap();
    assert_eq!(back.layers, out.model.layers);
    assert_eq!(back.meta.normalisation, out.model.meta.normalisation);
    assert_eq!(back.meta.robot, out.model.meta.robot);
    assert_eq!(back.meta.training, out.model.meta.training);
    assert_eq!(back.meta.metrics, out.model.meta.metrics);
    assert_eq!(back, out.model);
}

#[test]
fn history_csv_is_written_atomically_and_parses_back() {
    let history: Vec<EpochRecord> = (1..=3)
        .map(|e| EpochRecord {
            epoch: e,
            train_loss: 1.0 / e as f64,
            val_loss: 0.1 + 1.0 / e as f64,
            val_mae_rad: 0.01 / e as f64,
            lr: 1e-3,
            seconds: 0.25,
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("history.csv");
    std::fs::write(&path, "old").unwrap();
    write_history_csv(&history, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(HISTORY_HEADER));
    for (line, r) in lines.zip(&history) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(
            v,
            vec![
                r.epoch as f64,
                r.train_loss,
                r.val_loss,
                r.val_mae_rad,
                r.lr,
                r.seconds
            ]
        );
    }
    assert_eq!(text.lines().count(), 4);
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        names,
        vec![std::ffi::OsString::from("history.csv")],
        "no temporary left behind"
    );
    let bad = dir.path().join("missing").join("h.csv");
    let e = write_history_csv(&history, &bad).unwrap_err();
    assert!(matches!(e, TrainError::Io { .. }));
    assert!(e.to_string().contains("missing"), "{e}");
}

#[test]
fn bad_inputs_are_clear_errors() {
    let (robot, data) = sim_data(4, 2, 6);
    let two_joints = Robot::from_toml_str(
        "name = \"two\"\nhome = [0.0, 0.0]\n\
         [[joint]]\na = 0.2\nalpha = 0.0\nd = 0.0\noffset = 0.0\nmin = -1.0\nmax = 1.0\n\
         [[joint]]\na = 0.2\nalpha = 0.0\nd = 0.0\noffset = 0.0\nmin = -1.0\nmax = 1.0\n",
        "two.toml",
    )
    .unwrap();
    let e = train(&two_joints, &data, &quick(1), &mut |_| {}).unwrap_err();
    assert!(
        matches!(
            e,
            TrainError::DofMismatch {
                dataset: 3,
                robot: 2,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("`two`"), "{e}");

    let tiny = Dataset::new(3, data.values()[..4 * 9].to_vec()).unwrap();
    let e = train(&robot, &tiny, &quick(1), &mut |_| {}).unwrap_err();
    assert!(
        matches!(
            e,
            TrainError::TooFewRows {
                rows: 4,
                val_rows: 0,
                ..
            }
        ),
        "{e}"
    );

    let bad: [(&str, TrainConfig); 6] = [
        (
            "epochs",
            TrainConfig {
                epochs: 0,
                ..quick(1)
            },
        ),
        (
            "batch",
            TrainConfig {
                batch: 0,
                ..quick(1)
            },
        ),
        (
            "val_fraction",
            TrainConfig {
                val_fraction: 1.0,
                ..quick(1)
            },
        ),
        (
            "lr",
            TrainConfig {
                lr: Some(f64::NAN),
                ..quick(1)
            },
        ),
        (
            "hidden",
            TrainConfig {
                hidden: vec![128, 0],
                ..quick(1)
            },
        ),
        (
            "min_delta",
            TrainConfig {
                min_delta: -1.0,
                ..quick(1)
            },
        ),
    ];
    for (field, cfg) in bad {
        match train(&robot, &data, &cfg, &mut |_| {}) {
            Err(TrainError::Config { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    // A position dataset has no pose to scale a step by: a typed error
    // that speaks of the data, not of a command that makes one.
    let cfg = TrainConfig {
        output_mode: OutputMode::Scaled,
        ..quick(1)
    };
    let e = train(&robot, &data, &cfg, &mut |_| {}).unwrap_err();
    assert!(
        matches!(
            e,
            TrainError::NeedsPose {
                mode: OutputMode::Scaled
            }
        ),
        "{e}"
    );
    let words = e.to_string();
    assert!(
        words.contains("no orientation columns (qx, qy, qz, qw)"),
        "{words}"
    );
    assert!(!words.contains("nik ") && !words.contains("--"), "{words}");
    // A GPU device without its feature names the device and the feature.
    let missing = [
        (TrainDevice::Cuda, cfg!(feature = "cuda")),
        (TrainDevice::Wgpu, cfg!(feature = "wgpu")),
    ];
    for (device, built) in missing {
        if built {
            continue;
        }
        let cfg = TrainConfig { device, ..quick(1) };
        let e = train(&robot, &data, &cfg, &mut |_| {}).unwrap_err();
        match &e {
            TrainError::DeviceNotBuilt { device: d, feature } => {
                assert_eq!((*d, *feature), (device, device.name()))
            }
            other => panic!("{device}: {other:?}"),
        }
        let words = e.to_string();
        assert!(
            words.contains(&format!("training on `{device}`"))
                && words.contains(&format!("`{device}` Cargo feature")),
            "{words}"
        );
    }
}

/// nik's protocol with plain SGD: the one-cycle peak (10x Keras's 0.01)
/// made a 3-epoch run end with a non-finite loss in its first epoch
/// (issue 21: all 8 SGD runs of a small search) until SGD's gradient was
/// clipped ([`nik_train::SGD_CLIP_NORM`]). The sim dataset at its default
/// size, as `nik search` trains on.
#[test]
fn nik_protocol_sgd_trains_without_diverging() {
    let (robot, data) = sim_data(30, 5, 0);
    for (activation, loss) in [
        (Activation::Relu, LossKind::Mse),
        (Activation::Swish, LossKind::Mae),
    ] {
        let cfg = TrainConfig {
            optimizer: OptimizerKind::Sgd,
            activation,
            loss,
            epochs: 3,
            threads: 2,
            ..TrainConfig::nik()
        };
        assert_eq!(cfg.clip_norm(), Some(nik_train::SGD_CLIP_NORM));
        let untrained = untrained_val_mae(&robot, &data, &cfg);
        let out = train(&robot, &data, &cfg, &mut |_| {})
            .unwrap_or_else(|e| panic!("sgd/{activation}/{loss}: {e}"));
        let best = out.history[out.best_epoch - 1].val_mae_rad;
        eprintln!("sgd/{activation}/{loss}: untrained {untrained:.4} rad, best {best:.4}");
        assert!(
            best.is_finite() && best < untrained,
            "sgd/{activation}/{loss}: best {best} rad, untrained {untrained}"
        );
    }
    // Only SGD outside the seed protocol is clipped.
    let adam = TrainConfig::nik();
    assert_eq!(adam.clip_norm(), None);
    let seed_sgd = TrainConfig {
        optimizer: OptimizerKind::Sgd,
        ..TrainConfig::seed()
    };
    assert_eq!(seed_sgd.clip_norm(), None);
}
