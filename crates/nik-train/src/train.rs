//! The training loop (SPEC 3): split, normalisation, seeded shuffles,
//! schedules, early stopping and export; the batch steps are the
//! [`Engine`]'s.

use std::ops::ControlFlow;
use std::time::Instant;

use nik_data::Dataset;
use nik_infer::{FORMAT_VERSION, Model, ModelMeta, TrainingMetrics};
use nik_kinematics::Robot;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::config::{Protocol, TrainConfig, TrainRows};
use crate::cpu::{CpuMlp, MatKernel, Workspace};
use crate::engine::Engine;
use crate::error::TrainError;
use crate::init::Init;
use crate::position::PositionLoss;
use crate::rows::{Prepared, STREAM_INIT, STREAM_SHUFFLE, derive_seed, prepare, shuffle};
use crate::schedule::LrSchedule;
use crate::stopping::EarlyStopping;
use crate::validation::{EVAL_CHUNK, evaluate};

/// One epoch of training, as reported to the callback and in the history.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpochRecord {
    /// 1-based.
    pub epoch: usize,
    /// Mean training loss over the epoch's batches (in the units of the
    /// network's outputs: standardised under `nik`, radians under `seed`).
    pub train_loss: f64,
    /// Loss on the validation rows after the epoch (units as `train_loss`).
    pub val_loss: f64,
    /// Validation mean absolute joint error, radians (de-normalised): what
    /// early stopping watches.
    pub val_mae_rad: f64,
    /// Learning rate of the epoch's last batch.
    pub lr: f64,
    /// Wall-clock seconds of the epoch (training and validation).
    pub seconds: f64,
}

/// The result of [`train`].
#[derive(Debug, Clone)]
pub struct TrainOutcome {
    /// The weights of the epoch with the lowest validation joint error.
    pub model: Model,
    pub history: Vec<EpochRecord>,
    /// 1-based epoch whose weights `model` holds.
    pub best_epoch: usize,
    /// Whether early stopping ended the run before `epochs`.
    pub stopped_early: bool,
    /// Wall-clock seconds of the whole run.
    pub seconds: f64,
}

pub(crate) fn check_config(
    robot: &Robot,
    data: &Dataset,
    cfg: &TrainConfig,
) -> Result<(), TrainError> {
    cfg.validate()?;
    if data.dof() != robot.dof() {
        return Err(TrainError::DofMismatch {
            dataset: data.dof(),
            robot: robot.dof(),
            robot_name: robot.name().to_string(),
        });
    }
    let width = data.width();
    if let Some(i) = data.values().iter().position(|v| !v.is_finite()) {
        return Err(TrainError::NonFinite {
            row: i / width,
            column: data.column_names()[i % width].clone(),
            value: data.values()[i],
        });
    }
    Ok(())
}

/// The base learning rate of a pose network unless the user gives one
/// (one-cycle peaks at 10x): the optimizer's default, Adam's 0.001 (peak
/// 0.01), made a UR5 pose network of 1M rows collapse to predicting no
/// change once the rate peaked (validation loss back to 1.0 by epoch 78,
/// its activations then decaying into denormals). On 200,000 UR5 rows
/// over 60 epochs, bases 0.01 and 0.003 collapsed, 0.001 and 0.0005 did
/// not (5.9 and 5.8 mm, 3.3° on validation): 0.0003 keeps the peak 3x
/// below the rate that collapsed.
pub const POSE_LR: f64 = 3e-4;

/// Makes this thread's float arithmetic flush denormal results and inputs
/// to zero (x86's MXCSR FTZ and DAZ bits). A gradient or activation that
/// decays below f32's normal range (~1e-38) otherwise sends every fused
/// multiply-add that touches it through a microcode assist, about a
/// hundred times slower: measured on a UR5 pose network, epochs that took
/// 2 s stretched past 90 s once training got there. The values flushed are
/// far below anything a weight update or a loss can resolve; the result
/// stays deterministic. Only the training pool's threads are changed.
fn flush_denormals() {
    #[cfg(target_arch = "x86_64")]
    {
        /// MXCSR bit 15 (flush to zero) and bit 6 (denormals are zero).
        const FTZ_DAZ: u32 = 0x8040;
        let mut csr: u32 = 0;
        // SAFETY: stmxcsr/ldmxcsr read and write this thread's SSE control
        // register through a valid, aligned u32; setting FTZ and DAZ is
        // allowed in every mode and changes no memory.
        unsafe {
            std::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack, preserves_flags));
            csr |= FTZ_DAZ;
            std::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack, preserves_flags, readonly));
        }
    }
}

/// The threads a config asks for (0 = all available cores).
pub(crate) fn resolve_threads(threads: usize) -> usize {
    if threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        threads
    }
}

/// Trains the network of `cfg` on `data` for `robot` (SPEC 3) and returns
/// the model of the epoch with the lowest validation joint error.
///
/// `on_epoch` is called after every epoch (for progress output).
///
/// Errors: a config value out of range, a dataset whose joint count is not
/// the robot's, a non-finite value, too few rows for a non-empty training
/// and validation split, or a run whose loss is non-finite from the first
/// epoch on.
pub fn train(
    robot: &Robot,
    data: &Dataset,
    cfg: &TrainConfig,
    on_epoch: &mut (dyn FnMut(&EpochRecord) + Send),
) -> Result<TrainOutcome, TrainError> {
    train_until(robot, data, cfg, &mut |r| {
        on_epoch(r);
        ControlFlow::Continue(())
    })
}

/// [`train`] whose callback may stop the run: `ControlFlow::Break` after
/// an epoch ends it there with [`TrainError::Stopped`] (a caller's
/// cancel: Ctrl-C in Python, a progress callback that raised).
pub fn train_until(
    robot: &Robot,
    data: &Dataset,
    cfg: &TrainConfig,
    on_epoch: &mut (dyn FnMut(&EpochRecord) -> ControlFlow<()> + Send),
) -> Result<TrainOutcome, TrainError> {
    check_config(robot, data, cfg)?;
    let threads = resolve_threads(cfg.threads);
    let pool = training_pool(threads)?;
    pool.install(|| train_in_pool(robot, data, cfg, threads, &pool, on_epoch))
}

/// A private pool of `threads` threads that flush denormals: the part
/// gradients run on exactly `threads` threads, which is what makes runs
/// reproducible. The loop itself runs on one of them: a batch's parts then
/// start without waking a thread outside the pool (on a VM each wake-up
/// costs tens of µs, and there are 270 batches an epoch).
pub(crate) fn training_pool(threads: usize) -> Result<rayon::ThreadPool, TrainError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .start_handler(|_| flush_denormals())
        .build()
        .map_err(|e| TrainError::ThreadPool(e.to_string()))
}

/// A run from its setup through its epochs' batch steps: what [`train`]
/// and the benchmark of its epochs ([`crate::bench`]) share.
pub(crate) struct Run<'a> {
    robot: &'a Robot,
    cfg: &'a TrainConfig,
    pub(crate) prep: Prepared,
    pub(crate) engine: Engine,
    /// Layer widths, inputs first.
    pub(crate) sizes: Vec<usize>,
    /// The base learning rate.
    pub(crate) lr: f64,
    pub(crate) n_train: usize,
    fresh_rows: Option<usize>,
    schedule: LrSchedule,
    order: Vec<usize>,
    shuffle_rng: ChaCha8Rng,
    /// Optimizer steps taken.
    step: usize,
}

impl<'a> Run<'a> {
    /// The split, normalisation, first rows and seeded initial weights of
    /// `cfg` on `data` (checked by [`check_config`]).
    pub(crate) fn new(
        robot: &'a Robot,
        data: &Dataset,
        cfg: &'a TrainConfig,
        threads: usize,
        pool: &rayon::ThreadPool,
    ) -> Result<Run<'a>, TrainError> {
        let mut prep = prepare(robot, data, cfg)?;
        let (inputs, dof) = (prep.inputs, prep.dof);
        let fresh_rows = match cfg.rows {
            TrainRows::Dataset => None,
            TrainRows::Fresh => Some(cfg.fresh_rows.unwrap_or(prep.train_x.len() / inputs)),
        };
        if let Some(rows) = fresh_rows {
            pool.install(|| prep.draw_fresh(robot, rows, &cfg.fresh_eps, cfg.seed, 0))?;
        }
        let mut sizes = vec![inputs];
        sizes.extend(&cfg.hidden);
        sizes.push(dof);
        let init = match cfg.protocol {
            Protocol::Seed => Init::Glorot,
            Protocol::Nik => Init::PyTorch,
        };
        let n_train = prep.train_x.len() / inputs;
        // Buffers for the largest batch there is: a batch size beyond the
        // training rows means one batch of all of them.
        let engine = Engine::new(
            cfg,
            threads,
            &sizes,
            derive_seed(cfg.seed, STREAM_INIT),
            init,
            cfg.batch.min(n_train),
        )?;
        let lr = match (cfg.lr, prep.target) {
            (None, nik_infer::Target::Pose) => POSE_LR,
            _ => cfg.resolved_lr(),
        };
        let steps_per_epoch = n_train.div_ceil(cfg.batch);
        Ok(Run {
            robot,
            cfg,
            prep,
            engine,
            sizes,
            lr,
            n_train,
            fresh_rows,
            schedule: LrSchedule::new(cfg.schedule, lr, cfg.epochs, steps_per_epoch),
            order: (0..n_train).collect(),
            shuffle_rng: ChaCha8Rng::seed_from_u64(derive_seed(cfg.seed, STREAM_SHUFFLE)),
            step: 0,
        })
    }

    /// The batch steps of epoch `epoch` (1-based): its fresh rows where the
    /// config draws them ([`Run::new`] drew the first epoch's), the rows
    /// reshuffled, one optimizer step per batch. Returns the training loss
    /// (the mean over the epoch's elements) and the last batch's rate.
    pub(crate) fn epoch(
        &mut self,
        pool: &rayon::ThreadPool,
        epoch: usize,
    ) -> Result<(f64, f64), TrainError> {
        let (robot, cfg) = (self.robot, self.cfg);
        if let Some(rows) = self.fresh_rows
            && epoch > 1
        {
            let prep = &mut self.prep;
            pool.install(|| prep.draw_fresh(robot, rows, &cfg.fresh_eps, cfg.seed, epoch - 1))?;
        }
        shuffle(&mut self.order, &mut self.shuffle_rng);
        let prep = &self.prep;
        let position = (cfg.position_loss > 0.0).then(|| PositionLoss {
            robot,
            norm: &prep.norm,
            mode: cfg.output_mode,
            target: prep.target,
            weight: cfg.position_loss,
            scale: robot.summed_reach()
                * prep.norm.output_std.iter().map(|&s| s as f64).sum::<f64>()
                / prep.dof as f64,
        });
        let mut loss_total = 0.0;
        let mut batch_lr = self.lr;
        for batch in self.order.chunks(cfg.batch) {
            batch_lr = self.schedule.lr(self.step);
            self.step += 1;
            loss_total += self
                .engine
                .step(pool, prep, cfg, batch, position.as_ref(), batch_lr);
        }
        Ok((loss_total / (self.n_train * prep.dof) as f64, batch_lr))
    }

    /// Tells the schedule the epoch is over, `stall` epochs since early
    /// stopping last counted an improvement.
    pub(crate) fn end_epoch(&mut self, stall: usize) {
        self.schedule.end_epoch(stall, self.step);
    }
}

fn train_in_pool(
    robot: &Robot,
    data: &Dataset,
    cfg: &TrainConfig,
    threads: usize,
    pool: &rayon::ThreadPool,
    on_epoch: &mut (dyn FnMut(&EpochRecord) -> ControlFlow<()> + Send),
) -> Result<TrainOutcome, TrainError> {
    let started = Instant::now();
    let mut run = Run::new(robot, data, cfg, threads, pool)?;
    let mut eval_ws = Workspace::new(
        &run.engine.current(),
        EVAL_CHUNK.min(run.prep.val_rows.len()),
        MatKernel::detect(),
    );

    let mut history = Vec::new();
    let mut best: Option<(usize, f64, CpuMlp)> = None;
    let mut stopper = EarlyStopping::new(cfg.patience, cfg.min_delta);
    let mut stopped_early = false;

    for epoch in 1..=cfg.epochs {
        let t0 = Instant::now();
        let (train_loss, batch_lr) = run.epoch(pool, epoch)?;
        // The model validated and kept: the weight average where there is one.
        let current = run.engine.current();
        let eval = evaluate(&current, &mut eval_ws, &run.prep, data, cfg, false);
        let record = EpochRecord {
            epoch,
            train_loss,
            val_loss: eval.loss,
            val_mae_rad: eval.mae_rad,
            lr: batch_lr,
            seconds: t0.elapsed().as_secs_f64(),
        };
        if on_epoch(&record).is_break() {
            return Err(TrainError::Stopped { epoch });
        }
        history.push(record);
        if !(train_loss.is_finite() && eval.mae_rad.is_finite()) {
            // A run that diverged is a failed run (a learning rate too high
            // for the optimizer), never a model to hand back.
            return Err(TrainError::Diverged { epoch });
        }
        if best.as_ref().is_none_or(|(_, v, _)| eval.mae_rad < *v) {
            best = Some((epoch, eval.mae_rad, current));
        }
        let stop = stopper.update(eval.mae_rad);
        run.end_epoch(stopper.wait());
        if stop && cfg.early_stopping && epoch < cfg.epochs {
            stopped_early = true;
            break;
        }
    }

    let Run {
        prep,
        sizes,
        lr,
        n_train,
        ..
    } = run;
    let dof = prep.dof;
    let (best_epoch, best_mae, best_model) = best.expect("at least one finite epoch");
    let eval = evaluate(&best_model, &mut eval_ws, &prep, data, cfg, true);
    let joints = eval.joints.expect("joints requested");
    let (mut pos_sum, mut pos_max) = (0.0f64, 0.0f64);
    let (mut turn_sum, mut turn_max) = (0.0f64, 0.0f64);
    for (k, &row) in prep.val_rows.iter().enumerate() {
        let r = data.row(row);
        let q = &joints[k * dof..(k + 1) * dof];
        let reached = robot
            .fk_pose(q)
            .map_err(|e| TrainError::Kinematics(e.to_string()))?;
        let err = nik_kinematics::distance(reached.translation, [r[0], r[1], r[2]]) * 1000.0;
        pos_sum += err;
        pos_max = pos_max.max(err);
        if let Some(quat) = data.quaternion(row) {
            let want = nik_kinematics::transform::quat_to_mat(quat);
            let deg =
                nik_kinematics::transform::angle_between(&want, &reached.rotation).to_degrees();
            turn_sum += deg;
            turn_max = turn_max.max(deg);
        }
    }
    let n_val = prep.val_rows.len();
    let pose = data.is_pose();
    let seconds = started.elapsed().as_secs_f64();
    let last = history.last().expect("at least one epoch");
    let training = cfg.record(lr, threads, n_train, n_val);
    let metrics = TrainingMetrics {
        best_epoch,
        best_val_loss: eval.loss,
        best_val_mae_rad: best_mae,
        epochs_run: history.len(),
        final_train_loss: last.train_loss,
        final_val_loss: last.val_loss,
        seconds,
        stopped_early,
        val_orientation_error_deg_max: pose.then_some(turn_max),
        val_orientation_error_deg_mean: pose.then_some(turn_sum / n_val as f64),
        val_position_error_mm_max: pos_max,
        val_position_error_mm_mean: pos_sum / n_val as f64,
    };
    let model = Model {
        meta: ModelMeta {
            format_version: FORMAT_VERSION,
            nik_version: env!("CARGO_PKG_VERSION").to_string(),
            robot: robot.clone(),
            urdf_sha256: None,
            target: prep.target,
            layer_sizes: sizes,
            activation: cfg.activation,
            output_mode: cfg.output_mode,
            normalisation: prep.norm.clone(),
            seed: cfg.seed,
            training: Some(training),
            metrics: Some(metrics),
            cold_start: None,
        },
        layers: best_model.to_dense(),
        cold_start_joints: None,
    };
    model.validate()?;
    Ok(TrainOutcome {
        model,
        history,
        best_epoch,
        stopped_early,
        seconds,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::config::LossKind;
    use crate::cpu::loss_gradient;
    use crate::init::initial_layers;
    use nik_data::{DatasetConfig, Sampling, generate};
    use nik_infer::{Activation, OutputMode};

    #[test]
    fn split_is_seeded_random_and_disjoint() {
        let robot = nik_kinematics::preset("sim").unwrap();
        let data = generate(
            &robot,
            &DatasetConfig {
                sampling: Sampling::Grid {
                    points_per_joint: 5,
                    samples: 4,
                },
                eps: 0.2,
                seed: 0,
            },
        )
        .unwrap();
        let cfg = TrainConfig::default();
        let a = prepare(&robot, &data, &cfg).unwrap();
        let b = prepare(&robot, &data, &cfg).unwrap();
        let c = prepare(
            &robot,
            &data,
            &TrainConfig {
                seed: 9,
                ..cfg.clone()
            },
        )
        .unwrap();
        assert_eq!(a.val_rows, b.val_rows);
        assert_ne!(a.val_rows, c.val_rows);
        assert_eq!(a.val_rows.len(), 50);
        // Not the last rows: spread over the whole table.
        assert!(a.val_rows[0] < 100 && *a.val_rows.last().unwrap() >= 400);
        assert_eq!(a.train_x.len() / 6 + a.val_rows.len(), 500);
        // Training inputs are standardised with their own statistics.
        for c in 0..6 {
            let col: Vec<f64> = a
                .train_x
                .iter()
                .skip(c)
                .step_by(6)
                .map(|&v| v as f64)
                .collect();
            let mean = col.iter().sum::<f64>() / col.len() as f64;
            let var = col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / col.len() as f64;
            assert!(
                mean.abs() < 1e-5 && (var - 1.0).abs() < 1e-4,
                "column {c}: {mean} {var}"
            );
        }
    }

    #[test]
    fn seed_protocol_trains_on_raw_radians() {
        // SPEC 3.1 `seed`: inputs standardised (Keras Normalization),
        // outputs the raw target joints, so the loss and Huber's delta of
        // 1.0 are in radians.
        let robot = nik_kinematics::preset("real").unwrap();
        let data = generate(
            &robot,
            &DatasetConfig {
                sampling: Sampling::Grid {
                    points_per_joint: 4,
                    samples: 3,
                },
                eps: 0.2,
                seed: 1,
            },
        )
        .unwrap();
        let prep = prepare(&robot, &data, &TrainConfig::seed()).unwrap();
        assert_eq!(prep.norm.output_mean, vec![0.0; 3]);
        assert_eq!(prep.norm.output_std, vec![1.0; 3]);
        let train_rows: Vec<usize> = (0..data.rows())
            .filter(|r| prep.val_rows.binary_search(r).is_err())
            .collect();
        for (k, &row) in train_rows.iter().enumerate() {
            for j in 0..3 {
                assert_eq!(prep.train_y[k * 3 + j], data.row(row)[6 + j] as f32);
            }
        }
        // Under `nik` the same rows are standardised residuals instead.
        let nik = prepare(&robot, &data, &TrainConfig::nik()).unwrap();
        assert_ne!(nik.train_y, prep.train_y);
        // Huber with delta 1 rad on errors of 0.5 rad and 2 rad:
        // 0.5 * 0.5² = 0.125 and 1 * 2 - 0.5 = 1.5 (Keras's formula), and
        // the gradients 0.5 and -1 (scaled by 1).
        let mut d = [0.0f32; 2];
        let sum = loss_gradient(LossKind::Huber, &[0.5, -2.0], &[0.0, 0.0], 1.0, &mut d);
        assert_eq!((sum, d), (1.625, [0.5, -1.0]));
    }

    /// A robot, its dataset, and the output modes and activations its
    /// validation is checked in.
    pub(crate) type ValidationCase = (Robot, Dataset, Vec<(OutputMode, Activation)>);

    /// A 3-joint position network (6 inputs) and a 6-joint pose network
    /// (9 + 6 inputs, the rotation columns from the quaternions).
    pub(crate) fn validation_cases() -> Vec<ValidationCase> {
        let real = nik_kinematics::preset("real").unwrap();
        let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/six-axis.urdf");
        let six = Robot::from_urdf_file(std::path::Path::new(urdf), None, None).unwrap();
        let grid = DatasetConfig {
            sampling: Sampling::Grid {
                points_per_joint: 6,
                samples: 2,
            },
            eps: 0.2,
            seed: 3,
        };
        let random = DatasetConfig {
            sampling: Sampling::Random {
                targets: 300,
                samples: 1,
            },
            ..grid
        };
        let both = [
            (OutputMode::Residual, Activation::Swish),
            (OutputMode::Absolute, Activation::Tanh),
        ];
        let mut pose_runs = both.to_vec();
        pose_runs.push((OutputMode::Scaled, Activation::Swish));
        vec![
            (real.clone(), generate(&real, &grid).unwrap(), both.to_vec()),
            (
                six.clone(),
                nik_data::generate_pose(&six, &random).unwrap(),
                pose_runs,
            ),
        ]
    }

    /// The config and layer widths of one validation case.
    pub(crate) fn validation_config(
        data: &Dataset,
        dof: usize,
        mode: OutputMode,
        act: Activation,
    ) -> (TrainConfig, Vec<usize>) {
        let target = crate::rows::target_of(data);
        let cfg = TrainConfig {
            output_mode: mode,
            activation: act,
            ..TrainConfig::default()
        };
        (cfg, vec![target.width(mode) + dof, 128, 128, 64, dof])
    }

    #[test]
    fn validation_forward_matches_the_model_file_and_inference_engine() {
        // The CPU engine's validation -> Model -> f64 reference, through the
        // training code's own normalisation and de-normalisation, for every
        // output mode (against burn's forward: `crate::gpu`'s tests).
        for (robot, data, runs) in validation_cases() {
            let dof = robot.dof();
            let target = crate::rows::target_of(&data);
            for (mode, act) in runs {
                let (cfg, sizes) = validation_config(&data, dof, mode, act);
                let prep = prepare(&robot, &data, &cfg).unwrap();
                assert_eq!((prep.target, prep.inputs), (target, sizes[0]));
                let layers = initial_layers(&sizes, 5, Init::PyTorch);
                let cpu = CpuMlp::from_dense(&layers);
                let mut ws = Workspace::new(&cpu, 16, MatKernel::detect());
                let eval = evaluate(&cpu, &mut ws, &prep, &data, &cfg, true);
                let joints = eval.joints.unwrap();
                let model = Model {
                    meta: ModelMeta {
                        format_version: FORMAT_VERSION,
                        nik_version: "test".into(),
                        robot: robot.clone(),
                        urdf_sha256: None,
                        target,
                        layer_sizes: sizes.clone(),
                        activation: act,
                        output_mode: mode,
                        normalisation: prep.norm.clone(),
                        seed: 5,
                        training: None,
                        metrics: None,
                        cold_start: None,
                    },
                    layers,
                    cold_start_joints: None,
                };
                // Through the file: save, load, then the f64 reference.
                let dir = tempfile::tempdir().unwrap();
                let path = dir.path().join("m.nikm");
                model.save(&path).unwrap();
                let model = Model::load(&path).unwrap();
                assert_eq!(model.target(), target);
                let inputs_f64: Vec<Vec<f64>> = prep
                    .val_rows
                    .iter()
                    .map(|&row| crate::rows::network_input(&robot, &data, mode, row).unwrap())
                    .collect();
                let mut worst = 0.0f64;
                for (k, input) in inputs_f64.iter().enumerate() {
                    let reference = model.forward_reference(input);
                    for j in 0..dof {
                        worst = worst.max((reference[j] - joints[k * dof + j]).abs());
                    }
                }
                assert!(
                    worst <= 1e-5,
                    "{target} {mode}: validation and reference differ by {worst}"
                );
                // And the inference engine that evaluation, the CLI and ROS use.
                let net = nik_infer::Network::new(&model);
                let inputs: Vec<f32> = inputs_f64.iter().flatten().map(|&v| v as f32).collect();
                let mut out = vec![0f32; prep.val_rows.len() * dof];
                net.forward_batch(&inputs, &mut out);
                let engine_worst = out
                    .iter()
                    .zip(&joints)
                    .map(|(&e, &b)| (e as f64 - b).abs())
                    .fold(0.0, f64::max);
                assert!(
                    engine_worst <= 1e-5,
                    "{target} {mode}: validation and the inference engine differ by {engine_worst}"
                );
            }
        }
    }
}
