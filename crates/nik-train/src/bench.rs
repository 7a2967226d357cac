//! The epochs of `benches/train.rs` (not API): [`train`](crate::train)'s
//! own setup and epoch loop ([`Run`]: fresh rows where the config draws
//! them, the shuffle, the engine's batch steps) on its own thread pool,
//! without the validation pass or the model's export.

use nik_data::Dataset;
use nik_kinematics::Robot;

use crate::config::TrainConfig;
use crate::error::TrainError;
use crate::train::{Run, check_config, resolve_threads, training_pool};

/// A run of `cfg` ready for epoch after epoch.
pub struct Epochs<'a> {
    pool: rayon::ThreadPool,
    run: Run<'a>,
    epoch: usize,
}

impl<'a> Epochs<'a> {
    /// Checks `cfg` as [`train`](crate::train) does and sets the run up.
    pub fn new(
        robot: &'a Robot,
        data: &Dataset,
        cfg: &'a TrainConfig,
    ) -> Result<Epochs<'a>, TrainError> {
        check_config(robot, data, cfg)?;
        let threads = resolve_threads(cfg.threads);
        let pool = training_pool(threads)?;
        let run = pool.install(|| Run::new(robot, data, cfg, threads, &pool))?;
        Ok(Epochs {
            pool,
            run,
            epoch: 0,
        })
    }

    /// The next epoch's batch steps, on the pool as in `train`; its mean
    /// training loss. The schedule is `cfg`'s, over `cfg.epochs` epochs:
    /// past them it runs beyond its end, so a benchmark asks for more
    /// epochs than it times.
    pub fn run(&mut self) -> Result<f64, TrainError> {
        self.epoch += 1;
        let (pool, run, epoch) = (&self.pool, &mut self.run, self.epoch);
        let (loss, _) = pool.install(|| run.epoch(pool, epoch))?;
        run.end_epoch(0);
        Ok(loss)
    }
}
