//! control_msgs/action/FollowJointTrajectory over ros2-client's action
//! mapping, and a blocking wait with a deadline for discovery.

use std::future::Future;
use std::time::Duration;

use ros2_client::action::{ActionClientQosPolicies, ActionServerQosPolicies};
use ros2_client::dds::{ActionClient, ActionServer};
use ros2_client::{ActionTypeName, Node, ServiceMapping};

use crate::error::Ros2Error;
use crate::msg::{
    FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal, FollowJointTrajectoryResult,
};
use crate::node::{action_status, reliable, resolve_name};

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

/// Runs `fut` to completion on this thread, or gives up after `limit`.
pub fn block_on_timeout<F: Future>(fut: F, limit: Duration) -> Option<F::Output> {
    let (tx, rx) = futures::channel::oneshot::channel::<()>();
    std::thread::spawn(move || {
        std::thread::sleep(limit);
        let _ = tx.send(());
    });
    let fut = std::pin::pin!(fut);
    match futures::executor::block_on(futures::future::select(fut, rx)) {
        futures::future::Either::Left((out, _)) => Some(out),
        futures::future::Either::Right(_) => None,
    }
}

/// Waits until the action server answers (its goal and result services
/// matched), up to `limit`.
pub fn wait_for_server(client: &FjtClient, node: &Node, limit: Duration) -> Result<(), Ros2Error> {
    let both = async {
        client.goal_client().wait_for_service(node).await;
        client.result_client().wait_for_service(node).await;
    };
    block_on_timeout(both, limit).ok_or_else(|| {
        Ros2Error::Timeout(format!(
            "no FollowJointTrajectory action server answered within {:.1} s \
             (is the controller running, on this ROS_DOMAIN_ID?)",
            limit.as_secs_f64()
        ))
    })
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
