//! A deterministic stand-in for training, for tests, CI and demos: its
//! metrics are a fixed function of the configuration, path and seed, so a
//! search gives the same table (timings aside) however it is split up.

use std::time::{Duration, Instant};

use crate::run::Runner;
use crate::spec::RunSpec;
use crate::table::{PathMetrics, RunOutcome};

/// See the module. Each path has a different best configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct FakeRunner {
    pub paths: Vec<String>,
    /// Time each run takes (a sleep), to make kills and concurrency real.
    pub sleep: Duration,
    /// Keys of runs that fail (with a message holding a comma, a quote and
    /// a newline, to exercise the failures table).
    pub fail_keys: Vec<String>,
}

impl Default for FakeRunner {
    fn default() -> Self {
        FakeRunner {
            paths: vec!["circle".into(), "ellipse".into(), "star".into()],
            sleep: Duration::ZERO,
            fail_keys: Vec::new(),
        }
    }
}

/// FNV-1a over the parts, then a SplitMix64 finaliser: a stable hash
/// (std's hasher may change between Rust releases).
fn hash(parts: &[&str], seed: u64) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in p.bytes().chain([0xff]) {
            h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    crate::spec::run_seed(h ^ seed, 0)
}

/// A uniform value in [0, 1) from a hash.
fn unit(h: u64) -> f64 {
    (h >> 11) as f64 / (1u64 << 53) as f64
}

impl FakeRunner {
    /// The outcome of `run` with `train_seconds` = 0 (what [`Runner::run`]
    /// returns apart from the measured time): the oracle for tests.
    pub fn outcome(&self, run: &RunSpec) -> RunOutcome {
        let cfg = [
            run.optimizer.as_str(),
            run.activation.as_str(),
            run.loss.as_str(),
        ];
        let paths = self
            .paths
            .iter()
            .map(|p| {
                let quality = unit(hash(&[cfg[0], cfg[1], cfg[2], p], 0));
                let noise = unit(hash(&[cfg[0], cfg[1], cfg[2], p], run.seed)) - 0.5;
                // ISE over five decades by configuration, a factor ~2 by seed.
                let ise = 10f64.powf(-9.0 + 5.0 * quality + 0.3 * noise);
                let rmse_mm = ise.sqrt() * 1e3;
                PathMetrics {
                    ise,
                    rmse_mm,
                    mean_mm: 0.8 * rmse_mm,
                    max_mm: 2.5 * rmse_mm,
                    success_1mm: (1.0 - 0.4 * rmse_mm).clamp(0.0, 1.0),
                    max_step_rad: 0.01 + 0.05 * quality,
                }
            })
            .collect();
        let h = hash(&cfg, run.seed);
        RunOutcome {
            epochs: 20 + (h % 151) as usize,
            train_seconds: 0.0,
            final_train_loss: unit(h) * 1e-3,
            final_val_loss: unit(h.rotate_left(17)) * 1e-3,
            val_mae_rad: unit(h.rotate_left(33)) * 1e-2,
            paths,
        }
    }
}

impl Runner for FakeRunner {
    fn path_names(&self) -> Vec<String> {
        self.paths.clone()
    }

    fn run(&self, run: &RunSpec) -> Result<RunOutcome, String> {
        let start = Instant::now();
        if !self.sleep.is_zero() {
            std::thread::sleep(self.sleep);
        }
        if self.fail_keys.contains(&run.key()) {
            return Err(format!(
                "fake failure of {}, as asked: \"diverged\",\nloss = NaN",
                run.key()
            ));
        }
        let mut o = self.outcome(run);
        o.train_seconds = start.elapsed().as_secs_f64();
        Ok(o)
    }
}
