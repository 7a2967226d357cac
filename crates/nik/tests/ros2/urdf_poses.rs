//! URDF arms from `robot_description` and pose targets, reached and
//! refused.

use super::peers::rclpy;
use super::*;

/// Seeded joint vectors for `robot`, each within ±`spread` rad of the one
/// before (the first of `start`), kept `margin` inside the limits: targets
/// that are reachable and near each other. SplitMix64, so the same seed
/// gives the same vectors everywhere.
fn walk(robot: &nik_kinematics::Robot, start: &[f64], n: usize, spread: f64) -> Vec<Vec<f64>> {
    let mut state: u64 = 0x5eed_0013;
    let mut unit = || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let margin = 0.2;
    let mut q = start.to_vec();
    (0..n)
        .map(|_| {
            for (i, v) in q.iter_mut().enumerate() {
                let (lo, hi) = robot.limit(i);
                *v = (*v + spread * (2.0 * unit() - 1.0)).clamp(lo + margin, hi - margin);
            }
            q.clone()
        })
        .collect()
}

/// The joints of the mock arm's `reached joints [...]` lines.
fn reached_joints(log: &str) -> Vec<Vec<f64>> {
    log.lines()
        .filter_map(|l| l.split("reached joints [").nth(1))
        .map(|rest| {
            rest.split(']')
                .next()
                .unwrap()
                .split(',')
                .map(|s| s.trim().parse().unwrap())
                .collect()
        })
        .collect()
}

/// Script lines sending each pose target (full-precision position, then
/// orientation) and waiting `sleep` seconds for the arm to get there.
fn pose_target_lines(targets: &[(Vec<f64>, Vec<f64>)], sleep: &str) -> String {
    targets
        .iter()
        .map(|(p, o)| {
            format!(
                "$NIK ros2 target {} --orientation {} --loopback-only || exit 91\nsleep {sleep}\n",
                p.iter()
                    .map(|v| format!("{v:.17}"))
                    .collect::<Vec<_>>()
                    .join(" "),
                common::csv(o)
            )
        })
        .collect()
}

/// The angle between two unit quaternions, rad.
/// Each `reached` joint vector (checked by `nik fk`) puts the tool on its
/// target pose, within 0.1 mm and 1 mrad.
fn assert_reached_poses(
    urdf: &str,
    reached: &[Vec<f64>],
    targets: &[(Vec<f64>, Vec<f64>)],
    all: &str,
) {
    for (k, (q, (p, o))) in reached.iter().zip(targets).enumerate() {
        let (rp, ro) = common::fk_pose(urdf, q);
        let dp = rp
            .iter()
            .zip(p)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        let dr = quaternion_angle(&ro, o);
        assert!(
            dp < 1e-4 && dr < 1e-3,
            "target {k}: reached {q:?}, off by {dp:.2e} m and {dr:.2e} rad\n{all}"
        );
    }
}

fn quaternion_angle(a: &[f64], b: &[f64]) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    2.0 * dot.abs().min(1.0).acos()
}

#[test]
#[ignore = "needs `unshare --net` (root or CAP_SYS_ADMIN): run scripts/test"]
fn ik_node_builds_a_urdf_arm_from_robot_description_and_reaches_pose_targets() {
    let _guard = serial();
    need_netns();
    let work = tempfile::tempdir().unwrap();
    let urdf = repo_file("robots/six-axis.urdf");
    let robot =
        nik_kinematics::Robot::from_urdf_file(std::path::Path::new(&urdf), None, None).unwrap();
    // Ten poses near each other (each within 0.15 rad per joint of the
    // one before), made by `nik fk` from seeded joint vectors: reachable,
    // and an oracle independent of the node's solvers.
    let goals = walk(&robot, &[0.2, 0.3, 0.4, 0.1, 0.5, 0.2], 10, 0.15);
    let targets: Vec<(Vec<f64>, Vec<f64>)> =
        goals.iter().map(|q| common::fk_pose(&urdf, q)).collect();
    // The mock arm publishes the URDF (transient local) well before the
    // IK node exists: the node must get it as a late joiner. No model:
    // the exact solvers answer.
    let mut script = format!(
        "$NIK ros2 mock-arm '{urdf}' --loopback-only > mock.log 2>&1 &\nM=$!\nsleep 3\n\
         $NIK ros2 ik --robot-description --loopback-only --max-joint-velocity 2 > ik.log 2>&1 &\nI=$!\n"
    );
    script += &pose_target_lines(&targets, "2.5");
    script += "kill -INT $I $M; wait $I $M\n";
    let (ok, log) = in_netns(&script, work.path());
    let (mock, ik) = (read(work.path(), "mock.log"), read(work.path(), "ik.log"));
    let all = format!("{log}\n--- mock.log\n{mock}\n--- ik.log\n{ik}");
    assert!(ok, "{all}");
    assert!(
        mock.contains("robot description (") && mock.contains("on /robot_description"),
        "{all}"
    );
    assert!(
        ik.contains(
            "robot `six-axis`, chain world -> tool0: 6 joints (joint_1, joint_2, joint_3, \
             joint_4, joint_5, joint_6) (from /robot_description)"
        ),
        "{all}"
    );
    assert!(
        ik.contains("no model: solving position and pose targets"),
        "{all}"
    );
    assert!(
        ik.contains("10 targets, 0 superseded, 0 rejected, 10 trajectories sent"),
        "{all}"
    );
    assert!(ik.contains("; 10 pose targets"), "{all}");
    // Each target reached before the next: one `reached` line each, whose
    // joints (`nik fk` again) put the tool on the target pose.
    let reached = reached_joints(&mock);
    assert_eq!(reached.len(), targets.len(), "{all}");
    assert_reached_poses(&urdf, &reached, &targets, &all);
}

#[test]
#[ignore = "needs `unshare --net` (root or CAP_SYS_ADMIN): run scripts/test"]
fn a_pose_network_answers_far_pose_targets_with_its_cold_start() {
    let _guard = serial();
    need_netns();
    let work = tempfile::tempdir().unwrap();
    let urdf = repo_file("robots/six-axis.urdf");
    // A briefly trained pose network with a cold-start table.
    let data = work.path().join("d.csv");
    let model = work.path().join("pose.nikm");
    nik()
        .args(["dataset", &urdf, "--random", "1000", "--pose", "--out"])
        .arg(&data)
        .assert()
        .success();
    nik()
        .args(["train", &urdf, "--epochs", "2", "--hidden", "16", "-q"])
        .args(["--cold-start", "--cold-start-rows", "4096", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(&model)
        .assert()
        .success();
    // Three poses far from the arm's home and from each other: nothing
    // near them to start from but the table.
    let goals = [
        [2.0, 1.2, -1.5, 2.2, -1.0, 1.5],
        [-2.0, -0.8, 1.8, -1.5, 1.2, -2.0],
        [1.0, -1.2, 0.5, -2.5, 1.6, 0.8],
    ];
    let targets: Vec<(Vec<f64>, Vec<f64>)> =
        goals.iter().map(|q| common::fk_pose(&urdf, q)).collect();
    let mut script = format!(
        "$NIK ros2 mock-arm '{urdf}' --loopback-only > mock.log 2>&1 &\nM=$!\nsleep 3\n\
         $NIK ros2 ik '{urdf}' --model \"$MODEL\" --loopback-only --max-joint-velocity 4 > ik.log 2>&1 &\nI=$!\n"
    );
    script += &pose_target_lines(&targets, "4");
    script += "kill -INT $I $M; wait $I $M\n";
    let (ok, log) = in_netns_with(&script, work.path(), &model);
    let (mock, ik) = (read(work.path(), "mock.log"), read(work.path(), "ik.log"));
    let all = format!("{log}\n--- mock.log\n{mock}\n--- ik.log\n{ik}");
    assert!(ok, "{all}");
    assert!(
        ik.contains("solving pose targets with the learned pose cascade"),
        "{all}"
    );
    assert!(
        ik.contains("3 targets, 0 superseded, 0 rejected, 3 trajectories sent"),
        "{all}"
    );
    let reached = reached_joints(&mock);
    assert_eq!(reached.len(), targets.len(), "{all}");
    assert_reached_poses(&urdf, &reached, &targets, &all);
}

#[test]
#[ignore = "needs `unshare --net` (root or CAP_SYS_ADMIN): run scripts/test"]
fn robot_description_and_pose_targets_refuse_bad_input() {
    let _guard = serial();
    need_netns();
    let work = tempfile::tempdir().unwrap();
    let urdf = repo_file("robots/six-axis.urdf");
    // Usage and setting errors: clap's (exit 2) or nik's (exit 1), each
    // before any DDS traffic, except the wait for a description nobody
    // publishes (nothing else runs in the namespace yet).
    let six_with_sim_model = format!("$NIK ros2 ik '{urdf}' --model \"$MODEL\" --loopback-only");
    let cases: Vec<(&str, &str, &str)> = vec![
        (
            "$NIK ros2 ik sim --robot-description --loopback-only",
            "2",
            "cannot be used with '--robot-description'",
        ),
        (
            "$NIK ros2 ik --loopback-only",
            "2",
            "<ROBOT|--robot-description>",
        ),
        (
            "$NIK ros2 ik sim --robot-description-topic /x --loopback-only",
            "2",
            "cannot be used with '--robot-description-topic",
        ),
        (
            "$NIK ros2 ik --robot-description --robot-description-wait 3 --loopback-only",
            "1",
            "no robot description on /robot_description within 3.0 s",
        ),
        // The library says what is missing, the CLI which command provides it.
        (
            "$NIK ros2 ik --robot-description --robot-description-wait 1 --loopback-only",
            "1",
            "on this domain?); `nik ros2 mock-arm ARM.urdf` publishes one for a URDF arm",
        ),
        (
            "$NIK ros2 target 0.1 0.2 0.3 --wait 1 --loopback-only",
            "1",
            "within 1.0 s (no IK node, or other reader of targets, on this domain); is `nik ros2 ik` running?",
        ),
        (
            "$NIK ros2 ik --robot-description --robot-description-wait -1 --loopback-only",
            "1",
            "--robot-description-wait",
        ),
        (
            "$NIK ros2 ik sim --max-orientation-error 0 --loopback-only",
            "1",
            "max orientation error",
        ),
        (
            "$NIK ros2 target 0 0 0 --orientation 1,2,3 --loopback-only",
            "1",
            "--orientation takes 4 numbers",
        ),
        // The sim model on the six-axis arm: the model of another arm.
        (&six_with_sim_model, "1", "six-axis"),
    ];
    let mut script = String::new();
    for (i, (cmd, _, _)) in cases.iter().enumerate() {
        script += &format!("timeout 20 {cmd} > case{i}.txt 2>&1; echo \"$?\" > case{i}.rc\n");
    }
    // Then the loop, with targets it must refuse: a zero and a NaN
    // quaternion, a pose in another frame; then a point target (no model:
    // the exact solvers) that it sends.
    let goal = [0.1, 0.2, 0.3, 0.1, 0.2, 0.3];
    let (p, _) = common::fk_pose(&urdf, &goal);
    script += &format!(
        "$NIK ros2 mock-arm '{urdf}' --loopback-only > mock.log 2>&1 &\nM=$!\n\
         $NIK ros2 ik --robot-description --frame world --loopback-only --max-joint-velocity 2 > ik.log 2>&1 &\nI=$!\n\
         $NIK ros2 target 0.5 0.3 0.6 --orientation 0,0,0,0 --loopback-only || exit 91\nsleep 1.5\n\
         $NIK ros2 target 0.5 0.3 0.6 --orientation nan,0,0,1 --loopback-only || exit 92\nsleep 1.5\n\
         $NIK ros2 target 0.5 0.3 0.6 --orientation 0,0,0,1 --frame tool0 --loopback-only || exit 93\nsleep 1.5\n\
         $NIK ros2 target {} {} {} --loopback-only || exit 94\nsleep 3\n\
         kill -INT $I $M; wait $I $M\n",
        p[0], p[1], p[2]
    );
    let (ok, log) = in_netns(&script, work.path());
    let (mock, ik) = (read(work.path(), "mock.log"), read(work.path(), "ik.log"));
    let all = format!("{log}\n--- mock.log\n{mock}\n--- ik.log\n{ik}");
    for (i, (cmd, rc_want, needle)) in cases.iter().enumerate() {
        let out = read(work.path(), &format!("case{i}.txt"));
        let rc = read(work.path(), &format!("case{i}.rc"));
        let what = format!("case {i}: {cmd}\nrc {rc}\n{out}\n--- script log\n{log}");
        assert_eq!(rc.trim(), *rc_want, "{what}");
        assert!(out.contains(needle), "no `{needle}` in {what}");
        assert!(!out.contains("panicked"), "{what}");
    }
    assert!(ok, "{all}");
    assert_eq!(
        ik.matches("is not a rotation: the quaternion").count(),
        2,
        "{all}"
    );
    assert!(
        ik.contains("target frame `tool0` is not the robot's base frame `world`"),
        "{all}"
    );
    assert!(
        ik.contains("4 targets, 0 superseded, 3 rejected, 1 trajectories sent"),
        "{all}"
    );
    assert!(ik.contains("; 3 pose targets"), "{all}");
    // Only the point target moved the arm, onto its target.
    assert!(mock.contains("mock-arm: 1 trajectories"), "{all}");
    let reached = reached_points(&mock);
    assert_eq!(reached.len(), 1, "{all}");
    let r = reached[0];
    let d = ((r[0] - p[0]).powi(2) + (r[1] - p[1]).powi(2) + (r[2] - p[2]).powi(2)).sqrt();
    assert!(d < 2e-4, "reached {r:?} for {p:?}\n{all}");
}

#[test]
#[ignore = "needs `unshare --net` and python3 with the pip ROS wheels (rclpy, Fast DDS): run scripts/test"]
fn rclpy_peer_publishes_robot_description_and_pose_targets() {
    rclpy("description");
}
