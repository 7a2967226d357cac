//! nik against nik: the mock arm, the IK node and `nik ros2 target`/`draw`,
//! bad settings and the controller's topics.

use super::*;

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

#[test]
#[ignore = "needs `unshare --net` (root or CAP_SYS_ADMIN): run scripts/test"]
fn draw_records_the_joint_states_the_arm_reported_and_the_view_plays_them() {
    let _guard = serial();
    need_netns();
    let work = tempfile::tempdir().unwrap();
    // No model: the exact solvers plan the star; the mock arm reports its
    // joint states at 100 Hz while it moves.
    let script = "export ROS_DOMAIN_ID=9\n$NIK ros2 mock-arm sim --loopback-only > mock.log 2>&1 &\nM=$!\n\
         $NIK ros2 draw sim --path star --every 2 --duration 4 --loopback-only --record rec.csv > draw.out 2>&1; echo \"draw rc=$?\" >> draw.out\n\
         kill -INT $M; wait $M\n\
         $NIK view sim --recording rec.csv --path star --out rec.html > view.out 2>&1 || echo \"view failed\" >> view.out\n";
    let (ok, log) = in_netns(script, work.path());
    let (draw, view) = (read(work.path(), "draw.out"), read(work.path(), "view.out"));
    let all = format!("{log}\n--- draw.out\n{draw}\n--- view.out\n{view}");
    assert!(ok && draw.contains("draw rc=0"), "{all}");
    assert!(!view.contains("view failed"), "{all}");
    let rec = read(work.path(), "rec.csv");
    let mut lines = rec.lines();
    assert_eq!(lines.next(), Some("t_s,joint1,joint2,joint3"), "{all}");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // 4 s of drawing at 100 Hz, plus the approach.
    assert!(rows.len() > 300, "{} rows\n{all}", rows.len());
    assert!(rows.windows(2).all(|w| w[1][0] >= w[0][0]), "{all}");
    // The view plays the recording: one step per joint state, and the
    // tool (nik's FK of the reported joints) went through every point of
    // the star.
    let page = std::fs::read_to_string(work.path().join("rec.html")).unwrap();
    let start = page.find("id=\"nik-scene\">").unwrap() + "id=\"nik-scene\">".len();
    let end = start + page[start..].find("</script>").unwrap();
    let scene: serde_json::Value = serde_json::from_str(&page[start..end]).unwrap();
    let track = &scene["tracks"][0];
    assert_eq!(track["steps"].as_u64().unwrap() as usize, rows.len());
    let f = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (points, target) = (f(&track["points"]), f(&scene["target"]));
    let tools: Vec<&[f64]> = points.chunks(3).skip(4).step_by(5).collect();
    let worst = target
        .chunks(3)
        .map(|p| {
            tools
                .iter()
                .map(|t| {
                    ((t[0] - p[0]).powi(2) + (t[1] - p[1]).powi(2) + (t[2] - p[2]).powi(2)).sqrt()
                })
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    assert!(
        worst < 3e-3,
        "a star point {worst} m from every recorded tool point\n{all}"
    );
}
