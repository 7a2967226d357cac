//! Fixtures for tests and benchmarks, here and in the crates above: random
//! models and a sample training record. Hidden from the documentation: not
//! part of nik-infer's API, and free to change with its tests.

use nik_kinematics::Robot;

use crate::model::{
    Activation, Dense, FORMAT_VERSION, LossKind, Model, ModelMeta, Normalisation, OptimizerKind,
    OutputMode, Protocol, Schedule, Target, TrainDevice, TrainRows, TrainingMetrics,
    TrainingRecord, glorot_limit,
};
use crate::rng::SplitMix64;

/// A randomly initialised model for `robot` (Glorot-uniform weights,
/// small biases, normalisation from the robot's limits and reach), with no
/// training record. `hidden` are the hidden widths, e.g. `[128, 128, 64]`
/// (a zero width becomes 1). Deterministic in `seed`.
pub fn random_model(
    robot: &Robot,
    hidden: &[usize],
    activation: Activation,
    output_mode: OutputMode,
    seed: u64,
) -> Model {
    random_model_for(
        robot,
        Target::Position,
        hidden,
        activation,
        output_mode,
        seed,
    )
}

/// [`random_model`] for either kind of target (a pose network's rotation
/// inputs are normalised as mean 0, std 0.6).
pub fn random_model_for(
    robot: &Robot,
    target: Target,
    hidden: &[usize],
    activation: Activation,
    output_mode: OutputMode,
    seed: u64,
) -> Model {
    let dof = robot.dof();
    let mut rng = SplitMix64::new(seed);
    let mut layer_sizes = vec![target.width(output_mode) + dof];
    layer_sizes.extend(hidden.iter().map(|&h| h.max(1)));
    layer_sizes.push(dof);
    let layers = layer_sizes
        .windows(2)
        .map(|w| {
            let (inputs, outputs) = (w[0], w[1]);
            let limit = glorot_limit(inputs, outputs);
            Dense {
                inputs,
                outputs,
                weight: (0..inputs * outputs)
                    .map(|_| rng.uniform(-limit, limit) as f32)
                    .collect(),
                bias: (0..outputs)
                    .map(|_| rng.uniform(-0.1, 0.1) as f32)
                    .collect(),
            }
        })
        .collect();
    let reach: f64 = robot.summed_reach().max(0.05);
    let mid = |(lo, hi): (f64, f64)| 0.5 * (lo + hi);
    let half = |(lo, hi): (f64, f64)| (0.5 * (hi - lo)).max(0.1);
    let mut input_mean = vec![0.0f32; target.width(output_mode)];
    let mut input_std = vec![(0.5 * reach) as f32; 3];
    input_std.resize(target.width(output_mode), 0.6);
    for lim in robot.limits() {
        input_mean.push(mid(lim) as f32);
        input_std.push(half(lim) as f32);
    }
    let (output_mean, output_std) = match output_mode {
        OutputMode::Absolute => (
            robot.limits().map(|l| mid(l) as f32).collect(),
            robot.limits().map(|l| half(l) as f32).collect(),
        ),
        OutputMode::Residual => (vec![0.0; dof], vec![0.05; dof]),
        // rad per metre of error
        OutputMode::Scaled => (vec![0.0; dof], vec![1.0; dof]),
    };
    Model {
        meta: ModelMeta {
            format_version: FORMAT_VERSION,
            nik_version: env!("CARGO_PKG_VERSION").to_string(),
            robot: robot.clone(),
            urdf_sha256: None,
            target,
            layer_sizes,
            activation,
            output_mode,
            normalisation: Normalisation {
                input_mean,
                input_std,
                output_mean,
                output_std,
            },
            seed,
            training: None,
            metrics: None,
            cold_start: None,
        },
        layers,
        cold_start_joints: None,
    }
}

/// A plausible training record and metrics for `model` (nik's protocol,
/// three epochs), for tests of the metadata.
pub fn sample_training(model: &Model) -> (TrainingRecord, TrainingMetrics) {
    let meta = &model.meta;
    let record = TrainingRecord {
        activation: meta.activation,
        batch: 450,
        device: TrainDevice::Cpu,
        early_stopping: false,
        ema: None,
        epochs: 3,
        fresh_eps: vec![0.2, 0.02, 0.02, 0.02],
        fresh_rows: None,
        hidden: meta.layer_sizes[1..meta.layer_sizes.len() - 1].to_vec(),
        loss: LossKind::Mse,
        lr: 0.001,
        min_delta: 0.0005,
        optimizer: OptimizerKind::Adam,
        output_mode: meta.output_mode,
        patience: 10,
        position_loss: 100.0,
        protocol: Protocol::Nik,
        rows: TrainRows::Fresh,
        schedule: Schedule::OneCycle,
        seed: meta.seed,
        threads: 2,
        train_rows: 1382,
        val_fraction: 0.1,
        val_rows: 154,
    };
    let metrics = TrainingMetrics {
        best_epoch: 2,
        best_val_loss: 0.97,
        best_val_mae_rad: 0.0123,
        epochs_run: 3,
        final_train_loss: 25.2,
        final_val_loss: 0.96,
        seconds: 0.03,
        stopped_early: false,
        val_orientation_error_deg_max: None,
        val_orientation_error_deg_mean: None,
        val_position_error_mm_max: 63.2,
        val_position_error_mm_mean: 22.9,
    };
    (record, metrics)
}
