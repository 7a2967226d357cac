//! The pose solver [`PoseDls`] of any [`Kinematics`] and its settings.

use super::lm::{bad_config, check_run, lm};
use super::position::DlsConfig;
use super::step::step;
use crate::MAX_JOINTS;
use crate::Vec3;
use crate::error::IkError;
use crate::kinematics::Kinematics;
use crate::solver::{PoseSolveInfo, SolveInfo, Solver, check_pose_query, check_query};
use crate::transform::Pose;

/// Damping of the self-motion projection of [`PoseDls::nearer`]: small
/// against `J J^T` away from singularities, so the projection is nearly
/// exact, and still a bound on it near them.
const NULL_DAMPING: f64 = 1e-8;
/// Iterations of each re-solve after a self-motion step: a step of at most
/// `max_step` along the self-motion leaves the pose a few mm off.
const NULL_RESOLVE_ITERATIONS: usize = 20;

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
    ///
    /// [`LIMIT_KICK_RAD`]: super::lm::LIMIT_KICK_RAD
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
        let bad = |field, value, message: &str| Err(bad_config("pose-dls", field, value, message));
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
        check_run(
            "pose-dls",
            self.max_iterations,
            self.damping,
            "must be a finite number >= 0",
            self.max_step,
        )
    }
}

/// The pose solver: Levenberg–Marquardt on the weighted 6-D error from the
/// current joints, limit-aware like [`Dls`] (every iterate inside the
/// limits), with an honest `converged`: both tolerances met, measured by
/// the arm's own FK. Works on any [`Kinematics`]: a URDF [`crate::Chain`]
/// or a DH [`Robot`]. Position targets ([`Solver::solve_into`]) are solved
/// with the position rows alone.
///
/// [`Dls`]: super::Dls
/// [`Robot`]: crate::Robot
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

    /// Moves `q`, a solution of `target`, along the arm's self-motion
    /// towards `preferred` (a redundant arm's current joints or preferred
    /// posture): at most `steps` times, the part of `preferred - q` the
    /// pose does not see (`(I - J⁺J)`, J weighted as the solver weighs the
    /// rows; at most `max_step` long), then this solver from there to put
    /// the pose back; a step is kept when that converges nearer to
    /// `preferred`, else it is halved (twice) before the moves stop. `q`
    /// stays a solution throughout. Returns the last kept re-solve (`None`
    /// when no step was kept, e.g. on an arm with no self-motion) and the
    /// iterations spent. Allocates nothing.
    pub fn nearer(
        &self,
        target: &Pose,
        preferred: &[f64],
        q: &mut [f64],
        steps: usize,
    ) -> (Option<PoseSolveInfo>, usize) {
        let n = self.kin.dof();
        let (mut kept, mut iterations) = (None, 0);
        if n <= 6 || preferred.len() != n || q.len() != n {
            return (kept, iterations);
        }
        let c = &self.config;
        let weights = [
            c.position_weight,
            c.position_weight,
            c.position_weight,
            c.orientation_weight,
            c.orientation_weight,
            c.orientation_weight,
        ];
        let frozen = [false; MAX_JOINTS];
        let far = |q: &[f64]| -> f64 {
            q.iter()
                .zip(preferred)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        };
        let mut jac = [0.0; 6 * MAX_JOINTS];
        let (mut d, mut seen, mut trial, mut out) = (
            [0.0; MAX_JOINTS],
            [0.0; MAX_JOINTS],
            [0.0; MAX_JOINTS],
            [0.0; MAX_JOINTS],
        );
        for _ in 0..steps {
            let now = far(q);
            if now < 1e-12 || self.kin.fk_pose_jacobian(q, &mut jac[..6 * n]).is_err() {
                break;
            }
            for i in 0..n {
                d[i] = preferred[i] - q[i];
            }
            // The weighted task-space image of d, and its pre-image in the
            // row space: d minus that is the self-motion part.
            let mut e = [0.0; 6];
            for (r, v) in e.iter_mut().enumerate() {
                *v = weights[r] * (0..n).map(|i| jac[r * n + i] * d[i]).sum::<f64>();
            }
            step(
                &jac[..6 * n],
                n,
                6,
                &weights,
                &frozen[..n],
                &e,
                NULL_DAMPING,
                &mut seen[..n],
            );
            let mut null = [0.0; MAX_JOINTS];
            for i in 0..n {
                null[i] = d[i] - seen[i];
            }
            let len = null[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
            if len < 1e-12 {
                break;
            }
            let mut scale = (c.max_step / len).min(1.0);
            let mut moved = false;
            for _ in 0..3 {
                for i in 0..n {
                    trial[i] = q[i] + scale * null[i];
                }
                self.kin.clamp(&mut trial[..n]);
                let info = self.run_pose(
                    target,
                    &trial[..n],
                    &mut out[..n],
                    Some(NULL_RESOLVE_ITERATIONS),
                );
                iterations += info.iterations;
                if info.converged && far(&out[..n]) < now - 1e-12 {
                    q.copy_from_slice(&out[..n]);
                    kept = Some(info);
                    moved = true;
                    break;
                }
                scale *= 0.5;
            }
            if !moved {
                break;
            }
        }
        (kept, iterations)
    }

    /// The core takes this config itself (no copy into other settings).
    fn settings(&self, cap: Option<usize>) -> PoseDlsConfig {
        let mut s = self.config;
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
        Ok(self.run_position(target, current, out, None).position())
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
