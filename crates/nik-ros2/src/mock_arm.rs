//! `nik ros2 mock-arm`: a stand-in for ros2_control's mock hardware with
//! a joint_trajectory_controller and a joint_state_broadcaster. It takes
//! trajectories on `/<controller>/joint_trajectory` and as
//! FollowJointTrajectory goals, follows them with the controller's cubic
//! spline from its current state, and publishes `/joint_states`. Given
//! the robot's URDF it also publishes it on `/robot_description` (reliable,
//! transient local, as robot_state_publisher does), so an IK node started
//! with `--robot-description` builds the same arm.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use nik_kinematics::Robot;
use ros2_client::action::{GetResultResponse, SendGoalResponse};
use ros2_client::action_msgs::{
    CancelGoalResponse, CancelGoalResponseEnum, GoalId, GoalInfo, GoalStatus, GoalStatusArray,
    GoalStatusEnum,
};
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::{RmwRequestId, ServiceMapping};

use crate::action;
use crate::error::Ros2Error;
use crate::ik_node::topic_label;
use crate::msg::{
    FollowJointTrajectoryFeedback, FollowJointTrajectoryResult, Header, JointState,
    JointTrajectory, JointTrajectoryPoint, StringMsg, Time, error_code,
};
use crate::node::{NetworkOptions, RosNode, latched, reliable};
use crate::trajectory::{Knot, knots_from_message, sample};

#[derive(Debug, Clone)]
pub struct MockArmConfig {
    pub node_name: String,
    pub controller: String,
    pub joint_states_topic: String,
    /// Joint-state publishing (and integration) rate, Hz.
    pub rate_hz: f64,
    /// Starting joints (the robot's home pose when `None`).
    pub initial: Option<Vec<f64>>,
    pub network: NetworkOptions,
    pub service_mapping: ServiceMapping,
    /// URDF text published once on `robot_description_topic` (transient
    /// local: later subscribers get it too); `None` publishes nothing.
    pub robot_description: Option<String>,
    pub robot_description_topic: String,
}

/// What the arm is doing.
struct Motion {
    started: Instant,
    start: Vec<f64>,
    knots: Vec<Knot>,
    goal: Option<(GoalId, Time)>,
}

/// A finished goal, kept so a late result request still gets its answer.
struct Finished {
    id: GoalId,
    stamp: Time,
    status: GoalStatusEnum,
    result: FollowJointTrajectoryResult,
}

/// Finished goals remembered (older ones are forgotten).
const FINISHED_KEPT: usize = 64;

#[derive(Debug, Clone, Default, PartialEq)]
pub struct MockStats {
    pub trajectories: u64,
    pub goals: u64,
    pub rejected: u64,
    pub joint_states: u64,
}

impl MockArmConfig {
    /// The rate is a plausible frequency and the initial joints (where
    /// given) fit the robot and its limits.
    pub fn validate(&self, robot: &Robot) -> Result<(), Ros2Error> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= 10_000.0) {
            return Err(Ros2Error::Path(format!(
                "the joint-state rate must be between 0 and 10000 Hz, got {}",
                self.rate_hz
            )));
        }
        if let Some(q0) = &self.initial {
            robot
                .check_dof(q0)
                .map_err(|e| Ros2Error::Path(format!("initial joints: {e}")))?;
            if let Some((j, v)) = robot.limit_violation(q0, 0.0) {
                return Err(Ros2Error::Path(format!(
                    "initial joints: joint `{}` = {v} is outside its limits",
                    robot.joint_names()[j]
                )));
            }
        }
        Ok(())
    }
}

pub fn run_mock_arm(
    robot: &Robot,
    config: &MockArmConfig,
    stop: &AtomicBool,
) -> Result<MockStats, Ros2Error> {
    config.validate(robot)?;
    let n = robot.dof();
    let mut q = config
        .initial
        .clone()
        .unwrap_or_else(|| robot.home().to_vec());
    let mut v = vec![0.0; n];

    let mut ros = RosNode::open(&config.node_name, &config.network)?;
    let (js_pub, js_name) = ros.advertise::<JointState>(&config.joint_states_topic, reliable())?;
    let (mut traj_sub, traj_name) = ros
        .subscribe::<JointTrajectory>(&action::trajectory_topic(&config.controller), reliable())?;
    let server = action::create_server(&mut ros.node, &config.controller, config.service_mapping)?;
    // Kept for the whole run: a transient-local writer serves late
    // subscribers only while it exists.
    let _description = match &config.robot_description {
        Some(text) => {
            let (publisher, name) =
                ros.advertise::<StringMsg>(&config.robot_description_topic, latched())?;
            publisher
                .publish(StringMsg { data: text.clone() })
                .map_err(|e| Ros2Error::Dds(format!("publishing the robot description: {e:?}")))?;
            tracing::info!(
                "robot description ({} bytes of URDF) on {}",
                text.len(),
                topic_label(&name)
            );
            Some(publisher)
        }
        None => None,
    };

    let mut poll = Poll::new().map_err(|e| Ros2Error::Dds(format!("poll: {e}")))?;
    poll.registry()
        .register(&mut traj_sub, Token(0), Interest::READABLE)
        .map_err(|e| Ros2Error::Dds(format!("poll register: {e}")))?;
    let mut events = Events::with_capacity(8);
    tracing::info!(
        "mock arm `{}` on domain {}: joint states on {} at {} Hz, trajectories on {}, action {}",
        robot.name(),
        ros.domain_id(),
        topic_label(&js_name),
        config.rate_hz,
        topic_label(&traj_name),
        action::action_name(&config.controller)
    );

    let period = Duration::from_secs_f64(1.0 / config.rate_hz);
    let mut next_tick = Instant::now();
    let mut motion: Option<Motion> = None;
    let mut finished: Vec<Finished> = Vec::new();
    let mut pending_results: Vec<(RmwRequestId, GoalId)> = Vec::new();
    let mut stats = MockStats::default();
    let names = robot.joint_names().to_vec();

    while !stop.load(Ordering::SeqCst) {
        let wait = next_tick.saturating_duration_since(Instant::now());
        if let Err(e) = poll.poll(&mut events, Some(wait.min(Duration::from_millis(5))))
            && e.kind() != std::io::ErrorKind::Interrupted
        {
            return Err(Ros2Error::Dds(format!("poll: {e}")));
        }
        let now = Instant::now();
        let mut status_changed = false;

        while let Ok(Some((msg, _))) = traj_sub.take() {
            match knots_from_message(robot, &msg) {
                Ok(knots) => {
                    stats.trajectories += 1;
                    tracing::info!(
                        "trajectory: {} points over {:.2} s",
                        knots.len(),
                        knots.last().map_or(0.0, |k| k.time)
                    );
                    if let Some(old) = motion.take() {
                        status_changed |= preempt(old, &mut finished);
                    }
                    motion = Some(Motion {
                        started: now,
                        start: q.clone(),
                        knots,
                        goal: None,
                    });
                }
                Err(e) => {
                    stats.rejected += 1;
                    tracing::warn!("trajectory refused: {e}");
                }
            }
        }

        while let Ok(Some((req, goal))) = server.receive_goal() {
            let stamp = Time::now();
            match knots_from_message(robot, &goal.goal.trajectory) {
                Ok(knots) => {
                    stats.goals += 1;
                    let _ = server.send_goal_response(
                        req,
                        SendGoalResponse {
                            accepted: true,
                            stamp: ros_time(stamp),
                        },
                    );
                    tracing::info!(
                        "goal accepted: {} points over {:.2} s",
                        knots.len(),
                        knots.last().map_or(0.0, |k| k.time)
                    );
                    if let Some(old) = motion.take() {
                        preempt(old, &mut finished);
                    }
                    motion = Some(Motion {
                        started: now,
                        start: q.clone(),
                        knots,
                        goal: Some((goal.goal_id, stamp)),
                    });
                    status_changed = true;
                }
                Err(e) => {
                    stats.rejected += 1;
                    tracing::warn!("goal rejected: {e}");
                    let _ = server.send_goal_response(
                        req,
                        SendGoalResponse {
                            accepted: false,
                            stamp: ros_time(stamp),
                        },
                    );
                }
            }
        }

        while let Ok(Some((req, _cancel))) = server.receive_cancel_request() {
            // One goal runs at a time, so a cancel request cancels it.
            let response = match motion.as_ref().and_then(|m| m.goal) {
                Some((id, stamp)) => {
                    motion = None;
                    finish(
                        &mut finished,
                        id,
                        stamp,
                        GoalStatusEnum::Canceled,
                        error_code::SUCCESSFUL,
                        "canceled",
                    );
                    status_changed = true;
                    CancelGoalResponse {
                        return_code: CancelGoalResponseEnum::None,
                        goals_canceling: vec![GoalInfo {
                            goal_id: id,
                            stamp: ros_time(stamp),
                        }],
                    }
                }
                None => CancelGoalResponse {
                    return_code: CancelGoalResponseEnum::UnknownGoal,
                    goals_canceling: Vec::new(),
                },
            };
            let _ = server.send_cancel_response(req, response);
        }

        while let Ok(Some((req, r))) = server.receive_result_request() {
            pending_results.push((req, r.goal_id));
        }

        if now >= next_tick {
            next_tick += period;
            if next_tick < now {
                next_tick = now + period;
            }
            let mut done = false;
            if let Some(m) = &motion {
                let t = now.duration_since(m.started).as_secs_f64();
                sample(&m.start, &m.knots, t, &mut q, &mut v);
                robot.clamp(&mut q);
                done = t >= m.knots.last().map_or(0.0, |k| k.time);
                if let Some((id, _)) = m.goal {
                    let point = JointTrajectoryPoint {
                        positions: q.clone(),
                        velocities: v.clone(),
                        ..Default::default()
                    };
                    let _ = server.send_feedback(
                        id,
                        FollowJointTrajectoryFeedback {
                            header: Header {
                                stamp: Time::now(),
                                frame_id: String::new(),
                            },
                            joint_names: names.clone(),
                            desired: point.clone(),
                            actual: point,
                            ..Default::default()
                        },
                    );
                }
            }
            if done && let Some(m) = motion.take() {
                let tool = robot.fk(&q).unwrap_or([f64::NAN; 3]);
                // Six decimals: enough to check the pose reached (tests).
                tracing::info!(
                    "reached joints {:.6?}, tool at ({:.4}, {:.4}, {:.4})",
                    q,
                    tool[0],
                    tool[1],
                    tool[2]
                );
                if let Some((id, stamp)) = m.goal {
                    finish(
                        &mut finished,
                        id,
                        stamp,
                        GoalStatusEnum::Succeeded,
                        error_code::SUCCESSFUL,
                        "",
                    );
                    status_changed = true;
                }
            }
            let _ = js_pub.publish(JointState {
                header: Header {
                    stamp: Time::now(),
                    frame_id: String::new(),
                },
                name: names.clone(),
                position: q.clone(),
                velocity: v.clone(),
                effort: Vec::new(),
            });
            stats.joint_states += 1;
        }

        pending_results.retain(|&(req, id)| match finished.iter().find(|f| f.id == id) {
            Some(f) => {
                let _ = server.send_result(
                    req,
                    GetResultResponse {
                        status: f.status,
                        result: f.result.clone(),
                    },
                );
                false
            }
            None => true,
        });

        if status_changed {
            let mut list: Vec<GoalStatus> = finished
                .iter()
                .map(|f| GoalStatus {
                    goal_info: GoalInfo {
                        goal_id: f.id,
                        stamp: ros_time(f.stamp),
                    },
                    status: f.status,
                })
                .collect();
            if let Some((id, stamp)) = motion.as_ref().and_then(|m| m.goal) {
                list.push(GoalStatus {
                    goal_info: GoalInfo {
                        goal_id: id,
                        stamp: ros_time(stamp),
                    },
                    status: GoalStatusEnum::Executing,
                });
            }
            let _ = server.send_goal_statuses(GoalStatusArray { status_list: list });
        }
    }
    Ok(stats)
}

/// A new trajectory replaces the running one; a goal behind it ends
/// aborted (as the controller does when preempted).
fn preempt(old: Motion, finished: &mut Vec<Finished>) -> bool {
    match old.goal {
        Some((id, stamp)) => {
            finish(
                finished,
                id,
                stamp,
                GoalStatusEnum::Aborted,
                error_code::INVALID_GOAL,
                "preempted by a new trajectory",
            );
            true
        }
        None => false,
    }
}

fn finish(
    finished: &mut Vec<Finished>,
    id: GoalId,
    stamp: Time,
    status: GoalStatusEnum,
    code: i32,
    text: &str,
) {
    if finished.len() >= FINISHED_KEPT {
        finished.remove(0);
    }
    finished.push(Finished {
        id,
        stamp,
        status,
        result: FollowJointTrajectoryResult {
            error_code: code,
            error_string: text.to_string(),
        },
    });
}

fn ros_time(t: Time) -> ros2_client::builtin_interfaces::Time {
    ros2_client::builtin_interfaces::Time::new(t.sec, t.nanosec)
}
