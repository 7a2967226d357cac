//! `nik ros2 draw`: the seed's light-painting demo. The whole path is
//! solved from the arm's current joints and sent as one trajectory, with
//! an approach from the current pose to the first point.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use nik_kinematics::Vec3;
use ros2_client::ServiceMapping;

use crate::action;
use crate::error::Ros2Error;
use crate::ik_node::{Via, report_result};
use crate::msg::{FollowJointTrajectoryGoal, JointState, JointTrajectory};
use crate::node::{NetworkOptions, RosNode, best_effort, reliable};
use crate::planner::{PathPlan, Planner};
use crate::tracker::JointStateTracker;

#[derive(Debug, Clone)]
pub struct DrawConfig {
    pub node_name: String,
    pub joint_states_topic: String,
    pub controller: String,
    pub via: Via,
    pub assume_home: bool,
    pub network: NetworkOptions,
    pub service_mapping: ServiceMapping,
    /// How long to wait for the first joint state and for the controller.
    pub discovery_timeout: f64,
    /// Keep every joint state the arm reports (in [`DrawOutcome::recording`]).
    pub record: bool,
}

/// The joint states an arm reported while drawing, in the robot's joint
/// order: seconds since the first one, and the joints.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JointRecording {
    pub times_s: Vec<f64>,
    pub joints: Vec<Vec<f64>>,
}

/// Takes every joint state waiting on `sub` into `tracker` and, when
/// recording, the joints it then holds into `rec` (states the tracker
/// refuses are not recorded).
struct Recorder {
    on: bool,
    start: Option<Instant>,
    rec: JointRecording,
}

impl Recorder {
    fn take(
        &mut self,
        sub: &ros2_client::Subscription<JointState>,
        tracker: &mut JointStateTracker,
        warn: bool,
    ) {
        while let Ok(Some((msg, _))) = sub.take() {
            let now = Instant::now();
            match tracker.update(&msg, now) {
                Ok(()) => {
                    if self.on
                        && let Ok(q) = tracker.current(now, f64::INFINITY)
                    {
                        let start = *self.start.get_or_insert(now);
                        self.rec.times_s.push((now - start).as_secs_f64());
                        self.rec.joints.push(q.to_vec());
                    }
                }
                Err(e) if warn => tracing::warn!("ignoring a joint state: {e}"),
                Err(_) => {}
            }
        }
    }
}

/// How the drawing went.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawOutcome {
    pub plan: PathPlan,
    /// Action result code (control_msgs), when sent through the action.
    pub result_code: Option<i32>,
    pub succeeded: bool,
    /// Final tool position error from the joint states, m (topic mode,
    /// and action mode when joint states kept coming).
    pub final_error_m: Option<f64>,
    /// With [`DrawConfig::record`]: every joint state taken, from the first
    /// (before the plan) to the last (after the move).
    pub recording: Option<JointRecording>,
}

/// The points of a path the drawing goes through: every `every`-th point
/// from the first (`every` 0 counts as 1), and the last point always, so
/// that a thinned closed path still closes.
pub fn thin_path(points: &[Vec3], every: usize) -> Vec<Vec3> {
    let mut thinned: Vec<Vec3> = points.iter().step_by(every.max(1)).copied().collect();
    if let Some(&last) = points.last()
        && thinned.last() != Some(&last)
    {
        thinned.push(last);
    }
    thinned
}

pub fn run_draw(
    mut planner: Planner,
    points: &[Vec3],
    duration: f64,
    config: &DrawConfig,
    stop: &AtomicBool,
) -> Result<DrawOutcome, Ros2Error> {
    let robot = planner.robot().clone();
    tracing::info!("{}", planner.describe());
    let mut ros = RosNode::open(&config.node_name, &config.network)?;
    let (js_sub, js_name) =
        ros.subscribe::<JointState>(&config.joint_states_topic, best_effort())?;
    let limit = crate::node::wait_duration("the discovery timeout", config.discovery_timeout)?;

    let mut tracker = JointStateTracker::new(&robot, config.assume_home);
    let mut recorder = Recorder {
        on: config.record,
        start: None,
        rec: JointRecording::default(),
    };
    let deadline = Instant::now() + limit;
    let current = loop {
        recorder.take(&js_sub, &mut tracker, true);
        if let Ok(q) = tracker.current(Instant::now(), f64::INFINITY) {
            break q.to_vec();
        }
        if Instant::now() > deadline || stop.load(Ordering::SeqCst) {
            return Err(Ros2Error::Timeout(format!(
                "no joint state on {} within {:.1} s (the draw can start from home instead)",
                crate::ik_node::topic_label(&js_name),
                limit.as_secs_f64()
            )));
        }
        std::thread::sleep(Duration::from_millis(5));
    };

    let (message, plan) = planner.plan_path(points, &current, duration)?;
    tracing::info!(
        "path of {} points: approach {:.2} s, total {:.2} s, max tool error {:.3e} m{}",
        plan.points,
        plan.approach_seconds,
        plan.total_seconds,
        plan.max_error_m,
        if plan.fallbacks > 0 {
            format!(", {} points solved by a fallback stage", plan.fallbacks)
        } else {
            String::new()
        }
    );
    let last = message
        .points
        .last()
        .map(|p| p.positions.clone())
        .unwrap_or_default();

    let mut outcome = DrawOutcome {
        plan: plan.clone(),
        result_code: None,
        succeeded: false,
        final_error_m: None,
        recording: None,
    };
    let finish_by = Duration::from_secs_f64(plan.total_seconds + 10.0);
    match config.via {
        Via::Topic => {
            let (publisher, traj_name) = ros.advertise::<JointTrajectory>(
                &action::trajectory_topic(&config.controller),
                reliable(),
            )?;
            let node = &ros.node;
            if !action::poll_until(limit, || action::subscribed(&publisher, node)) {
                return Err(Ros2Error::Timeout(format!(
                    "no controller subscribes to {} within {:.1} s",
                    crate::ik_node::topic_label(&traj_name),
                    limit.as_secs_f64()
                )));
            }
            // The reader's side of the match, as in `send_target`.
            std::thread::sleep(Duration::from_millis(200));
            publisher
                .publish(message)
                .map_err(|e| Ros2Error::Dds(format!("publishing the trajectory: {e:?}")))?;
            tracing::info!(
                "trajectory sent on {}",
                crate::ik_node::topic_label(&traj_name)
            );
            outcome.final_error_m = watch_until_reached(
                &js_sub,
                &mut tracker,
                &mut recorder,
                &planner,
                &last,
                points,
                finish_by,
                stop,
            );
            outcome.succeeded = outcome.final_error_m.is_some_and(|e| e < 1e-3);
        }
        Via::Action => {
            let client =
                action::create_client(&mut ros.node, &config.controller, config.service_mapping)?;
            action::wait_for_server(&ros, &client, &config.controller, limit)?;
            let goal = FollowJointTrajectoryGoal {
                trajectory: message,
                ..Default::default()
            };
            let mut goals = action::Goals::default();
            let goal_id = goals.send(&client, goal)?;
            // The answer within `limit`, then the result before the
            // trajectory's end + 10 s.
            let mut deadline = Instant::now() + limit;
            let mut accepted = false;
            let (status, result) = 'wait: loop {
                for event in goals.poll(&client) {
                    match event {
                        action::GoalEvent::Accepted(id) if id == goal_id => {
                            tracing::info!("goal accepted");
                            accepted = true;
                            deadline = Instant::now() + finish_by;
                        }
                        action::GoalEvent::Rejected(id) if id == goal_id => {
                            return Err(Ros2Error::GoalRejected);
                        }
                        action::GoalEvent::Finished(id, status, result) if id == goal_id => {
                            break 'wait (status, result);
                        }
                        _ => {}
                    }
                }
                recorder.take(&js_sub, &mut tracker, false);
                if Instant::now() >= deadline || stop.load(Ordering::SeqCst) {
                    return Err(Ros2Error::Timeout(if accepted {
                        "no action result before the trajectory's end + 10 s".into()
                    } else {
                        "the action server did not answer the goal".into()
                    }));
                }
                std::thread::sleep(Duration::from_millis(5));
            };
            outcome.result_code = Some(result.error_code);
            outcome.succeeded = report_result(status, &result);
            std::thread::sleep(Duration::from_millis(100));
            recorder.take(&js_sub, &mut tracker, false);
            outcome.final_error_m = tool_error(&tracker, &planner, points);
        }
    }
    if let Some(e) = outcome.final_error_m {
        tracing::info!("final tool position is {:.3e} m from the path's end", e);
    }
    if config.record {
        outcome.recording = Some(recorder.rec);
    }
    Ok(outcome)
}

fn tool_error(tracker: &JointStateTracker, planner: &Planner, points: &[Vec3]) -> Option<f64> {
    let q = tracker.current(Instant::now(), f64::INFINITY).ok()?;
    let p = planner.robot().fk(q).ok()?;
    Some(nik_kinematics::distance(p, *points.last()?))
}

/// Follows the joint states until the arm rests at `last` (within 1e-4
/// rad on every joint) or `limit` passes; the tool's final distance from
/// the path's last point.
#[allow(clippy::too_many_arguments)]
fn watch_until_reached(
    js_sub: &ros2_client::Subscription<JointState>,
    tracker: &mut JointStateTracker,
    recorder: &mut Recorder,
    planner: &Planner,
    last: &[f64],
    points: &[Vec3],
    limit: Duration,
    stop: &AtomicBool,
) -> Option<f64> {
    let deadline = Instant::now() + limit;
    while Instant::now() < deadline && !stop.load(Ordering::SeqCst) {
        recorder.take(js_sub, tracker, false);
        if let Ok(q) = tracker.current(Instant::now(), f64::INFINITY)
            && q.iter().zip(last).all(|(a, b)| (a - b).abs() < 1e-4)
        {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    tool_error(tracker, planner, points)
}

#[cfg(test)]
mod tests {
    use super::thin_path;

    fn points(n: usize) -> Vec<[f64; 3]> {
        (0..n).map(|k| [k as f64, 0.0, 0.0]).collect()
    }

    #[test]
    fn every_kth_point_and_the_last() {
        let p = points(10);
        let xs = |v: Vec<[f64; 3]>| v.iter().map(|q| q[0] as usize).collect::<Vec<_>>();
        assert_eq!(xs(thin_path(&p, 1)), (0..10).collect::<Vec<_>>());
        assert_eq!(xs(thin_path(&p, 3)), [0, 3, 6, 9]);
        assert_eq!(xs(thin_path(&p, 4)), [0, 4, 8, 9]);
        assert_eq!(xs(thin_path(&p, 20)), [0, 9]);
        assert_eq!(xs(thin_path(&p, 0)), xs(thin_path(&p, 1)));
        assert_eq!(xs(thin_path(&points(1), 5)), [0]);
        assert!(thin_path(&[], 2).is_empty());
    }

    #[test]
    fn a_closed_path_stays_closed() {
        let mut p = points(9);
        p.push(p[0]);
        // The last point equals the first: kept once at the end.
        let t = thin_path(&p, 4);
        assert_eq!(t.first(), t.last());
        assert_eq!(t.len(), 4);
    }
}
