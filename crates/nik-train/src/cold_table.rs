//! Learning a cold-start table (nik-infer's [`ColdTable`], which the
//! learned cold start answers with): random joint vectors first, then,
//! round after round, the joints of the probe poses the table could not
//! yet solve (each such probe's own joints are a solution of it, so the
//! table grows exactly where it was weak). A table is judged as the
//! benchmarks judge the cold start: [`GlobalConfig`]'s default tolerances
//! (1e-5 m, 1e-4 rad).

use nik_infer::{COLD_CANDIDATES, ColdStart, ColdStartMeta, ColdTable, Model};
use nik_kinematics::{GlobalConfig, IkError, MAX_JOINTS, Robot};
use nik_rng::SplitMix64;
use rayon::prelude::*;

use crate::TrainError;

/// Rows of a cold-start table unless told: 65,536 (1.8 MB for 7 joints).
pub const DEFAULT_COLD_START_ROWS: usize = 65_536;
/// Largest table accepted: 4M rows, 112 MB for 7 joints.
pub const MAX_COLD_START_ROWS: usize = 1 << 22;

/// How [`grow_table`] learns a table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableConfig {
    /// Rows of the finished table.
    pub rows: usize,
    /// Share of `rows` drawn at random before the growth rounds.
    pub initial_share: f64,
    /// Probe poses per growth round.
    pub probes_per_round: usize,
    /// Held-out poses the finished table is measured on.
    pub held_out: usize,
    pub seed: u64,
}

impl Default for TableConfig {
    fn default() -> Self {
        TableConfig {
            rows: DEFAULT_COLD_START_ROWS,
            initial_share: 0.5,
            probes_per_round: 16_384,
            held_out: 2_000,
            seed: 0,
        }
    }
}

impl TableConfig {
    /// The table `nik train --cold-start` grows: `rows` rows from `seed`,
    /// a quarter of the rows probed per round (at least one).
    pub fn for_rows(rows: usize, seed: u64) -> TableConfig {
        TableConfig {
            rows,
            probes_per_round: (rows / 4).max(1),
            seed,
            ..TableConfig::default()
        }
    }
}

/// A grown table: its joints (row-major) and the share of held-out poses
/// its candidates solved without the fallback.
#[derive(Debug, Clone)]
pub struct GrownTable {
    pub joints: Vec<f64>,
    pub held_out_success: f64,
}

/// Uniform joints inside the limits from stream `k` of `seed`.
fn random_joints(robot: &Robot, seed: u64, k: u64, out: &mut [f64]) {
    let mut rng = SplitMix64::new(nik_rng::derive_seed(seed, k));
    for (i, q) in out.iter_mut().enumerate() {
        let (lo, hi) = robot.limit(i);
        *q = lo + (hi - lo) * rng.unit();
    }
}

/// Stream tags of the table's random draws.
const STREAM_INITIAL: u64 = 1 << 40;
const STREAM_PROBE: u64 = 2 << 40;
const STREAM_HELD_OUT: u64 = 3 << 40;

/// Whether the table's candidates (no fallback) solve pose `k` of a stream,
/// with the probe's own joints in `q`.
fn table_solves(cold: &mut ColdStart, robot: &Robot, q: &[f64], current: &[f64]) -> bool {
    let Ok(target) = robot.fk_pose(q) else {
        return true;
    };
    let mut out = [0.0; MAX_JOINTS];
    let n = robot.dof();
    cold.table_stage(&target, current, false, &mut out[..n])
        .is_some()
}

/// Learns a cold-start table for `robot` (see the module doc): the same
/// config and seed give the same table, whatever the thread count.
/// `on_round(rows, failures)` reports each growth round.
pub fn grow_table(
    robot: &Robot,
    cfg: &TableConfig,
    on_round: &mut dyn FnMut(usize, usize),
) -> Result<GrownTable, IkError> {
    let n = robot.dof();
    if cfg.rows == 0 || n == 0 {
        return Err(IkError::Config {
            solver: "cold".into(),
            field: "rows",
            value: cfg.rows as f64,
            message: "a cold-start table needs at least one row".into(),
        });
    }
    let initial = ((cfg.rows as f64 * cfg.initial_share).round() as usize).clamp(1, cfg.rows);
    let mut joints = vec![0.0; initial * n];
    for (k, q) in joints.chunks_exact_mut(n).enumerate() {
        random_joints(robot, cfg.seed ^ STREAM_INITIAL, k as u64, q);
    }
    let home = robot.home().to_vec();
    let mut round = 0u64;
    while joints.len() / n < cfg.rows && cfg.probes_per_round > 0 {
        let cold = cold_over(robot, &joints)?;
        let first = round * cfg.probes_per_round as u64;
        let failures: Vec<Vec<f64>> = (0..cfg.probes_per_round as u64)
            .into_par_iter()
            .map_init(
                || cold.clone(),
                |cold, k| {
                    let mut q = vec![0.0; n];
                    random_joints(robot, cfg.seed ^ STREAM_PROBE, first + k, &mut q);
                    (!table_solves(cold, robot, &q, &home)).then_some(q)
                },
            )
            .flatten()
            .collect();
        on_round(joints.len() / n, failures.len());
        round += 1;
        if failures.is_empty() {
            break;
        }
        let room = cfg.rows - joints.len() / n;
        for q in failures.into_iter().take(room) {
            joints.extend_from_slice(&q);
        }
    }
    // Grown to size without failures left: fill with random rows.
    let mut k = initial as u64;
    while joints.len() / n < cfg.rows {
        let mut q = vec![0.0; n];
        random_joints(robot, cfg.seed ^ STREAM_INITIAL, k, &mut q);
        joints.extend_from_slice(&q);
        k += 1;
    }
    let cold = cold_over(robot, &joints)?;
    let solved = (0..cfg.held_out as u64)
        .into_par_iter()
        .map_init(
            || cold.clone(),
            |cold, k| {
                let mut q = vec![0.0; n];
                random_joints(robot, cfg.seed ^ STREAM_HELD_OUT, k, &mut q);
                usize::from(table_solves(cold, robot, &q, &home))
            },
        )
        .sum::<usize>();
    Ok(GrownTable {
        joints,
        held_out_success: if cfg.held_out == 0 {
            1.0
        } else {
            solved as f64 / cfg.held_out as f64
        },
    })
}

/// The cold start `cold` runs over the rows `joints` (what a grown table
/// is judged by).
fn cold_over(robot: &Robot, joints: &[f64]) -> Result<ColdStart, IkError> {
    ColdStart::new(
        robot,
        ColdTable::new(robot, joints)?,
        COLD_CANDIDATES,
        GlobalConfig::default(),
    )
}

/// Learns a cold-start table for `robot` by `cfg` ([`grow_table`]) and
/// stores it in `model`, with what it was learned from and how it did
/// (`ColdStartMeta`); the held-out success is returned too.
///
/// # Errors
/// Rows outside 1..=[`MAX_COLD_START_ROWS`], or a model the table does not
/// fit.
pub fn add_cold_start(
    model: &mut Model,
    robot: &Robot,
    cfg: &TableConfig,
    on_round: &mut dyn FnMut(usize, usize),
) -> Result<f64, TrainError> {
    if !(1..=MAX_COLD_START_ROWS).contains(&cfg.rows) {
        return Err(TrainError::Config {
            field: "cold_start_rows",
            value: cfg.rows.to_string(),
            reason: format!("must be 1 to {MAX_COLD_START_ROWS}"),
        });
    }
    let grown =
        grow_table(robot, cfg, on_round).map_err(|e| TrainError::Kinematics(e.to_string()))?;
    model.meta.cold_start = Some(ColdStartMeta {
        rows: cfg.rows,
        seed: cfg.seed,
        held_out_success: grown.held_out_success,
    });
    model.cold_start_joints = Some(grown.joints.iter().map(|&v| v as f32).collect());
    model.validate()?;
    Ok(grown.held_out_success)
}
