//! `nik ros2 ik`: targets in, joint trajectories out.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use ros2_client::ServiceMapping;
use ros2_client::action_msgs::GoalStatusEnum;
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};

use crate::action::{self, FjtClient};
use crate::error::Ros2Error;
use crate::msg::{
    FollowJointTrajectoryGoal, JointState, JointTrajectory, PointStamped, PoseStamped, error_code,
};
use crate::node::{NetworkOptions, RosNode, best_effort, reliable};
use crate::planner::Planner;
use crate::tracker::JointStateTracker;

/// How trajectories reach the controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Via {
    /// `/<controller>/joint_trajectory` (trajectory_msgs/JointTrajectory).
    Topic,
    /// `/<controller>/follow_joint_trajectory` (FollowJointTrajectory).
    Action,
}

/// The IK node's wiring.
#[derive(Debug, Clone)]
pub struct IkNodeConfig {
    pub node_name: String,
    /// Position targets (geometry_msgs/PointStamped).
    pub target_topic: String,
    /// Pose targets (geometry_msgs/PoseStamped).
    pub pose_target_topic: String,
    pub joint_states_topic: String,
    pub controller: String,
    pub via: Via,
    /// Joint states older than this stop output, s.
    pub stale_timeout: f64,
    /// Plan from the home pose until the first joint state arrives.
    pub assume_home: bool,
    pub network: NetworkOptions,
    pub service_mapping: ServiceMapping,
    /// Stop after this many published trajectories (tests, scripts).
    pub max_trajectories: Option<u64>,
}

/// What the node did, printed when it stops.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IkStats {
    /// Targets received, points and poses.
    pub targets: u64,
    /// Of which pose targets.
    pub pose_targets: u64,
    /// Targets replaced by a newer one before they were solved.
    pub superseded: u64,
    pub published: u64,
    pub rejected: u64,
    /// Published targets the network reached by stepping along a line.
    pub stepped: u64,
    /// Published position targets the network missed and the cascade's
    /// exact fallback solved.
    pub fallbacks: u64,
    /// Published targets solved by seeded restarts (`global`'s, or the
    /// learned pose cascade's last stage): the first tries missed.
    pub global: u64,
    /// Receive-to-publish time of published targets, µs: median, p99, max.
    pub latency_us: Option<(f64, f64, f64)>,
}

/// Latencies kept for the summary: a fixed ring, so a long run's memory
/// stays flat.
struct LatencyRing {
    samples: Vec<f32>,
    next: usize,
    full: bool,
}

impl LatencyRing {
    fn new(capacity: usize) -> LatencyRing {
        LatencyRing {
            samples: vec![0.0; capacity],
            next: 0,
            full: false,
        }
    }

    fn push(&mut self, us: f32) {
        self.samples[self.next] = us;
        self.next = (self.next + 1) % self.samples.len();
        self.full |= self.next == 0;
    }

    fn summary(&self) -> Option<(f64, f64, f64)> {
        let n = if self.full {
            self.samples.len()
        } else {
            self.next
        };
        if n == 0 {
            return None;
        }
        let mut v: Vec<f32> = self.samples[..n].to_vec();
        v.sort_by(f32::total_cmp);
        let at = |q: f64| v[((n - 1) as f64 * q).round() as usize] as f64;
        Some((at(0.5), at(0.99), v[n - 1] as f64))
    }
}

/// Logs at most once a second per kind, counting what it held back.
#[derive(Default)]
pub(crate) struct Throttle {
    last: Option<Instant>,
    held: u64,
}

impl Throttle {
    pub(crate) fn allow(&mut self, now: Instant) -> Option<u64> {
        match self.last {
            Some(t) if now.duration_since(t) < Duration::from_secs(1) => {
                self.held += 1;
                None
            }
            _ => {
                self.last = Some(now);
                Some(std::mem::take(&mut self.held))
            }
        }
    }
}

fn suffix(held: u64) -> String {
    if held == 0 {
        String::new()
    } else {
        format!(" ({held} more like it in the last second)")
    }
}

/// A target as it arrived.
enum Target {
    Point(PointStamped),
    Pose(PoseStamped),
}

/// Runs the node until `stop` turns true (or `max_trajectories`).
pub fn run_ik(
    planner: Planner,
    config: &IkNodeConfig,
    stop: &AtomicBool,
) -> Result<IkStats, Ros2Error> {
    let ros = RosNode::open(&config.node_name, &config.network)?;
    run_ik_on(ros, planner, config, stop)
}

/// [`run_ik`] on a node that is already open (`ros`, named
/// `config.node_name`), e.g. one that first received the robot
/// description.
pub fn run_ik_on(
    mut ros: RosNode,
    mut planner: Planner,
    config: &IkNodeConfig,
    stop: &AtomicBool,
) -> Result<IkStats, Ros2Error> {
    let robot = planner.robot().clone();
    let (mut js_sub, js_name) =
        ros.subscribe::<JointState>(&config.joint_states_topic, best_effort())?;
    let (mut target_sub, target_name) =
        ros.subscribe::<PointStamped>(&config.target_topic, reliable())?;
    let (mut pose_sub, pose_name) =
        ros.subscribe::<PoseStamped>(&config.pose_target_topic, reliable())?;
    let trajectory_topic = action::trajectory_topic(&config.controller);
    let (publisher, client): (
        Option<ros2_client::Publisher<JointTrajectory>>,
        Option<FjtClient>,
    ) = match config.via {
        Via::Topic => (Some(ros.advertise(&trajectory_topic, reliable())?.0), None),
        Via::Action => (
            None,
            Some(action::create_client(
                &mut ros.node,
                &config.controller,
                config.service_mapping,
            )?),
        ),
    };

    let mut poll = Poll::new().map_err(|e| Ros2Error::Dds(format!("poll: {e}")))?;
    let reg = |e: std::io::Error| Ros2Error::Dds(format!("poll register: {e}"));
    poll.registry()
        .register(&mut js_sub, Token(0), Interest::READABLE)
        .map_err(reg)?;
    poll.registry()
        .register(&mut target_sub, Token(1), Interest::READABLE)
        .map_err(reg)?;
    poll.registry()
        .register(&mut pose_sub, Token(2), Interest::READABLE)
        .map_err(reg)?;
    let mut events = Events::with_capacity(16);

    tracing::info!(
        "node /{} on domain {}: targets on {} (points) and {} (poses), joint states on {}, trajectories to {} via {}",
        config.node_name,
        ros.domain_id(),
        topic_label(&target_name),
        topic_label(&pose_name),
        topic_label(&js_name),
        config.controller,
        match config.via {
            Via::Topic => format!("topic {trajectory_topic}"),
            Via::Action => format!("action {}", action::action_name(&config.controller)),
        }
    );
    tracing::info!("{}", planner.describe());

    let mut tracker = JointStateTracker::new(&robot, config.assume_home);
    let mut stats = IkStats::default();
    let mut latencies = LatencyRing::new(1 << 16);
    let (mut warn_state, mut info_pub) = (Throttle::default(), Throttle::default());
    // One throttle per kind of rejection, so a flood of one kind never
    // hides another.
    let mut warn_target: Vec<(std::mem::Discriminant<crate::error::Rejection>, Throttle)> =
        Vec::new();
    // Action goals in flight.
    let mut goals = action::Goals::default();
    // A goal sent before the server's request reader is matched is lost
    // (our writer is volatile), so targets wait for it; once matched, it
    // stays so.
    let mut server_ready = false;
    let mut info_wait = Throttle::default();
    // The latest target, kept while no action server is matched.
    let mut held: Option<(Target, Option<ros2_client::ROSTime>)> = None;
    let mut first_state_logged = false;

    while !stop.load(Ordering::SeqCst) {
        // A held target is looked at again at the next wake-up: 50 ms at
        // most.
        let wait = if goals.is_empty() {
            Duration::from_millis(50)
        } else {
            Duration::from_millis(2)
        };
        if let Err(e) = poll.poll(&mut events, Some(wait))
            && e.kind() != std::io::ErrorKind::Interrupted
        {
            return Err(Ros2Error::Dds(format!("poll: {e}")));
        }
        let now = Instant::now();
        while let Ok(Some((msg, _))) = js_sub.take() {
            match tracker.update(&msg, now) {
                Ok(()) if !first_state_logged => {
                    first_state_logged = true;
                    tracing::info!("first joint state received");
                }
                Ok(()) => {}
                Err(e) => {
                    if let Some(held) = warn_state.allow(now) {
                        tracing::warn!("ignoring a joint state: {e}{}", suffix(held));
                    }
                }
            }
        }
        // Only the latest target matters: older ones are superseded, so a
        // flood costs one solve per wake-up, not a growing queue. Between
        // the two topics the one received last wins (the pose where the
        // receive times cannot tell).
        let mut latest = held.take();
        while let Ok(Some((msg, info))) = target_sub.take() {
            stats.targets += 1;
            if latest
                .replace((Target::Point(msg), info.received_timestamp()))
                .is_some()
            {
                stats.superseded += 1;
            }
        }
        while let Ok(Some((msg, info))) = pose_sub.take() {
            stats.targets += 1;
            stats.pose_targets += 1;
            let at = info.received_timestamp();
            match &latest {
                Some((Target::Point(_), Some(point_at))) if at.is_some_and(|a| a < *point_at) => {
                    stats.superseded += 1
                }
                _ => {
                    if latest.replace((Target::Pose(msg), at)).is_some() {
                        stats.superseded += 1;
                    }
                }
            }
        }
        if let Some(c) = &client
            && latest.is_some()
            && !server_ready
        {
            server_ready = action::server_ready(&ros, c, &config.controller);
            if !server_ready {
                if let Some(held_back) = info_wait.allow(now) {
                    tracing::info!(
                        "holding the latest target: no FollowJointTrajectory server matched yet{}",
                        suffix(held_back)
                    );
                }
                held = latest.take();
            }
        }
        if let Some((target, _)) = latest {
            let (frame, p, orientation) = match &target {
                Target::Point(t) => (&t.header.frame_id, [t.point.x, t.point.y, t.point.z], None),
                Target::Pose(t) => {
                    let (p, o) = (&t.pose.position, &t.pose.orientation);
                    (
                        &t.header.frame_id,
                        [p.x, p.y, p.z],
                        Some([o.x, o.y, o.z, o.w]),
                    )
                }
            };
            // A pose that is no pose is refused for that, whatever the
            // joint state.
            let planned = planner
                .check_frame(frame)
                .and_then(|()| orientation.map(|o| Planner::pose_target(p, o)).transpose())
                .and_then(|pose| {
                    let q = tracker.current(now, config.stale_timeout)?;
                    match pose {
                        None => planner.plan(p, q),
                        Some(pose) => planner.plan_pose(&pose, q),
                    }
                });
            match planned {
                Err(e) => {
                    stats.rejected += 1;
                    let kind = std::mem::discriminant(&e);
                    let slot = match warn_target.iter().position(|(k, _)| *k == kind) {
                        Some(i) => i,
                        None => {
                            warn_target.push((kind, Throttle::default()));
                            warn_target.len() - 1
                        }
                    };
                    if let Some(held) = warn_target[slot].1.allow(now) {
                        tracing::warn!("target not sent: {e}{}", suffix(held));
                    }
                }
                Ok((message, by)) => {
                    // Which solver answered goes into the log line below.
                    if by.is_stepped() {
                        stats.stepped += 1;
                    }
                    if by.is_restarts() {
                        stats.global += 1;
                    } else if by.is_fallback() {
                        stats.fallbacks += 1;
                    }
                    let solved_by = by.label();
                    let duration = message
                        .points
                        .last()
                        .map_or(0.0, |q| q.time_from_start.as_secs_f64());
                    let joints = message.points.last().map(|q| q.positions.clone());
                    let sent = match (&publisher, &client) {
                        (Some(p), _) => p.publish(message).map_err(|e| format!("{e:?}")),
                        (_, Some(c)) => {
                            let goal = FollowJointTrajectoryGoal {
                                trajectory: message,
                                ..Default::default()
                            };
                            goals.send(c, goal).map(|_| ()).map_err(|e| e.to_string())
                        }
                        _ => unreachable!("one of publisher and client exists"),
                    };
                    match sent {
                        Ok(()) => {
                            stats.published += 1;
                            latencies.push(now.elapsed().as_secs_f32() * 1e6);
                            if let Some(held) = info_pub.allow(now) {
                                let what = match orientation {
                                    None => {
                                        format!("target ({:.4}, {:.4}, {:.4})", p[0], p[1], p[2])
                                    }
                                    Some(o) => format!(
                                        "pose target ({:.4}, {:.4}, {:.4}), orientation ({:.4}, {:.4}, {:.4}, {:.4})",
                                        p[0], p[1], p[2], o[0], o[1], o[2], o[3]
                                    ),
                                };
                                tracing::info!(
                                    "{what} -> joints {:.4?} over {:.2} s, solved by {solved_by}{}",
                                    joints.unwrap_or_default(),
                                    duration,
                                    suffix(held)
                                );
                            }
                        }
                        Err(e) => {
                            stats.rejected += 1;
                            tracing::warn!("sending the trajectory failed: {e}");
                        }
                    }
                    if config
                        .max_trajectories
                        .is_some_and(|m| stats.published >= m)
                    {
                        break;
                    }
                }
            }
        }
        if let Some(c) = &client {
            poll_goals(c, &mut goals);
        }
    }
    // Let the last goal's result arrive before leaving (bounded).
    if let Some(c) = &client {
        let deadline = Instant::now() + Duration::from_secs(30);
        while !goals.is_empty() && Instant::now() < deadline && config.max_trajectories.is_some() {
            poll_goals(c, &mut goals);
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    stats.latency_us = latencies.summary();
    Ok(stats)
}

fn poll_goals(client: &FjtClient, goals: &mut action::Goals) {
    for event in goals.poll(client) {
        match event {
            action::GoalEvent::Accepted(_) => {}
            action::GoalEvent::Rejected(_) => tracing::warn!("the controller rejected the goal"),
            action::GoalEvent::Unanswered(_) => {
                tracing::warn!("the controller neither answered nor listed a goal")
            }
            action::GoalEvent::Finished(_, status, result) => {
                report_result(status, &result);
            }
        }
    }
}

/// Logs a goal's end; returns whether it succeeded.
pub(crate) fn report_result(
    status: GoalStatusEnum,
    result: &crate::msg::FollowJointTrajectoryResult,
) -> bool {
    let ok = status == GoalStatusEnum::Succeeded && result.error_code == error_code::SUCCESSFUL;
    let line = format!(
        "result: {} ({}), goal {:?}{}",
        error_code::name(result.error_code),
        result.error_code,
        status,
        if result.error_string.is_empty() {
            String::new()
        } else {
            format!(": {}", result.error_string)
        }
    );
    if ok {
        tracing::info!("{line}");
    } else {
        tracing::warn!("{line}");
    }
    ok
}

pub(crate) fn topic_label(name: &ros2_client::Name) -> String {
    let dds = name.to_dds_name(
        "",
        &ros2_client::NodeName::new("/", "n").expect("valid node name"),
        "",
    );
    if dds.starts_with('/') {
        dds
    } else {
        format!("/{dds}")
    }
}
