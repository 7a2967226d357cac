//! Chain selection, malformed elements and documents, joint kinds, and the
//! writer reading back to the same FK.

use super::*;

#[test]
fn chains_are_chosen_by_base_and_tip() {
    let text = arm(GOOD_ELBOW);
    let c = load(&text, None, Some("hand")).unwrap();
    assert_eq!(c.dof(), 2);
    assert_eq!((c.base_link(), c.tip_link()), ("base", "hand"));
    assert_eq!(c.joints()[1].name, "elbow");
    // The fixed wrist is folded into the tip transform.
    assert_eq!(c.tip().translation, [0.2, 0.0, 0.0]);
    let c = load(&text, None, Some("left")).unwrap();
    assert_eq!(c.dof(), 3);
    assert_eq!(c.joints()[2].kind, JointKind::Prismatic);
    assert_eq!(c.joints()[2].axis, [0.0, 1.0, 0.0]);
    let c = load(&text, Some("upper"), Some("fore")).unwrap();
    assert_eq!(c.dof(), 1);
    // The tree branches at the hand: the candidates are listed.
    let e = err(&text, None);
    assert!(
        e.contains("the tree below link \"base\" branches at link \"hand\"")
            && e.contains("left, right"),
        "{e}"
    );
    assert!(matches!(
        load(&text, None, None),
        Err(UrdfError::Branching { candidates, .. }) if candidates == ["left", "right"]
    ));
    // One serial chain: the default tip is its end.
    let c = load(&text, Some("upper"), None);
    assert!(c.is_err());
    let panda = Chain::from_urdf_file(&fixture("panda.urdf"), None, Some("panda_link8")).unwrap();
    assert_eq!(panda.dof(), 7);
    let e = Chain::from_urdf_file(&fixture("panda.urdf"), None, None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("panda_hand_tcp")
            && e.contains("panda_leftfinger")
            && e.contains("panda_rightfinger"),
        "{e}"
    );
}

#[test]
fn unknown_and_unrelated_links_are_named() {
    let text = arm(GOOD_ELBOW);
    let e = err(&text, Some("gripper"));
    assert!(
        e.contains("no link \"gripper\" (the tip link)") && e.contains("base, upper"),
        "{e}"
    );
    let e = load(&text, Some("nowhere"), None).unwrap_err().to_string();
    assert!(e.contains("no link \"nowhere\" (the base link)"), "{e}");
    let e = load(&text, Some("left"), Some("right"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("\"right\" is not below link \"left\""), "{e}");
}

#[test]
fn mimic_joints_on_the_chain_are_refused() {
    let e = err(&arm(GOOD_ELBOW), Some("right"));
    assert!(
        e.contains("joint \"finger_r\" mimics joint \"finger_l\"") && e.contains("mimic"),
        "{e}"
    );
    let e =
        Chain::from_urdf_file(&fixture("panda.urdf"), None, Some("panda_rightfinger")).unwrap_err();
    assert!(
        matches!(e, UrdfError::Mimic { ref joint, .. } if joint == "panda_finger_joint2"),
        "{e}"
    );
}

#[test]
fn malformed_elements_name_the_element_and_attribute() {
    for (elbow, want) in [
        (
            r#"<axis xyz="1 0"/><limit lower="-1" upper="1"/>"#,
            r#"joint "elbow": <axis xyz="1 0"> needs 3 numbers"#,
        ),
        (
            r#"<axis xyz="1 0 zero"/><limit lower="-1" upper="1"/>"#,
            r#"joint "elbow": <axis xyz="1 0 zero"> `zero` is not a number"#,
        ),
        (
            r#"<axis xyz="0 0 0"/><limit lower="-1" upper="1"/>"#,
            r#"joint "elbow": <axis xyz="0 0 0"> is not a direction"#,
        ),
        (
            r#"<origin xyz="0 0 inf"/><limit lower="-1" upper="1"/>"#,
            r#"joint "elbow": <origin xyz="0 0 inf"> `inf` is not a finite number"#,
        ),
        (
            r#"<origin rpy="0 0"/><limit lower="-1" upper="1"/>"#,
            r#"joint "elbow": <origin rpy="0 0"> needs 3 numbers"#,
        ),
        (
            r#"<limit lower="x" upper="1"/>"#,
            r#"joint "elbow": <limit lower="x"> `x` is not a number"#,
        ),
        (
            r#"<limit lower="2" upper="1"/>"#,
            r#"joint "elbow": <limit lower="2"> is above upper (1)"#,
        ),
        (
            "",
            r#"joint "elbow": a revolute joint needs a <limit lower upper>"#,
        ),
        (
            r#"<axis/><limit lower="-1" upper="1"/>"#,
            r#"joint "elbow": <axis> needs the attribute `xyz`"#,
        ),
        (
            r#"<limit lower="-20" upper="1"/>"#,
            r#"joint "elbow".min`: -20 is not a finite limit"#,
        ),
    ] {
        let e = err(&arm(elbow), Some("hand"));
        assert!(e.contains(want), "{elbow}\n  got:  {e}\n  want: {want}");
        assert!(
            e.starts_with("URDF file tiny.urdf") || e.starts_with("robot file tiny.urdf"),
            "{e}"
        );
    }
    // Line numbers point at the element.
    let e = err(&arm(r#"<axis xyz="1 0"/>"#), Some("hand"));
    assert!(e.contains("line 13"), "{e}");
}

#[test]
fn malformed_trees_and_documents_are_named() {
    let text = arm(GOOD_ELBOW);
    for (from, to, want) in [
        (
            r#"type="revolute">
    <parent link="upper"/>"#,
            r#"type="screw">
    <parent link="upper"/>"#,
            r#"joint "elbow": <joint type="screw"> is not a URDF joint type"#,
        ),
        (
            r#"type="revolute">
    <parent link="upper"/>"#,
            r#"type="floating">
    <parent link="upper"/>"#,
            r#"<joint type="floating"> is not supported on a serial chain"#,
        ),
        (
            r#"<child link="fore"/>"#,
            r#"<child link="forearm"/>"#,
            r#"joint "elbow": <child link="forearm"> names no <link> of this file"#,
        ),
        (
            r#"<child link="fore"/>"#,
            r#"<child link="upper"/>"#,
            r#"link "upper" already has the parent joint "shoulder""#,
        ),
        (
            r#"<joint name="elbow" type="revolute">"#,
            r#"<joint type="revolute">"#,
            "joint: <joint> needs the attribute `name`",
        ),
        (
            r#"<link name="left"/>"#,
            r#"<link name="left"/><link name="spare"/>"#,
            "2 root links (base, spare)",
        ),
        (
            r#"<robot name="tiny">"#,
            r#"<robit name="tiny">"#,
            "not well-formed XML",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        let e = err(&text.replace(from, to), Some("hand"));
        assert!(e.contains(want), "{to}\n  got:  {e}\n  want: {want}");
    }
    let e = err("<model/>", None);
    assert!(
        e.contains("the root element is <model>, not <robot>"),
        "{e}"
    );
    let missing = Chain::from_urdf_file(&fixture("no-such.urdf"), None, None).unwrap_err();
    assert!(matches!(missing, UrdfError::Io { .. }), "{missing}");
}

#[test]
fn continuous_joints_get_two_turns_and_axes_are_normalised() {
    let text = arm(r#"<axis xyz="0 3 4"/><limit lower="-2" upper="2"/>"#).replace(
        r#"name="shoulder" type="revolute""#,
        r#"name="shoulder" type="continuous""#,
    );
    let c = load(&text, None, Some("hand")).unwrap();
    assert_eq!(c.joints()[0].kind, JointKind::Continuous);
    let t = nik_kinematics::CONTINUOUS_LIMIT_RAD;
    assert_eq!((c.joints()[0].min, c.joints()[0].max), (-t, t));
    assert_eq!(c.joints()[1].axis, [0.0, 0.6, 0.8]);
}

#[test]
fn chains_written_as_urdf_read_back_with_the_same_fk() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut chains = vec![
        Chain::from_urdf_file(&root.join("../../robots/six-axis.urdf"), None, None).unwrap(),
        Chain::from_urdf_file(&fixture("skew.urdf"), None, None).unwrap(),
        Chain::from_urdf_file(&fixture("panda.urdf"), None, Some("panda_leftfinger")).unwrap(),
    ];
    for name in nik_kinematics::PRESETS {
        chains.push(nik_kinematics::preset(name).unwrap().to_chain());
    }
    for robot in ["desk-arm.toml", "four-link.toml"] {
        let r = nik_kinematics::Robot::from_file(&root.join("../../robots").join(robot)).unwrap();
        chains.push(r.to_chain());
    }
    let mut state = 99u64;
    let mut unit = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for chain in chains {
        let text = chain.to_urdf();
        let back = Chain::from_urdf_str(&text, "written.urdf", None, None)
            .unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(back.dof(), chain.dof());
        assert_eq!(
            (back.base_link(), back.tip_link()),
            (chain.base_link(), chain.tip_link())
        );
        for (a, b) in back.joints().iter().zip(chain.joints()) {
            assert_eq!(
                (&a.name, a.kind, a.min, a.max),
                (&b.name, b.kind, b.min, b.max)
            );
            // The reader normalises the axis again: the last bit may move.
            let d = (0..3)
                .map(|k| (a.axis[k] - b.axis[k]).abs())
                .fold(0.0, f64::max);
            assert!(d <= 1e-15, "{:?} vs {:?}", a.axis, b.axis);
        }
        let mut worst = 0.0f64;
        for _ in 0..200 {
            let q: Vec<f64> = chain
                .joints()
                .iter()
                .map(|j| j.min + unit() * (j.max - j.min))
                .collect();
            let (p, r) = (chain.fk_pose(&q).unwrap(), back.fk_pose(&q).unwrap());
            for k in 0..3 {
                worst = worst.max((p.translation[k] - r.translation[k]).abs());
                for c in 0..3 {
                    worst = worst.max((p.rotation[k][c] - r.rotation[k][c]).abs());
                }
            }
        }
        assert!(worst <= 1e-12, "{}: {worst:e}", chain.name());
    }
}
