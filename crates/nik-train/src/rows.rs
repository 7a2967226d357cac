//! The training rows: the seeded validation split, the normalisation
//! (SPEC 3.1: standardised outputs under `nik`, raw radians under `seed`)
//! and, under `nik`, fresh rows drawn from the forward kinematics every
//! epoch.

use nik_data::{Dataset, DatasetConfig, Sampling};
use nik_infer::{Normalisation, OutputMode, SCALED_POSE_FEATURES, Target, encode_pose};
use nik_kinematics::transform::quat_to_mat;
use nik_kinematics::{Pose, Robot};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::{Protocol, TrainConfig};
use crate::error::TrainError;

/// Distinct seed streams derived from the one user seed.
pub(crate) const STREAM_SPLIT: u64 = 1;
pub(crate) const STREAM_INIT: u64 = 2;
pub(crate) const STREAM_SHUFFLE: u64 = 3;
/// Fresh training rows; the epoch is mixed into the tag.
const STREAM_FRESH: u64 = 4;

pub(crate) use nik_rng::derive_seed;

/// Fisher–Yates shuffle with an explicit, portable index draw.
pub(crate) fn shuffle(v: &mut [usize], rng: &mut ChaCha8Rng) {
    for i in (1..v.len()).rev() {
        let j = ((rng.next_u64() as u128 * (i as u128 + 1)) >> 64) as usize;
        v.swap(i, j);
    }
}

/// How a (near-)constant column is standardised.
#[derive(Clone, Copy)]
enum ConstantColumn {
    /// std 1: the column is only centred (nik).
    Unit,
    /// std floored at 1e-7, Keras `Normalization`'s `max(sqrt(var), epsilon)`.
    KerasEpsilon,
}

/// Mean and population standard deviation of each column, both rounded to
/// f32, the precision the model file stores.
fn column_stats(
    cols: usize,
    constant: ConstantColumn,
    rows: impl Iterator<Item = Vec<f64>> + Clone,
) -> (Vec<f32>, Vec<f32>) {
    let mut n = 0usize;
    let mut sum = vec![0.0; cols];
    for r in rows.clone() {
        n += 1;
        for (s, v) in sum.iter_mut().zip(&r) {
            *s += v;
        }
    }
    let mean: Vec<f64> = sum.iter().map(|s| s / n as f64).collect();
    let mut var = vec![0.0; cols];
    for r in rows {
        for ((s, v), m) in var.iter_mut().zip(&r).zip(&mean) {
            *s += (v - m) * (v - m);
        }
    }
    let std = var
        .iter()
        .map(|s| {
            let sd = (s / n as f64).sqrt();
            match constant {
                ConstantColumn::Unit if sd <= 1e-9 => 1.0,
                ConstantColumn::Unit => sd as f32,
                ConstantColumn::KerasEpsilon => sd.max(1e-7) as f32,
            }
        })
        .collect();
    (mean.iter().map(|&m| m as f32).collect(), std)
}

/// The prepared data: normalised f32 inputs and standardised outputs.
pub(crate) struct Prepared {
    /// What the rows target (the dataset's kind), which decides the inputs.
    pub(crate) target: Target,
    pub(crate) inputs: usize,
    pub(crate) dof: usize,
    pub(crate) norm: Normalisation,
    pub(crate) mode: OutputMode,
    pub(crate) train_x: Vec<f32>,
    pub(crate) train_y: Vec<f32>,
    pub(crate) val_rows: Vec<usize>,
    pub(crate) val_x: Vec<f32>,
    pub(crate) val_y: Vec<f32>,
}

/// What a dataset's rows target.
pub(crate) fn target_of(data: &Dataset) -> Target {
    if data.is_pose() {
        Target::Pose
    } else {
        Target::Position
    }
}

/// The network's inputs for row `i` (before normalisation): the target's
/// encoding (for a pose, [`encode_pose`] of `mode` with the tool `robot`
/// reaches at `q_in`), then `q_in`.
pub(crate) fn network_input(
    robot: &Robot,
    data: &Dataset,
    mode: OutputMode,
    i: usize,
) -> Result<Vec<f64>, TrainError> {
    let r = data.row(i);
    let mut x = Vec::with_capacity(target_of(data).width(mode) + data.dof());
    match data.quaternion(i) {
        Some(q) => {
            let target = Pose::new(quat_to_mat(q), [r[0], r[1], r[2]]);
            let reached = robot
                .fk_pose(data.inputs(i))
                .map_err(|e| TrainError::Kinematics(e.to_string()))?;
            let mut features = [0.0; SCALED_POSE_FEATURES];
            let width = encode_pose(&target, &reached, mode, &mut features);
            x.extend(&features[..width]);
        }
        None => x.extend(&r[..3]),
    }
    x.extend(data.inputs(i));
    Ok(x)
}

/// The target of the network for row `i` (before standardisation), whose
/// inputs are `x` (before normalisation).
fn raw_target(data: &Dataset, i: usize, x: &[f64], mode: OutputMode, j: usize) -> f64 {
    let (q, q_in) = (data.targets(i)[j], data.inputs(i)[j]);
    match mode {
        OutputMode::Absolute => q,
        OutputMode::Residual => q - q_in,
        OutputMode::Scaled => {
            // The error size, last of the target's encoding; none means the
            // current joints are an answer, and the step is zero.
            let size = x[x.len() - data.dof() - 1];
            if size > 0.0 { (q - q_in) / size } else { 0.0 }
        }
    }
}

pub(crate) fn prepare(
    robot: &Robot,
    data: &Dataset,
    cfg: &TrainConfig,
) -> Result<Prepared, TrainError> {
    let rows = data.rows();
    let dof = data.dof();
    let target = target_of(data);
    let mode = cfg.output_mode;
    if mode == OutputMode::Scaled && target == Target::Position {
        return Err(TrainError::NeedsPose { mode });
    }
    let inputs = target.width(mode) + dof;
    let n_val = (rows as f64 * cfg.val_fraction).round() as usize;
    if n_val == 0 || n_val >= rows {
        return Err(TrainError::TooFewRows {
            rows,
            val_fraction: cfg.val_fraction,
            val_rows: n_val,
        });
    }
    let mut order: Vec<usize> = (0..rows).collect();
    shuffle(
        &mut order,
        &mut ChaCha8Rng::seed_from_u64(derive_seed(cfg.seed, STREAM_SPLIT)),
    );
    let (val, train) = order.split_at(n_val);
    let mut val_rows = val.to_vec();
    let mut train_rows = train.to_vec();
    val_rows.sort_unstable();
    train_rows.sort_unstable();

    let constant = match cfg.protocol {
        Protocol::Seed => ConstantColumn::KerasEpsilon,
        Protocol::Nik => ConstantColumn::Unit,
    };
    let train_inputs: Vec<Vec<f64>> = train_rows
        .iter()
        .map(|&i| network_input(robot, data, mode, i))
        .collect::<Result<_, _>>()?;
    let (input_mean, input_std) = column_stats(inputs, constant, train_inputs.iter().cloned());
    let (output_mean, output_std) = match cfg.protocol {
        // The seed's network outputs radians: the loss (Huber's delta
        // included) is in radians.
        Protocol::Seed => (vec![0.0; dof], vec![1.0; dof]),
        Protocol::Nik => column_stats(
            dof,
            constant,
            train_rows
                .iter()
                .zip(&train_inputs)
                .map(|(&i, x)| (0..dof).map(|j| raw_target(data, i, x, mode, j)).collect()),
        ),
    };
    let norm = Normalisation {
        input_mean,
        input_std,
        output_mean,
        output_std,
    };
    let (train_x, train_y) = normalise(robot, data, &norm, mode, train_rows.iter().copied())?;
    let (val_x, val_y) = normalise(robot, data, &norm, mode, val_rows.iter().copied())?;
    Ok(Prepared {
        target,
        inputs,
        dof,
        norm,
        mode,
        train_x,
        train_y,
        val_rows,
        val_x,
        val_y,
    })
}

/// The network's inputs and outputs for `rows` of `data`, normalised with
/// the f32-rounded statistics the model file will hold, so that training
/// and inference see exactly the same transform.
fn normalise(
    robot: &Robot,
    data: &Dataset,
    norm: &Normalisation,
    mode: OutputMode,
    rows: impl ExactSizeIterator<Item = usize>,
) -> Result<(Vec<f32>, Vec<f32>), TrainError> {
    let dof = data.dof();
    let inputs = target_of(data).width(mode) + dof;
    let mut x = Vec::with_capacity(rows.len() * inputs);
    let mut y = Vec::with_capacity(rows.len() * dof);
    for i in rows {
        let raw = network_input(robot, data, mode, i)?;
        for ((&v, &m), &s) in raw.iter().zip(&norm.input_mean).zip(&norm.input_std) {
            x.push(((v - m as f64) / s as f64) as f32);
        }
        for j in 0..dof {
            let t = raw_target(data, i, &raw, mode, j);
            y.push(((t - norm.output_mean[j] as f64) / norm.output_std[j] as f64) as f32);
        }
    }
    Ok((x, y))
}

impl Prepared {
    /// Input `c` of a normalised input row `x`, back in its own units.
    pub(crate) fn raw_input(&self, x: &[f32], c: usize) -> f64 {
        x[c] as f64 * self.norm.input_std[c] as f64 + self.norm.input_mean[c] as f64
    }

    /// Replaces the training rows by `rows` fresh ones for `epoch`: target
    /// joints uniform inside the limits, each perturbed by one of
    /// `eps` (rows split evenly between them, SPEC 2's perturbation),
    /// seeded by `(seed, epoch)`. Normalisation stays that of the dataset.
    pub(crate) fn draw_fresh(
        &mut self,
        robot: &Robot,
        rows: usize,
        eps: &[f64],
        seed: u64,
        epoch: usize,
    ) -> Result<(), TrainError> {
        self.train_x.clear();
        self.train_y.clear();
        let parts = eps.len().max(1);
        for (k, &e) in eps.iter().enumerate() {
            let n = rows / parts + usize::from(k < rows % parts);
            let cfg = DatasetConfig {
                sampling: Sampling::Random {
                    targets: n,
                    samples: 1,
                },
                eps: e,
                seed: derive_seed(seed, STREAM_FRESH ^ ((epoch as u64) << 8) ^ k as u64),
            };
            let data = match self.target {
                Target::Position => nik_data::generate(robot, &cfg),
                Target::Pose => nik_data::generate_pose(robot, &cfg),
            }
            .map_err(|e| TrainError::Data(e.to_string()))?;
            let (x, y) = normalise(robot, &data, &self.norm, self.mode, 0..data.rows())?;
            self.train_x.extend_from_slice(&x);
            self.train_y.extend_from_slice(&y);
        }
        Ok(())
    }
}
