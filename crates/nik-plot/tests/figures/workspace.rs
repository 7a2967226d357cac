//! Workspace and tracking figures: clouds, arms, thinning, non-finite
//! points, equal aspect and empty input.

use super::*;

fn sim_workspace(n: usize) -> Vec<Vec3> {
    let robot = nik_kinematics::preset("sim").unwrap();
    let lim: Vec<(f64, f64)> = robot.limits().collect();
    let at = |k: usize, (lo, hi): (f64, f64)| lo + (hi - lo) * k as f64 / (n - 1) as f64;
    let mut points = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                points.push(
                    robot
                        .fk(&[at(i, lim[0]), at(j, lim[1]), at(k, lim[2])])
                        .unwrap(),
                );
            }
        }
    }
    points
}

fn sim_arm() -> Vec<Vec3> {
    let robot = nik_kinematics::preset("sim").unwrap();
    robot.joint_positions(robot.home()).unwrap()
}

/// The sim circle of SPEC section 4: centre (0, 0.30, 0), radius 0.08, plane (ex, ez).
fn circle(n: usize, wobble: f64) -> Vec<Vec3> {
    (0..n)
        .map(|k| {
            let s = 2.0 * PI * k as f64 / n as f64;
            let r = 0.08 * (1.0 + wobble * (7.0 * s).sin());
            [r * s.cos(), 0.30, r * s.sin()]
        })
        .collect()
}

const JOINT: [u8; 3] = [255, 127, 14];
const ACHIEVED: [u8; 3] = [214, 39, 40];

#[test]
fn workspace_draws_cloud_and_arm_in_all_four_panels() {
    let dir = tempfile::tempdir().unwrap();
    let w = nik_plot::workspace(
        &sim_workspace(14),
        &sim_arm(),
        "Workspace of sim",
        dir.path(),
        "ws",
    )
    .unwrap();
    let (img, svg) = check(
        &w,
        dir.path(),
        "ws",
        (1600, 1400),
        &[
            "Workspace of sim",
            "x [m]",
            "y [m]",
            "z [m]",
            "x-y projection",
            "x-z projection",
            "y-z projection",
            "3-D view",
        ],
    );
    // The orange joint markers belong to the arm only: present in each quadrant.
    for quadrant in [
        (0, 100, 800, 750),
        (800, 100, 1600, 750),
        (0, 750, 800, 1400),
        (800, 750, 1600, 1400),
    ] {
        assert!(
            !img.find(JOINT, quadrant).is_empty(),
            "no arm joint drawn in {quadrant:?}"
        );
    }
    // 2744 points, under the SVG limit: every one is drawn in each of the 4 panels.
    let dots = svg.matches(r#"r="1" opacity="0.4""#).count();
    assert_eq!(dots, 4 * 14 * 14 * 14);
}

#[test]
fn workspace_without_arm_has_no_joint_markers() {
    let dir = tempfile::tempdir().unwrap();
    let w = nik_plot::workspace(&sim_workspace(8), &[], "cloud only", dir.path(), "ws").unwrap();
    let (img, _) = check(&w, dir.path(), "ws", (1600, 1400), &["cloud only"]);
    assert!(img.find(JOINT, img.everywhere()).is_empty());
}

#[test]
fn workspace_thins_large_clouds_per_backend() {
    let dir = tempfile::tempdir().unwrap();
    let points = sim_workspace(48); // 110,592 points
    let w = nik_plot::workspace(&points, &sim_arm(), "big", dir.path(), "ws").unwrap();
    let (_, svg) = check(&w, dir.path(), "ws", (1600, 1400), &["big", "(110592)"]);
    assert_eq!(svg.matches(r#"r="1" opacity="0.4""#).count(), 4 * 10_000);
}

#[test]
fn non_finite_points_are_skipped_exactly() {
    // A cloud with NaN/inf rows draws the same picture as the cloud without them.
    let clean = sim_workspace(8);
    let mut dirty = Vec::new();
    for (i, p) in clean.iter().enumerate() {
        dirty.push(*p);
        if i % 7 == 0 {
            dirty.push([f64::NAN, 0.0, 0.0]);
            dirty.push([0.0, f64::INFINITY, 0.0]);
        }
    }
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let wa = nik_plot::workspace(&clean, &sim_arm(), "t", a.path(), "ws").unwrap();
    let wb = nik_plot::workspace(&dirty, &sim_arm(), "t", b.path(), "ws").unwrap();
    check(&wb, b.path(), "ws", (1600, 1400), &["t", "(512)"]);
    assert_eq!(fs::read(&wa.png).unwrap(), fs::read(&wb.png).unwrap());
    assert_eq!(fs::read(&wa.svg).unwrap(), fs::read(&wb.svg).unwrap());

    // A non-finite arm point breaks the arm's line but is not drawn.
    let mut arm = sim_arm();
    arm.insert(1, [f64::NEG_INFINITY; 3]);
    let c = tempfile::tempdir().unwrap();
    let wc = nik_plot::workspace(&clean, &arm, "t", c.path(), "ws").unwrap();
    check(&wc, c.path(), "ws", (1600, 1400), &["t"]);
}

#[test]
fn tracking_draws_legend_and_keeps_equal_aspect() {
    let dir = tempfile::tempdir().unwrap();
    let target = circle(400, 0.0);
    let w = nik_plot::tracking(&target, &target, "circle tracking", dir.path(), "track").unwrap();
    let (img, _) = check(
        &w,
        dir.path(),
        "track",
        (1600, 1400),
        &[
            "circle tracking",
            "target",
            "achieved",
            "start",
            "x [m]",
            "z [m]",
        ],
    );
    // The circle lies in the x-z plane: in the x-z panel (top right) its red
    // outline must be as wide as it is tall, or the axes are not equal.
    let red = img.find(ACHIEVED, (800, 130, 1600, 750));
    assert!(red.len() > 500, "{} red pixels", red.len());
    let (xs, ys): (Vec<u32>, Vec<u32>) = red.iter().copied().unzip();
    let width = xs.iter().max().unwrap() - xs.iter().min().unwrap();
    let height = ys.iter().max().unwrap() - ys.iter().min().unwrap();
    assert!(width > 200, "circle only {width} px wide");
    assert!(
        width.abs_diff(height) <= 2,
        "circle drawn {width} x {height} px"
    );
}

#[test]
fn tracking_skips_non_finite_points_and_rejects_empty_paths() {
    let dir = tempfile::tempdir().unwrap();
    let target = circle(200, 0.0);
    let mut achieved = circle(200, 0.03);
    achieved[50] = [f64::NAN; 3];
    achieved[51][1] = f64::INFINITY;
    let w = nik_plot::tracking(&target, &achieved, "gap", dir.path(), "track").unwrap();
    check(&w, dir.path(), "track", (1600, 1400), &["gap"]);

    let empty = tempfile::tempdir().unwrap();
    for (t, a) in [
        (&[][..], &target[..]),
        (&target[..], &[][..]),
        (&target[..], &[[f64::NAN; 3]; 4][..]),
    ] {
        let err = nik_plot::tracking(t, a, "x", empty.path(), "track").unwrap_err();
        assert!(matches!(err, PlotError::Empty { .. }), "{err}");
        assert!(err.to_string().contains("track.png"), "{err}");
        assert_no_files(empty.path());
    }
}

#[test]
fn empty_or_non_finite_workspace_is_an_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let err = nik_plot::workspace(&[], &sim_arm(), "x", dir.path(), "ws").unwrap_err();
    assert!(matches!(err, PlotError::Empty { .. }), "{err}");
    let err = nik_plot::workspace(
        &[[f64::NAN, 0.0, 0.0], [0.0, 0.0, f64::INFINITY]],
        &[],
        "x",
        dir.path(),
        "ws",
    )
    .unwrap_err();
    assert!(
        err.to_string()
            .contains("none of the 2 workspace points is finite"),
        "{err}"
    );
    assert!(err.to_string().contains("ws.png"), "{err}");
    assert_no_files(dir.path());
}
