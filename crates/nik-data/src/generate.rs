//! SPEC 2 dataset generation, generalised to any number of joints.

use nik_kinematics::Robot;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::{DataError, Dataset};

/// Most rows [`generate`] will produce (a larger table would not fit memory
/// on any machine nik targets, nor train in reasonable time).
pub const MAX_ROWS: u64 = 2_000_000_000;

/// Largest perturbation width `eps`, rad: a full turn. Input joints then
/// lie within π of their targets.
pub const MAX_EPS: f64 = std::f64::consts::TAU;

/// Target joint vectors handled per rayon task: big enough to amortise task
/// overhead, small enough to balance over many cores.
const CHUNK_TARGETS: usize = 512;

/// How the target joint vectors `theta_target` are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sampling {
    /// SPEC 2: every point of a full grid over the joint limits.
    ///
    /// Each joint takes `points_per_joint` evenly spaced values over
    /// `[min, max]`, both ends included (computed like `numpy.linspace`:
    /// `min + k * (max - min) / (m - 1)`, the last value exactly `max`); a
    /// joint with `min == max` takes the same value `m` times. Grid points are
    /// visited in row-major "ij" order (joint 1 varies slowest), and each grid
    /// point contributes `samples` consecutive rows, so there are
    /// `points_per_joint^dof * samples` rows (30³ · 5 = 135,000 for the
    /// defaults). The grid grows exponentially with the number of joints:
    /// use [`Sampling::Random`] for long chains.
    Grid {
        points_per_joint: usize,
        samples: usize,
    },
    /// `targets` joint vectors drawn uniformly inside the joint limits (each
    /// joint independently), each contributing `samples` consecutive
    /// perturbed rows, so there are `targets * samples` rows. Target `k` and
    /// its perturbations come from the random stream of index `k` only.
    Random { targets: usize, samples: usize },
}

/// SPEC 2's grid values per joint.
pub const SPEC_GRID: usize = 30;
/// SPEC 2's perturbed rows per grid point.
pub const SPEC_SAMPLES: usize = 5;
/// SPEC 2's perturbation width, rad.
pub const SPEC_EPS: f64 = 0.2;

impl Default for Sampling {
    fn default() -> Self {
        Sampling::Grid {
            points_per_joint: SPEC_GRID,
            samples: SPEC_SAMPLES,
        }
    }
}

/// Everything that decides a dataset besides the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DatasetConfig {
    pub sampling: Sampling,
    /// Width of the input-joint perturbation, rad: every joint of
    /// `theta_input` is `theta_target + eps * (U(0,1) - 0.5)`, so it differs
    /// from the target by at most `eps / 2` (plus the rounding of that sum).
    /// Any finite value in `[0, MAX_EPS]`; larger values train a solver that tolerates
    /// a worse starting guess. SPEC default 0.2.
    pub eps: f64,
    /// Makes the dataset reproducible bit for bit, whatever the thread count.
    pub seed: u64,
}

impl Default for DatasetConfig {
    /// SPEC 2: a 30-point grid per joint, 5 samples per grid point, eps 0.2, seed 0.
    fn default() -> Self {
        DatasetConfig {
            sampling: Sampling::default(),
            eps: SPEC_EPS,
            seed: 0,
        }
    }
}

/// A portable `U[0, 1)` draw: the top 53 bits of one 64-bit word.
#[inline]
fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// `m` values over `[min, max]` the way `numpy.linspace` computes them.
fn linspace(min: f64, max: f64, m: usize) -> Vec<f64> {
    let step = (max - min) / (m - 1) as f64;
    let mut v: Vec<f64> = (0..m)
        .map(|k| (min + k as f64 * step).clamp(min, max))
        .collect();
    v[m - 1] = max;
    v
}

fn config_error(field: &'static str, value: impl ToString, message: &str) -> DataError {
    DataError::Config {
        field,
        value: value.to_string(),
        message: message.to_string(),
    }
}

/// Memory the OS says is available, bytes; `None` where it cannot tell.
fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// Number of targets and rows; refuses sizes that overflow, exceed
/// [`MAX_ROWS`] or cannot fit in memory.
fn plan(cfg: &DatasetConfig, width: usize) -> Result<(usize, usize, usize), DataError> {
    let dof = (width - 3) / 2;
    if !cfg.eps.is_finite() || cfg.eps < 0.0 || cfg.eps > MAX_EPS {
        return Err(config_error(
            "eps",
            format!("{:?}", cfg.eps),
            "the perturbation width must be a finite number >= 0 and at most 2π (6.2832) rad \
             (a wider one wraps around the joint circle and only adds noise)",
        ));
    }
    let (targets, samples, describe, advice) = match cfg.sampling {
        Sampling::Grid {
            points_per_joint: m,
            samples,
        } => {
            if m < 2 {
                return Err(config_error(
                    "points_per_joint",
                    m,
                    "a grid needs at least 2 points per joint (both limits)",
                ));
            }
            let targets = u32::try_from(dof)
                .ok()
                .and_then(|n| (m as u128).checked_pow(n));
            (
                targets,
                samples,
                format!("{m}^{dof} grid points x {samples} samples"),
                "a full grid grows exponentially with the number of joints; \
                 use Random sampling (a number of random targets) instead",
            )
        }
        Sampling::Random { targets, samples } => {
            if targets == 0 {
                return Err(config_error("targets", 0, "must be at least 1"));
            }
            (
                Some(targets as u128),
                samples,
                format!("{targets} targets x {samples} samples"),
                "reduce the number of targets or samples",
            )
        }
    };
    if samples == 0 {
        return Err(config_error("samples", 0, "must be at least 1"));
    }
    let rows = targets.and_then(|t| t.checked_mul(samples as u128));
    let too_large = |rows: String, why: String| DataError::TooLarge {
        rows,
        message: format!("{why}; {advice}"),
    };
    let Some(rows) = rows else {
        return Err(too_large(
            describe,
            "the row count overflows 128 bits".into(),
        ));
    };
    if rows > MAX_ROWS as u128 {
        return Err(too_large(
            format!("{describe} = {rows}"),
            format!("nik generates at most {MAX_ROWS} rows"),
        ));
    }
    let bytes = rows * width as u128 * 8;
    if let Some(avail) = available_memory()
        && bytes > avail as u128
    {
        return Err(too_large(
            format!("{describe} = {rows}"),
            format!(
                "it needs {:.1} GiB and only {:.1} GiB of memory is available",
                bytes as f64 / (1u64 << 30) as f64,
                avail as f64 / (1u64 << 30) as f64
            ),
        ));
    }
    // Both fit in usize: rows <= MAX_ROWS and bytes fit in memory.
    Ok((targets.unwrap() as usize, samples, rows as usize))
}

/// Generates the SPEC 2 dataset for `robot`.
///
/// For every target joint vector `theta_target` (see [`Sampling`]):
/// `p = FK(theta_target)`, then `samples` rows
/// `(p, theta_input, theta_target)` with
/// `theta_input = theta_target + eps * (U(0,1) - 0.5)` per joint, not
/// clamped to the limits.
///
/// Reproducibility: target `k` (grid index or random target index) draws
/// from its own `ChaCha8Rng::seed_from_u64(seed)` stream `k`
/// (`set_stream(k)`), in the order: (Random only) one draw per joint for the
/// target, then for each sample one draw per joint; a draw is
/// `(next_u64() >> 11) * 2^-53`. So the result depends on the seed only, bit
/// for bit, however many threads rayon uses.
pub fn generate(robot: &Robot, cfg: &DatasetConfig) -> Result<Dataset, DataError> {
    generate_rows(robot, cfg, false)
}

/// [`generate`] with full-pose targets: each row's target is the tool pose
/// `FK(theta_target)`, its orientation as a unit quaternion with `qw >= 0`
/// (columns [`crate::pose_column_names`]). The joints, and the random draws
/// that make them, are those [`generate`] makes for the same settings.
pub fn generate_pose(robot: &Robot, cfg: &DatasetConfig) -> Result<Dataset, DataError> {
    generate_rows(robot, cfg, true)
}

fn generate_rows(robot: &Robot, cfg: &DatasetConfig, pose: bool) -> Result<Dataset, DataError> {
    let dof = robot.dof();
    let t = if pose { 7 } else { 3 };
    let width = t + 2 * dof;
    let (targets, samples, rows) = plan(cfg, 3 + 2 * dof)?;
    let mut values = Vec::new();
    values
        .try_reserve_exact(rows * width)
        .map_err(|e| DataError::TooLarge {
            rows: rows.to_string(),
            message: format!("cannot allocate the table: {e}"),
        })?;
    values.resize(rows * width, 0.0);

    let limits: Vec<(f64, f64)> = robot.limits().collect();
    let grids: Vec<Vec<f64>> = match cfg.sampling {
        Sampling::Grid {
            points_per_joint, ..
        } => limits
            .iter()
            .map(|&(lo, hi)| linspace(lo, hi, points_per_joint))
            .collect(),
        Sampling::Random { .. } => Vec::new(),
    };
    let base = ChaCha8Rng::seed_from_u64(cfg.seed);
    let eps = cfg.eps;
    let per_target = samples * width;
    debug_assert_eq!(values.len(), targets * per_target);

    values
        .par_chunks_mut(CHUNK_TARGETS * per_target)
        .enumerate()
        .try_for_each(|(c, chunk)| -> Result<(), DataError> {
            let mut target = vec![0.0; dof];
            for (i, block) in chunk.chunks_exact_mut(per_target).enumerate() {
                let k = c * CHUNK_TARGETS + i;
                let mut rng = base.clone();
                rng.set_stream(k as u64);
                if grids.is_empty() {
                    for (t, &(lo, hi)) in target.iter_mut().zip(&limits) {
                        *t = (lo + (hi - lo) * unit(&mut rng)).clamp(lo, hi);
                    }
                } else {
                    // Row-major "ij" order: the last joint varies fastest.
                    let mut rem = k;
                    for (t, grid) in target.iter_mut().zip(&grids).rev() {
                        *t = grid[rem % grid.len()];
                        rem /= grid.len();
                    }
                }
                let mut head = [0.0; 7];
                if pose {
                    let tool = robot.fk_pose(&target)?;
                    head[..3].copy_from_slice(&tool.translation);
                    head[3..].copy_from_slice(&tool.quaternion());
                } else {
                    head[..3].copy_from_slice(&robot.fk(&target)?);
                }
                for row in block.chunks_exact_mut(width) {
                    row[..t].copy_from_slice(&head[..t]);
                    for (q_in, &q) in row[t..t + dof].iter_mut().zip(&target) {
                        *q_in = q + eps * (unit(&mut rng) - 0.5);
                    }
                    row[t + dof..].copy_from_slice(&target);
                }
            }
            Ok(())
        })?;
    Dataset::with_target(dof, pose, values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linspace_matches_numpy_endpoints_and_spacing() {
        let v = linspace(-1.0, 2.0, 4);
        assert_eq!(v, vec![-1.0, 0.0, 1.0, 2.0]);
        let v = linspace(0.5, 0.5, 3);
        assert_eq!(v, vec![0.5; 3]);
        // An endpoint that the step formula would miss by rounding is exact.
        let (lo, hi) = (-0.1, 0.3);
        let v = linspace(lo, hi, 7);
        assert_eq!((v[0], v[6]), (lo, hi));
        assert!(v.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn unit_draws_are_in_half_open_interval() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let draws: Vec<f64> = (0..10_000).map(|_| unit(&mut rng)).collect();
        assert!(draws.iter().all(|&u| (0.0..1.0).contains(&u)));
        let mean = draws.iter().sum::<f64>() / draws.len() as f64;
        // Standard error of the mean is 0.0029; 0.015 is five of them.
        assert!((mean - 0.5).abs() < 0.015, "mean {mean}");
    }
}
