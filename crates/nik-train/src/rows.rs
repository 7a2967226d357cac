//! The training rows: the seeded validation split, the normalisation
//! (SPEC 3.1: standardised outputs under `nik`, raw radians under `seed`)
//! and, under `nik`, fresh rows drawn from the forward kinematics every
//! epoch.

use nik_data::{Dataset, DatasetConfig, Sampling};
use nik_infer::{Normalisation, OutputMode};
use nik_kinematics::Robot;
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

/// The target of the network for one row (before standardisation).
fn raw_target(row: &[f64], dof: usize, mode: OutputMode, j: usize) -> f64 {
    let q = row[3 + dof + j];
    match mode {
        OutputMode::Absolute => q,
        OutputMode::Residual => q - row[3 + j],
    }
}

pub(crate) fn prepare(data: &Dataset, cfg: &TrainConfig) -> Result<Prepared, TrainError> {
    let rows = data.rows();
    let dof = data.dof();
    let inputs = 3 + dof;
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
    let (input_mean, input_std) = column_stats(
        inputs,
        constant,
        train_rows.iter().map(|&i| data.row(i)[..inputs].to_vec()),
    );
    let mode = cfg.output_mode;
    let (output_mean, output_std) = match cfg.protocol {
        // The seed's network outputs radians: the loss (Huber's delta
        // included) is in radians.
        Protocol::Seed => (vec![0.0; dof], vec![1.0; dof]),
        Protocol::Nik => column_stats(
            dof,
            constant,
            train_rows.iter().map(|&i| {
                (0..dof)
                    .map(|j| raw_target(data.row(i), dof, mode, j))
                    .collect()
            }),
        ),
    };
    let norm = Normalisation {
        input_mean,
        input_std,
        output_mean,
        output_std,
    };
    let (train_x, train_y) = normalise(data, &norm, mode, train_rows.iter().copied());
    let (val_x, val_y) = normalise(data, &norm, mode, val_rows.iter().copied());
    Ok(Prepared {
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
    data: &Dataset,
    norm: &Normalisation,
    mode: OutputMode,
    rows: impl ExactSizeIterator<Item = usize>,
) -> (Vec<f32>, Vec<f32>) {
    let dof = data.dof();
    let inputs = 3 + dof;
    let mut x = Vec::with_capacity(rows.len() * inputs);
    let mut y = Vec::with_capacity(rows.len() * dof);
    for i in rows {
        let r = data.row(i);
        for ((&v, &m), &s) in r[..inputs]
            .iter()
            .zip(&norm.input_mean)
            .zip(&norm.input_std)
        {
            x.push(((v - m as f64) / s as f64) as f32);
        }
        for j in 0..dof {
            let t = raw_target(r, dof, mode, j);
            y.push(((t - norm.output_mean[j] as f64) / norm.output_std[j] as f64) as f32);
        }
    }
    (x, y)
}

impl Prepared {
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
            let data =
                nik_data::generate(robot, &cfg).map_err(|e| TrainError::Data(e.to_string()))?;
            let (x, y) = normalise(&data, &self.norm, self.mode, 0..data.rows());
            self.train_x.extend_from_slice(&x);
            self.train_y.extend_from_slice(&y);
        }
        Ok(())
    }
}
