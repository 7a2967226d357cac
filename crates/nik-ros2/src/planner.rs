//! The node's decisions, free of DDS so they can be tested directly:
//! which joint state is current, whether a target may move the arm, and
//! the trajectory that moves it.

use std::time::Instant;

use nik_kinematics::{Cascade, IkError, Robot, Solver, Vec3};

use crate::error::{JointStateError, Rejection, Ros2Error};
use crate::msg::{JointState, JointTrajectory};
use crate::trajectory::{self, MotionLimits};

/// Which stage of the cascade produced an answer.
pub use nik_kinematics::Stage as SolvedBy;
pub use nik_kinematics::{FALLBACK_RESTARTS, MAX_STEPS, STEP_FRACTION};

/// Where the arm's current joints come from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    Nothing,
    AssumedHome,
    Received(Instant),
}

/// The latest joint state, reordered into the robot's joint order by
/// name (a joint-state message may list joints in any order, and more
/// joints than the robot has, e.g. a gripper).
#[derive(Debug, Clone)]
pub struct JointStateTracker {
    names: Vec<String>,
    positions: Vec<f64>,
    scratch: Vec<f64>,
    source: Source,
}

impl JointStateTracker {
    /// A tracker with no state yet, or the home pose with `assume_home`.
    pub fn new(robot: &Robot, assume_home: bool) -> JointStateTracker {
        JointStateTracker {
            names: robot.joint_names().to_vec(),
            positions: robot.home().to_vec(),
            scratch: vec![0.0; robot.dof()],
            source: if assume_home {
                Source::AssumedHome
            } else {
                Source::Nothing
            },
        }
    }

    /// Takes `msg` as the arm's state at `now`; a message that lacks one
    /// of the robot's joints or is malformed leaves the state unchanged.
    pub fn update(&mut self, msg: &JointState, now: Instant) -> Result<(), JointStateError> {
        if msg.name.len() != msg.position.len() {
            return Err(JointStateError::Mismatch {
                names: msg.name.len(),
                positions: msg.position.len(),
            });
        }
        for (slot, want) in self.scratch.iter_mut().zip(&self.names) {
            let i = msg
                .name
                .iter()
                .position(|n| n == want)
                .ok_or_else(|| JointStateError::MissingJoint(want.clone()))?;
            let value = msg.position[i];
            if !value.is_finite() {
                return Err(JointStateError::NonFinite {
                    joint: want.clone(),
                    value,
                });
            }
            *slot = value;
        }
        self.positions.copy_from_slice(&self.scratch);
        self.source = Source::Received(now);
        Ok(())
    }

    /// The joints to plan from at `now`, unless there are none yet or the
    /// last state is older than `timeout` s.
    pub fn current(&self, now: Instant, timeout: f64) -> Result<&[f64], Rejection> {
        match self.source {
            Source::Nothing => Err(Rejection::NoJointState),
            Source::AssumedHome => Ok(&self.positions),
            Source::Received(at) => {
                let age = now.saturating_duration_since(at).as_secs_f64();
                if age > timeout {
                    Err(Rejection::StaleJointState { age, timeout })
                } else {
                    Ok(&self.positions)
                }
            }
        }
    }

    /// Whether any joint state has arrived.
    pub fn has_received(&self) -> bool {
        matches!(self.source, Source::Received(_))
    }
}

/// How targets become trajectories.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerConfig {
    pub limits: MotionLimits,
    /// The answer must put the tool this close to the target, m; farther
    /// means unreachable.
    pub max_error: f64,
    /// When set, only targets in this frame are accepted.
    pub frame: Option<String>,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            limits: MotionLimits::default(),
            max_error: 1e-3,
            frame: None,
        }
    }
}

/// Solves targets with the robot's [`Cascade`]: the primary solver (the
/// network, usually refined), the primary stepped along the line to a far
/// target, damped least squares with restarts; an answer missing by more
/// than `max_error` is unreachable. Then plans the move.
pub struct Planner {
    robot: Robot,
    cascade: Cascade,
    config: PlannerConfig,
    answer: Vec<f64>,
}

impl Planner {
    pub fn new(
        robot: &Robot,
        primary: Box<dyn Solver + Send>,
        config: PlannerConfig,
    ) -> Result<Planner, Ros2Error> {
        config.limits.validate()?;
        if !(config.max_error.is_finite() && config.max_error > 0.0) {
            return Err(crate::error::TrajectoryError::BadLimit {
                name: "max error",
                value: config.max_error,
            }
            .into());
        }
        let cascade = Cascade::new(robot, primary, config.max_error)?;
        Ok(Planner {
            robot: robot.clone(),
            cascade,
            config,
            answer: vec![0.0; robot.dof()],
        })
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// Joints that reach `target` from `current`, inside the limits (the
    /// cascade's), and the stage that found them.
    pub fn solve(
        &mut self,
        target: Vec3,
        current: &[f64],
    ) -> Result<(&[f64], SolvedBy), Rejection> {
        let [x, y, z] = target;
        let info = match self.cascade.solve_into(target, current, &mut self.answer) {
            Ok(info) => info,
            Err(IkError::NonFiniteTarget { .. }) => return Err(Rejection::NonFinite { x, y, z }),
            Err(IkError::OutOfReach {
                distance_m,
                reach_m,
                ..
            }) => {
                return Err(Rejection::OutOfReach {
                    x,
                    y,
                    z,
                    distance_m,
                    reach_m,
                });
            }
            Err(e) => return Err(Rejection::Solver(e.to_string())),
        };
        match self.cascade.last_stage() {
            Some(by) if info.converged => Ok((&self.answer, by)),
            _ => Err(Rejection::Unreachable {
                x,
                y,
                z,
                residual: info.residual,
                allowed: self.config.max_error,
            }),
        }
    }

    /// Checks the target's frame against the configured one.
    pub fn check_frame(&self, frame: &str) -> Result<(), Rejection> {
        match &self.config.frame {
            Some(want) if want != frame => Err(Rejection::WrongFrame {
                got: frame.to_string(),
                want: want.clone(),
            }),
            _ => Ok(()),
        }
    }

    /// The trajectory from `current` to `target`: solve, a smooth move
    /// under the velocity cap, the safety gate.
    pub fn plan(
        &mut self,
        target: Vec3,
        current: &[f64],
    ) -> Result<(JointTrajectory, SolvedBy), Rejection> {
        let limits = self.config.limits;
        let from = {
            let mut q = current.to_vec();
            self.robot.clamp(&mut q);
            q
        };
        let (goal, by) = self.solve(target, current)?;
        let knots = trajectory::point_to_point(&from, goal, &limits);
        let message = trajectory::to_message(&self.robot, &knots);
        trajectory::check_outgoing(&self.robot, &message, limits.max_joint_velocity)?;
        Ok((message, by))
    }

    /// The trajectory drawing `points` from `current`: every point solved
    /// from the previous answer (the first from `current`), an approach
    /// to the first point, then the points spaced evenly over `duration`
    /// s (longer where the velocity cap needs it). Fails, sending
    /// nothing, if any point is unreachable.
    pub fn plan_path(
        &mut self,
        points: &[Vec3],
        current: &[f64],
        duration: f64,
    ) -> Result<(JointTrajectory, PathPlan), Ros2Error> {
        if points.len() < 2 {
            return Err(Ros2Error::Path(format!(
                "a path needs at least 2 points, got {}",
                points.len()
            )));
        }
        if !(duration.is_finite() && duration > 0.0) {
            return Err(Ros2Error::Path(format!(
                "the path duration must be a positive number of seconds, got {duration}"
            )));
        }
        let limits = self.config.limits;
        let mut from = current.to_vec();
        self.robot.clamp(&mut from);
        let mut waypoints: Vec<Vec<f64>> = Vec::with_capacity(points.len());
        let mut fallbacks = 0;
        let mut worst = 0.0f64;
        let mut prev = from.clone();
        for (index, &p) in points.iter().enumerate() {
            let (q, by) = self
                .solve(p, &prev)
                .map_err(|e| Ros2Error::Path(format!("path point {index} ({:?}): {e}", p)))?;
            if by == SolvedBy::Fallback {
                fallbacks += 1;
            }
            prev.copy_from_slice(q);
            let err = nik_kinematics::distance(self.robot.fk(&prev).unwrap_or([f64::NAN; 3]), p);
            worst = worst.max(err);
            waypoints.push(prev.clone());
        }
        let dt = duration / (points.len() - 1) as f64;
        let knots = trajectory::through_waypoints(&from, &waypoints, dt, &limits);
        let message = trajectory::to_message(&self.robot, &knots);
        trajectory::check_outgoing(&self.robot, &message, limits.max_joint_velocity)?;
        let total = knots.last().map_or(0.0, |k| k.time);
        let approach = knots
            .get(trajectory::MOVE_SAMPLES - 1)
            .map_or(0.0, |k| k.time);
        Ok((
            message,
            PathPlan {
                points: points.len(),
                fallbacks,
                max_error_m: worst,
                approach_seconds: approach,
                total_seconds: total,
            },
        ))
    }
}

/// What `plan_path` planned.
#[derive(Debug, Clone, PartialEq)]
pub struct PathPlan {
    pub points: usize,
    /// Points the network missed and the exact solver answered.
    pub fallbacks: usize,
    pub max_error_m: f64,
    pub approach_seconds: f64,
    pub total_seconds: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::Header;
    use nik_kinematics::{ClosedForm, preset};
    use std::time::Duration;

    fn sim() -> Robot {
        preset("sim").unwrap()
    }

    fn state(names: &[&str], positions: &[f64]) -> JointState {
        JointState {
            header: Header::default(),
            name: names.iter().map(|s| s.to_string()).collect(),
            position: positions.to_vec(),
            velocity: vec![],
            effort: vec![],
        }
    }

    /// A primary solver that is deliberately poor (answers the current
    /// joints), so every real move must come from the fallback.
    struct Stay(usize);
    impl Solver for Stay {
        fn name(&self) -> &str {
            "stay"
        }
        fn dof(&self) -> usize {
            self.0
        }
        fn solve_into(
            &mut self,
            target: Vec3,
            current: &[f64],
            out: &mut [f64],
        ) -> Result<nik_kinematics::SolveInfo, nik_kinematics::IkError> {
            out.copy_from_slice(current);
            Ok(nik_kinematics::SolveInfo {
                residual: nik_kinematics::distance([0.0; 3], target) + 1.0,
                iterations: 0,
                converged: true,
            })
        }
    }

    fn exact_planner(robot: &Robot) -> Planner {
        let cf = ClosedForm::new(robot).unwrap();
        Planner::new(robot, Box::new(cf), PlannerConfig::default()).unwrap()
    }

    #[test]
    fn joint_states_are_matched_by_name_not_position() {
        let robot = sim();
        let names = robot.joint_names().to_vec();
        let mut t = JointStateTracker::new(&robot, false);
        let now = Instant::now();
        assert_eq!(t.current(now, 1.0), Err(Rejection::NoJointState));
        // Reversed, with an extra gripper joint in the middle.
        let msg = state(
            &[&names[2], "gripper", &names[1], &names[0]],
            &[0.3, 9.0, 0.2, 0.1],
        );
        t.update(&msg, now).unwrap();
        assert_eq!(t.current(now, 1.0).unwrap(), &[0.1, 0.2, 0.3]);
        // A message without joint 2 is refused and changes nothing.
        let bad = state(&[&names[0], &names[2]], &[5.0, 5.0]);
        assert_eq!(
            t.update(&bad, now),
            Err(JointStateError::MissingJoint(names[1].clone()))
        );
        assert_eq!(t.current(now, 1.0).unwrap(), &[0.1, 0.2, 0.3]);
        let nan = state(&[&names[0], &names[1], &names[2]], &[0.0, f64::NAN, 0.0]);
        assert!(matches!(
            t.update(&nan, now),
            Err(JointStateError::NonFinite { .. })
        ));
    }

    #[test]
    fn stale_states_stop_output_and_fresh_ones_resume_it() {
        let robot = sim();
        let names: Vec<&str> = robot.joint_names().iter().map(|s| s.as_str()).collect();
        let mut t = JointStateTracker::new(&robot, false);
        let t0 = Instant::now();
        t.update(&state(&names, &[0.0, 0.1, 0.2]), t0).unwrap();
        let later = t0 + Duration::from_millis(700);
        assert!(matches!(
            t.current(later, 0.5),
            Err(Rejection::StaleJointState { .. })
        ));
        t.update(&state(&names, &[0.0, 0.1, 0.2]), later).unwrap();
        assert!(t.current(later, 0.5).is_ok());
    }

    #[test]
    fn assume_home_plans_from_home_before_any_state() {
        let robot = sim();
        let t = JointStateTracker::new(&robot, true);
        assert_eq!(t.current(Instant::now(), 0.5).unwrap(), robot.home());
        assert!(!t.has_received());
    }

    #[test]
    fn reachable_targets_give_trajectories_that_end_on_the_target() {
        let robot = sim();
        let mut planner = exact_planner(&robot);
        let goal = [0.2, 1.0, 1.2];
        let target = robot.fk(&goal).unwrap();
        let (m, _) = planner.plan(target, robot.home()).unwrap();
        let last = m.points.last().unwrap();
        let reached = robot.fk(&last.positions).unwrap();
        assert!(nik_kinematics::distance(reached, target) < 1e-9);
        assert_eq!(m.joint_names, robot.joint_names());
    }

    #[test]
    fn non_finite_and_unreachable_targets_are_rejected() {
        let robot = sim();
        let mut planner = exact_planner(&robot);
        for bad in [[f64::NAN, 0.0, 0.1], [0.0, f64::INFINITY, 0.1]] {
            assert!(matches!(
                planner.plan(bad, robot.home()),
                Err(Rejection::NonFinite { .. })
            ));
        }
        assert!(matches!(
            planner.plan([10.0, 0.0, 0.0], robot.home()),
            Err(Rejection::OutOfReach { reach_m, .. }) if (reach_m - robot.summed_reach()).abs() < 1e-12
        ));
        // Within reach, outside the workspace (sim's base joint turns ±90°
        // only): every solver tried, then unreachable.
        assert!(matches!(
            planner.plan([0.0, -0.3, 0.0], robot.home()),
            Err(Rejection::Unreachable { .. })
        ));
    }

    #[test]
    fn a_poor_primary_is_rescued_by_the_fallback() {
        let robot = sim();
        let mut planner =
            Planner::new(&robot, Box::new(Stay(3)), PlannerConfig::default()).unwrap();
        let goal = [0.5, 0.9, 1.4];
        let target = robot.fk(&goal).unwrap();
        let (q, by) = planner.solve(target, robot.home()).unwrap();
        assert_eq!(by, SolvedBy::Fallback);
        assert!(nik_kinematics::distance(robot.fk(q).unwrap(), target) < 1e-6);
    }

    /// A stand-in for the network: exact for small moves (within 2 cm of
    /// the tool's present position), useless beyond.
    struct LocalOnly(Robot, ClosedForm);
    impl Solver for LocalOnly {
        fn name(&self) -> &str {
            "local"
        }
        fn dof(&self) -> usize {
            self.0.dof()
        }
        fn solve_into(
            &mut self,
            target: Vec3,
            current: &[f64],
            out: &mut [f64],
        ) -> Result<nik_kinematics::SolveInfo, nik_kinematics::IkError> {
            let here = self.0.fk(current)?;
            if nik_kinematics::distance(here, target) < 0.02 {
                self.1.solve_into(target, current, out)
            } else {
                out.copy_from_slice(current);
                Ok(nik_kinematics::SolveInfo {
                    residual: nik_kinematics::distance(here, target),
                    iterations: 0,
                    converged: true,
                })
            }
        }
    }

    #[test]
    fn far_targets_are_reached_by_stepping_the_primary() {
        let robot = sim();
        let local = LocalOnly(robot.clone(), ClosedForm::new(&robot).unwrap());
        let mut planner = Planner::new(&robot, Box::new(local), PlannerConfig::default()).unwrap();
        let target = robot.fk(&[0.4, 1.1, 1.2]).unwrap();
        let from = robot.home().to_vec();
        assert!(nik_kinematics::distance(robot.fk(&from).unwrap(), target) > 0.1);
        let (q, by) = planner.solve(target, &from).unwrap();
        assert_eq!(by, SolvedBy::Stepped);
        assert!(nik_kinematics::distance(robot.fk(q).unwrap(), target) < 1e-9);
        // Close targets need no steps.
        let near = robot.fk(&[0.01, 1.58, 1.56]).unwrap();
        assert_eq!(planner.solve(near, &from).unwrap().1, SolvedBy::Primary);
    }

    #[test]
    fn frames_are_checked_only_when_configured() {
        let robot = sim();
        let planner = exact_planner(&robot);
        assert!(planner.check_frame("anything").is_ok());
        let cf = ClosedForm::new(&robot).unwrap();
        let strict = Planner::new(
            &robot,
            Box::new(cf),
            PlannerConfig {
                frame: Some("base_link".into()),
                ..PlannerConfig::default()
            },
        )
        .unwrap();
        assert!(strict.check_frame("base_link").is_ok());
        assert!(strict.check_frame("world").is_err());
    }

    #[test]
    fn paths_pass_through_every_point() {
        let robot = sim();
        let mut planner = exact_planner(&robot);
        let points: Vec<Vec3> = (0..40)
            .map(|k| {
                let a = k as f64 / 39.0 * std::f64::consts::TAU;
                robot
                    .fk(&[0.3 + 0.2 * a.cos(), 1.2 + 0.1 * a.sin(), 1.3])
                    .unwrap()
            })
            .collect();
        let (m, plan) = planner.plan_path(&points, robot.home(), 4.0).unwrap();
        assert_eq!(plan.points, 40);
        assert!(plan.max_error_m < 1e-9);
        assert!(plan.total_seconds >= 4.0 + plan.approach_seconds - 1e-9);
        let path_knots = &m.points[trajectory::MOVE_SAMPLES - 1..];
        for (k, p) in path_knots.iter().zip(&points) {
            let reached = robot.fk(&k.positions).unwrap();
            assert!(nik_kinematics::distance(reached, *p) < 1e-9);
        }
        let mut bad = points.clone();
        bad[7] = [5.0, 5.0, 5.0];
        let e = planner.plan_path(&bad, robot.home(), 4.0).unwrap_err();
        assert!(e.to_string().contains("path point 7"), "{e}");
    }
}
