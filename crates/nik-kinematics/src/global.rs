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
            // and the next start is cheaper. Measured on 3000 random
            // reachable poses of Panda, UR5 and SO-100 from random starts
            // (iterations per converged run, restarts included): 25-31
            // with these settings against 43-57 with PoseDls's (max step
            // 0.5, damping 1e-4, 20 iterations).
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

/// Restarted [`PoseDls`]. The starts are a Latin hypercube over the joint
/// limits (each joint's range cut into `restarts` equal strata, one start
/// per stratum, strata shuffled per joint), drawn once from `seed` when
/// the solver is made: the same seed gives the same answers.
#[derive(Debug, Clone)]
pub struct Global<K: Kinematics = crate::Chain> {
    local: PoseDls<K>,
    restarts: usize,
    restart_iterations: usize,
    /// `restarts` rows of `dof` joint values.
    starts: Vec<f64>,
}

impl<K: Kinematics> Global<K> {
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
            local: PoseDls::new(kin, config.local),
            restarts: r,
            restart_iterations: config.restart_iterations.max(1),
            starts,
        })
    }

    pub fn kinematics(&self) -> &K {
        self.local.kinematics()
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

    /// Runs `run` from the current joints, then each start, until one
    /// converges; the best by (converged, merit) otherwise.
    fn search(
        &self,
        current: &[f64],
        out: &mut [f64],
        run: impl Fn(&[f64], &mut [f64], bool) -> PoseSolveInfo,
        better: impl Fn(&PoseSolveInfo, &PoseSolveInfo) -> bool,
    ) -> PoseSolveInfo {
        let n = out.len();
        let mut best = run(current, out, false);
        let mut iterations = best.iterations;
        let mut q = [0.0; MAX_JOINTS];
        for k in 0..self.restarts {
            if best.converged {
                break;
            }
            let info = run(&self.starts[k * n..(k + 1) * n], &mut q[..n], true);
            iterations += info.iterations;
            if info.converged || better(&info, &best) {
                best = info;
                out.copy_from_slice(&q[..n]);
            }
        }
        best.iterations = iterations;
        best
    }
}

impl<K: Kinematics> Solver for Global<K> {
    fn name(&self) -> &str {
        "global"
    }
    fn dof(&self) -> usize {
        self.local.kinematics().dof()
    }
    fn solve_into(
        &mut self,
        target: Vec3,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<SolveInfo, IkError> {
        check_query(self.dof(), target, current, out.len())?;
        let info = self.search(
            current,
            out,
            |s, o, r| self.local.run_position(target, s, o, self.cap(r)),
            |a, b| a.residual_m < b.residual_m,
        );
        Ok(info.position())
    }
    fn solve_pose_into(
        &mut self,
        target: &Pose,
        current: &[f64],
        out: &mut [f64],
    ) -> Result<PoseSolveInfo, IkError> {
        check_pose_query(self.dof(), target, current, out.len())?;
        let c = self.local.config;
        let merit = |i: &PoseSolveInfo| {
            (c.position_weight * i.residual_m).powi(2)
                + (c.orientation_weight * i.residual_rad).powi(2)
        };
        Ok(self.search(
            current,
            out,
            |s, o, r| self.local.run_pose(target, s, o, self.cap(r)),
            |a, b| merit(a) < merit(b),
        ))
    }
}
