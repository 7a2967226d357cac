//! The position solver [`Dls`] of a DH [`Robot`] and its settings.

use super::lm::{bad_config, check_run, lm};
use super::pose::PoseDlsConfig;
use crate::Vec3;
use crate::chain::MAX_JOINTS;
use crate::error::IkError;
use crate::robot::Robot;
use crate::solver::{SolveInfo, Solver, check_query};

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
        let bad = |field, value, message: &str| Err(bad_config("dls", field, value, message));
        let t = self.tolerance;
        if !(t.is_finite() && t > 0.0 && t <= Self::MAX_TOLERANCE_M) {
            return bad(
                "tolerance",
                t,
                "the position tolerance must be a finite number > 0 and at most 1 m",
            );
        }
        check_run(
            "dls",
            self.max_iterations,
            self.damping,
            "must be a finite number >= 0 (m²)",
            self.max_step,
        )
    }
}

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
                for (i, (lo, hi)) in self.robot.limits().enumerate() {
                    let g =
                        ((k as f64) * (0.618_033_988_75 + 0.1 * i as f64) + 0.5 * i as f64).fract();
                    start[i] = lo + g * (hi - lo);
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
        lm(
            &self.robot,
            target,
            None,
            &self.config.settings(),
            start,
            out,
        )
        .position()
    }
}

impl DlsConfig {
    /// The same run as a pose config of the core: orientation weight 0,
    /// and no limit kicks (so the numbers stay those of nik's original
    /// DLS, tests/dh_golden.rs).
    fn settings(&self) -> PoseDlsConfig {
        PoseDlsConfig {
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
