//! control_msgs/action/FollowJointTrajectory over ros2-client's action
//! mapping: discovery waits that read the match state afresh, and goals
//! followed to their result.

use std::time::{Duration, Instant};

use futures::FutureExt;
use ros2_client::action::{ActionClientQosPolicies, ActionServerQosPolicies};
use ros2_client::action_msgs::{GoalId, GoalStatusEnum};
use ros2_client::dds::{ActionClient, ActionServer};
use ros2_client::{ActionTypeName, Message, Node, Publisher, RmwRequestId, ServiceMapping};

use crate::error::Ros2Error;
use crate::msg::{
    FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal, FollowJointTrajectoryResult,
};
use crate::node::{RosNode, action_status, reliable, resolve_name};

pub type FjtClient = ActionClient<
    FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult,
    FollowJointTrajectoryFeedback,
>;
pub type FjtServer = ActionServer<
    FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult,
    FollowJointTrajectoryFeedback,
>;

fn action_type() -> ActionTypeName {
    ActionTypeName::new("control_msgs", "FollowJointTrajectory")
}

/// `/<controller>/follow_joint_trajectory`.
pub fn action_name(controller: &str) -> String {
    format!(
        "/{}/follow_joint_trajectory",
        controller.trim_start_matches('/')
    )
}

/// `/<controller>/joint_trajectory`.
pub fn trajectory_topic(controller: &str) -> String {
    format!("/{}/joint_trajectory", controller.trim_start_matches('/'))
}

pub fn create_client(
    node: &mut Node,
    controller: &str,
    mapping: ServiceMapping,
) -> Result<FjtClient, Ros2Error> {
    let name = resolve_name(&action_name(controller), "")?;
    let qos = ActionClientQosPolicies {
        goal_service: reliable(),
        result_service: reliable(),
        cancel_service: reliable(),
        feedback_subscription: reliable(),
        status_subscription: action_status(),
    };
    node.create_action_client(mapping, &name, &action_type(), qos)
        .map_err(|e| Ros2Error::Dds(format!("cannot create the action client {name:?}: {e:?}")))
}

pub fn create_server(
    node: &mut Node,
    controller: &str,
    mapping: ServiceMapping,
) -> Result<FjtServer, Ros2Error> {
    let name = resolve_name(&action_name(controller), "")?;
    let qos = ActionServerQosPolicies {
        goal_service: reliable(),
        result_service: reliable(),
        cancel_service: reliable(),
        feedback_publisher: reliable(),
        status_publisher: action_status(),
    };
    node.create_action_server(mapping, &name, &action_type(), qos)
        .map_err(|e| Ros2Error::Dds(format!("cannot create the action server {name:?}: {e:?}")))
}

/// How often a discovery wait reads the match state again.
const RECHECK: Duration = Duration::from_millis(50);

/// Calls `ready` every [`RECHECK`] until it holds (true) or `limit`
/// passes (false).
pub fn poll_until(limit: Duration, mut ready: impl FnMut() -> bool) -> bool {
    let deadline = Instant::now() + limit;
    loop {
        if ready() {
            return true;
        }
        if Instant::now() >= deadline {
            return false;
        }
        std::thread::sleep(RECHECK);
    }
}

// Why the matches are read afresh, never awaited: ros2-client's
// `wait_for_service`/`wait_for_subscription` futures read the node's match
// map once, when created, and afterwards only when a match event reaches
// them through a channel of 8 per future that the spinner fills with
// `try_send`, dropping what does not fit (`Node::send_status_event`).
// Creating an action client sets off a burst of some 20 graph events; on a
// loaded machine this thread is not scheduled while they land, the events
// that would end the wait are dropped, and the future sleeps to its
// deadline although every endpoint is matched (seen under load: 20
// "send_status_event: Send error ... Full(..)" per waiter, then 8 events of
// the other kind, then the 30 s timeout: 5 draws in 22 under two busy
// loops, none in 25 with this). A future that is polled once, when
// created, reads the map itself: nothing to miss.

/// Whether the DDS discovery database holds a server for `controller`'s
/// action: a remote reader on the goal and result request topics, a
/// remote writer on their reply topics. A look that registers nothing, so
/// it can be repeated for as long as no server exists.
pub fn server_discovered(ros: &RosNode, controller: &str) -> bool {
    let base = format!("{}/_action/", action_name(controller));
    let dp = ros.participant();
    let readers = dp.discovered_readers();
    let writers = dp.discovered_writers();
    ["send_goal", "get_result"].iter().all(|service| {
        let (rq, rr) = (
            format!("rq{base}{service}Request"),
            format!("rr{base}{service}Reply"),
        );
        readers
            .iter()
            .any(|r| r.subscription_topic_data.topic_name == rq)
            && writers
                .iter()
                .any(|w| w.publication_topic_data.topic_name == rr)
    })
}

/// Whether `client`'s goal and result services are matched with a
/// server's (their request writers and reply readers all matched), now.
/// Each look registers an event channel with the node that lives until
/// the node's next graph event, so [`server_ready`] looks only once a
/// server is discovered.
pub fn server_matched(client: &FjtClient, node: &Node) -> bool {
    async {
        client.goal_client().wait_for_service(node).await;
        client.result_client().wait_for_service(node).await;
    }
    .now_or_never()
    .is_some()
}

/// A server for `controller` is discovered and `client` matched with it.
pub fn server_ready(ros: &RosNode, client: &FjtClient, controller: &str) -> bool {
    server_discovered(ros, controller) && server_matched(client, &ros.node)
}

/// Whether `publisher` has a matched subscription, now.
pub fn subscribed<T: Message>(publisher: &Publisher<T>, node: &Node) -> bool {
    publisher
        .wait_for_subscription(node)
        .now_or_never()
        .is_some()
}

/// Waits until an action server for `controller` is matched with
/// `client`, up to `limit`.
pub fn wait_for_server(
    ros: &RosNode,
    client: &FjtClient,
    controller: &str,
    limit: Duration,
) -> Result<(), Ros2Error> {
    if poll_until(limit, || server_ready(ros, client, controller)) {
        return Ok(());
    }
    Err(Ros2Error::Timeout(format!(
        "no FollowJointTrajectory action server answered within {:.1} s \
         (is the controller running, on this ROS_DOMAIN_ID?)",
        limit.as_secs_f64()
    )))
}

/// First wait before a result request is sent again, doubled each time up
/// to [`RESULT_RETRY_MAX`].
const RESULT_RETRY: Duration = Duration::from_secs(1);
const RESULT_RETRY_MAX: Duration = Duration::from_secs(8);
/// A goal request neither answered nor listed by the server this long is
/// given up.
pub const GOAL_ANSWER_WAIT: Duration = Duration::from_secs(30);

/// What became of a goal sent through [`Goals`].
#[derive(Debug, Clone, PartialEq)]
pub enum GoalEvent {
    Accepted(GoalId),
    Rejected(GoalId),
    /// Neither answered nor listed within [`GOAL_ANSWER_WAIT`].
    Unanswered(GoalId),
    Finished(GoalId, GoalStatusEnum, FollowJointTrajectoryResult),
}

/// Goals in flight through one action client, followed until their result.
///
/// A server's reply writer is volatile: what it writes before it has
/// matched this client's reply reader is GAPped, not delivered, and its
/// discovery of this client runs on its own, so it can trail ours. A goal
/// whose answer is lost that way is still recognised as accepted when the
/// status topic lists it (transient local: a late match still brings the
/// latest list). Result requests are safe to repeat and are repeated, with
/// a growing wait, until one is answered. The goal itself is never sent
/// twice: a second goal would move the arm again.
#[derive(Default)]
pub struct Goals {
    /// Goal requests not yet answered: (request, goal, when sent).
    asked: Vec<(RmwRequestId, GoalId, Instant)>,
    /// Accepted goals: their result requests, when the last was sent and
    /// the wait before the next.
    results: Vec<(GoalId, Vec<RmwRequestId>, Instant, Duration)>,
}

impl Goals {
    /// Sends `goal`; its id.
    pub fn send(
        &mut self,
        client: &FjtClient,
        goal: FollowJointTrajectoryGoal,
    ) -> Result<GoalId, Ros2Error> {
        let (req, id) = client
            .send_goal(goal)
            .map_err(|e| Ros2Error::Dds(format!("sending the goal: {e:?}")))?;
        self.asked.push((req, id, Instant::now()));
        Ok(id)
    }

    /// No goal in flight.
    pub fn is_empty(&self) -> bool {
        self.asked.is_empty() && self.results.is_empty()
    }

    /// Reads the answers, statuses and results that arrived; what changed.
    pub fn poll(&mut self, client: &FjtClient) -> Vec<GoalEvent> {
        let mut events = Vec::new();
        loop {
            match client.goal_client().receive_response() {
                Ok(Some((req, answer))) => {
                    if let Some(k) = self.asked.iter().position(|a| a.0 == req) {
                        let (_, id, _) = self.asked.swap_remove(k);
                        if answer.accepted {
                            self.accepted(client, id, &mut events);
                        } else {
                            events.push(GoalEvent::Rejected(id));
                        }
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!("goal response: {e:?}");
                    break;
                }
            }
        }
        loop {
            match client.receive_status() {
                Ok(Some(list)) => {
                    for s in &list.status_list {
                        let id = s.goal_info.goal_id;
                        if let Some(k) = self.asked.iter().position(|a| a.1 == id) {
                            self.asked.swap_remove(k);
                            tracing::debug!("goal listed by the server before its answer came");
                            self.accepted(client, id, &mut events);
                        }
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!("goal status: {e:?}");
                    break;
                }
            }
        }
        loop {
            match client.result_client().receive_response() {
                Ok(Some((req, r))) => {
                    if let Some(k) = self.results.iter().position(|g| g.1.contains(&req)) {
                        let (id, ..) = self.results.swap_remove(k);
                        events.push(GoalEvent::Finished(id, r.status, r.result));
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!("goal result: {e:?}");
                    break;
                }
            }
        }
        let now = Instant::now();
        self.asked.retain(|&(_, id, sent)| {
            let keep = now.duration_since(sent) < GOAL_ANSWER_WAIT;
            if !keep {
                events.push(GoalEvent::Unanswered(id));
            }
            keep
        });
        for (id, reqs, last, wait) in &mut self.results {
            if now.duration_since(*last) >= *wait {
                match client.request_result(*id) {
                    Ok(r) => reqs.push(r),
                    Err(e) => tracing::warn!("cannot request the goal's result: {e:?}"),
                }
                *last = now;
                *wait = (*wait * 2).min(RESULT_RETRY_MAX);
            }
        }
        events
    }

    fn accepted(&mut self, client: &FjtClient, id: GoalId, events: &mut Vec<GoalEvent>) {
        let reqs = match client.request_result(id) {
            Ok(r) => vec![r],
            Err(e) => {
                tracing::warn!("cannot request the goal's result: {e:?}");
                Vec::new()
            }
        };
        self.results.push((id, reqs, Instant::now(), RESULT_RETRY));
        events.push(GoalEvent::Accepted(id));
    }
}

/// The service mapping by name: `enhanced` (Fast DDS, the default RMW of
/// Humble and Jazzy) or `cyclone` (rmw_cyclonedds).
pub fn parse_service_mapping(name: &str) -> Result<ServiceMapping, String> {
    match name {
        "enhanced" => Ok(ServiceMapping::Enhanced),
        "cyclone" => Ok(ServiceMapping::Cyclone),
        "basic" => Ok(ServiceMapping::Basic),
        other => Err(format!(
            "unknown service mapping `{other}` (enhanced, cyclone or basic)"
        )),
    }
}
