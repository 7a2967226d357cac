//! The robot's best IK, as one [`Solver`]: a fast primary solver (the
//! network, usually refined) from the current joints; the primary stepped
//! along the straight line to a far target; damped least squares with
//! restarts as the last resort. nik-infer's solver registry builds it
//! under the name `cascade` for every entry point (`nik ik`, `nik eval`,
//! the ROS 2 node).

use crate::dls::{Dls, DlsConfig};
use crate::error::IkError;
use crate::robot::Robot;
use crate::solver::{SolveInfo, Solver, check_query};
use crate::{Vec3, distance};

/// Restarts of the exact fallback before a target counts as unreachable.
pub const FALLBACK_RESTARTS: usize = 64;
/// Longest step of the primary along a line to a far target, as a fraction
/// of the arm's reach ([`Robot::summed_reach`]): about 0.05 rad of joint
/// motion per step, well inside the ±0.1 rad moves the network is trained
/// on (SPEC 2).
pub const STEP_FRACTION: f64 = 0.02;
/// More steps than this (a target many reaches away) is not worth trying.
pub const MAX_STEPS: usize = 500;
/// Default [`Cascade::max_error`]: an answer this close is accepted, m.
pub const CASCADE_MAX_ERROR_M: f64 = 1e-3;

/// Which stage produced the last answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The primary solver from the current joints.
    Primary,
    /// The primary solver stepping along a line to the target.
    Stepped,
    /// Damped least squares with restarts.
    Fallback,
}

impl Stage {
    /// The stage's name in reports ([`Solver::stage`]).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Primary => "primary",
            Stage::Stepped => "stepped",
            Stage::Fallback => "fallback",
        }
    }
}

/// Primary → primary stepped → DLS with restarts; the first answer within
/// `max_error` (measured here by forward kinematics, not taken from a
/// stage's report) wins. None within it: the best answer with
/// `converged: false`. Targets farther than the arm's reach plus
/// `max_error` are [`IkError::OutOfReach`] before any stage runs. Current joints slightly
/// outside the limits (a joint state's rounding) are clamped in.
pub struct Cascade {
    robot: Robot,
    primary: Box<dyn Solver + Send>,
    fallback: Dls,
    max_error: f64,
    start: Vec<f64>,
    stepping: Vec<f64>,
    last: Option<Stage>,
}

impl Cascade {
    /// # Errors
    ///
    /// A `max_error` that is not a positive finite length, or a primary
    /// for another joint count.
    pub fn new(
        robot: &Robot,
        primary: Box<dyn Solver + Send>,
        max_error: f64,
    ) -> Result<Cascade, IkError> {
        if !(max_error.is_finite() && max_error > 0.0) {
            return Err(IkError::Config {
                solver: "cascade".into(),
                field: "max_error",
                value: max_error,
                message: "must be a positive finite length in m".into(),
            });
        }
        if primary.dof() != robot.dof() {
            return Err(IkError::WrongJointCount {
                expected: robot.dof(),
                got: primary.dof(),
            });
        }
        Ok(Cascade {
            robot: robot.clone(),
            primary,
            fallback: Dls::new(robot, DlsConfig::default()),
            max_error,
            start: vec![0.0; robot.dof()],
            stepping: vec![0.0; robot.dof()],
            last: None,
        })
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// An answer this close to the target (m) is accepted.
    pub fn max_error(&self) -> f64 {
        self.max_error
    }

    /// The stage that produced the last answer (`None` before the first,
    /// or after a refusal).
    pub fn last_stage(&self) -> Option<Stage> {
        self.last
    }

    /// How far FK of `q` is from `target` (infinite for a non-finite
    /// answer or one outside the limits).
    fn miss(&self, q: &[f64], target: Vec3) -> f64 {
        if !self.robot.within_limits(q, 0.0) {
            return f64::INFINITY;
        }
        match self.robot.fk(q) {
            Ok(p) if p.iter().all(|v| v.is_finite()) => distance(p, target),
            _ => f64::INFINITY,
        }
    }

    /// The primary once, from the (clamped) current joints. A primary that
    /// fails (a closed form with no branch inside the limits, say) leaves
    /// the decision to the next stage.
    fn primary_from_start(&mut self, target: Vec3, out: &mut [f64]) -> f64 {
        match self.primary.solve_into(target, &self.start, out) {
            Ok(_) => self.miss(out, target),
            Err(_) => f64::INFINITY,
        }
    }

    /// The primary along the line from FK(start) to `target` in steps of
    /// at most [`STEP_FRACTION`] of the arm's reach; the miss at the end.
    fn primary_stepping(&mut self, target: Vec3, out: &mut [f64]) -> f64 {
        let Ok(from) = self.robot.fk(&self.start) else {
            return f64::INFINITY;
        };
        let steps = (distance(from, target) / (STEP_FRACTION * self.robot.summed_reach()))
            .ceil()
            .max(1.0);
        if steps > MAX_STEPS as f64 {
            return f64::INFINITY;
        }
        let steps = steps as usize;
        self.stepping.copy_from_slice(&self.start);
        for k in 1..=steps {
            let t = k as f64 / steps as f64;
            let p = std::array::from_fn(|i| from[i] + (target[i] - from[i]) * t);
            if self.primary.solve_into(p, &self.stepping, out).is_err()
                || out.iter().any(|v| !v.is_finite())
            {
                return f64::INFINITY;
            }
            self.robot.clamp(out);
            self.stepping.copy_from_slice(out);
        }
        self.miss(out, target)
    }
}

impl Solver for Cascade {
    fn name(&self) -> &str {
        "cascade"
    }

    fn stage(&self) -> Option<&'static str> {
        self.last.map(Stage::name)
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
        self.last = None;
        check_query(self.robot.dof(), target, current, out.len())?;
        // Farther from the base than the summed reach plus the error allowed:
        // no answer can be accepted.
        let (distance_m, reach_m) = (crate::bounds::norm(target), self.robot.summed_reach());
        if distance_m > reach_m + self.max_error {
            return Err(IkError::OutOfReach {
                target,
                distance_m,
                reach_m,
            });
        }
        self.start.copy_from_slice(current);
        self.robot.clamp(&mut self.start);
        let accepted = |residual| SolveInfo {
            residual,
            iterations: 0,
            converged: true,
        };
        let miss = self.primary_from_start(target, out);
        if miss <= self.max_error {
            self.last = Some(Stage::Primary);
            return Ok(accepted(miss));
        }
        let miss = self.primary_stepping(target, out);
        if miss <= self.max_error {
            self.last = Some(Stage::Stepped);
            return Ok(accepted(miss));
        }
        let info =
            self.fallback
                .solve_with_restarts(target, &self.start, FALLBACK_RESTARTS, out)?;
        self.robot.clamp(out);
        self.last = Some(Stage::Fallback);
        let residual = self.miss(out, target);
        Ok(SolveInfo {
            residual,
            iterations: info.iterations,
            converged: residual <= self.max_error,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ClosedForm, preset};

    /// A primary that answers the current joints: useless, never fails.
    struct StandStill(usize);

    impl Solver for StandStill {
        fn name(&self) -> &str {
            "stand-still"
        }
        fn dof(&self) -> usize {
            self.0
        }
        fn solve_into(
            &mut self,
            target: Vec3,
            current: &[f64],
            out: &mut [f64],
        ) -> Result<SolveInfo, IkError> {
            check_query(self.0, target, current, out.len())?;
            out.copy_from_slice(current);
            Ok(SolveInfo {
                residual: f64::NAN,
                iterations: 0,
                converged: true,
            })
        }
    }

    #[test]
    fn each_stage_answers_where_the_one_before_misses() {
        let robot = preset("sim").unwrap();
        let home = robot.home().to_vec();
        let near = robot.fk(&home).unwrap();
        let far_q = [0.6, 1.2, 1.9];
        let far = robot.fk(&far_q).unwrap();
        // A closed form reaches everything from the start.
        let mut exact =
            Cascade::new(&robot, Box::new(ClosedForm::new(&robot).unwrap()), 1e-6).unwrap();
        let sol = exact.solve(far, &home).unwrap();
        assert_eq!(exact.last_stage(), Some(Stage::Primary));
        assert!(distance(robot.fk(&sol.joints).unwrap(), far) <= 1e-9);
        // A useless primary: its answer (the start) is checked by FK, not
        // trusted; near the start it is right, elsewhere DLS answers.
        let mut useless = Cascade::new(&robot, Box::new(StandStill(3)), 1e-6).unwrap();
        let sol = useless.solve(near, &home).unwrap();
        assert_eq!(useless.last_stage(), Some(Stage::Primary));
        assert_eq!(sol.joints, home);
        let sol = useless.solve(far, &home).unwrap();
        assert_eq!(useless.last_stage(), Some(Stage::Fallback));
        assert!(sol.info.converged);
        let reached = robot.fk(&sol.joints).unwrap();
        assert!(distance(reached, far) <= 1e-6, "{reached:?} vs {far:?}");
        assert!((sol.info.residual - distance(reached, far)).abs() < 1e-15);
    }

    #[test]
    fn unreachable_and_out_of_reach_targets_are_told_apart() {
        let robot = preset("sim").unwrap();
        let home = robot.home().to_vec();
        let mut c = Cascade::new(&robot, Box::new(StandStill(3)), 1e-4).unwrap();
        assert!(matches!(
            c.solve([10.0, 0.0, 0.0], &home),
            Err(IkError::OutOfReach { .. })
        ));
        assert_eq!(c.last_stage(), None);
        // Within reach but behind the base joint's ±90°: the best answer,
        // not converged, its residual measured.
        let sol = c.solve([0.0, -0.3, 0.0], &home).unwrap();
        assert!(!sol.info.converged);
        let miss = distance(robot.fk(&sol.joints).unwrap(), [0.0, -0.3, 0.0]);
        assert!(miss > 0.1 && (sol.info.residual - miss).abs() < 1e-12);
        assert!(robot.within_limits(&sol.joints, 0.0));
    }

    #[test]
    fn bad_settings_are_refused() {
        let robot = preset("sim").unwrap();
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(Cascade::new(&robot, Box::new(StandStill(3)), bad).is_err());
        }
        assert!(matches!(
            Cascade::new(&robot, Box::new(StandStill(4)), 1e-3),
            Err(IkError::WrongJointCount { .. })
        ));
    }
}
