//! Damped least squares (Levenberg–Marquardt) IK for any chain, on the
//! position error (3 rows) or the full 6-D pose error (position and the
//! rotation vector of the orientation error, each weighted).
//!
//! One core ([`lm`]) serves both: [`Dls`] is the position solver of a
//! [`Robot`] (orientation weight 0; its numbers are those of nik's original
//! DLS bit for bit, tests/dh_golden.rs), [`PoseDls`] the pose solver of any
//! [`Kinematics`] (a URDF [`crate::Chain`] or a DH robot).

use crate::chain::MAX_JOINTS;
use crate::error::IkError;
use crate::kinematics::Kinematics;
use crate::robot::Robot;
use crate::solver::{PoseSolveInfo, SolveInfo, Solver, check_pose_query, check_query};
use crate::transform::{Mat3, Pose, orientation_error};
use crate::{Vec3, distance};

/// Settings of the damped-least-squares solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DlsConfig {
    /// Stop when the position error is below this, m.
    pub tolerance: f64,
    /// Give up after this many iterations.
    pub max_iterations: usize,
    /// Initial damping `mu` of `(J J^T + mu I)`, m².
    pub damping: f64,
    /// Largest joint change per iteration (Euclidean norm), rad.
    pub max_step: f64,
}

impl Default for DlsConfig {
    fn default() -> Self {
        DlsConfig {
            tolerance: 1e-10,
            max_iterations: 200,
            damping: 1e-4,
            max_step: 0.5,
        }
    }
}

impl DlsConfig {
    /// Largest `tolerance` accepted, m: above it any answer "converges".
    pub const MAX_TOLERANCE_M: f64 = 1.0;

    /// Checks that the settings can work: `tolerance` finite, > 0 and at
    /// most [`DlsConfig::MAX_TOLERANCE_M`] (`inf` would accept the start as
    /// the answer), `max_iterations` ≥ 1, `damping` finite and ≥ 0,
    /// `max_step` finite and > 0. Every solve checks this first.
    pub fn validate(&self) -> Result<(), IkError> {
        let bad = |field: &'static str, value: f64, message: &str| {
            Err(IkError::Config {
                solver: "dls".into(),
                field,
                value,
                message: message.into(),
            })
        };
        let t = self.tolerance;
        if !(t.is_finite() && t > 0.0 && t <= Self::MAX_TOLERANCE_M) {
            return bad(
                "tolerance",
                t,
                "the position tolerance must be a finite number > 0 and at most 1 m",
            );
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", 0.0, "at least one iteration is needed");
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return bad("damping", self.damping, "must be a finite number >= 0 (m²)");
        }
        if !(self.max_step.is_finite() && self.max_step > 0.0) {
            return bad(
                "max_step",
                self.max_step,
                "must be a finite number > 0 (rad)",
            );
        }
        Ok(())
    }
}

const MU_MIN: f64 = 1e-12;
const MU_MAX: f64 = 1e3;

/// The damped-least-squares solver: starts at the current joints, clamps
/// every iterate into the limits and freezes joints that a step would push
/// past them, so the answer always respects the limits.
#[derive(Debug, Clone)]
pub struct Dls {
    robot: Robot,
    pub config: DlsConfig,
}

impl Dls {
    pub fn new(robot: &Robot, config: DlsConfig) -> Dls {
        Dls {
            robot: robot.clone(),
            config,
        }
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Solves from several starts (the current joints, home, then a fixed
    /// spread over the limits) and keeps the best; for when no good start
    /// is known, such as the first point of a path on an unfamiliar arm.
    pub fn solve_with_restarts(
        &self,
        target: Vec3,
        current: &[f64],
        restarts: usize,
        out: &mut [f64],
    ) -> Result<SolveInfo, IkError> {
        check_query(self.robot.dof(), target, current, out.len())?;
        self.config.validate()?;
        let n = self.robot.dof();
        let mut best = self.run(target, current, out);
        let mut q = [0.0; MAX_JOINTS];
        let mut start = [0.0; MAX_JOINTS];
        for k in 0..restarts {
            if best.converged {
                break;
            }
            if k == 0 {
                start[..n].copy_from_slice(self.robot.home());
            } else {
                // A low-discrepancy spread (golden-ratio sequence) over the limits.
                for (i, j) in self.robot.joints().iter().enumerate() {
                    let g =
                        ((k as f64) * (0.618_033_988_75 + 0.1 * i as f64) + 0.5 * i as f64).fract();
                    start[i] = j.min + g * (j.max - j.min);
                }
            }
            let info = self.run(target, &start[..n], &mut q[..n]);
            if info.residual < best.residual {
                best = info;
                out.copy_from_slice(&q[..n]);
            }
        }
        Ok(best)
    }

    /// One Levenberg–Marquardt run from `start`; writes the best iterate.
    fn run(&self, target: Vec3, start: &[f64], out: &mut [f64]) -> SolveInfo {
        let info = lm(
            &self.robot,
            target,
            None,
            &self.config.settings(),
            start,
            out,
        );
        SolveInfo {
            residual: info.residual_m,
            iterations: info.iterations,
            converged: info.converged,
        }
    }
}

impl DlsConfig {
    fn settings(&self) -> Settings {
        Settings {
            position_tolerance: self.tolerance,
            orientation_tolerance: f64::INFINITY,
            position_weight: 1.0,
            orientation_weight: 0.0,
            max_iterations: self.max_iterations,
            damping: self.damping,
            max_step: self.max_step,
            limit_kicks: 0,
        }
    }
}

/// What the core needs; both configs map onto it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Settings {
    pub position_tolerance: f64,
    pub orientation_tolerance: f64,
    pub position_weight: f64,
    pub orientation_weight: f64,
    pub max_iterations: usize,
    pub damping: f64,
    pub max_step: f64,
    /// How often a stalled run may move the joints that sit on a limit
    /// inward ([`LIMIT_KICK_RAD`]) and go on; 0 for [`Dls`] (its numbers
    /// stay those of nik's original DLS).
    pub limit_kicks: usize,
}

/// How far a stalled run moves a joint that sits on a limit inward, rad
/// (or m; at most half the joint's range). A joint stopped on its limit
/// where the arm folds or stretches (a UR elbow at ±pi) has a Jacobian
/// column that no longer sees the way back, so the run stalls there; a
/// step off the limit restores it.
pub const LIMIT_KICK_RAD: f64 = 0.05;

/// The Levenberg–Marquardt core from `start`; writes the best iterate.
///
/// With no target orientation, or an orientation weight of 0, it works on
/// the 3 position rows alone, the merit is the position error and only
/// the position tolerance decides convergence (`residual_rad` then
/// reports the orientation error when a target orientation was given, 0
/// otherwise). Otherwise the 6 rows `[w_p (p* - p); w_r log(R* R^T)]`
/// and the merit `sqrt(w_p² |e_p|² + w_r² |e_r|²)`; convergence needs
/// both tolerances. Every iterate is clamped into the limits; joints at a
/// limit that a step would push further out are frozen for that step.
pub(crate) fn lm<K: Kinematics + ?Sized>(
    kin: &K,
    target: Vec3,
    orientation: Option<&Mat3>,
    cfg: &Settings,
    start: &[f64],
    out: &mut [f64],
) -> PoseSolveInfo {
    let n = kin.dof();
    let full = orientation.is_some() && cfg.orientation_weight > 0.0;
    let m = if full { 6 } else { 3 };
    let (wp, wr) = (cfg.position_weight, cfg.orientation_weight);
    let weights = [wp, wp, wp, wr, wr, wr];
    let rot_error = |pose: &Pose| -> Vec3 {
        match orientation {
            Some(r) => orientation_error(r, &pose.rotation),
            None => [0.0; 3],
        }
    };
    let norm3 = |v: Vec3| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let merit = |pos: f64, rot: f64| {
        if full {
            ((wp * pos) * (wp * pos) + (wr * rot) * (wr * rot)).sqrt()
        } else {
            pos
        }
    };
    let mut q = [0.0; MAX_JOINTS];
    q[..n].copy_from_slice(start);
    kin.clamp(&mut q[..n]);
    let mut jac = [0.0; 6 * MAX_JOINTS];
    let mut jac_trial = [0.0; 6 * MAX_JOINTS];
    let mut pose = kin
        .fk_pose_jacobian(&q[..n], &mut jac[..6 * n])
        .expect("sizes checked");
    let mut pos_err = distance(pose.translation, target);
    let mut er = rot_error(&pose);
    let mut rot_err = norm3(er);
    let mut err = merit(pos_err, rot_err);
    let unconverged = |pos: f64, rot: f64| {
        pos > cfg.position_tolerance || (full && rot > cfg.orientation_tolerance)
    };
    let mut mu = cfg.damping;
    let mut trial = [0.0; MAX_JOINTS];
    let mut dq = [0.0; MAX_JOINTS];
    let mut iterations = 0;
    let mut kicks = 0;
    // The best iterate before a kick: (joints, merit, position, rotation).
    let mut saved = ([0.0; MAX_JOINTS], f64::INFINITY, 0.0, 0.0);
    while unconverged(pos_err, rot_err) && iterations < cfg.max_iterations {
        if mu >= MU_MAX {
            // Stalled. Joints on a limit step inward, once per kick.
            if kicks == cfg.limit_kicks {
                break;
            }
            kicks += 1;
            if err < saved.1 {
                saved = (q, err, pos_err, rot_err);
            }
            let mut moved = false;
            for (i, qi) in q[..n].iter_mut().enumerate() {
                let (lo, hi) = kin.limits(i);
                let d = LIMIT_KICK_RAD.min(0.5 * (hi - lo));
                if *qi <= lo {
                    *qi = lo + d;
                    moved |= d > 0.0;
                } else if *qi >= hi {
                    *qi = hi - d;
                    moved |= d > 0.0;
                }
            }
            if !moved {
                break;
            }
            pose = kin
                .fk_pose_jacobian(&q[..n], &mut jac[..6 * n])
                .expect("sizes checked");
            pos_err = distance(pose.translation, target);
            er = rot_error(&pose);
            rot_err = norm3(er);
            err = merit(pos_err, rot_err);
            mu = cfg.damping;
        }
        iterations += 1;
        let p = pose.translation;
        let mut e = [0.0; 6];
        for r in 0..3 {
            e[r] = wp * (target[r] - p[r]);
            e[3 + r] = wr * er[r];
        }
        // Joints at a limit that the unconstrained step would push
        // further out are frozen (their Jacobian column dropped).
        let mut frozen = [false; MAX_JOINTS];
        for _pass in 0..2 {
            step(&jac[..m * n], n, m, &weights, &frozen, &e, mu, &mut dq[..n]);
            let mut changed = false;
            for i in 0..n {
                let (lo, hi) = kin.limits(i);
                let at_min = q[i] <= lo && dq[i] < 0.0;
                let at_max = q[i] >= hi && dq[i] > 0.0;
                if !frozen[i] && (at_min || at_max) {
                    frozen[i] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let norm = dq[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
        let scale = if norm > cfg.max_step {
            cfg.max_step / norm
        } else {
            1.0
        };
        for i in 0..n {
            trial[i] = q[i] + scale * dq[i];
        }
        kin.clamp(&mut trial[..n]);
        // Pose runs take the trial's Jacobian with its pose (most trials
        // are accepted, and then it is the next step's); position runs
        // keep the order of nik's original DLS.
        let pose_trial = if full {
            kin.fk_pose_jacobian(&trial[..n], &mut jac_trial[..6 * n])
        } else {
            kin.fk_pose(&trial[..n])
        }
        .expect("sizes checked");
        let pos_trial = distance(pose_trial.translation, target);
        let er_trial = rot_error(&pose_trial);
        let rot_trial = norm3(er_trial);
        let err_trial = merit(pos_trial, rot_trial);
        if err_trial < err {
            q[..n].copy_from_slice(&trial[..n]);
            if full {
                jac[..6 * n].copy_from_slice(&jac_trial[..6 * n]);
                pose = pose_trial;
            } else {
                pose = kin
                    .fk_pose_jacobian(&q[..n], &mut jac[..6 * n])
                    .expect("sizes checked");
            }
            (pos_err, er, rot_err, err) = (pos_trial, er_trial, rot_trial, err_trial);
            mu = (mu / 3.0).max(MU_MIN);
        } else {
            mu *= 4.0;
        }
    }
    if saved.1 < err {
        (q, err, pos_err, rot_err) = saved;
    }
    let _ = err;
    out.copy_from_slice(&q[..n]);
    PoseSolveInfo {
        residual_m: pos_err,
        residual_rad: rot_err,
        iterations,
        converged: pos_err <= cfg.position_tolerance
            && (!full || rot_err <= cfg.orientation_tolerance),
    }
}

/// `dq = J^T (J J^T + mu I)^-1 e` over the joints not frozen, with the
/// rows of `J` (the first `m` of `jac`, `n` columns each) scaled by
/// `weights`; `e` is already weighted.
#[allow(clippy::too_many_arguments)]
fn step(
    jac: &[f64],
    n: usize,
    m: usize,
    weights: &[f64; 6],
    frozen: &[bool],
    e: &[f64; 6],
    mu: f64,
    dq: &mut [f64],
) {
    if m == 6 {
        return step6(jac, n, weights, frozen, e, mu, dq);
    }
    let mut a = [[0.0; 6]; 6];
    for r in 0..m {
        for c in 0..m {
            let mut s = 0.0;
            for i in 0..n {
                if !frozen[i] {
                    s += (weights[r] * jac[r * n + i]) * (weights[c] * jac[c * n + i]);
                }
            }
            a[r][c] = s + if r == c { mu } else { 0.0 };
        }
    }
    let mut y = [0.0; 6];
    if m == 3 {
        let a3 = [
            [a[0][0], a[0][1], a[0][2]],
            [a[1][0], a[1][1], a[1][2]],
            [a[2][0], a[2][1], a[2][2]],
        ];
        let y3 = solve3_spd(a3, [e[0], e[1], e[2]]);
        y[..3].copy_from_slice(&y3);
    } else {
        solve_spd::<6>(&a, e, &mut y);
    }
    for i in 0..n {
        dq[i] = if frozen[i] {
            0.0
        } else {
            let mut s = (weights[0] * jac[i]) * y[0];
            for r in 1..m {
                s += (weights[r] * jac[r * n + i]) * y[r];
            }
            s
        };
    }
}

/// [`step`] for the 6 pose rows, the same numbers bit for bit, quicker:
/// `A = J_w J_w^T + mu I` accumulated joint by joint (one outer product
/// of a weighted column per joint, lower triangle only, in the order the
/// general loop sums), and [`solve6_spd`].
#[inline]
fn step6(
    jac: &[f64],
    n: usize,
    weights: &[f64; 6],
    frozen: &[bool],
    e: &[f64; 6],
    mu: f64,
    dq: &mut [f64],
) {
    let mut a = [[0.0; 6]; 6];
    for i in 0..n {
        if frozen[i] {
            continue;
        }
        let v: [f64; 6] = std::array::from_fn(|r| weights[r] * jac[r * n + i]);
        for r in 0..6 {
            for c in 0..=r {
                a[r][c] += v[r] * v[c];
            }
        }
    }
    for (r, row) in a.iter_mut().enumerate() {
        row[r] += mu;
    }
    let y = solve6_spd(&a, e);
    for i in 0..n {
        dq[i] = if frozen[i] {
            0.0
        } else {
            let mut s = (weights[0] * jac[i]) * y[0];
            for r in 1..6 {
                s += (weights[r] * jac[r * n + i]) * y[r];
            }
            s
        };
    }
}

/// Solves a symmetric positive-definite 6×6 system by Cholesky, reading
/// the lower triangle of `a`: fixed size, each pivot's reciprocal taken
/// once (6 divisions instead of 27).
#[allow(clippy::needless_range_loop)] // index-for-index as the textbook writes it
#[inline]
fn solve6_spd(a: &[[f64; 6]; 6], b: &[f64; 6]) -> [f64; 6] {
    let mut l = [[0.0; 6]; 6];
    let mut inv = [0.0; 6];
    for j in 0..6 {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        let ljj = d.max(f64::MIN_POSITIVE).sqrt();
        l[j][j] = ljj;
        inv[j] = 1.0 / ljj;
        for i in j + 1..6 {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s * inv[j];
        }
    }
    let mut z = [0.0; 6];
    for i in 0..6 {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * z[k];
        }
        z[i] = s * inv[i];
    }
    let mut x = [0.0; 6];
    for i in (0..6).rev() {
        let mut s = z[i];
        for k in i + 1..6 {
            s -= l[k][i] * x[k];
        }
        x[i] = s * inv[i];
    }
    x
}

/// Solves a symmetric positive-definite `M`×`M` system (M ≤ 6) by
/// Cholesky, reading the lower triangle of `a`.
#[allow(clippy::needless_range_loop)] // index-for-index as the textbook writes it
#[inline]
fn solve_spd<const M: usize>(a: &[[f64; 6]; 6], b: &[f64; 6], x: &mut [f64; 6]) {
    let m = M;
    let mut l = [[0.0; 6]; 6];
    for j in 0..m {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        l[j][j] = d.max(f64::MIN_POSITIVE).sqrt();
        for i in j + 1..m {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / l[j][j];
        }
    }
    let mut z = [0.0; 6];
    for i in 0..m {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * z[k];
        }
        z[i] = s / l[i][i];
    }
    for i in (0..m).rev() {
        let mut s = z[i];
        for k in i + 1..m {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
}

/// Solves a symmetric positive-definite 3×3 system by Cholesky.
fn solve3_spd(a: [[f64; 3]; 3], b: Vec3) -> Vec3 {
    let l00 = a[0][0].sqrt();
    let l10 = a[1][0] / l00;
    let l20 = a[2][0] / l00;
    let l11 = (a[1][1] - l10 * l10).max(f64::MIN_POSITIVE).sqrt();
    let l21 = (a[2][1] - l20 * l10) / l11;
    let l22 = (a[2][2] - l20 * l20 - l21 * l21)
        .max(f64::MIN_POSITIVE)
        .sqrt();
    let z0 = b[0] / l00;
    let z1 = (b[1] - l10 * z0) / l11;
    let z2 = (b[2] - l20 * z0 - l21 * z1) / l22;
    let x2 = z2 / l22;
    let x1 = (z1 - l21 * x2) / l11;
    let x0 = (z0 - l10 * x1 - l20 * x2) / l00;
    [x0, x1, x2]
}

impl Solver for Dls {
    fn name(&self) -> &str {
        "dls"
    }
    fn dof(&self) -> usize {
        self.robot.dof()
    }
    fn solve_into(
        &mut self,
        target: Vec3,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<SolveInfo, IkError> {
        check_query(self.robot.dof(), target, current, out.len())?;
        self.config.validate()?;
        Ok(self.run(target, current, out))
    }
}

/// Settings of the pose solver [`PoseDls`] (and of each run of
/// [`crate::Global`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseDlsConfig {
    /// Converged when the position error is at most this, m.
    pub position_tolerance: f64,
    /// … and the orientation error at most this, rad.
    pub orientation_tolerance: f64,
    /// Weight of the position rows, 1/m (> 0).
    pub position_weight: f64,
    /// Weight of the orientation rows, 1/rad (≥ 0; 0 solves for the
    /// position alone and ignores the orientation in convergence).
    pub orientation_weight: f64,
    /// Give up after this many iterations. Most warm solves take 3–6; a
    /// start near a singular pose (a UR wrist at ±pi, an elbow
    /// stretched) can crawl for hundreds before it meets 1e-9, and a run
    /// that is really stuck stops earlier anyway (its damping runs away).
    pub max_iterations: usize,
    /// Initial damping `mu` of `(J J^T + mu I)`.
    pub damping: f64,
    /// Largest joint change per iteration (Euclidean norm), rad.
    pub max_step: f64,
    /// How often a stalled run may step the joints that sit on a limit
    /// inward by [`LIMIT_KICK_RAD`] and go on (0: never).
    pub limit_kicks: usize,
}

impl Default for PoseDlsConfig {
    fn default() -> Self {
        PoseDlsConfig {
            position_tolerance: 1e-5,
            orientation_tolerance: 1e-4,
            position_weight: 1.0,
            orientation_weight: 1.0,
            max_iterations: 1000,
            damping: 1e-4,
            max_step: 0.5,
            limit_kicks: 2,
        }
    }
}

impl PoseDlsConfig {
    /// Checks that the settings can work: tolerances finite and > 0
    /// (position at most 1 m, orientation at most pi rad), weights finite
    /// (position > 0, orientation ≥ 0), `max_iterations` ≥ 1, `damping`
    /// finite and ≥ 0, `max_step` finite and > 0.
    pub fn validate(&self) -> Result<(), IkError> {
        let bad = |field: &'static str, value: f64, message: &str| {
            Err(IkError::Config {
                solver: "pose-dls".into(),
                field,
                value,
                message: message.into(),
            })
        };
        let t = self.position_tolerance;
        if !(t.is_finite() && t > 0.0 && t <= DlsConfig::MAX_TOLERANCE_M) {
            return bad(
                "position_tolerance",
                t,
                "must be a finite number > 0 and at most 1 m",
            );
        }
        let t = self.orientation_tolerance;
        if !(t.is_finite() && t > 0.0 && t <= std::f64::consts::PI) {
            return bad(
                "orientation_tolerance",
                t,
                "must be a finite number > 0 and at most pi rad",
            );
        }
        let w = self.position_weight;
        if !(w.is_finite() && w > 0.0) {
            return bad("position_weight", w, "must be a finite number > 0 (1/m)");
        }
        let w = self.orientation_weight;
        if !(w.is_finite() && w >= 0.0) {
            return bad(
                "orientation_weight",
                w,
                "must be a finite number >= 0 (1/rad)",
            );
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", 0.0, "at least one iteration is needed");
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return bad("damping", self.damping, "must be a finite number >= 0");
        }
        if !(self.max_step.is_finite() && self.max_step > 0.0) {
            return bad(
                "max_step",
                self.max_step,
                "must be a finite number > 0 (rad)",
            );
        }
        Ok(())
    }

    pub(crate) fn settings(&self) -> Settings {
        Settings {
            position_tolerance: self.position_tolerance,
            orientation_tolerance: self.orientation_tolerance,
            position_weight: self.position_weight,
            orientation_weight: self.orientation_weight,
            max_iterations: self.max_iterations,
            damping: self.damping,
            max_step: self.max_step,
            limit_kicks: self.limit_kicks,
        }
    }
}

/// The pose solver: Levenberg–Marquardt on the weighted 6-D error from the
/// current joints, limit-aware like [`Dls`] (every iterate inside the
/// limits), with an honest `converged`: both tolerances met, measured by
/// the arm's own FK. Works on any [`Kinematics`]: a URDF [`crate::Chain`]
/// or a DH [`Robot`]. Position targets ([`Solver::solve_into`]) are solved
/// with the position rows alone.
#[derive(Debug, Clone)]
pub struct PoseDls<K: Kinematics = crate::Chain> {
    kin: K,
    pub config: PoseDlsConfig,
}

impl<K: Kinematics> PoseDls<K> {
    pub fn new(kin: K, config: PoseDlsConfig) -> PoseDls<K> {
        PoseDls { kin, config }
    }

    pub fn kinematics(&self) -> &K {
        &self.kin
    }

    /// One run from `start` (no query checks; the caller made them),
    /// with `max_iterations` replaced by `cap` when given.
    pub(crate) fn run_pose(
        &self,
        target: &Pose,
        start: &[f64],
        out: &mut [f64],
        cap: Option<usize>,
    ) -> PoseSolveInfo {
        lm(
            &self.kin,
            target.translation,
            Some(&target.rotation),
            &self.settings(cap),
            start,
            out,
        )
    }

    pub(crate) fn run_position(
        &self,
        target: Vec3,
        start: &[f64],
        out: &mut [f64],
        cap: Option<usize>,
    ) -> PoseSolveInfo {
        lm(&self.kin, target, None, &self.settings(cap), start, out)
    }

    fn settings(&self, cap: Option<usize>) -> Settings {
        let mut s = self.config.settings();
        if let Some(c) = cap {
            s.max_iterations = c;
        }
        s
    }
}

impl<K: Kinematics> Solver for PoseDls<K> {
    fn name(&self) -> &str {
        "pose-dls"
    }
    fn dof(&self) -> usize {
        self.kin.dof()
    }
    fn solve_into(
        &mut self,
        target: Vec3,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<SolveInfo, IkError> {
        check_query(self.kin.dof(), target, current, out.len())?;
        self.config.validate()?;
        let info = self.run_position(target, current, out, None);
        Ok(SolveInfo {
            residual: info.residual_m,
            iterations: info.iterations,
            converged: info.converged,
        })
    }
    fn solve_pose_into(
        &mut self,
        target: &Pose,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<PoseSolveInfo, IkError> {
        check_pose_query(self.kin.dof(), target, current, out.len())?;
        self.config.validate()?;
        Ok(self.run_pose(target, current, out, None))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_known_system() {
        let a = [[4.0, 2.0, 0.6], [2.0, 5.0, 1.0], [0.6, 1.0, 3.0]];
        let x = [1.0, -2.0, 0.5];
        let b: Vec3 = std::array::from_fn(|r| (0..3).map(|c| a[r][c] * x[c]).sum());
        let got = solve3_spd(a, b);
        for i in 0..3 {
            assert!((got[i] - x[i]).abs() < 1e-14, "{got:?}");
        }
    }

    #[test]
    fn the_6x6_cholesky_agrees_with_the_general_one() {
        // A = B B^T + 0.1 I for a fixed B: symmetric positive definite.
        let bm: [[f64; 6]; 6] =
            std::array::from_fn(|r| std::array::from_fn(|c| ((r * 7 + c * 3) % 5) as f64 - 1.7));
        let a: [[f64; 6]; 6] = std::array::from_fn(|r| {
            std::array::from_fn(|c| {
                (0..6).map(|k| bm[r][k] * bm[c][k]).sum::<f64>() + if r == c { 0.1 } else { 0.0 }
            })
        });
        let x = [1.0, -2.0, 0.5, 3.0, -0.25, 0.75];
        let b: [f64; 6] = std::array::from_fn(|r| (0..6).map(|c| a[r][c] * x[c]).sum());
        let got = solve6_spd(&a, &b);
        let mut general = [0.0; 6];
        solve_spd::<6>(&a, &b, &mut general);
        for i in 0..6 {
            assert!((got[i] - x[i]).abs() < 1e-9, "{got:?}");
            assert!((got[i] - general[i]).abs() < 1e-11, "{got:?} {general:?}");
        }
    }
}
