//! `/robot_description`: the URDF text robot_state_publisher publishes
//! (std_msgs/String, reliable, transient local). `nik ros2 ik
//! --robot-description` builds its robot from it; `nik ros2 mock-arm
//! ARM.urdf` publishes it.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use nik_kinematics::Robot;

use crate::error::Ros2Error;
use crate::ik_node::topic_label;
use crate::msg::StringMsg;
use crate::node::{RosNode, latched, wait_duration};

/// Where robot_state_publisher publishes the URDF.
pub const ROBOT_DESCRIPTION_TOPIC: &str = "/robot_description";

/// Waits up to `timeout` s for the robot description on `topic` and
/// returns its text and the topic's resolved name. The subscription is
/// transient local, so a description published before this node started
/// arrives too (DDS discovery repeats every 10 s: allow 30 s or more).
pub fn receive_robot_description(
    ros: &mut RosNode,
    topic: &str,
    timeout: f64,
    stop: &AtomicBool,
) -> Result<(String, String), Ros2Error> {
    let limit = wait_duration("the robot-description wait", timeout)?;
    let (sub, name) = ros.subscribe::<StringMsg>(topic, latched())?;
    let label = topic_label(&name);
    tracing::info!(
        "waiting up to {:.1} s for the robot description on {label}",
        limit.as_secs_f64()
    );
    let deadline = Instant::now() + limit;
    let mut warned = false;
    loop {
        match sub.take() {
            Ok(Some((msg, _))) => return Ok((msg.data, label)),
            Ok(None) => {}
            Err(e) if !warned => {
                warned = true;
                tracing::warn!("ignoring an unreadable message on {label}: {e:?}");
            }
            Err(_) => {}
        }
        if stop.load(Ordering::SeqCst) {
            return Err(Ros2Error::Timeout(format!(
                "stopped while waiting for the robot description on {label}"
            )));
        }
        if Instant::now() >= deadline {
            return Err(Ros2Error::NoRobotDescription {
                topic: label,
                waited: limit.as_secs_f64(),
            });
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The chain from `base` to `tip` (URDF defaults when `None`) of the
/// description `text` received on `topic`. A text that is not a usable
/// URDF is [`Ros2Error::BadRobotDescription`], naming the topic, with the
/// URDF problem as its source.
pub fn robot_from_description(
    text: &str,
    topic: &str,
    base: Option<&str>,
    tip: Option<&str>,
) -> Result<Robot, Ros2Error> {
    Robot::from_urdf_str(text, topic, base, tip).map_err(|source| Ros2Error::BadRobotDescription {
        topic: topic.to_string(),
        source,
    })
}

/// A line naming the robot and its joints, for the logs.
pub fn describe_robot(robot: &Robot) -> String {
    let chain = robot
        .chain()
        .map(|c| format!(", chain {} -> {}", c.base_link(), c.tip_link()))
        .unwrap_or_default();
    format!(
        "robot `{}`{chain}: {} joints ({})",
        robot.name(),
        robot.dof(),
        robot.joint_names().join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO_LINK: &str = r#"<robot name="two">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#;

    #[test]
    fn a_description_becomes_the_robot_with_the_urdf_joint_names() {
        let robot = robot_from_description(TWO_LINK, "/robot_description", None, None).unwrap();
        assert_eq!(robot.joint_names(), ["j1", "j2"]);
        let line = describe_robot(&robot);
        assert!(
            line.contains("robot `two`, chain a -> c: 2 joints (j1, j2)"),
            "{line}"
        );
    }

    #[test]
    fn a_malformed_description_names_the_topic_and_the_urdf_problem() {
        for (text, problem) in [
            ("<robot name=\"x\"><link name=\"a\">", "not well-formed XML"),
            ("not xml at all", "not well-formed XML"),
            (TWO_LINK, "no link \"nowhere\""),
        ] {
            let tip = text.contains("two").then_some("nowhere");
            let e = robot_from_description(text, "/robot_description", None, tip).unwrap_err();
            let full = format!("{e}: {}", std::error::Error::source(&e).unwrap());
            assert!(
                full.starts_with(
                    "the robot description on /robot_description is not a usable URDF: "
                ),
                "{full}"
            );
            assert!(full.contains(problem), "{full}");
        }
    }
}
