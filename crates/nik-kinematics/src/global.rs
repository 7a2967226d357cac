//! The global pose solver: [`PoseDls`] from the current joints, then from a
//! seeded, stratified set of starts, stopping at the first converged
//! answer; when none converges it reports failure (`converged: false`)
//! with the best answer it saw.

use crate::Vec3;
use crate::chain::MAX_JOINTS;
use crate::dls::{PoseDls, PoseDlsConfig};
use crate::error::IkError;
use crate::kinematics::Kinematics;
use crate::solver::{PoseSolveInfo, SolveInfo, Solver, check_pose_query, check_query};
use crate::transform::Pose;

/// Settings of [`Global`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalConfig {
    /// Each run's settings (tolerances, weights, iterations).
    pub local: PoseDlsConfig,
    /// Starts tried after the current joints.
    pub restarts: usize,
    /// Iterations of each run from a start (the run from the current
    /// joints gets `local.max_iterations`): a run that has not converged
    /// by then is rarely going to, and the next start is cheaper.
    pub restart_iterations: usize,
    /// Seed of the starts.
    pub seed: u64,
}

impl Default for GlobalConfig {
    fn default() -> Self {
        GlobalConfig {
            // Short, bolder runs and no limit kicks: from a random start
            // a run that has not converged in 12 iterations seldom will,
            // and the next start is cheaper. On random reachable poses of
            // Panda, UR5 and SO-100 from random starts these settings
            // needed fewer iterations per converged run, restarts
            // included, than PoseDls's defaults (a measurement kept in no
            // results file, so its figures are not quoted).
            local: PoseDlsConfig {
                max_iterations: 12,
                max_step: 1.0,
                damping: 1e-2,
                limit_kicks: 0,
                ..PoseDlsConfig::default()
            },
            restarts: 64,
            restart_iterations: 12,
            seed: 0,
        }
    }
}

/// The widest prismatic travel the runs step in plain metres, m: a turn's
/// worth, since their `max_step` is sized for radians.
const PRISMATIC_SPAN: f64 = std::f64::consts::TAU;

/// `K` with each prismatic joint wider than [`PRISMATIC_SPAN`] measured in
/// units of `range / PRISMATIC_SPAN` m. The runs' `max_step` is radian
/// sized, and a start spread over a 100 m travel would otherwise spend
/// every iteration of a short run crossing it; scaled, such a joint is
/// crossed in as few steps as a revolute one. Scales are 1 (exact, the
/// wrapper then a no-op) for every other joint. A joint is prismatic
/// when its Jacobian column has no angular part (a rotation always has a
/// unit one), which every [`Kinematics`] answers.
#[derive(Debug, Clone)]
struct Scaled<K> {
    kin: K,
    scale: [f64; MAX_JOINTS],
    identity: bool,
}

impl<K: Kinematics> Scaled<K> {
    fn new(kin: K) -> Scaled<K> {
        let n = kin.dof().min(MAX_JOINTS);
        let q: Vec<f64> = (0..n)
            .map(|i| {
                let (lo, hi) = kin.limits(i);
                0.5 * (lo + hi)
            })
            .collect();
        let mut jac = vec![0.0; 6 * n];
        let ok = kin.fk_pose_jacobian(&q, &mut jac).is_ok();
        let mut scale = [1.0; MAX_JOINTS];
        for (i, s) in scale.iter_mut().enumerate().take(n) {
            let (lo, hi) = kin.limits(i);
            let prismatic = ok && (3..6).all(|r| jac[r * n + i] == 0.0);
            if prismatic && hi - lo > PRISMATIC_SPAN {
                *s = (hi - lo) / PRISMATIC_SPAN;
            }
        }
        let identity = scale.iter().all(|&s| s == 1.0);
        Scaled {
            kin,
            scale,
            identity,
        }
    }

    /// Joint values to scaled ones (`n` at most [`MAX_JOINTS`]).
    fn to_scaled(&self, q: &[f64], u: &mut [f64]) {
        for ((u, q), s) in u.iter_mut().zip(q).zip(&self.scale) {
            *u = q / s;
        }
    }

    /// Scaled values back to joint values, clamped into the limits
    /// (a round trip may move the last bit past one).
    fn to_joints(&self, u: &mut [f64]) {
        for (u, s) in u.iter_mut().zip(&self.scale) {
            *u *= s;
        }
        self.kin.clamp(u);
    }

    fn joints(&self, u: &[f64]) -> ([f64; MAX_JOINTS], usize) {
        let mut q = [0.0; MAX_JOINTS];
        let n = u.len().min(MAX_JOINTS);
        for i in 0..n {
            q[i] = u[i] * self.scale[i];
        }
        (q, n)
    }
}

impl<K: Kinematics> Kinematics for Scaled<K> {
    fn dof(&self) -> usize {
        self.kin.dof()
    }
    fn limits(&self, i: usize) -> (f64, f64) {
        let (lo, hi) = self.kin.limits(i);
        (lo / self.scale[i], hi / self.scale[i])
    }
    fn fk_pose(&self, u: &[f64]) -> Result<Pose, IkError> {
        if self.identity || u.is_empty() || u.len() > MAX_JOINTS {
            return self.kin.fk_pose(u);
        }
        let (q, n) = self.joints(u);
        self.kin.fk_pose(&q[..n])
    }
    fn fk_pose_jacobian(&self, u: &[f64], jac: &mut [f64]) -> Result<Pose, IkError> {
        if self.identity || u.is_empty() || u.len() > MAX_JOINTS {
            return self.kin.fk_pose_jacobian(u, jac);
        }
        let (q, n) = self.joints(u);
        let pose = self.kin.fk_pose_jacobian(&q[..n], jac)?;
        // d/du = s d/dq, column by column.
        for row in jac.chunks_exact_mut(n) {
            for (v, s) in row.iter_mut().zip(&self.scale) {
                *v *= s;
            }
        }
        Ok(pose)
    }
}

/// Restarted [`PoseDls`]. The starts are a Latin hypercube over the joint
/// limits (each joint's range cut into `restarts` equal strata, one start
/// per stratum, strata shuffled per joint), drawn once from `seed` when
/// the solver is made: the same seed gives the same answers. The runs
/// step prismatic joints of long travel in scaled units (see
/// [`Global::new`]).
#[derive(Debug, Clone)]
pub struct Global<K: Kinematics = crate::Chain> {
    local: PoseDls<Scaled<K>>,
    restarts: usize,
    restart_iterations: usize,
    /// `restarts` rows of `dof` joint values.
    starts: Vec<f64>,
    /// Whether the last answer came from a restart (`None` before the
    /// first, or after a refusal).
    restarted: Option<bool>,
}

impl<K: Kinematics> Global<K> {
    /// The starts are drawn over the limits of `kin`. Prismatic joints of
    /// more than 2π m travel are stepped in units of `travel / 2π` m, so
    /// that a run's radian sized `max_step` crosses them in a few
    /// iterations (answers and `starts` are in metres all the same).
    ///
    /// # Errors
    ///
    /// Settings that cannot work ([`PoseDlsConfig::validate`]).
    pub fn new(kin: K, config: GlobalConfig) -> Result<Global<K>, IkError> {
        config.local.validate()?;
        let n = kin.dof();
        let r = config.restarts;
        let mut starts = vec![0.0; r * n];
        for i in 0..n {
            let mut rng = nik_rng::SplitMix64::new(nik_rng::derive_seed(config.seed, i as u64));
            let mut strata: Vec<usize> = (0..r).collect();
            for k in (1..r).rev() {
                let j = (rng.next_u64() % (k as u64 + 1)) as usize;
                strata.swap(k, j);
            }
            let (lo, hi) = kin.limits(i);
            for (k, &s) in strata.iter().enumerate() {
                let u = (s as f64 + rng.unit()) / r as f64;
                starts[k * n + i] = lo + u * (hi - lo);
            }
        }
        Ok(Global {
            local: PoseDls::new(Scaled::new(kin), config.local),
            restarts: r,
            restart_iterations: config.restart_iterations.max(1),
            starts,
            restarted: None,
        })
    }

    pub fn kinematics(&self) -> &K {
        &self.local.kinematics().kin
    }

    /// The iteration cap of a run: `None` (the configured one) for the
    /// run from the current joints.
    fn cap(&self, restart: bool) -> Option<usize> {
        restart.then_some(self.restart_iterations)
    }

    /// The starts tried after the current joints, one row per restart.
    pub fn starts(&self) -> impl Iterator<Item = &[f64]> {
        self.starts
            .chunks_exact(self.local.kinematics().dof().max(1))
    }

    /// Runs `run` (in scaled joints) from the current joints, then each
    /// start, until one converges; the best by (converged, merit)
    /// otherwise. Also whether the answer came from a restart.
    fn search(
        &self,
        current: &[f64],
        out: &mut [f64],
        run: impl Fn(&[f64], &mut [f64], bool) -> PoseSolveInfo,
        better: impl Fn(&PoseSolveInfo, &PoseSolveInfo) -> bool,
    ) -> (PoseSolveInfo, bool) {
        let n = out.len();
        let scaled = self.local.kinematics();
        let mut start = [0.0; MAX_JOINTS];
        scaled.to_scaled(current, &mut start[..n]);
        let mut best = run(&start[..n], out, false);
        let mut iterations = best.iterations;
        let mut restarted = false;
        let mut q = [0.0; MAX_JOINTS];
        for k in 0..self.restarts {
            if best.converged {
                break;
            }
            scaled.to_scaled(&self.starts[k * n..(k + 1) * n], &mut start[..n]);
            let info = run(&start[..n], &mut q[..n], true);
            iterations += info.iterations;
            if info.converged || better(&info, &best) {
                best = info;
                restarted = true;
                out.copy_from_slice(&q[..n]);
            }
        }
        scaled.to_joints(out);
        best.iterations = iterations;
        (best, restarted)
    }
}

impl<K: Kinematics> Solver for Global<K> {
    fn name(&self) -> &str {
        "global"
    }
    fn dof(&self) -> usize {
        self.kinematics().dof()
    }
    fn stage(&self) -> Option<&'static str> {
        self.restarted
            .map(|r| if r { "restart" } else { "current" })
    }
    fn solve_into(
        &mut self,
        target: Vec3,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<SolveInfo, IkError> {
        self.restarted = None;
        check_query(self.dof(), target, current, out.len())?;
        let (info, restarted) = self.search(
            current,
            out,
            |s, o, r| self.local.run_position(target, s, o, self.cap(r)),
            |a, b| a.residual_m < b.residual_m,
        );
        self.restarted = Some(restarted);
        Ok(info.position())
    }
    fn solve_pose_into(
        &mut self,
        target: &Pose,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<PoseSolveInfo, IkError> {
        self.restarted = None;
        check_pose_query(self.dof(), target, current, out.len())?;
        let c = self.local.config;
        let merit = |i: &PoseSolveInfo| {
            (c.position_weight * i.residual_m).powi(2)
                + (c.orientation_weight * i.residual_rad).powi(2)
        };
        let (info, restarted) = self.search(
            current,
            out,
            |s, o, r| self.local.run_pose(target, s, o, self.cap(r)),
            |a, b| merit(a) < merit(b),
        );
        self.restarted = Some(restarted);
        Ok(info)
    }
}
