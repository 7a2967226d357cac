//! `nik ros2 target`: publish one target, a point (geometry_msgs/
//! PointStamped, the way RViz's "Publish Point" does) or a full pose
//! (geometry_msgs/PoseStamped).

use std::time::Duration;

use nik_kinematics::Vec3;

use crate::error::Ros2Error;
use crate::ik_node::topic_label;
use crate::msg::{Header, Point, PointStamped, Pose, PoseStamped, Quaternion, RosType, Time};
use crate::node::{NetworkOptions, RosNode, reliable, wait_duration};

/// Publishes `point` once on `topic` after a subscriber has matched
/// (waiting up to `timeout` s), then lingers briefly so a reliable
/// delivery completes before the process exits.
pub fn send_target(
    point: Vec3,
    frame: &str,
    topic: &str,
    network: &NetworkOptions,
    timeout: f64,
) -> Result<(), Ros2Error> {
    let msg = PointStamped {
        header: header(frame),
        point: to_point(point),
    };
    let label = send_once(msg, topic, network, timeout)?;
    tracing::info!(
        "target ({}, {}, {}) sent on {label}",
        point[0],
        point[1],
        point[2]
    );
    Ok(())
}

/// [`send_target`] for a full pose: the tool at `point` with the
/// orientation `quaternion` (`[qx, qy, qz, qw]`, sent as given: the node
/// normalises it, or refuses one that is not a rotation).
pub fn send_pose_target(
    point: Vec3,
    quaternion: [f64; 4],
    frame: &str,
    topic: &str,
    network: &NetworkOptions,
    timeout: f64,
) -> Result<(), Ros2Error> {
    let [x, y, z, w] = quaternion;
    let msg = PoseStamped {
        header: header(frame),
        pose: Pose {
            position: to_point(point),
            orientation: Quaternion { x, y, z, w },
        },
    };
    let label = send_once(msg, topic, network, timeout)?;
    tracing::info!(
        "pose target ({}, {}, {}), orientation ({x}, {y}, {z}, {w}) sent on {label}",
        point[0],
        point[1],
        point[2]
    );
    Ok(())
}

fn header(frame: &str) -> Header {
    Header {
        stamp: Time::now(),
        frame_id: frame.to_string(),
    }
}

fn to_point(p: Vec3) -> Point {
    Point {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// Publishes `msg` once on `topic` when a subscriber has matched; the
/// topic's resolved name.
fn send_once<T: RosType + std::fmt::Debug + 'static>(
    msg: T,
    topic: &str,
    network: &NetworkOptions,
    timeout: f64,
) -> Result<String, Ros2Error> {
    let limit = wait_duration("the subscriber wait", timeout)?;
    let mut ros = RosNode::open("nik_target", network)?;
    // `~/` names refer to the IK node's default name, which is where a
    // user sends targets.
    let topic = match topic.strip_prefix("~/") {
        Some(rest) => format!("/nik_ik/{rest}"),
        None => topic.to_string(),
    };
    let (publisher, name) = ros.advertise::<T>(&topic, reliable())?;
    let node = &ros.node;
    // Matched on the writer's side (the node's match events), then a
    // moment for the reader's side: volatile data sent before both ends
    // know each other is lost.
    if !crate::action::poll_until(limit, || crate::action::subscribed(&publisher, node)) {
        return Err(Ros2Error::NoSubscriber {
            topic: topic_label(&name),
            waited: limit.as_secs_f64(),
        });
    }
    std::thread::sleep(Duration::from_millis(200));
    publisher
        .publish(msg)
        .map_err(|e| Ros2Error::Dds(format!("publishing: {e:?}")))?;
    std::thread::sleep(Duration::from_millis(300));
    Ok(topic_label(&name))
}
