//! The node's decisions about targets, free of DDS so they can be tested
//! directly: whether a target may move the arm (finite, in reach, in the
//! right frame), the answer the solvers give for it, judged by FK against
//! the node's acceptance, and the trajectory that moves the arm there.
//!
//! The solvers themselves are not chosen here: the node is given one for
//! position targets and one for full poses (nik's CLI builds them from
//! nik-infer's solver registry, the same solvers `nik ik` and `nik eval`
//! run under the same names), and this module only asks them.

use nik_kinematics::transform::angle_between;
use nik_kinematics::{IkError, Pose, Robot, Solver, Vec3};

use crate::error::{Rejection, Ros2Error};
use crate::msg::JointTrajectory;
use crate::trajectory::{self, MotionLimits};

/// Default [`PlannerConfig::max_orientation_error`], rad (about 0.6°).
pub const MAX_ORIENTATION_ERROR_RAD: f64 = 0.01;

/// Which solver, and which of its stages, produced an answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SolvedBy {
    /// The solver's name (`cascade`, `global`, …).
    pub solver: String,
    /// The stage that answered ([`Solver::stage`]), for staged solvers.
    pub stage: Option<&'static str>,
    /// Whether the target was a full pose.
    pub pose: bool,
}

impl SolvedBy {
    /// How the logs name it.
    pub fn label(&self) -> String {
        match (self.solver.as_str(), self.stage, self.pose) {
            ("cascade", Some("primary"), false) => "the network".into(),
            ("cascade", Some("stepped"), false) => "the network in steps".into(),
            ("cascade", Some("fallback"), false) => "the exact fallback (dls)".into(),
            ("cascade", Some(stage), true) => format!(
                "the learned pose cascade ({})",
                match stage {
                    "warm" => "the network",
                    "table" => "its cold-start table",
                    _ => "global restarts",
                }
            ),
            ("global", Some("current"), _) => "damped least squares".into(),
            ("global", Some("restart"), _) => "global restarts".into(),
            (name, Some(stage), _) => format!("{name} ({stage})"),
            (name, None, _) => name.to_string(),
        }
    }

    /// The network reached a far position target by stepping along the
    /// line to it.
    pub fn is_stepped(&self) -> bool {
        self.stage == Some("stepped")
    }

    /// The first stage missed and a last resort answered: the cascade's
    /// exact fallback, or restarts.
    pub fn is_fallback(&self) -> bool {
        matches!(self.stage, Some("fallback" | "restart"))
    }

    /// Seeded restarts answered (`global`'s, or the pose cascade's last
    /// stage).
    pub fn is_restarts(&self) -> bool {
        self.stage == Some("restart") || (self.pose && self.stage == Some("fallback"))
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
            max_error: nik_kinematics::CASCADE_MAX_ERROR_M, // what the position cascade accepts by default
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

/// Solves targets and plans the moves: position targets with the
/// `position` solver, full poses with the `pose` solver, each answer
/// clamped into the limits and measured by FK. An answer missing by more
/// than `max_error` (or, for a pose, turned by more than
/// `max_orientation_error`) is unreachable and nothing is planned.
pub struct Planner {
    robot: Robot,
    position: Box<dyn Solver + Send>,
    pose: Box<dyn Solver + Send>,
    config: PlannerConfig,
    answer: Vec<f64>,
    start: Vec<f64>,
}

impl Planner {
    /// A planner asking `position` for position targets and `pose` for
    /// full poses (it must solve poses; see [`Solver::solve_pose_into`]).
    ///
    /// # Errors
    /// Bad motion settings, or a solver for another joint count.
    pub fn new(
        robot: &Robot,
        position: Box<dyn Solver + Send>,
        pose: Box<dyn Solver + Send>,
        config: PlannerConfig,
    ) -> Result<Planner, Ros2Error> {
        config.validate()?;
        for solver in [&position, &pose] {
            if solver.dof() != robot.dof() {
                return Err(IkError::WrongJointCount {
                    expected: robot.dof(),
                    got: solver.dof(),
                }
                .into());
            }
        }
        Ok(Planner {
            robot: robot.clone(),
            position,
            pose,
            config,
            answer: vec![0.0; robot.dof()],
            start: vec![0.0; robot.dof()],
        })
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// What solves the targets, for the startup log.
    pub fn describe(&self) -> String {
        let what = |name: &str, pose: bool| match (name, pose) {
            ("cascade", false) => "the network's cascade (the network, stepped along the line to \
                                   far targets, damped least squares with restarts last)"
                .to_string(),
            ("cascade", true) => "the learned pose cascade (the pose network from the current \
                                  joints, its cold-start table, then global restarts)"
                .to_string(),
            ("global", _) => "global (damped least squares from the current joints, then \
                              seeded restarts)"
                .to_string(),
            (name, _) => name.to_string(),
        };
        let (pose, position) = (self.pose.name(), self.position.name());
        if pose == "global" && position == "global" {
            return format!(
                "no model: solving position and pose targets with {}",
                what("global", false)
            );
        }
        format!(
            "solving pose targets with {}, position targets with {}",
            what(pose, true),
            what(position, false)
        )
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
    /// rounding may put it just outside), or says why it is no joint
    /// vector of this arm.
    fn set_start(&mut self, current: &[f64]) -> Result<(), Rejection> {
        self.robot
            .check_dof(current)
            .map_err(|e| Rejection::Solver(e.to_string()))?;
        self.start.copy_from_slice(current);
        self.robot.clamp(&mut self.start);
        Ok(())
    }

    /// Joints that reach `target` from `current`, inside the limits, and
    /// the solver that found them.
    pub fn solve(
        &mut self,
        target: Vec3,
        current: &[f64],
    ) -> Result<(&[f64], SolvedBy), Rejection> {
        let [x, y, z] = target;
        self.check_position(target)?;
        self.set_start(current)?;
        match self
            .position
            .solve_into(target, &self.start, &mut self.answer)
        {
            Ok(_) => {}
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
        }
        let by = SolvedBy {
            solver: self.position.name().to_string(),
            stage: self.position.stage(),
            pose: false,
        };
        self.robot.clamp(&mut self.answer);
        // A claim of convergence is not taken on trust: FK decides.
        let miss = match self.robot.fk(&self.answer) {
            Ok(p) if p.iter().all(|v| v.is_finite()) => nik_kinematics::distance(p, target),
            _ => f64::INFINITY,
        };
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

    /// Joints that put the tool at the full pose `target` from
    /// `current`, inside the limits, and the solver that found them.
    pub fn solve_pose(
        &mut self,
        target: &Pose,
        current: &[f64],
    ) -> Result<(&[f64], SolvedBy), Rejection> {
        let [x, y, z] = target.translation;
        self.check_position(target.translation)?;
        self.set_start(current)?;
        self.pose
            .solve_pose_into(target, &self.start, &mut self.answer)
            .map_err(|e| Rejection::Solver(e.to_string()))?;
        let by = SolvedBy {
            solver: self.pose.name().to_string(),
            stage: self.pose.stage(),
            pose: true,
        };
        self.robot.clamp(&mut self.answer);
        let (residual_m, residual_rad) = self.pose_miss(&self.answer, target);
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

    /// The trajectory from `current` to `target`: solve, a smooth move
    /// under the velocity cap, the safety gate.
    pub fn plan(
        &mut self,
        target: Vec3,
        current: &[f64],
    ) -> Result<(JointTrajectory, SolvedBy), Rejection> {
        let (_, by) = self.solve(target, current)?;
        // The solve's start is the current joints clamped into the limits.
        let message = self.move_to(&self.start, &self.answer)?;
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
        let (_, by) = self.solve_pose(target, current)?;
        // The solve's start is the current joints clamped into the limits.
        let message = self.move_to(&self.start, &self.answer)?;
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
            if by.is_fallback() {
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
mod tests;
