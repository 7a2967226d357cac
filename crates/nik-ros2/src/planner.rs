//! The node's decisions, free of DDS so they can be tested directly:
//! which joint state is current, whether a target may move the arm, and
//! the trajectory that moves it.

use std::time::Instant;

use nik_kinematics::transform::angle_between;
use nik_kinematics::{
    Cascade, Global, GlobalConfig, IkError, Pose, PoseDls, PoseDlsConfig, Robot, Solver, Stage,
    Vec3,
};

use crate::error::{JointStateError, Rejection, Ros2Error};
use crate::msg::{JointState, JointTrajectory};
use crate::trajectory::{self, MotionLimits};

pub use nik_kinematics::{FALLBACK_RESTARTS, MAX_STEPS, STEP_FRACTION};

/// Position tolerance of the exact solvers (pose targets, and position
/// targets without a model), m: far inside any `max_error`, so what they
/// accept is as exact as the arm's FK.
pub const EXACT_TOLERANCE_M: f64 = 1e-6;
/// Orientation tolerance of the exact solvers, rad.
pub const EXACT_TOLERANCE_RAD: f64 = 1e-5;
/// Default [`PlannerConfig::max_orientation_error`], rad (about 0.6°).
pub const MAX_ORIENTATION_ERROR_RAD: f64 = 0.01;

/// Which solver produced an answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolvedBy {
    /// The primary solver (the network) from the current joints.
    Primary,
    /// The primary stepped along the line to a far target.
    Stepped,
    /// The cascade's last resort: damped least squares with restarts.
    Fallback,
    /// Damped least squares ([`PoseDls`]) from the current joints.
    Dls,
    /// [`PoseDls`] from seeded, stratified restarts ([`Global`]): the run
    /// from the current joints did not converge.
    Global,
    /// The learned pose solver (a pose network's cascade: the network from
    /// the current joints, its cold-start table, then restarts).
    Learned,
}

impl From<Stage> for SolvedBy {
    fn from(stage: Stage) -> SolvedBy {
        match stage {
            Stage::Primary => SolvedBy::Primary,
            Stage::Stepped => SolvedBy::Stepped,
            Stage::Fallback => SolvedBy::Fallback,
        }
    }
}

impl SolvedBy {
    /// How the logs name it.
    pub fn label(self) -> &'static str {
        match self {
            SolvedBy::Primary => "the network",
            SolvedBy::Stepped => "the network in steps",
            SolvedBy::Fallback => "the exact fallback (dls)",
            SolvedBy::Dls => "damped least squares",
            SolvedBy::Global => "global restarts",
            SolvedBy::Learned => "the learned pose cascade",
        }
    }
}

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
    /// A pose target's answer must turn the tool this close to the
    /// target orientation, rad; farther means unreachable.
    pub max_orientation_error: f64,
    /// When set, only targets in this frame are accepted.
    pub frame: Option<String>,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            limits: MotionLimits::default(),
            max_error: 1e-3,
            max_orientation_error: MAX_ORIENTATION_ERROR_RAD,
            frame: None,
        }
    }
}

impl PlannerConfig {
    /// The limits are positive and finite, `max_error` a positive finite
    /// length, `max_orientation_error` an angle in (0, pi].
    pub fn validate(&self) -> Result<(), Ros2Error> {
        self.limits.validate()?;
        let bad = |name, value| -> Result<(), Ros2Error> {
            Err(crate::error::TrajectoryError::BadLimit { name, value }.into())
        };
        if !(self.max_error.is_finite() && self.max_error > 0.0) {
            return bad("max error", self.max_error);
        }
        let o = self.max_orientation_error;
        if !(o.is_finite() && o > 0.0 && o <= std::f64::consts::PI) {
            return Err(Ros2Error::Path(format!(
                "the max orientation error must be an angle in (0, pi] rad, got {o}"
            )));
        }
        Ok(())
    }
}

/// Solves targets and plans the moves.
///
/// Position targets: with a model, the robot's [`Cascade`] (the network,
/// usually refined; the network stepped along the line to a far target;
/// damped least squares with restarts); without one ([`Planner::exact`]),
/// [`PoseDls`] on the position rows from the current joints, then
/// [`Global`] restarts if that did not converge. Pose targets: with a pose
/// network ([`Planner::with_pose_solver`]) its learned cascade, which needs
/// no joint-state guess; otherwise [`PoseDls`] from the current joints;
/// then, if that did not converge, [`Global`]. An answer missing by more than `max_error`
/// (or, for a pose, turned by more than `max_orientation_error`) is
/// unreachable.
pub struct Planner {
    robot: Robot,
    /// `None`: no model, position targets go to the exact solvers.
    cascade: Option<Cascade>,
    local: PoseDls<Robot>,
    global: Global<Robot>,
    /// The learned pose solver for pose targets, when the model is a pose
    /// network (`None`: the exact ones).
    pose: Option<Box<dyn Solver + Send>>,
    config: PlannerConfig,
    answer: Vec<f64>,
    other: Vec<f64>,
    start: Vec<f64>,
}

impl Planner {
    /// A planner whose position targets go to `primary` (the network) in
    /// the robot's [`Cascade`].
    pub fn new(
        robot: &Robot,
        primary: Box<dyn Solver + Send>,
        config: PlannerConfig,
    ) -> Result<Planner, Ros2Error> {
        config.validate()?;
        let cascade = Cascade::new(robot, primary, config.max_error)?;
        Planner::build(robot, Some(cascade), config)
    }

    /// A planner without a model: every target is solved by the exact
    /// solvers ([`PoseDls`] from the current joints, then [`Global`]).
    pub fn exact(robot: &Robot, config: PlannerConfig) -> Result<Planner, Ros2Error> {
        config.validate()?;
        Planner::build(robot, None, config)
    }

    fn build(
        robot: &Robot,
        cascade: Option<Cascade>,
        config: PlannerConfig,
    ) -> Result<Planner, Ros2Error> {
        let tight = |c: PoseDlsConfig| PoseDlsConfig {
            position_tolerance: EXACT_TOLERANCE_M,
            orientation_tolerance: EXACT_TOLERANCE_RAD,
            ..c
        };
        let local = tight(PoseDlsConfig::default());
        local.validate()?;
        let g = GlobalConfig::default();
        let global = Global::new(
            robot.clone(),
            GlobalConfig {
                local: tight(g.local),
                ..g
            },
        )?;
        let n = robot.dof();
        Ok(Planner {
            robot: robot.clone(),
            cascade,
            local: PoseDls::new(robot.clone(), local),
            global,
            pose: None,
            config,
            answer: vec![0.0; n],
            other: vec![0.0; n],
            start: vec![0.0; n],
        })
    }

    /// Pose targets go to `solver` (a pose network's cascade, which needs
    /// no good current joints) before the exact solvers; position targets
    /// stay as they were.
    ///
    /// # Errors
    /// A solver for another joint count.
    pub fn with_pose_solver(
        mut self,
        solver: Box<dyn Solver + Send>,
    ) -> Result<Planner, Ros2Error> {
        if solver.dof() != self.robot.dof() {
            return Err(IkError::WrongJointCount {
                expected: self.robot.dof(),
                got: solver.dof(),
            }
            .into());
        }
        self.pose = Some(solver);
        Ok(self)
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// Whether position targets go to a network (a model was given).
    pub fn has_model(&self) -> bool {
        self.cascade.is_some()
    }

    /// What solves the targets, for the startup log.
    pub fn describe(&self) -> &'static str {
        if self.pose.is_some() {
            "solving pose targets with the learned pose cascade (the pose network from the \
             current joints, its cold-start table, then global restarts), position targets \
             with damped least squares from the current joints, then global restarts"
        } else if self.has_model() {
            "solving position targets with the network (stepped along the line to far \
             targets, damped least squares with restarts last), pose targets with damped \
             least squares from the current joints, then global restarts"
        } else {
            "no model: solving position and pose targets with the exact solvers, damped \
             least squares from the current joints, then global restarts"
        }
    }

    /// Checks that `target` is finite and within the arm's reach plus
    /// `max_error`.
    fn check_position(&self, target: Vec3) -> Result<(), Rejection> {
        let [x, y, z] = target;
        if target.iter().any(|v| !v.is_finite()) {
            return Err(Rejection::NonFinite { x, y, z });
        }
        let distance_m = (x * x + y * y + z * z).sqrt();
        let reach_m = self.robot.summed_reach();
        if distance_m > reach_m + self.config.max_error {
            return Err(Rejection::OutOfReach {
                x,
                y,
                z,
                distance_m,
                reach_m,
            });
        }
        Ok(())
    }

    /// Sets `start` to `current` clamped into the limits (a joint state's
    /// rounding may put it just outside).
    fn set_start(&mut self, current: &[f64]) -> Result<(), Rejection> {
        self.robot
            .check_dof(current)
            .map_err(|e| Rejection::Solver(e.to_string()))?;
        self.start.copy_from_slice(current);
        self.robot.clamp(&mut self.start);
        Ok(())
    }

    /// How far the tool at `q` is from `target` (infinite where FK fails).
    fn miss(&self, q: &[f64], target: Vec3) -> f64 {
        match self.robot.fk(q) {
            Ok(p) if p.iter().all(|v| v.is_finite()) => nik_kinematics::distance(p, target),
            _ => f64::INFINITY,
        }
    }

    /// Joints that reach `target` from `current`, inside the limits, and
    /// the solver that found them.
    pub fn solve(
        &mut self,
        target: Vec3,
        current: &[f64],
    ) -> Result<(&[f64], SolvedBy), Rejection> {
        let [x, y, z] = target;
        let Some(cascade) = self.cascade.as_mut() else {
            return self.solve_exact(target, current);
        };
        let info = match cascade.solve_into(target, current, &mut self.answer) {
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
        match cascade.last_stage() {
            Some(by) if info.converged => Ok((&self.answer, by.into())),
            _ => Err(Rejection::Unreachable {
                x,
                y,
                z,
                residual: info.residual,
                allowed: self.config.max_error,
            }),
        }
    }

    /// A position target without a model: [`PoseDls`] (position rows)
    /// from the current joints, [`Global`] if that did not converge; the
    /// closer answer.
    fn solve_exact(
        &mut self,
        target: Vec3,
        current: &[f64],
    ) -> Result<(&[f64], SolvedBy), Rejection> {
        let [x, y, z] = target;
        self.check_position(target)?;
        self.set_start(current)?;
        let info = self
            .local
            .solve_into(target, &self.start, &mut self.answer)
            .map_err(|e| Rejection::Solver(e.to_string()))?;
        self.robot.clamp(&mut self.answer);
        let mut miss = self.miss(&self.answer, target);
        let mut by = SolvedBy::Dls;
        if !(info.converged && miss <= self.config.max_error) {
            self.global
                .solve_into(target, &self.start, &mut self.other)
                .map_err(|e| Rejection::Solver(e.to_string()))?;
            self.robot.clamp(&mut self.other);
            let other = self.miss(&self.other, target);
            if other < miss {
                std::mem::swap(&mut self.answer, &mut self.other);
                miss = other;
                by = SolvedBy::Global;
            }
        }
        if miss <= self.config.max_error {
            Ok((&self.answer, by))
        } else {
            Err(Rejection::Unreachable {
                x,
                y,
                z,
                residual: miss,
                allowed: self.config.max_error,
            })
        }
    }

    /// The pose of a target given as a position and a quaternion
    /// `[qx, qy, qz, qw]` (normalised here), or why it is not one.
    pub fn pose_target(position: Vec3, quaternion: [f64; 4]) -> Result<Pose, Rejection> {
        let [x, y, z] = position;
        if position.iter().any(|v| !v.is_finite()) {
            return Err(Rejection::NonFinite { x, y, z });
        }
        Pose::from_quaternion(position, quaternion).map_err(|e| match e {
            IkError::BadQuaternion { reason, .. } => {
                let [qx, qy, qz, qw] = quaternion;
                Rejection::BadOrientation {
                    qx,
                    qy,
                    qz,
                    qw,
                    reason,
                }
            }
            e => Rejection::Solver(e.to_string()),
        })
    }

    /// Position and orientation errors of the tool at `q` from `target`
    /// (infinite where FK fails).
    fn pose_miss(&self, q: &[f64], target: &Pose) -> (f64, f64) {
        match self.robot.fk_pose(q) {
            Ok(p) if p.translation.iter().all(|v| v.is_finite()) => (
                nik_kinematics::distance(p.translation, target.translation),
                angle_between(&target.rotation, &p.rotation),
            ),
            _ => (f64::INFINITY, f64::INFINITY),
        }
    }

    /// Joints that put the tool at the full pose `target` from `current`:
    /// the learned pose solver where there is one, else [`PoseDls`] from
    /// the current joints; [`Global`] restarts if it did not converge; refused when the answer misses by more than
    /// `max_error` or turns by more than `max_orientation_error`.
    pub fn solve_pose(
        &mut self,
        target: &Pose,
        current: &[f64],
    ) -> Result<(&[f64], SolvedBy), Rejection> {
        let [x, y, z] = target.translation;
        self.check_position(target.translation)?;
        self.set_start(current)?;
        let solver = |e: IkError| Rejection::Solver(e.to_string());
        let (info, mut by) = match &mut self.pose {
            Some(learned) => (
                learned
                    .solve_pose_into(target, &self.start, &mut self.answer)
                    .map_err(solver)?,
                SolvedBy::Learned,
            ),
            None => (
                self.local
                    .solve_pose_into(target, &self.start, &mut self.answer)
                    .map_err(solver)?,
                SolvedBy::Dls,
            ),
        };
        self.robot.clamp(&mut self.answer);
        let mut miss = self.pose_miss(&self.answer, target);
        // A claim of convergence is not taken on trust: FK decides.
        let within = |(m, r): (f64, f64)| {
            m <= self.config.max_error && r <= self.config.max_orientation_error
        };
        if !info.converged || !within(miss) {
            self.global
                .solve_pose_into(target, &self.start, &mut self.other)
                .map_err(solver)?;
            self.robot.clamp(&mut self.other);
            let other = self.pose_miss(&self.other, target);
            let merit = |(m, r): (f64, f64)| m * m + r * r;
            if merit(other) < merit(miss) {
                std::mem::swap(&mut self.answer, &mut self.other);
                miss = other;
                by = SolvedBy::Global;
            }
        }
        let (residual_m, residual_rad) = miss;
        if residual_m <= self.config.max_error && residual_rad <= self.config.max_orientation_error
        {
            Ok((&self.answer, by))
        } else {
            Err(Rejection::PoseUnreachable {
                x,
                y,
                z,
                residual_m,
                residual_rad,
                allowed_m: self.config.max_error,
                allowed_rad: self.config.max_orientation_error,
            })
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

    /// The move from `from` (clamped current joints) to `goal`: a smooth
    /// move under the velocity cap, through the safety gate.
    fn move_to(&self, from: &[f64], goal: &[f64]) -> Result<JointTrajectory, Rejection> {
        let limits = self.config.limits;
        let knots = trajectory::point_to_point(from, goal, &limits);
        let message = trajectory::to_message(&self.robot, &knots);
        trajectory::check_outgoing(&self.robot, &message, limits.max_joint_velocity)?;
        Ok(message)
    }

    fn clamped(&self, current: &[f64]) -> Vec<f64> {
        let mut q = current.to_vec();
        self.robot.clamp(&mut q);
        q
    }

    /// The trajectory from `current` to `target`: solve, a smooth move
    /// under the velocity cap, the safety gate.
    pub fn plan(
        &mut self,
        target: Vec3,
        current: &[f64],
    ) -> Result<(JointTrajectory, SolvedBy), Rejection> {
        let from = self.clamped(current);
        let (_, by) = self.solve(target, current)?;
        let message = self.move_to(&from, &self.answer)?;
        Ok((message, by))
    }

    /// The trajectory from `current` to the pose `target` (see
    /// [`Planner::pose_target`]): solved for the full pose, then planned
    /// exactly like a position target.
    pub fn plan_pose(
        &mut self,
        target: &Pose,
        current: &[f64],
    ) -> Result<(JointTrajectory, SolvedBy), Rejection> {
        let from = self.clamped(current);
        let (_, by) = self.solve_pose(target, current)?;
        let message = self.move_to(&from, &self.answer)?;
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
            if matches!(by, SolvedBy::Fallback | SolvedBy::Global) {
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
    /// Points the first solver missed and a fallback answered (the
    /// cascade's exact fallback, or global restarts without a model).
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

    fn six_axis() -> Robot {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/six-axis.urdf");
        Robot::from_urdf_file(std::path::Path::new(path), None, None).unwrap()
    }

    /// Position and orientation error of the tool at `q` from `target`.
    fn pose_error(robot: &Robot, q: &[f64], target: &Pose) -> (f64, f64) {
        let p = robot.fk_pose(q).unwrap();
        (
            nik_kinematics::distance(p.translation, target.translation),
            angle_between(&target.rotation, &p.rotation),
        )
    }

    #[test]
    fn without_a_model_position_targets_are_solved_exactly() {
        for robot in [sim(), six_axis()] {
            let mut planner = Planner::exact(&robot, PlannerConfig::default()).unwrap();
            assert!(!planner.has_model());
            assert!(planner.describe().starts_with("no model"));
            let mut goal = robot.home().to_vec();
            for (i, v) in goal.iter_mut().enumerate() {
                let (lo, hi) = robot.limit(i);
                *v = (*v + 0.2).clamp(lo, hi);
            }
            let target = robot.fk(&goal).unwrap();
            let (m, by) = planner.plan(target, robot.home()).unwrap();
            assert_eq!(by, SolvedBy::Dls, "{}", robot.name());
            let end = &m.points.last().unwrap().positions;
            assert!(nik_kinematics::distance(robot.fk(end).unwrap(), target) < 1e-6);
            assert_eq!(m.joint_names, robot.joint_names());
            assert!(matches!(
                planner.plan([9.0, 0.0, 0.0], robot.home()),
                Err(Rejection::OutOfReach { .. })
            ));
            assert!(matches!(
                planner.plan([f64::NAN, 0.0, 0.0], robot.home()),
                Err(Rejection::NonFinite { .. })
            ));
        }
    }

    #[test]
    fn pose_targets_are_reached_in_position_and_orientation() {
        let robot = six_axis();
        let mut planner = Planner::exact(&robot, PlannerConfig::default()).unwrap();
        let mut current = vec![0.2, 0.3, 0.4, 0.1, 0.5, 0.2];
        for k in 0..5 {
            let goal: Vec<f64> = current
                .iter()
                .map(|v| v + 0.05 * (k as f64 - 2.0))
                .collect();
            let want = robot.fk_pose(&goal).unwrap();
            let target = Planner::pose_target(want.translation, want.quaternion()).unwrap();
            let (m, by) = planner.plan_pose(&target, &current).unwrap();
            assert_eq!(by, SolvedBy::Dls);
            let end = m.points.last().unwrap().positions.clone();
            let (dp, dr) = pose_error(&robot, &end, &want);
            assert!(dp < 1e-6 && dr < 1e-5, "target {k}: {dp:e} m, {dr:e} rad");
            trajectory::check_outgoing(&robot, &m, planner.config().limits.max_joint_velocity)
                .unwrap();
            current = end;
        }
    }

    #[test]
    fn pose_targets_with_a_model_go_to_the_pose_solvers_too() {
        // The network (here a closed form) answers positions only: a pose
        // target is solved by damped least squares whatever the primary.
        let robot = sim();
        let mut planner = exact_planner(&robot);
        assert!(planner.has_model());
        let want = robot.fk_pose(&[0.3, 1.2, 1.4]).unwrap();
        let (q, by) = planner.solve_pose(&want, robot.home()).unwrap();
        assert!(matches!(by, SolvedBy::Dls | SolvedBy::Global));
        let (dp, dr) = pose_error(&robot, q, &want);
        assert!(dp < 1e-6 && dr < 1e-5, "{dp:e} m, {dr:e} rad");
    }

    /// A learned pose solver stand-in: answers `answer` whatever it is
    /// asked (right for one target, wrong for every other).
    struct Fixed(Vec<f64>);
    impl Solver for Fixed {
        fn name(&self) -> &str {
            "fixed"
        }
        fn dof(&self) -> usize {
            self.0.len()
        }
        fn solve_into(
            &mut self,
            _: Vec3,
            _: &[f64],
            out: &mut [f64],
        ) -> Result<nik_kinematics::SolveInfo, IkError> {
            out.copy_from_slice(&self.0);
            Ok(nik_kinematics::SolveInfo {
                residual: 0.0,
                iterations: 0,
                converged: true,
            })
        }
        fn solve_pose_into(
            &mut self,
            _: &Pose,
            _: &[f64],
            out: &mut [f64],
        ) -> Result<nik_kinematics::PoseSolveInfo, IkError> {
            out.copy_from_slice(&self.0);
            Ok(nik_kinematics::PoseSolveInfo {
                residual_m: 0.0,
                residual_rad: 0.0,
                iterations: 0,
                converged: true,
            })
        }
    }

    #[test]
    fn a_learned_pose_solver_answers_pose_targets_and_is_checked_by_fk() {
        let robot = six_axis();
        let goal = [2.5, 1.5, -2.0, 2.5, -1.5, 2.0];
        let want = robot.fk_pose(&goal).unwrap();
        let mut planner = Planner::exact(&robot, PlannerConfig::default())
            .unwrap()
            .with_pose_solver(Box::new(Fixed(goal.to_vec())))
            .unwrap();
        assert!(
            planner
                .describe()
                .starts_with("solving pose targets with the learned")
        );
        // From the limits, far from the answer: the learned solver's answer.
        let start: Vec<f64> = (0..6).map(|i| robot.limit(i).0).collect();
        let (q, by) = planner.solve_pose(&want, &start).unwrap();
        assert_eq!((q.to_vec(), by), (goal.to_vec(), SolvedBy::Learned));
        // Its claim is not taken on trust: an answer that misses the
        // target is measured by FK, and the global restarts take over.
        let near = [0.1, 0.2, 0.3, 0.1, 0.2, 0.3];
        let other = robot.fk_pose(&near).unwrap();
        let (q, by) = planner.solve_pose(&other, &near).unwrap();
        assert_eq!(by, SolvedBy::Global);
        let (dp, dr) = pose_error(&robot, q, &other);
        assert!(dp < 1e-6 && dr < 1e-5, "{dp:e} m, {dr:e} rad");
        // Position targets are not its business: damped least squares.
        let p = robot.fk(&[0.1, 0.2, 0.3, 0.1, 0.2, 0.3]).unwrap();
        let (_, by) = planner.plan(p, robot.home()).unwrap();
        assert_eq!(by, SolvedBy::Dls);
        // A solver for another arm is refused.
        let e = Planner::exact(&robot, PlannerConfig::default())
            .unwrap()
            .with_pose_solver(Box::new(Fixed(vec![0.0; 3])));
        assert!(e.is_err());
    }

    #[test]
    fn a_far_pose_target_is_found_by_the_global_restarts_when_needed() {
        // From a start at the joint limits, a pose on another branch: the
        // answer must reach it whichever solver finds it.
        let robot = six_axis();
        let mut planner = Planner::exact(&robot, PlannerConfig::default()).unwrap();
        let start: Vec<f64> = (0..6).map(|i| robot.limit(i).0).collect();
        let want = robot.fk_pose(&[2.5, 1.5, -2.0, 2.5, -1.5, 2.0]).unwrap();
        let (q, _) = planner.solve_pose(&want, &start).unwrap();
        let (dp, dr) = pose_error(&robot, q, &want);
        assert!(dp < 1e-6 && dr < 1e-5, "{dp:e} m, {dr:e} rad");
    }

    #[test]
    fn bad_orientations_and_unreachable_poses_are_rejected_with_the_reason() {
        let robot = six_axis();
        let mut planner = Planner::exact(&robot, PlannerConfig::default()).unwrap();
        let p = robot.fk(robot.home()).unwrap();
        for q in [
            [0.0; 4],
            [f64::NAN, 0.0, 0.0, 1.0],
            [0.0, f64::INFINITY, 0.0, 1.0],
        ] {
            let e = Planner::pose_target(p, q).unwrap_err();
            assert!(matches!(e, Rejection::BadOrientation { .. }), "{e}");
            assert!(e.to_string().contains("is not a rotation"), "{e}");
        }
        let e = Planner::pose_target([f64::NAN, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]).unwrap_err();
        assert!(matches!(e, Rejection::NonFinite { .. }), "{e}");
        // An unnormalised quaternion is a rotation: normalised, solved.
        let want = robot.fk_pose(&[0.1, 0.2, 0.3, 0.1, 0.2, 0.3]).unwrap();
        let doubled =
            Planner::pose_target(want.translation, want.quaternion().map(|v| 2.0 * v)).unwrap();
        assert!(planner.plan_pose(&doubled, robot.home()).is_ok());
        // The sim arm has 3 joints: the home position turned about x by
        // 1 rad is not a pose it can take.
        let sim = sim();
        let mut planner = Planner::exact(&sim, PlannerConfig::default()).unwrap();
        let p = sim.fk(sim.home()).unwrap();
        let (s, c) = (0.5f64.sin(), 0.5f64.cos());
        let turned = Planner::pose_target(p, [s, 0.0, 0.0, c]).unwrap();
        let e = planner.plan_pose(&turned, sim.home()).unwrap_err();
        match &e {
            Rejection::PoseUnreachable {
                residual_rad,
                allowed_rad,
                ..
            } => assert!(residual_rad > allowed_rad, "{e}"),
            other => panic!("{other}"),
        }
        assert!(e.to_string().contains("is unreachable"), "{e}");
    }

    #[test]
    fn motion_settings_are_checked() {
        let robot = sim();
        for bad in [0.0, -0.1, f64::NAN, 4.0] {
            let config = PlannerConfig {
                max_orientation_error: bad,
                ..PlannerConfig::default()
            };
            assert!(Planner::exact(&robot, config).is_err(), "{bad}");
        }
        let config = PlannerConfig {
            max_error: 0.0,
            ..PlannerConfig::default()
        };
        assert!(Planner::exact(&robot, config.clone()).is_err());
        assert!(PlannerConfig::default().validate().is_ok());
    }
}
