//! Issue 22: files that are not trees, sizes, bounds, unsupported joint
//! kinds and long prismatic joints.

use super::*;

// ---- issue 22: files that are not trees, sizes, bounds ----

/// `arm(GOOD_ELBOW)` with `extra` (links and joints) before `</robot>`.
fn arm_with(extra: &str) -> String {
    arm(GOOD_ELBOW).replace("</robot>", &format!("{extra}\n</robot>"))
}

fn fixed(name: &str, parent: &str, child: &str) -> String {
    format!(
        r#"<joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/></joint>"#
    )
}

#[test]
fn joint_loops_are_refused_naming_the_joint_that_closes_them() {
    // A loop of two links hung nowhere (the root stays unique): a search
    // from `a` used to run round it for ever, memory growing.
    let two = arm_with(&format!(
        r#"<link name="a"/><link name="b"/>{}{}"#,
        fixed("ab", "a", "b"),
        fixed("ba", "b", "a")
    ));
    // A joint from a link to itself: it used to spin.
    let own = arm_with(&format!(
        r#"<link name="lone"/>{}"#,
        fixed("spin", "lone", "lone")
    ));
    // The shoulder hung below the hand: upper, fore and hand loop.
    let three = arm(GOOD_ELBOW).replacen(
        r#"<parent link="base"/><child link="upper"/>"#,
        r#"<parent link="hand"/><child link="upper"/>"#,
        1,
    );
    assert_ne!(three, arm(GOOD_ELBOW));
    for (text, base, joint, links, message) in [
        (
            &two,
            "a",
            "ba",
            &["a", "b", "a"][..],
            r#"joint "ba" closes a loop of joints (a -> b -> a); a URDF is a tree"#,
        ),
        (
            &own,
            "lone",
            "spin",
            &["lone", "lone"][..],
            r#"joint "spin" closes a loop of joints (lone -> lone)"#,
        ),
        (
            &three,
            "upper",
            "wrist",
            &["hand", "upper", "fore", "hand"][..],
            r#"joint "wrist" closes a loop of joints (hand -> upper -> fore -> hand)"#,
        ),
    ] {
        // Refused before any chain search, whichever chain is asked for.
        for (b, t) in [(Some(base), None), (None, Some("hand")), (None, None)] {
            let e = load(text, b, t).unwrap_err();
            match &e {
                UrdfError::Loop {
                    joint: j, links: l, ..
                } => {
                    assert_eq!(
                        (j.as_str(), l.as_slice()),
                        (joint, &links_owned(links)[..]),
                        "{e}"
                    )
                }
                other => panic!("not a loop error: {other}"),
            }
            assert!(e.to_string().contains(message), "{e}");
        }
    }
}

#[test]
fn links_and_joints_are_unique_and_joints_name_links_of_the_file() {
    let text = arm(GOOD_ELBOW);
    for (extra, want) in [
        (
            r#"<link name="fore"/>"#.to_string(),
            r#"link "fore": is defined twice"#,
        ),
        (
            format!(r#"<link name="x"/>{}"#, fixed("wrist", "hand", "x")),
            r#"joint "wrist": is defined twice"#,
        ),
        (
            format!(r#"<link name="x"/>{}"#, fixed("extra", "ghost", "x")),
            r#"joint "extra": <parent link="ghost"> names no <link> of this file"#,
        ),
        (
            fixed("second", "base", "fore"),
            r#"joint "second": link "fore" already has the parent joint "elbow"; a URDF is a tree"#,
        ),
    ] {
        let e = err(
            &text.replace("</robot>", &format!("{extra}</robot>")),
            Some("hand"),
        );
        assert!(e.contains(want), "{extra}\n  got:  {e}\n  want: {want}");
    }
}

/// Start tags in `text` (what [`Urdf::MAX_ELEMENTS`] counts).
fn elements(text: &str) -> usize {
    text.match_indices('<')
        .filter(|(i, _)| !matches!(text.as_bytes()[i + 1], b'/' | b'?' | b'!'))
        .count()
}

#[test]
fn deep_or_huge_xml_is_refused_with_a_typed_error() {
    use nik_kinematics::Urdf;
    // `<robot>` is level 1, the nest starts at level 2.
    let nest = |levels: usize| {
        arm_with(&format!(
            "{}{}",
            "<g>".repeat(levels),
            "</g>".repeat(levels)
        ))
    };
    let deepest = nest(Urdf::MAX_DEPTH - 1);
    assert_eq!(load(&deepest, None, Some("hand")).unwrap().dof(), 2);
    match load(&nest(Urdf::MAX_DEPTH), None, Some("hand")) {
        Err(UrdfError::TooDeep { limit, line, .. }) => {
            assert_eq!((limit, line), (Urdf::MAX_DEPTH, 28))
        }
        other => panic!("{other:?}"),
    }
    // The report's file: 20,000 levels used to overflow the stack.
    let e = load(&nest(20_000), None, Some("hand")).unwrap_err();
    assert!(
        e.to_string()
            .contains("XML elements nest more than 256 deep; a robot file needs a handful"),
        "{e}"
    );
    // Comments, CDATA and instructions are not tags; a quoted `/>` does
    // not close one.
    let o = "<g>".repeat(300);
    let skipped = arm_with(&format!(
        r#"<!-- {o} --><![CDATA[{o}]]><?pi {o}?><g a="/>" b='>'/>"#
    ));
    assert_eq!(load(&skipped, None, Some("hand")).unwrap().dof(), 2);
    let quoted = arm_with(&format!(
        "{}{}",
        r#"<g a="/>">"#.repeat(Urdf::MAX_DEPTH),
        "</g>".repeat(Urdf::MAX_DEPTH)
    ));
    assert!(matches!(
        load(&quoted, None, Some("hand")),
        Err(UrdfError::TooDeep { .. })
    ));
    // Elements: exactly the limit loads, one more is refused.
    let base = arm(GOOD_ELBOW);
    let fill = |n: usize| arm_with(&"<g/>".repeat(n - elements(&base)));
    let full = fill(Urdf::MAX_ELEMENTS);
    assert_eq!(elements(&full), Urdf::MAX_ELEMENTS);
    assert_eq!(load(&full, None, Some("hand")).unwrap().dof(), 2);
    let e = load(&fill(Urdf::MAX_ELEMENTS + 1), None, Some("hand")).unwrap_err();
    assert!(
        matches!(e, UrdfError::TooManyElements { limit, .. } if limit == Urdf::MAX_ELEMENTS),
        "{e}"
    );
    assert!(
        e.to_string().contains("more than 1000000 XML elements"),
        "{e}"
    );
}

#[test]
fn large_trees_load_in_one_pass() {
    // 100,000 links in a line, three of the joints moving: loading took
    // quadratic time (an 80,000-link file 40 s); name lookups are hashed.
    let n = 100_000;
    let mut text = String::from(r#"<robot name="long">"#);
    for i in 0..=n {
        text += &format!(r#"<link name="l{i}"/>"#);
    }
    let moving = [10, 50_000, n - 5];
    for i in 1..=n {
        let (kind, limit) = if moving.contains(&i) {
            (
                "revolute",
                r#"<axis xyz="0 0 1"/><limit lower="-1" upper="1"/>"#,
            )
        } else {
            ("fixed", "")
        };
        text += &format!(
            r#"<joint name="j{i}" type="{kind}"><parent link="l{}"/><child link="l{i}"/><origin xyz="0.001 0 0"/>{limit}</joint>"#,
            i - 1
        );
    }
    text += "</robot>";
    let c = load(&text, None, None).unwrap();
    assert_eq!((c.dof(), c.base_link(), c.tip_link()), (3, "l0", "l100000"));
    let names: Vec<&str> = c.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["j10", "j50000", "j99995"]);
    let x = c.fk_pose(&[0.0; 3]).unwrap().translation[0];
    assert!((x - 100.0).abs() < 1e-6, "{x}");
    // 100,000 leaves below one link: the default tip lists them all.
    let mut star = String::from(r#"<robot name="star"><link name="hub"/>"#);
    for i in 0..n {
        star += &format!(
            r#"<link name="s{i}"/><joint name="k{i}" type="prismatic"><parent link="hub"/><child link="s{i}"/><limit lower="0" upper="1"/></joint>"#
        );
    }
    star += "</robot>";
    match load(&star, None, None) {
        Err(UrdfError::Branching {
            fork, candidates, ..
        }) => {
            assert_eq!((fork.as_str(), candidates.len()), ("hub", n));
            assert_eq!(candidates[77_777], "s77777");
        }
        other => panic!("{:?}", other.map(|c| c.dof())),
    }
    let c = load(&star, None, Some("s77777")).unwrap();
    assert_eq!(c.joints()[0].name, "k77777");
}

#[test]
fn numbers_are_finite_and_bounded_naming_joint_and_attribute() {
    let lim = r#"<limit lower="-1" upper="1"/>"#;
    for (elbow, want) in [
        (
            format!(r#"<origin rpy="0 0 1e308"/>{lim}"#),
            r#"joint "elbow": <origin rpy="0 0 1e308"> `1e308` is not a plausible angle: |value| must be at most 4π (12.5664) rad"#,
        ),
        (
            format!(r#"<origin rpy="-12.6 0 0"/>{lim}"#),
            r#"<origin rpy="-12.6 0 0"> `-12.6` is not a plausible angle"#,
        ),
        (
            format!(r#"<origin xyz="1e308 0 0"/>{lim}"#),
            r#"joint "elbow": <origin xyz="1e308 0 0"> is not a plausible offset: it must be at most 500 m long"#,
        ),
        (
            format!(r#"<origin xyz="0 nan 0"/>{lim}"#),
            r#"joint "elbow": <origin xyz="0 nan 0"> `nan` is not a finite number"#,
        ),
        (
            format!(r#"<origin rpy="0 0 -inf"/>{lim}"#),
            r#"joint "elbow": <origin rpy="0 0 -inf"> `-inf` is not a finite number"#,
        ),
        (
            format!(r#"<axis xyz="NaN 0 1"/>{lim}"#),
            r#"joint "elbow": <axis xyz="NaN 0 1"> `NaN` is not a finite number"#,
        ),
        (
            format!(r#"<axis xyz="1e400 0 0"/>{lim}"#),
            r#"joint "elbow": <axis xyz="1e400 0 0"> `1e400` is not a finite number"#,
        ),
        (
            r#"<limit lower="nan" upper="1"/>"#.to_string(),
            r#"joint "elbow": <limit lower="nan"> `nan` is not a finite number"#,
        ),
        (
            r#"<limit lower="-1" upper="inf"/>"#.to_string(),
            r#"joint "elbow": <limit upper="inf"> `inf` is not a finite number"#,
        ),
        (
            r#"<limit lower="1" upper="-1"/>"#.to_string(),
            r#"joint "elbow": <limit lower="1"> is above upper (-1)"#,
        ),
    ] {
        let e = err(&arm(&elbow), Some("hand"));
        assert!(e.contains(want), "{elbow}\n  got:  {e}\n  want: {want}");
    }
    // 4π itself is allowed, as in robot files.
    let at = format!("{}", 4.0 * std::f64::consts::PI);
    let c = load(
        &arm(&format!(r#"<origin rpy="0 {at} 0"/>{lim}"#)),
        None,
        Some("hand"),
    )
    .unwrap();
    assert_eq!(c.dof(), 2);
    // A fixed joint's origin is checked as well.
    let e = err(
        &arm(GOOD_ELBOW).replace(
            r#"<origin xyz="0.2 0 0"/>"#,
            r#"<origin xyz="0.2 0 0" rpy="1e308 0 0"/>"#,
        ),
        Some("hand"),
    );
    assert!(
        e.contains(r#"joint "wrist": <origin rpy="1e308 0 0"> `1e308` is not a plausible angle"#),
        "{e}"
    );
}

#[test]
fn axes_are_normalised_robustly_and_absurd_lengths_refused() {
    let with_axis = |xyz: &str| {
        arm(&format!(
            r#"<axis xyz="{xyz}"/><limit lower="-1" upper="1"/>"#
        ))
    };
    for (xyz, want) in [
        ("0 -1e4 0", [0.0, -1.0, 0.0]),
        ("3000 4000 0", [0.6, 0.8, 0.0]),
        // Squares of these underflowed to 0: "not a direction".
        ("0 3e-300 4e-300", [0.0, 0.6, 0.8]),
        ("1e-320 0 0", [1.0, 0.0, 0.0]),
    ] {
        let c = load(&with_axis(xyz), None, Some("hand")).unwrap_or_else(|e| panic!("{xyz}: {e}"));
        let a = c.joints()[1].axis;
        let d = (0..3).map(|k| (a[k] - want[k]).abs()).fold(0.0, f64::max);
        assert!(d < 1e-12, "{xyz}: {a:?}");
    }
    // The sum of squares overflowed to inf, the axis to [0, 0, 0]: "[0.0,
    // 0.0, 0.0] is not a unit vector". Now the words the user wrote.
    for xyz in [
        "1e308 0 0",
        "1e200 1e200 0",
        "-1.7e308 1.7e308 1.7e308",
        "0 10001 0",
    ] {
        let e = err(&with_axis(xyz), Some("hand"));
        let want = format!(
            r#"joint "elbow": <axis xyz="{xyz}"> is not a plausible direction: its length must be at most 10000"#
        );
        assert!(e.contains(&want), "{xyz}\n  got:  {e}\n  want: {want}");
    }
}

#[test]
fn unsupported_joint_kinds_on_the_chain_are_refused_by_name() {
    for kind in ["planar", "floating"] {
        let text = arm(GOOD_ELBOW).replace(
            r#"<joint name="elbow" type="revolute">"#,
            &format!(r#"<joint name="elbow" type="{kind}">"#),
        );
        let e = err(&text, Some("hand"));
        assert!(
            e.contains(&format!(
                r#"joint "elbow": <joint type="{kind}"> is not supported on a serial chain"#
            )),
            "{e}"
        );
        // Off the chain they do not matter.
        assert_eq!(load(&text, Some("fore"), Some("left")).unwrap().dof(), 1);
    }
}

#[test]
fn global_reaches_poses_of_an_arm_with_a_long_prismatic_joint() {
    use nik_kinematics::transform::angle_between;
    use nik_kinematics::{Global, GlobalConfig, Kinematics, Solver, distance};
    let chain = load(
        &std::fs::read_to_string(fixture("long-reach.urdf")).unwrap(),
        None,
        None,
    )
    .unwrap();
    assert_eq!(chain.dof(), 6);
    let config = GlobalConfig::default();
    let (tol_m, tol_rad) = (
        config.local.position_tolerance,
        config.local.orientation_tolerance,
    );
    let mut global = Global::new(chain.clone(), config).unwrap();
    let home: Vec<f64> = chain
        .joints()
        .iter()
        .map(|j| 0.0f64.clamp(j.min, j.max))
        .collect();
    // Random joints within the limits (the restarts drew 64 starts over
    // the 100 m travel but stepped it at most 1 m an iteration: 4 of 20
    // such poses were missed).
    let mut rng = nik_rng::SplitMix64::new(7);
    let mut missed = Vec::new();
    for k in 0..20 {
        let q: Vec<f64> = chain
            .joints()
            .iter()
            .map(|j| j.min + rng.unit() * (j.max - j.min))
            .collect();
        let target = chain.fk_pose(&q).unwrap();
        let mut out = [0.0; 6];
        let info = global.solve_pose_into(&target, &home, &mut out).unwrap();
        let got = chain.fk_pose(&out).unwrap();
        let (dp, da) = (
            distance(got.translation, target.translation),
            angle_between(&got.rotation, &target.rotation),
        );
        assert!(chain.limit_violation(&out, 0.0).is_none(), "{out:?}");
        if !(info.converged && dp <= tol_m && da <= tol_rad) {
            missed.push(format!(
                "{k}: {q:.3?} -> {info:?}, fk off {dp:e} m {da:e} rad"
            ));
        }
        // The position alone as well.
        let info = global
            .solve_into(target.translation, &home, &mut out)
            .unwrap();
        let dp = distance(chain.fk_pose(&out).unwrap().translation, target.translation);
        if !(info.converged && dp <= tol_m) {
            missed.push(format!("{k} (position): {q:.3?} -> {info:?}"));
        }
    }
    assert!(missed.is_empty(), "missed:\n{}", missed.join("\n"));
}

fn links_owned(links: &[&str]) -> Vec<String> {
    links.iter().map(|l| l.to_string()).collect()
}
