//! The ROS 2 node over real DDS, end to end.
//!
//! The network rule: every DDS process here runs inside a network
//! namespace that the test creates (`unshare --net`, only `lo`, brought
//! up with multicast inside) and that vanishes with it, and nik runs with
//! `--loopback-only`. Nothing is ever started in the host's namespace.
//!
//! Three kinds of test:
//! - nik against nik (mock arm + IK node + `nik ros2 target`/`draw`):
//!   needs only `unshare`;
//! - nik against an independent DDS implementation, Eclipse Cyclone DDS
//!   through its Python binding (`crates/nik/tests/ros2_peer/ros2_peer.py`),
//!   which checks every field of what nik sends;
//! - nik against a real ROS 2 client, rclpy over Fast DDS
//!   (`crates/nik/tests/ros2_peer/rclpy_peer.py`, the pip ROS wheels).
//!
//! Every test here needs a peer (namespace rights, Python packages), so
//! each is `#[ignore]` with the reason: a plain `cargo test` shows them as
//! ignored, never as passed. `scripts/test` installs the peers and runs
//! them with `--include-ignored`; run that way, a missing prerequisite is
//! a failure.
//!
//! They stay in the `nik` package although they test `nik-ros2`: they run
//! the `nik` binary, which only this package's tests can name
//! (`CARGO_BIN_EXE_nik`); `nik-ros2` cannot depend on `nik` (a cycle).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

mod common;
use common::{nik, nik_bin, repo_file};

/// DDS tests run one at a time: they share two cores and the loopback.
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

/// An ignored test that was asked to run fails when its peer is missing.
fn need(ok: bool, why: &str) {
    assert!(ok, "cannot run: {why} (scripts/test installs the peers)");
}

fn need_netns() {
    need(netns_ok(), "`unshare --net` is not permitted here");
}

/// Whether this process may create a network namespace.
fn netns_ok() -> bool {
    Command::new("unshare")
        .args(["--net", "--", "true"])
        .status()
        .is_ok_and(|s| s.success())
}

fn python_imports(modules: &str) -> bool {
    Command::new("python3")
        .args(["-c", &format!("import {modules}")])
        .status()
        .is_ok_and(|s| s.success())
}

/// A model for the sim arm, trained once per test run (a few seconds).
fn model() -> PathBuf {
    static MODEL: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    MODEL
        .get_or_init(|| {
            let dir = tempfile::tempdir().unwrap();
            let data = dir.path().join("d.parquet");
            let model = dir.path().join("m.nikm");
            let run = |args: &[&str]| {
                let out = Command::new(nik_bin())
                    .args(args)
                    .env("NIK_LOG", "warn")
                    .output()
                    .unwrap();
                assert!(
                    out.status.success(),
                    "{args:?}: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
            };
            run(&[
                "dataset",
                "sim",
                "--grid",
                "20",
                "--samples",
                "5",
                "-q",
                "--out",
                data.to_str().unwrap(),
            ]);
            run(&[
                "train",
                "sim",
                "--epochs",
                "30",
                "-q",
                "--data",
                data.to_str().unwrap(),
                "--out",
                model.to_str().unwrap(),
            ]);
            (dir, model)
        })
        .1
        .clone()
}

/// Runs `script` (sh) inside a fresh network namespace with `lo` up;
/// `$NIK` and `$MODEL` are set. Returns (status ok, stdout+stderr).
fn in_netns(script: &str, work: &Path) -> (bool, String) {
    in_netns_with(script, work, &model())
}

/// [`in_netns`] with `$MODEL` set to `model`.
fn in_netns_with(script: &str, work: &Path, model: &Path) -> (bool, String) {
    let full = format!(
        "set -u\nip link set lo up || exit 90\nip link set lo multicast on || exit 90\ncd '{}'\n{script}",
        work.display()
    );
    let out = Command::new("timeout")
        .args([
            "-s",
            "KILL",
            "240",
            "unshare",
            "--net",
            "--fork",
            "--kill-child",
            "--",
            "sh",
            "-c",
            &full,
        ])
        .env("NIK", nik_bin())
        .env("MODEL", model)
        .env("NIK_LOG", "info,rustdds=off,ros2_client=error")
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.success(), text)
}

/// Parses the mock arm's `tool at (x, y, z)` lines.
fn reached_points(log: &str) -> Vec<[f64; 3]> {
    log.lines()
        .filter_map(|l| l.split("tool at (").nth(1))
        .map(|rest| {
            let inner = rest.trim_end_matches(')');
            let v: Vec<f64> = inner
                .split(',')
                .map(|s| s.trim().parse().unwrap())
                .collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// A file the script left in the work directory ("" if none).
fn read(work: &Path, name: &str) -> String {
    std::fs::read_to_string(work.join(name)).unwrap_or_default()
}

/// The IK node's per-target log lines (`target (x, y, z) -> joints ...`).
fn solved_lines(ik_log: &str) -> Vec<&str> {
    ik_log
        .lines()
        .filter(|l| l.contains("target (") && l.contains("-> joints"))
        .collect()
}

#[test]
#[ignore = "needs `unshare --net` (root or CAP_SYS_ADMIN): run scripts/test"]
fn nik_drives_its_mock_arm_to_targets_and_draws_through_the_action() {
    let _guard = serial();
    need_netns();
    let work = tempfile::tempdir().unwrap();
    // Targets: FK of joints inside the limits (an independent oracle is
    // the closed form, checked below through the mock arm's report).
    let targets = [[0.1, 0.2, 0.1], [-0.15, 0.25, 0.05], [0.05, 0.3, -0.1]];
    // Every process on domain 7, through ROS_DOMAIN_ID as with ROS 2.
    let mut script = String::from(
        "export ROS_DOMAIN_ID=7\n$NIK ros2 mock-arm sim --loopback-only > mock.log 2>&1 &\nM=$!\n\
         $NIK ros2 ik sim --model \"$MODEL\" --loopback-only --max-joint-velocity 1.5 > ik.log 2>&1 &\nI=$!\n",
    );
    for t in &targets {
        script += &format!(
            "$NIK ros2 target {} {} {} --loopback-only || exit 91\nsleep 3.5\n",
            t[0], t[1], t[2]
        );
    }
    script += "$NIK ros2 draw sim --model \"$MODEL\" --path star --duration 2 --via action --loopback-only > draw.out 2>&1; echo \"draw rc=$?\" >> draw.out\n";
    script += "kill -INT $I $M; wait $I $M\n";
    let (ok, log) = in_netns(&script, work.path());
    let (mock, ik, draw) = (
        read(work.path(), "mock.log"),
        read(work.path(), "ik.log"),
        read(work.path(), "draw.out"),
    );
    let all = format!("{log}\n--- mock.log\n{mock}\n--- ik.log\n{ik}\n--- draw.out\n{draw}");
    assert!(ok, "{all}");
    let reached = reached_points(&mock);
    assert!(reached.len() > targets.len(), "{all}");
    for (r, t) in reached.iter().zip(&targets) {
        let d = ((r[0] - t[0]).powi(2) + (r[1] - t[1]).powi(2) + (r[2] - t[2]).powi(2)).sqrt();
        // The log prints 4 decimals: 1e-4 m resolution.
        assert!(d < 2e-4, "reached {r:?} for target {t:?}\n{all}");
    }
    assert!(draw.contains("result: SUCCESSFUL (0)"), "{all}");
    assert!(draw.contains("draw rc=0"), "{all}");
    assert!(ik.contains("node /nik_ik on domain 7"), "{all}");
    assert!(mock.contains("mock arm `sim` on domain 7"), "{all}");
    // The trained network answered every target (directly, or in steps
    // along the line for a far one), never the exact fallback, which
    // would answer for a useless network too.
    assert!(ik.contains("3 trajectories sent ("), "{all}");
    assert!(ik.contains(", 0 by the exact fallback)"), "{all}");
    let lines = solved_lines(&ik);
    assert_eq!(lines.len(), 3, "{all}");
    assert!(
        lines.iter().all(|l| l.ends_with("solved by the network")
            || l.ends_with("solved by the network in steps")),
        "{all}"
    );
}

#[test]
#[ignore = "needs `unshare --net` (root or CAP_SYS_ADMIN): run scripts/test"]
fn a_useless_network_is_answered_by_the_exact_fallback_and_says_so() {
    let _guard = serial();
    need_netns();
    let work = tempfile::tempdir().unwrap();
    // Random weights: the network's answer is nowhere near the target.
    let robot = nik_kinematics::preset("sim").unwrap();
    let useless = work.path().join("useless.nikm");
    nik_infer::testing::random_model(
        &robot,
        &[16],
        nik_infer::Activation::Tanh,
        nik_infer::OutputMode::Absolute,
        5,
    )
    .save(&useless)
    .unwrap();
    let script = "$NIK ros2 mock-arm sim --loopback-only > mock.log 2>&1 &\nM=$!\n\
        $NIK ros2 ik sim --model \"$MODEL\" --refine 0 --max-joint-velocity 2 --loopback-only > ik.log 2>&1 &\nI=$!\n\
        $NIK ros2 target 0.1 0.2 0.1 --loopback-only || exit 91\nsleep 3\n\
        kill -INT $I $M; wait $I $M\n";
    let (ok, log) = in_netns_with(script, work.path(), &useless);
    let ik = read(work.path(), "ik.log");
    let all = format!("{log}\n--- ik.log\n{ik}");
    assert!(ok, "{all}");
    let lines = solved_lines(&ik);
    assert_eq!(lines.len(), 1, "{all}");
    assert!(
        lines[0].ends_with("solved by the exact fallback (dls)"),
        "{all}"
    );
    assert!(
        ik.contains("1 trajectories sent (0 by the network in steps, 1 by the exact fallback)"),
        "{all}"
    );
    // The fallback's answer still reaches the target.
    let reached = reached_points(&read(work.path(), "mock.log"));
    let r = reached.last().unwrap_or_else(|| panic!("{all}"));
    let d = ((r[0] - 0.1).powi(2) + (r[1] - 0.2).powi(2) + (r[2] - 0.1).powi(2)).sqrt();
    assert!(d < 2e-4, "reached {r:?}\n{all}");
}

#[test]
#[ignore = "needs `unshare --net` (root or CAP_SYS_ADMIN): run scripts/test"]
fn nothing_is_published_before_a_joint_state_or_for_bad_targets() {
    let _guard = serial();
    need_netns();
    let work = tempfile::tempdir().unwrap();
    // No mock arm, so no joint states: the node must refuse everything.
    let script = "$NIK ros2 ik sim --model \"$MODEL\" --loopback-only > ik.log 2>&1 &\nI=$!\n\
        $NIK ros2 target 0.1 0.2 0.1 --loopback-only || exit 91\n\
        $NIK ros2 mock-arm sim --loopback-only > mock.log 2>&1 &\nM=$!\nsleep 1.5\n\
        $NIK ros2 target nan 0.2 0.1 --loopback-only || exit 92\n\
        $NIK ros2 target 10 0 0 --loopback-only || exit 93\nsleep 1\n\
        kill -INT $I $M; wait $I $M\n\
        ROS_DOMAIN_ID=abc $NIK ros2 ik sim --model \"$MODEL\" --loopback-only > domain.log 2>&1; echo \"$?\" > domain.rc\n";
    let (ok, log) = in_netns(script, work.path());
    let (ik, mock, domain) = (
        read(work.path(), "ik.log"),
        read(work.path(), "mock.log"),
        read(work.path(), "domain.log"),
    );
    let all = format!("{log}\n--- ik.log\n{ik}\n--- mock.log\n{mock}\n--- domain.log\n{domain}");
    assert!(ok, "{all}");
    assert!(ik.contains("no joint state received yet"), "{all}");
    assert!(ik.contains("is not finite"), "{all}");
    assert!(ik.contains("is unreachable"), "{all}");
    assert!(ik.contains("3 rejected, 0 trajectories sent"), "{all}");
    assert!(mock.contains("mock-arm: 0 trajectories"), "{all}");
    assert!(
        domain.contains("ROS_DOMAIN_ID=`abc` is not a domain id"),
        "{all}"
    );
    assert_eq!(read(work.path(), "domain.rc").trim(), "1", "{all}");
}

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
fn rclpy(scenario: &str) {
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

#[test]
#[ignore = "needs `unshare --net` (root or CAP_SYS_ADMIN): run scripts/test"]
fn bad_settings_are_clear_errors_before_joining_dds() {
    let _guard = serial();
    need_netns();
    let work = tempfile::tempdir().unwrap();
    let four = repo_file("robots/four-link.toml");
    let four_case = format!("$NIK ros2 ik '{four}' --model \"$MODEL\" --loopback-only");
    // Each must fail at once with a message naming the value; none may
    // reach DDS (they would hang waiting for peers otherwise). Each case's
    // own output is checked, not the log of all of them.
    let cases: Vec<(&str, &str)> = vec![
        (
            "$NIK ros2 ik sim --model missing.nikm --loopback-only",
            "missing.nikm",
        ),
        (
            "$NIK ros2 ik sim --model \"$MODEL\" --max-joint-velocity -1 --loopback-only",
            "max joint velocity",
        ),
        (
            "$NIK ros2 ik sim --model \"$MODEL\" --domain-id 999 --loopback-only",
            "--domain-id `999`",
        ),
        (
            "$NIK ros2 ik sim --model \"$MODEL\" --stale-timeout 0 --loopback-only",
            "--stale-timeout",
        ),
        (
            "$NIK ros2 ik sim --model \"$MODEL\" --service-mapping zenoh --loopback-only",
            "unknown service mapping `zenoh`",
        ),
        // The sim model on the 4-joint arm: refused for the robot, not
        // for a missing file.
        (&four_case, "four-link"),
        (
            "$NIK ros2 draw sim --model \"$MODEL\" --path nowhere.csv --loopback-only",
            "nowhere.csv",
        ),
        (
            "$NIK ros2 draw sim --model \"$MODEL\" --duration -2 --loopback-only",
            "--duration",
        ),
        (
            "$NIK ros2 mock-arm sim --initial 0,0 --loopback-only",
            "--initial",
        ),
        (
            "$NIK ros2 mock-arm sim --initial 5,5,5 --loopback-only",
            "outside its limits",
        ),
        ("$NIK ros2 mock-arm sim --rate 0 --loopback-only", "--rate"),
    ];
    let mut script = String::new();
    for (i, (cmd, _)) in cases.iter().enumerate() {
        script += &format!("timeout 20 {cmd} > case{i}.txt 2>&1; echo \"$?\" > case{i}.rc\n");
    }
    let (_, log) = in_netns(&script, work.path());
    for (i, (cmd, needle)) in cases.iter().enumerate() {
        let out = read(work.path(), &format!("case{i}.txt"));
        let rc = read(work.path(), &format!("case{i}.rc"));
        let what = format!("case {i}: {cmd}\nrc {rc}\n{out}\n--- script log\n{log}");
        assert_eq!(rc.trim(), "1", "{what}");
        assert!(out.contains(needle), "no `{needle}` in {what}");
        if cmd.contains("four-link") {
            // The robot file was found: the refusal is about the robot.
            assert!(!out.contains("No such file"), "{what}");
        }
        assert!(!out.contains("panicked"), "{what}");
    }
}

#[test]
#[ignore = "needs `unshare --net` (root or CAP_SYS_ADMIN): run scripts/test"]
fn controller_names_the_topics_and_max_error_bounds_what_is_sent() {
    let _guard = serial();
    need_netns();
    let work = tempfile::tempdir().unwrap();
    // Just beyond the sim arm's reach (6.7 mm, see below): refused at the
    // default --max-error (1 mm), sent (to the nearest point) with 10 mm.
    let script = "$NIK ros2 mock-arm sim --controller arm_ctl --loopback-only > mock.log 2>&1 &\nM=$!\n\
        $NIK ros2 ik sim --model \"$MODEL\" --controller arm_ctl --max-joint-velocity 2 --loopback-only > ik.log 2>&1 &\nI=$!\n\
        $NIK ros2 target 0.1 0.2 0.1 --loopback-only || exit 91\nsleep 3\n\
        $NIK ros2 target 0 0.455 0 --loopback-only || exit 92\nsleep 1.5\n\
        kill -INT $I; wait $I\n\
        $NIK ros2 ik sim --model \"$MODEL\" --controller arm_ctl --max-error 0.01 --max-joint-velocity 2 --loopback-only > ik2.log 2>&1 &\nI=$!\nsleep 2\n\
        $NIK ros2 target 0 0.455 0 --loopback-only || exit 93\nsleep 3\n\
        kill -INT $I; wait $I\n\
        $NIK ros2 ik sim --model \"$MODEL\" --max-joint-velocity 2 --loopback-only > ik3.log 2>&1 &\nI=$!\nsleep 2\n\
        $NIK ros2 target 0.1 0.25 0.05 --loopback-only || exit 94\nsleep 2\n\
        kill -INT $I $M; wait $I $M\n";
    // (The sleeps after starting a node: `nik ros2 target` publishes once
    // the target has a reader, and the reader of the node stopped just
    // before may still be announced.)
    let (ok, log) = in_netns(script, work.path());
    let [mock, ik, ik2, ik3] =
        ["mock.log", "ik.log", "ik2.log", "ik3.log"].map(|f| read(work.path(), f));
    let all = format!(
        "{log}\n--- mock.log\n{mock}\n--- ik.log\n{ik}\n--- ik2.log\n{ik2}\n--- ik3.log\n{ik3}"
    );
    assert!(ok, "{all}");
    assert!(
        ik.contains("trajectories to arm_ctl via topic /arm_ctl/joint_trajectory"),
        "{all}"
    );
    assert!(ik.contains("is unreachable"), "{all}");
    assert!(ik.contains("1 rejected, 1 trajectories sent"), "{all}");
    assert!(ik2.contains("0 rejected, 1 trajectories sent"), "{all}");
    // The third node sends to the default controller, which nobody runs:
    // the mock arm of `arm_ctl` gets the first two trajectories only.
    assert!(
        ik3.contains("via topic /joint_trajectory_controller/joint_trajectory"),
        "{all}"
    );
    assert!(ik3.contains("1 trajectories sent"), "{all}");
    assert!(mock.contains("mock-arm: 2 trajectories"), "{all}");
    let reached = reached_points(&mock);
    assert_eq!(reached.len(), 2, "{all}");
    let d = |r: [f64; 3], t: [f64; 3]| {
        ((r[0] - t[0]).powi(2) + (r[1] - t[1]).powi(2) + (r[2] - t[2]).powi(2)).sqrt()
    };
    assert!(d(reached[0], [0.1, 0.2, 0.1]) < 2e-4, "{all}");
    // The elbow stops at q3 = 170 deg, so the arm reaches at most
    // |0.25 + 0.20 e^(i 10 deg)| = 0.4483 m: the answer sent misses by at
    // least 6.7 mm and, by --max-error, at most 10 mm.
    let reach =
        (0.25f64.powi(2) + 0.2f64.powi(2) + 2.0 * 0.25 * 0.2 * 10f64.to_radians().cos()).sqrt();
    let miss = d(reached[1], [0.0, 0.455, 0.0]);
    assert!(
        miss > 0.455 - reach - 2e-4 && miss < 0.01 + 2e-4,
        "missed by {miss}\n{all}"
    );
}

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
