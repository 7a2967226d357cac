//! Physical sanity (issue 11, "Absurd input accepted"): robot files,
//! targets, current joints and solver settings that no arm can have.

use nik_kinematics::{Dls, DlsConfig, IkError, MAX_ANGLE_RAD, Robot, RobotError, Solver, preset};

fn sim_with(edit: impl FnOnce(&mut nik_kinematics::RobotSpec)) -> Result<Robot, RobotError> {
    let mut spec = preset("sim").unwrap().to_spec().unwrap();
    edit(&mut spec);
    Robot::from_spec(spec, "arm.toml")
}

fn refused(r: Result<Robot, RobotError>, field: &str) -> String {
    let msg = r.unwrap_err().to_string();
    assert!(
        msg.contains("arm.toml") && msg.contains(field),
        "{field}: {msg}"
    );
    msg
}

#[test]
fn robot_file_with_1e308_link_lengths_is_refused() {
    let msg = refused(sim_with(|s| s.joint[1].a = 1e308), "joint[2].a");
    assert!(msg.contains("at most 100 m"), "{msg}");
    refused(sim_with(|s| s.joint[0].d = -1e308), "joint[1].d");
    refused(sim_with(|s| s.joint[2].a = 100.5), "joint[3].a");
    // 100 m is the documented bound and still accepted.
    sim_with(|s| s.joint[2].a = 100.0).unwrap();
    let msg = refused(sim_with(|s| s.tool = Some([0.0, 1e308, 0.0])), "tool");
    assert!(msg.contains("100 m"), "{msg}");
}

#[test]
fn robot_file_with_1e308_limits_is_refused() {
    let msg = refused(
        sim_with(|s| {
            s.joint[0].min = -1e308;
            s.joint[0].max = 1e308;
        }),
        "joint[1].min",
    );
    assert!(msg.contains("4π"), "{msg}");
    refused(sim_with(|s| s.joint[0].max = 1e308), "joint[1].max");
    refused(sim_with(|s| s.joint[1].offset = 1e9), "joint[2].offset");
    refused(sim_with(|s| s.joint[1].alpha = -20.0), "joint[2].alpha");
    // ±4π is the documented bound and still accepted.
    sim_with(|s| {
        s.joint[0].min = -MAX_ANGLE_RAD;
        s.joint[0].max = MAX_ANGLE_RAD;
    })
    .unwrap();
}

#[test]
fn a_target_beyond_the_summed_reach_is_an_error() {
    let sim = preset("sim").unwrap();
    for (target, shown) in [
        ([17.0, 0.0, 0.0], "17.0000 m"),
        ([1e308, 0.0, 0.0], "1.000e308 m"),
    ] {
        let err = sim.check_target(target).unwrap_err();
        assert!(matches!(err, IkError::OutOfReach { .. }), "{err}");
        let msg = err.to_string();
        assert!(
            msg.contains("unreachable") && msg.contains(shown) && msg.contains("reach 0.4500 m"),
            "{msg}"
        );
    }
    assert!(matches!(
        sim.check_target([f64::NAN, 0.0, 0.0]),
        Err(IkError::NonFiniteTarget { .. })
    ));
    // The home tool point and a point at exactly the reach are fine.
    let home = sim.fk(sim.home()).unwrap();
    sim.check_target(home).unwrap();
    sim.check_target([0.0, sim.summed_reach(), 0.0]).unwrap();
}

#[test]
fn current_joints_outside_the_limits_are_refused() {
    let sim = preset("sim").unwrap();
    for q in [[100.0, 100.0, 100.0], [0.0, 1.0, 3.0]] {
        let err = sim.check_joints(&q).unwrap_err();
        assert!(matches!(err, IkError::OutsideLimits { .. }), "{err}");
        assert!(err.to_string().contains("outside its limits"), "{err}");
    }
    let err = sim.check_joints(&[0.0, 1.0, 3.0]).unwrap_err();
    assert!(
        matches!(
            err,
            IkError::OutsideLimits {
                joint: 3,
                value: 3.0,
                ..
            }
        ),
        "{err}"
    );
    sim.check_joints(sim.home()).unwrap();
    // Rounding at a limit is not a violation.
    let (_, max1) = sim.limit(0);
    sim.check_joints(&[max1 + 1e-9, 1.0, 1.0]).unwrap();
    assert!(sim.check_joints(&[0.0, 1.0]).is_err());
    assert!(sim.check_joints(&[f64::NAN, 1.0, 1.0]).is_err());
}

#[test]
fn a_dls_tolerance_of_inf_is_refused() {
    let sim = preset("sim").unwrap();
    for (cfg, field) in [
        (
            DlsConfig {
                tolerance: f64::INFINITY,
                ..DlsConfig::default()
            },
            "tolerance",
        ),
        (
            DlsConfig {
                tolerance: 0.0,
                ..DlsConfig::default()
            },
            "tolerance",
        ),
        (
            DlsConfig {
                tolerance: 5.0,
                ..DlsConfig::default()
            },
            "tolerance",
        ),
        (
            DlsConfig {
                max_iterations: 0,
                ..DlsConfig::default()
            },
            "max_iterations",
        ),
        (
            DlsConfig {
                max_step: f64::NAN,
                ..DlsConfig::default()
            },
            "max_step",
        ),
        (
            DlsConfig {
                damping: -1.0,
                ..DlsConfig::default()
            },
            "damping",
        ),
    ] {
        let err = cfg.validate().unwrap_err();
        assert!(err.to_string().contains(field), "{err}");
        // The solver itself refuses, rather than returning the start.
        let mut dls = Dls::new(&sim, cfg);
        let target = sim.fk(&[0.1, 1.2, 1.4]).unwrap();
        let err = dls.solve(target, sim.home()).unwrap_err();
        assert!(matches!(err, IkError::Config { .. }), "{err}");
    }
    DlsConfig::default().validate().unwrap();
}

#[test]
fn geometry_difference_names_what_differs() {
    let sim = preset("sim").unwrap();
    assert_eq!(sim.geometry_difference(&sim), None);
    // Another name and other limits are the same arm.
    let renamed = sim_with(|s| {
        s.name = "copy".into();
        s.joint[0].min = -1.0;
    })
    .unwrap();
    assert_eq!(sim.geometry_difference(&renamed), None);
    let longer = sim_with(|s| s.joint[1].a = 0.3).unwrap();
    let d = sim.geometry_difference(&longer).unwrap();
    assert!(d.contains("joint[2].a"), "{d}");
    let real = preset("real").unwrap();
    assert!(sim.geometry_difference(&real).is_some());
}
