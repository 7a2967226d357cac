//! Batches of IK targets (`nik ik --targets`): a CSV file of targets read
//! and checked before anything is solved, every target solved once from
//! its own start, each answer timed, and the answers written as CSV.
//!
//! The targets file has a header and one target per line: `x,y,z` (m),
//! then optionally `qx,qy,qz,qw` (a full-pose target; the quaternion is
//! normalised), then optionally `q1_in … qn_in` (the current joints, rad or
//! m; n is the arm's joint count). Without them every target starts from
//! the `home` joints given to [`solve_batch`].
//!
//! A batch is a measurement: a target that a solver misses is still an
//! answer (its best joints, `converged = false`), and [`BatchSummary`]
//! counts how many were solved.
//!
//! Its unit tests (the reader's refusals, one case each) are in
//! `batch/tests.rs`.

use std::path::Path;
use std::time::Instant;

use nik_kinematics::transform::{angle_between, normalize_quaternion};
use nik_kinematics::{Kinematics, LIMIT_SLACK_RAD, MAX_POSITION_M, Pose, Solver, Vec3, distance};

use crate::error::EvalError;

/// One target of a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// Tool position, m.
    pub position: Vec3,
    /// Tool orientation `[qx, qy, qz, qw]`, normalised; `None` for a
    /// position target.
    pub orientation: Option<[f64; 4]>,
    /// Current joints (inside the limits, clamped within
    /// [`LIMIT_SLACK_RAD`]); `None`: start from the batch's home joints.
    pub current: Option<Vec<f64>>,
    /// The line of the targets file it was read from (1-based; the header
    /// is line 1), 0 for targets made otherwise.
    pub line: u64,
}

impl Target {
    /// A position target starting from the batch's home joints.
    pub fn position(position: Vec3) -> Target {
        Target {
            position,
            orientation: None,
            current: None,
            line: 0,
        }
    }
}

/// The answer to one target.
#[derive(Debug, Clone, PartialEq)]
pub struct Answer {
    /// The solver's joints (its best ones when it did not converge);
    /// `None` when it gave none (an error, in `error`).
    pub joints: Option<Vec<f64>>,
    /// Distance from the target position to the answer's, m.
    pub residual_m: Option<f64>,
    /// Rotation angle between the target orientation and the answer's,
    /// rad; `None` for position targets.
    pub residual_rad: Option<f64>,
    /// Whether the answer meets the batch's tolerance(s), by FK.
    pub converged: bool,
    /// Wall time of the solve call, µs.
    pub us: f64,
    /// Why the solver gave no joints.
    pub error: Option<String>,
    /// The stage of a staged solver that answered ([`Solver::stage`]).
    pub stage: Option<&'static str>,
}

/// The numbers of a batch.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BatchSummary {
    /// Targets.
    pub n: usize,
    /// Targets whose answer converged.
    pub solved: usize,
    /// `solved / n` (0 for an empty batch).
    pub success_rate: f64,
    /// Median solve time, µs (the mean of the two middle times for an even
    /// count).
    pub median_us: f64,
    /// 99th percentile of the solve times, µs (nearest rank: the
    /// ⌈0.99 n⌉-th smallest).
    pub p99_us: f64,
}

impl BatchSummary {
    /// The summary of `answers` (all zero for none).
    pub fn of(answers: &[Answer]) -> BatchSummary {
        let n = answers.len();
        let solved = answers.iter().filter(|a| a.converged).count();
        let times: Vec<f64> = answers.iter().map(|a| a.us).collect();
        BatchSummary {
            n,
            solved,
            success_rate: if n == 0 {
                0.0
            } else {
                solved as f64 / n as f64
            },
            median_us: median(&times),
            p99_us: percentile(&times, 0.99),
        }
    }
}

fn sorted(values: &[f64]) -> Vec<f64> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    v
}

/// The median of `values` (the mean of the middle two for an even count;
/// 0 for none).
pub fn median(values: &[f64]) -> f64 {
    let v = sorted(values);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The nearest-rank percentile `p` (in (0, 1]) of `values`: the
/// ⌈p n⌉-th smallest (0 for none).
pub fn percentile(values: &[f64], p: f64) -> f64 {
    let v = sorted(values);
    if v.is_empty() {
        return 0.0;
    }
    let rank = (p * v.len() as f64).ceil() as usize;
    v[rank.clamp(1, v.len()) - 1]
}

const POSITION: [&str; 3] = ["x", "y", "z"];
const QUATERNION: [&str; 4] = ["qx", "qy", "qz", "qw"];

/// The name of current-joint column `k` (1-based).
fn current_name(k: usize) -> String {
    format!("q{k}_in")
}

/// Reads and checks a targets file for `arm` (see the module docs). Every
/// problem is refused with the file, the line and, where it lies in one,
/// the column: an unknown or missing header column, a wrong number of
/// `q*_in` columns, a missing value, a non-number, NaN or infinity, a
/// coordinate beyond [`MAX_POSITION_M`], a zero quaternion, current joints
/// outside the limits; a file without targets too.
pub fn read_targets(file: &Path, arm: &dyn Kinematics) -> Result<Vec<Target>, EvalError> {
    let bad = |line: u64, column: Option<(usize, &str)>, message: String| EvalError::TargetsCsv {
        path: file.to_path_buf(),
        line,
        column: column.map(|(c, _)| c),
        name: column.map(|(_, n)| n.to_string()).filter(|n| !n.is_empty()),
        message,
    };
    let mut reader = crate::path::open_csv(file, "read targets file")?;
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| bad(1, None, e.to_string()))?
        .iter()
        .map(|s| s.trim().to_string())
        .collect();
    let dof = arm.dof();
    let expected = format!(
        "expected `x,y,z`, then optionally `qx,qy,qz,qw`, then optionally `q1_in` … `q{dof}_in` \
         (one per joint)"
    );
    if header.is_empty() || header.iter().all(String::is_empty) {
        return Err(bad(1, None, format!("the file is empty; {expected}")));
    }
    // The header: x,y,z [qx,qy,qz,qw] [q1_in … qn_in].
    let mut names: Vec<String> = Vec::new();
    for (k, name) in POSITION.iter().enumerate() {
        match header.get(k) {
            Some(h) if h == name => names.push(h.clone()),
            Some(h) => {
                return Err(bad(
                    1,
                    Some((k + 1, h)),
                    format!("header column `{h}`: {expected}"),
                ));
            }
            None => {
                return Err(bad(
                    1,
                    Some((k + 1, name)),
                    format!("header column `{name}` is missing: {expected}"),
                ));
            }
        }
    }
    let pose = header.get(3).is_some_and(|h| h == "qx");
    if pose {
        for (k, name) in QUATERNION.iter().enumerate() {
            let col = 3 + k;
            match header.get(col) {
                Some(h) if h == name => names.push(h.clone()),
                Some(h) => {
                    return Err(bad(
                        1,
                        Some((col + 1, h)),
                        format!("header column `{h}`: after `qx` expected `{name}` ({expected})"),
                    ));
                }
                None => {
                    return Err(bad(
                        1,
                        Some((col + 1, name)),
                        format!("header column `{name}` is missing ({expected})"),
                    ));
                }
            }
        }
    }
    let first_joint = names.len();
    let joint_columns = header.len() - first_joint;
    for (j, h) in header[first_joint..].iter().enumerate() {
        let want = current_name(j + 1);
        if *h == want && j < dof {
            names.push(want);
            continue;
        }
        let why = if j >= dof && (h.starts_with('q') && h.ends_with("_in")) {
            format!(
                "header column `{h}`: the arm has {dof} joints, so {dof} current-joint columns \
                 `q1_in` … `q{dof}_in`; the file has {joint_columns}"
            )
        } else {
            format!("header column `{h}`: expected `{want}` here ({expected})")
        };
        return Err(bad(1, Some((first_joint + j + 1, h)), why));
    }
    let currents = joint_columns > 0;
    if currents && joint_columns != dof {
        let missing = current_name(joint_columns + 1);
        return Err(bad(
            1,
            Some((header.len() + 1, &missing)),
            format!(
                "header column `{missing}` is missing: the arm has {dof} joints, so {dof} \
                 current-joint columns `q1_in` … `q{dof}_in`; the file has {joint_columns}"
            ),
        ));
    }

    let mut targets = Vec::new();
    let mut record = csv::StringRecord::new();
    loop {
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => {
                let line = e.position().map_or(0, |p| p.line());
                return Err(bad(line, None, e.to_string()));
            }
        }
        let line = record.position().map_or(0, |p| p.line());
        if record.len() > names.len() {
            return Err(bad(
                line,
                Some((names.len() + 1, "")),
                format!(
                    "{} values; the header has {} columns ({})",
                    record.len(),
                    names.len(),
                    names.join(",")
                ),
            ));
        }
        let mut values = Vec::with_capacity(names.len());
        for (c, name) in names.iter().enumerate() {
            let text = record.get(c).map(str::trim).unwrap_or("");
            if text.is_empty() {
                return Err(bad(
                    line,
                    Some((c + 1, name)),
                    format!("`{name}` is missing"),
                ));
            }
            let v: f64 = text.parse().map_err(|_| {
                bad(
                    line,
                    Some((c + 1, name)),
                    format!("`{name}` = {text:?} is not a number"),
                )
            })?;
            if !v.is_finite() {
                return Err(bad(
                    line,
                    Some((c + 1, name)),
                    format!("`{name}` = {text} is not a finite number"),
                ));
            }
            if c < 3 && v.abs() > MAX_POSITION_M {
                return Err(bad(
                    line,
                    Some((c + 1, name)),
                    format!(
                        "`{name}` = {v:?} m is implausible: |value| must be at most \
                         {MAX_POSITION_M} m"
                    ),
                ));
            }
            values.push(v);
        }
        let position = [values[0], values[1], values[2]];
        let orientation = if pose {
            let q = [values[3], values[4], values[5], values[6]];
            let unit = normalize_quaternion(q).map_err(|e| {
                bad(
                    line,
                    Some((4, "qx,qy,qz,qw")),
                    format!("quaternion {q:?}: {e}"),
                )
            })?;
            Some(unit)
        } else {
            None
        };
        let current = if currents {
            let q = current_joints(arm, &values[first_joint..]).map_err(|(i, why)| {
                let col = first_joint + i;
                bad(line, Some((col + 1, &names[col])), format!("current {why}"))
            })?;
            Some(q)
        } else {
            None
        };
        targets.push(Target {
            position,
            orientation,
            current,
            line,
        });
    }
    if targets.is_empty() {
        return Err(bad(2, None, "no targets after the header".into()));
    }
    Ok(targets)
}

/// Current joints `q` of a target for `arm`: clamped into the limits
/// within [`LIMIT_SLACK_RAD`]; a joint further out is refused, not
/// clamped (`Err`: the joint's index and why, in words that start
/// "joint k = …").
pub fn current_joints(arm: &dyn Kinematics, q: &[f64]) -> Result<Vec<f64>, (usize, String)> {
    if let Some((i, v)) = arm.limit_violation(q, LIMIT_SLACK_RAD) {
        let (lo, hi) = arm.limits(i);
        return Err((
            i,
            format!(
                "joint {} = {v:?} is outside its limits [{lo}, {hi}]: refused, not clamped (a \
                 wrong unit, robot or encoder?)",
                i + 1
            ),
        ));
    }
    let mut q = q.to_vec();
    arm.clamp(&mut q);
    Ok(q)
}

/// Solves every target with `solver` from its own current joints (or
/// `home`), in order, timing each solve call alone. A pose target goes to
/// [`Solver::solve_pose_into`], a position target to
/// [`Solver::solve_into`]; a solver error is an answer without joints.
/// The residuals are measured by `arm`'s forward kinematics, not taken
/// from the solver, and an answer is `converged` only when the solver says
/// so and it is within `tolerance_m` and, for a pose target,
/// `tolerance_rad` (whatever the solver's own tolerances).
pub fn solve_batch(
    solver: &mut dyn Solver,
    targets: &[Target],
    home: &[f64],
    arm: &dyn Kinematics,
    tolerance_m: f64,
    tolerance_rad: f64,
) -> Vec<Answer> {
    let mut out = vec![0.0; solver.dof()];
    targets
        .iter()
        .map(|t| {
            let current = t.current.as_deref().unwrap_or(home);
            let pose = t.orientation.map(|q| Pose::from_quaternion(t.position, q));
            let start = Instant::now();
            let result = match &pose {
                Some(Ok(pose)) => solver
                    .solve_pose_into(pose, current, &mut out)
                    .map(|i| i.converged),
                Some(Err(e)) => Err(e.clone()),
                None => solver
                    .solve_into(t.position, current, &mut out)
                    .map(|i| i.converged),
            };
            let us = start.elapsed().as_secs_f64() * 1e6;
            let claimed = match result {
                Ok(claimed) => claimed,
                Err(e) => {
                    return Answer {
                        joints: None,
                        residual_m: None,
                        residual_rad: None,
                        converged: false,
                        us,
                        error: Some(e.to_string()),
                        stage: solver.stage(),
                    };
                }
            };
            // FK is the judge: NaN or a failed FK is no residual and no
            // convergence.
            let reached = arm.fk_pose(&out).ok();
            let residual_m = reached
                .as_ref()
                .map(|r| distance(r.translation, t.position))
                .filter(|v| v.is_finite());
            let residual_rad = match (&pose, &reached) {
                (Some(Ok(pose)), Some(r)) => {
                    Some(angle_between(&pose.rotation, &r.rotation)).filter(|v| v.is_finite())
                }
                _ => None,
            };
            let within = residual_m.is_some_and(|m| m <= tolerance_m)
                && (pose.is_none() || residual_rad.is_some_and(|r| r <= tolerance_rad));
            Answer {
                joints: Some(out.clone()),
                residual_m,
                residual_rad,
                converged: claimed && within,
                us,
                error: None,
                stage: solver.stage(),
            }
        })
        .collect()
}

/// [`solve_batch`] over the current rayon pool: the targets in as many
/// contiguous chunks as there are `solvers` (one solver per chunk, so
/// give one per thread; `nik_infer::build_copies` makes them), the
/// answers in order. A solver's answer depends only on its settings, the
/// target and the current joints, so they are those of [`solve_batch`]
/// with one solver, whatever the thread count.
///
/// # Panics
/// If `solvers` is empty.
pub fn solve_batch_parallel<K: Kinematics + Sync>(
    solvers: &mut [Box<dyn Solver + Send>],
    targets: &[Target],
    home: &[f64],
    arm: &K,
    tolerance_m: f64,
    tolerance_rad: f64,
) -> Vec<Answer> {
    use rayon::prelude::*;
    assert!(!solvers.is_empty(), "a batch needs a solver");
    let chunk = targets.len().div_ceil(solvers.len()).max(1);
    let parts: Vec<Vec<Answer>> = solvers
        .par_iter_mut()
        .zip(targets.par_chunks(chunk))
        .map(|(solver, part)| {
            solve_batch(solver.as_mut(), part, home, arm, tolerance_m, tolerance_rad)
        })
        .collect();
    parts.into_iter().flatten().collect()
}

/// The answers as CSV: header `q1,…,qn,residual_m,residual_rad,converged,us`
/// (`dof` joint columns), a row per answer in order. Numbers are written
/// with every digit (they read back bit for bit); `residual_rad` is empty
/// for position targets, and the joints and residuals are empty for an
/// answer without joints.
pub fn answers_csv(answers: &[Answer], dof: usize) -> String {
    let mut text = String::with_capacity(64 + answers.len() * (dof + 4) * 22);
    for k in 1..=dof {
        text.push_str(&format!("q{k},"));
    }
    text.push_str("residual_m,residual_rad,converged,us\n");
    let opt = |v: Option<f64>| v.map(|v| format!("{v:?}")).unwrap_or_default();
    for a in answers {
        match &a.joints {
            Some(q) => {
                for v in q {
                    text.push_str(&format!("{v:?},"));
                }
            }
            None => text.push_str(&",".repeat(dof)),
        }
        text.push_str(&format!(
            "{},{},{},{:.3}\n",
            opt(a.residual_m),
            opt(a.residual_rad),
            a.converged,
            a.us
        ));
    }
    text
}

/// Writes [`answers_csv`] to `file`, all or nothing (nik-fs).
pub fn write_answers(answers: &[Answer], dof: usize, file: &Path) -> Result<(), EvalError> {
    let mut set = nik_fs::OutputSet::new();
    write_answers_into(&mut set, answers, dof, file)?;
    set.commit()?;
    Ok(())
}

/// Stages [`answers_csv`] for `file` in `set` (committed with the set's
/// other files; the set refuses an output that is one of its inputs).
pub fn write_answers_into(
    set: &mut nik_fs::OutputSet,
    answers: &[Answer],
    dof: usize,
    file: &Path,
) -> Result<(), EvalError> {
    set.stage(file, answers_csv(answers, dof).as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests;
