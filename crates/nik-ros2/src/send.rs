//! `nik ros2 target`: publish one target point, the way a user (or RViz's
//! "Publish Point") would.

use std::time::Duration;

use nik_kinematics::Vec3;

use crate::error::Ros2Error;
use crate::ik_node::topic_label;
use crate::msg::{Header, Point, PointStamped, Time};
use crate::node::{NetworkOptions, RosNode, reliable};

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
    let mut ros = RosNode::open("nik_target", network)?;
    // `~/` names refer to the IK node's default name, which is where a
    // user sends targets.
    let topic = match topic.strip_prefix("~/") {
        Some(rest) => format!("/nik_ik/{rest}"),
        None => topic.to_string(),
    };
    let (publisher, name) = ros.advertise::<PointStamped>(&topic, reliable())?;
    let node = &ros.node;
    // Matched on the writer's side (the node's match events), then a
    // moment for the reader's side: volatile data sent before both ends
    // know each other is lost.
    let limit = Duration::from_secs_f64(timeout);
    if crate::action::block_on_timeout(publisher.wait_for_subscription(node), limit).is_none() {
        return Err(Ros2Error::Timeout(format!(
            "nobody subscribes to {} within {timeout:.1} s (is `nik ros2 ik` running?)",
            topic_label(&name)
        )));
    }
    std::thread::sleep(Duration::from_millis(200));
    publisher
        .publish(PointStamped {
            header: Header {
                stamp: Time::now(),
                frame_id: frame.to_string(),
            },
            point: Point {
                x: point[0],
                y: point[1],
                z: point[2],
            },
        })
        .map_err(|e| Ros2Error::Dds(format!("publishing: {e:?}")))?;
    tracing::info!(
        "target ({}, {}, {}) sent on {}",
        point[0],
        point[1],
        point[2],
        topic_label(&name)
    );
    std::thread::sleep(Duration::from_millis(300));
    Ok(())
}
