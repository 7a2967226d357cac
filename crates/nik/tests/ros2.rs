//! The ROS 2 node over real DDS, end to end.
//!
//! The network rule: every DDS process here runs inside a network
//! namespace that the test creates (`unshare --net`, only `lo`, brought
//! up inside) and that vanishes with it, and nik runs with
//! `--loopback-only`. Nothing is ever started in the host's namespace.
//!
//! Two kinds of test:
//! - nik against nik (mock arm + IK node + `nik ros2 target`/`draw`):
//!   needs only `unshare`;
//! - nik against an independent DDS implementation, Eclipse Cyclone DDS
//!   through its Python binding (`crates/nik-ros2/tests/peer/`), which
//!   checks every field of what nik sends.
//!
//! Where the namespace or the Cyclone binding is missing the tests say so
//! and skip, unless `NIK_REQUIRE_ROS2_TESTS=1` (CI sets it), which turns a
//! missing prerequisite into a failure.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

fn nik_bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_nik"))
}

fn required() -> bool {
    std::env::var("NIK_REQUIRE_ROS2_TESTS").is_ok_and(|v| v == "1")
}

/// DDS tests run one at a time: they time things and share two cores.
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

fn skip_or_fail(why: &str) -> bool {
    if required() {
        panic!("NIK_REQUIRE_ROS2_TESTS=1 but {why}");
    }
    eprintln!("SKIPPED: {why} (set NIK_REQUIRE_ROS2_TESTS=1 to make this an error)");
    true
}

/// Whether this process may create a network namespace.
fn netns_ok() -> bool {
    Command::new("unshare")
        .args(["--net", "--", "true"])
        .status()
        .is_ok_and(|s| s.success())
}

fn cyclone_ok() -> bool {
    Command::new("python3")
        .args(["-c", "import cyclonedds, numpy"])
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
    let full = format!(
        "set -u\nip link set lo up || exit 90\ncd '{}'\n{script}",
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
        .env("MODEL", model())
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

#[test]
fn nik_drives_its_mock_arm_to_targets_and_draws_through_the_action() {
    let _guard = serial();
    if !netns_ok() && skip_or_fail("`unshare --net` is not permitted here") {
        return;
    }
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
    script +=
        "kill -INT $I $M; wait $I $M\ncat mock.log; echo ===; cat ik.log; echo ===; cat draw.out\n";
    let (ok, log) = in_netns(&script, work.path());
    assert!(ok, "{log}");
    let reached = reached_points(&log);
    assert!(reached.len() > targets.len(), "{log}");
    for (r, t) in reached.iter().zip(&targets) {
        let d = ((r[0] - t[0]).powi(2) + (r[1] - t[1]).powi(2) + (r[2] - t[2]).powi(2)).sqrt();
        // The log prints 4 decimals: 1e-4 m resolution.
        assert!(d < 2e-4, "reached {r:?} for target {t:?}\n{log}");
    }
    assert!(log.contains("result: SUCCESSFUL (0)"), "{log}");
    assert!(log.contains("draw rc=0"), "{log}");
    assert!(log.contains("3 trajectories sent"), "{log}");
    assert!(log.contains("node /nik_ik on domain 7"), "{log}");
    assert!(log.contains("mock arm `sim` on domain 7"), "{log}");
}

#[test]
fn nothing_is_published_before_a_joint_state_or_for_bad_targets() {
    let _guard = serial();
    if !netns_ok() && skip_or_fail("`unshare --net` is not permitted here") {
        return;
    }
    let work = tempfile::tempdir().unwrap();
    // No mock arm, so no joint states: the node must refuse everything.
    let script = "$NIK ros2 ik sim --model \"$MODEL\" --loopback-only > ik.log 2>&1 &\nI=$!\n\
        $NIK ros2 target 0.1 0.2 0.1 --loopback-only || exit 91\n\
        $NIK ros2 mock-arm sim --loopback-only > mock.log 2>&1 &\nM=$!\nsleep 1.5\n\
        $NIK ros2 target nan 0.2 0.1 --loopback-only || exit 92\n\
        $NIK ros2 target 10 0 0 --loopback-only || exit 93\nsleep 1\n\
        kill -INT $I $M; wait $I $M\ncat ik.log; echo ===; cat mock.log\n\
        ROS_DOMAIN_ID=abc $NIK ros2 ik sim --model \"$MODEL\" --loopback-only; echo \"bad domain rc=$?\"\n";
    let (ok, log) = in_netns(script, work.path());
    assert!(ok, "{log}");
    assert!(log.contains("no joint state received yet"), "{log}");
    assert!(log.contains("is not finite"), "{log}");
    assert!(log.contains("is unreachable"), "{log}");
    assert!(log.contains("3 rejected, 0 trajectories sent"), "{log}");
    assert!(log.contains("mock-arm: 0 trajectories"), "{log}");
    assert!(
        log.contains("ROS_DOMAIN_ID=`abc` is not a domain id"),
        "{log}"
    );
    assert!(log.contains("bad domain rc=1"), "{log}");
}

/// One Cyclone DDS peer scenario (see crates/nik-ros2/tests/peer).
fn cyclone(scenario: &str, extra: &[&str]) {
    let _guard = serial();
    if !netns_ok() && skip_or_fail("`unshare --net` is not permitted here") {
        return;
    }
    if !cyclone_ok()
        && skip_or_fail(
            "python3 cannot import cyclonedds and numpy (pip install cyclonedds==11.0.1 numpy)",
        )
    {
        return;
    }
    let peer = Path::new(env!("CARGO_MANIFEST_DIR")).join("../nik-ros2/tests/peer/run_in_netns.sh");
    let work = tempfile::tempdir().unwrap();
    let out = Command::new("timeout")
        .args(["-s", "KILL", "400", "sh"])
        .arg(&peer)
        .arg(scenario)
        .arg("--nik")
        .arg(nik_bin())
        .arg("--model")
        .arg(model())
        .arg("--workdir")
        .arg(work.path())
        .args(extra)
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
    assert!(text.contains("PASS"), "{text}");
}

#[test]
fn cyclone_peer_checks_every_trajectory_field() {
    cyclone("fields", &[]);
}

#[test]
fn cyclone_peer_safety_rules() {
    cyclone("safety", &[]);
}

#[test]
fn cyclone_peer_qos_matching() {
    cyclone("qos", &[]);
}

#[test]
fn cyclone_peer_mock_arm_loop_reaches_ten_targets() {
    // 2 rad/s keeps the ten moves short; the cap is checked in `safety`.
    cyclone("loop", &["--loop-vmax", "2.0"]);
}

#[test]
fn cyclone_peer_action_succeeds() {
    cyclone("action", &[]);
}

#[test]
fn cyclone_peer_action_in_cyclone_service_mapping() {
    cyclone("action-cyclone", &[]);
}

#[test]
fn cyclone_peer_flood_keeps_memory_flat_and_latency_bounded() {
    // 30 s: long enough to see the working set level off (a leak would not).
    cyclone("flood", &["--flood-seconds", "30"]);
}

#[test]
fn bad_settings_are_clear_errors_before_joining_dds() {
    let _guard = serial();
    if !netns_ok() && skip_or_fail("`unshare --net` is not permitted here") {
        return;
    }
    let work = tempfile::tempdir().unwrap();
    // Each must fail at once with a message naming the value; none may
    // reach DDS (they would hang waiting for peers otherwise).
    let cases = [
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
        (
            "$NIK ros2 ik robots/four-link.toml --model \"$MODEL\" --loopback-only",
            "4",
        ),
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
        script += &format!(
            "timeout 20 {cmd} > case{i}.txt 2>&1; echo \"case {i} rc=$?\"; cat case{i}.txt\n"
        );
    }
    let (_, log) = in_netns(&script, work.path());
    for (i, (cmd, needle)) in cases.iter().enumerate() {
        assert!(log.contains(&format!("case {i} rc=1")), "{cmd}\n{log}");
        assert!(log.contains(needle), "{cmd}: no `{needle}`\n{log}");
    }
    assert!(!log.contains("panicked"), "{log}");
}
