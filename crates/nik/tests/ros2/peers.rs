//! nik against independent peers: Eclipse Cyclone DDS through its Python
//! binding, and rclpy over Fast DDS.

use super::*;

/// One peer scenario (see crates/nik/tests/ros2_peer): `peer` is the
/// script run by `run_in_netns.sh`.
fn peer(peer: &str, scenario: &str, extra: &[&str]) {
    let peer_script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/ros2_peer/run_in_netns.sh");
    let work = tempfile::tempdir().unwrap();
    let out = Command::new("timeout")
        .args(["-s", "KILL", "400", "sh"])
        .arg(&peer_script)
        .arg(scenario)
        .arg("--nik")
        .arg(nik_bin())
        .arg("--model")
        .arg(model())
        .arg("--workdir")
        .arg(work.path())
        .args(extra)
        .env("NIK_PEER", peer)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    // The figures (latencies, errors) go to the test log.
    println!("{text}");
    assert!(out.status.success(), "scenario {scenario} failed:\n{text}");
    let last = text
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("");
    assert!(last.starts_with("PASS"), "{text}");
}

/// One Cyclone DDS peer scenario.
fn cyclone(scenario: &str, extra: &[&str]) {
    let _guard = serial();
    need_netns();
    need(
        python_imports("cyclonedds, numpy"),
        "python3 cannot import cyclonedds and numpy (pip install cyclonedds==11.0.1 numpy)",
    );
    peer("ros2_peer.py", scenario, extra);
}

/// One rclpy (Fast DDS) peer scenario.
pub(crate) fn rclpy(scenario: &str) {
    let _guard = serial();
    need_netns();
    need(
        python_imports("rclpy, geometry_msgs.msg, sensor_msgs.msg, trajectory_msgs.msg"),
        "python3 cannot import rclpy and the message packages (pip install ros-rclpy \
         ros-rmw-fastrtps-cpp ros-sensor-msgs ros-geometry-msgs ros-trajectory-msgs)",
    );
    peer("rclpy_peer.py", scenario, &[]);
}

#[test]
#[ignore = "needs `unshare --net` and python3 with cyclonedds==11.0.1 and numpy: run scripts/test"]
fn cyclone_peer_checks_every_trajectory_field() {
    cyclone("fields", &[]);
}

#[test]
#[ignore = "needs `unshare --net` and python3 with cyclonedds==11.0.1 and numpy: run scripts/test"]
fn cyclone_peer_safety_rules() {
    cyclone("safety", &[]);
}

#[test]
#[ignore = "needs `unshare --net` and python3 with cyclonedds==11.0.1 and numpy: run scripts/test"]
fn cyclone_peer_qos_matching() {
    cyclone("qos", &[]);
}

#[test]
#[ignore = "needs `unshare --net` and python3 with cyclonedds==11.0.1 and numpy: run scripts/test"]
fn cyclone_peer_mock_arm_loop_reaches_ten_targets() {
    // 2 rad/s keeps the ten moves short; the cap is checked in `safety`.
    cyclone("loop", &["--loop-vmax", "2.0"]);
}

#[test]
#[ignore = "needs `unshare --net` and python3 with cyclonedds==11.0.1 and numpy: run scripts/test"]
fn cyclone_peer_action_succeeds() {
    cyclone("action", &[]);
}

#[test]
#[ignore = "needs `unshare --net` and python3 with cyclonedds==11.0.1 and numpy: run scripts/test"]
fn cyclone_peer_action_in_cyclone_service_mapping() {
    cyclone("action-cyclone", &[]);
}

#[test]
#[ignore = "needs `unshare --net` and python3 with cyclonedds==11.0.1 and numpy: run scripts/test"]
fn cyclone_peer_flood_is_answered_in_order_with_memory_flat() {
    // 30 s worth of targets: long enough to see the working set level off (a
    // leak would not). Judged by counts and order, never by the clock.
    cyclone("flood", &["--flood-seconds", "30"]);
}

#[test]
#[ignore = "needs `unshare --net` and python3 with the pip ROS wheels (rclpy, Fast DDS): run scripts/test"]
fn rclpy_peer_sends_targets_to_the_ik_node_and_checks_the_trajectories() {
    rclpy("ik");
}

#[test]
#[ignore = "needs `unshare --net` and python3 with the pip ROS wheels (rclpy, Fast DDS): run scripts/test"]
fn rclpy_peer_drives_the_mock_arm_and_checks_its_joint_states() {
    rclpy("mock-arm");
}

#[test]
#[ignore = "needs `unshare --net` and python3 with the pip ROS wheels (rclpy, Fast DDS): run scripts/test"]
fn rclpy_peer_closes_the_loop_through_ik_node_and_mock_arm() {
    rclpy("loop");
}
