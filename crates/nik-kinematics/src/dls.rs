//! Damped least squares (Levenberg–Marquardt) IK for any chain.

use crate::chain::MAX_JOINTS;
use crate::error::IkError;
use crate::robot::Robot;
use crate::solver::{SolveInfo, Solver, check_query};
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
        let robot = &self.robot;
        let n = robot.dof();
        let cfg = &self.config;
        let mut q = [0.0; MAX_JOINTS];
        q[..n].copy_from_slice(start);
        robot.clamp(&mut q[..n]);
        let mut jac = [0.0; 3 * MAX_JOINTS];
        let mut p = robot
            .fk_jacobian(&q[..n], &mut jac[..3 * n])
            .expect("sizes checked");
        let mut err = distance(p, target);
        let mut mu = cfg.damping;
        let mut trial = [0.0; MAX_JOINTS];
        let mut dq = [0.0; MAX_JOINTS];
        let mut iterations = 0;
        while err > cfg.tolerance && iterations < cfg.max_iterations && mu < MU_MAX {
            iterations += 1;
            let e = [target[0] - p[0], target[1] - p[1], target[2] - p[2]];
            // Joints at a limit that the unconstrained step would push
            // further out are frozen (their Jacobian column dropped).
            let mut frozen = [false; MAX_JOINTS];
            for _pass in 0..2 {
                step(&jac[..3 * n], n, &frozen, e, mu, &mut dq[..n]);
                let mut changed = false;
                for (i, j) in robot.joints().iter().enumerate() {
                    let at_min = q[i] <= j.min && dq[i] < 0.0;
                    let at_max = q[i] >= j.max && dq[i] > 0.0;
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
            robot.clamp(&mut trial[..n]);
            let p_trial = robot.fk(&trial[..n]).expect("sizes checked");
            let err_trial = distance(p_trial, target);
            if err_trial < err {
                q[..n].copy_from_slice(&trial[..n]);
                p = robot
                    .fk_jacobian(&q[..n], &mut jac[..3 * n])
                    .expect("sizes checked");
                err = err_trial;
                mu = (mu / 3.0).max(MU_MIN);
            } else {
                mu *= 4.0;
            }
        }
        out.copy_from_slice(&q[..n]);
        SolveInfo {
            residual: err,
            iterations,
            converged: err <= cfg.tolerance,
        }
    }
}

/// `dq = J^T (J J^T + mu I)^-1 e` over the joints not frozen.
fn step(jac: &[f64], n: usize, frozen: &[bool], e: Vec3, mu: f64, dq: &mut [f64]) {
    let mut a = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            let mut s = 0.0;
            for i in 0..n {
                if !frozen[i] {
                    s += jac[r * n + i] * jac[c * n + i];
                }
            }
            a[r][c] = s + if r == c { mu } else { 0.0 };
        }
    }
    let y = solve3_spd(a, e);
    for i in 0..n {
        dq[i] = if frozen[i] {
            0.0
        } else {
            jac[i] * y[0] + jac[n + i] * y[1] + jac[2 * n + i] * y[2]
        };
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
}
