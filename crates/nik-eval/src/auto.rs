//! Paths for any arm: the SPEC 4 table for the presets, and the same
//! three shapes derived automatically for every other robot.

use nik_kinematics::{Dls, DlsConfig, Robot, Vec3, preset};

use crate::error::EvalError;
use crate::path::{Path, SPEC_POINTS, Shape, shape_path, spec_path};
use crate::track::track;

/// Shape size (circle radius, ellipse major semi-axis, star outer radius)
/// as a fraction of the arm's summed reach.
pub const AUTO_SIZE_FRACTION: f64 = 0.12;
/// Size factors tried in turn when a shape is not reachable.
pub const AUTO_SHRINK: [f64; 4] = [1.0, 0.6, 0.35, 0.2];
/// A derived path must be tracked by DLS this closely at every point, m.
pub const AUTO_TOLERANCE: f64 = 1e-9;
/// ... and without any joint jumping more than this between points, rad
/// (a jump means DLS had to leave a limit-blocked branch).
pub const AUTO_MAX_STEP: f64 = 0.25;

/// The path of `shape` to evaluate `robot` on.
///
/// For the presets (`robot.name()` is `"sim"` or `"real"` and its DH
/// geometry, limits, base rotation and tool equal the preset's) this is the
/// SPEC 4 path, [`spec_path`]. For any other robot it is [`auto_path`].
pub fn path_for(robot: &Robot, shape: Shape) -> Result<Path, EvalError> {
    if matches_preset(robot)
        && let Some(path) = spec_path(robot.name(), shape)
    {
        return Ok(path);
    }
    auto_path(robot, shape)
}

/// Whether `robot` is one of the built-in arms under its own name.
pub fn matches_preset(robot: &Robot) -> bool {
    let Some(p) = preset(robot.name()) else {
        return false;
    };
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12;
    let (Some(robot), Some(p)) = (robot.dh(), p.dh()) else {
        return false;
    };
    robot.joints().len() == p.joints().len()
        && robot.joints().iter().zip(p.joints()).all(|(a, b)| {
            close(a.a, b.a)
                && close(a.alpha, b.alpha)
                && close(a.d, b.d)
                && close(a.offset, b.offset)
                && a.sign == b.sign
                && close(a.min, b.min)
                && close(a.max, b.max)
        })
        && robot
            .base_rotation()
            .iter()
            .flatten()
            .zip(p.base_rotation().iter().flatten())
            .all(|(&a, &b)| close(a, b))
        && robot.tool().iter().zip(p.tool()).all(|(&a, b)| close(a, b))
}

/// `shape` derived for an arbitrary robot. The rule:
///
/// - centre: the tool point at the home pose, `FK(home)`;
/// - plane: spanned by two principal directions of the tool's mobility at
///   home, the eigenvectors `e1, e2, e3` of `J Jᵀ` (J the positional
///   Jacobian at home) by decreasing eigenvalue, tried as the planes
///   (e1, e2), then (e1, e3), then (e2, e3); u is the first vector of the
///   pair (the ellipse's major axis, the star's 0° direction), each vector's
///   largest component made positive;
/// - size: [`AUTO_SIZE_FRACTION`] of [`Robot::summed_reach`] (circle radius,
///   ellipse semi-axes that and half of it, star outer radius, inner
///   0.382 × outer), times each factor of [`AUTO_SHRINK`] in turn;
/// - [`SPEC_POINTS`] points, closed, sampled as in SPEC 4.
///
/// The first (size, plane) candidate, largest size first, that damped
/// least squares tracks closed-loop from [`crate::start_joints`] with every
/// point reached to [`AUTO_TOLERANCE`] inside the limits and no joint step
/// above [`AUTO_MAX_STEP`] is returned. When none is, the error asks for a
/// CSV path (a home pose at full stretch or against a limit is the usual
/// cause).
pub fn auto_path(robot: &Robot, shape: Shape) -> Result<Path, EvalError> {
    derive_path(robot, shape, robot.home(), "", |path| {
        check_reachable(robot, path)
    })
}

/// Seeded joint vectors tried after home as the centre of pose paths.
pub const POSE_PATH_CENTRES: usize = 16;

/// [`auto_path`] for pose tracking: the same shapes, planes and sizes, each
/// point with one tool orientation, the first size and plane whose every
/// pose the exact pose solver tracks continuously
/// ([`check_pose_reachable`]). The centre and the orientation are the tool
/// pose of home, or where home is singular for it (a stretched arm, a
/// wrist at a limit) of the first of [`POSE_PATH_CENTRES`] seeded joint
/// vectors inside the limits for which every shape in `shapes` works.
/// Returns the paths, the orientation and the centre's joints. An arm of
/// fewer than six joints can rarely hold one orientation along a plane
/// curve: the error then says so.
pub fn auto_pose_paths(
    robot: &Robot,
    shapes: &[Shape],
) -> Result<(Vec<Path>, nik_kinematics::Mat3, Vec<f64>), EvalError> {
    let note = if robot.dof() < 6 {
        format!(
            "; with {} joints the tool can hold one orientation only on a curve of few \
             directions, so a plane path with a fixed orientation is seldom reachable",
            robot.dof()
        )
    } else {
        String::new()
    };
    let mut centres = vec![robot.home().to_vec()];
    let mut rng = nik_rng::SplitMix64::new(0);
    for _ in 0..POSE_PATH_CENTRES {
        centres.push(
            robot
                .limits()
                .map(|(lo, hi)| lo + (hi - lo) * (0.2 + 0.6 * rng.unit()))
                .collect(),
        );
    }
    let mut last = None;
    'centres: for q in &centres {
        let orientation = robot.fk_pose(q)?.rotation;
        let mut paths = Vec::with_capacity(shapes.len());
        for &shape in shapes {
            match derive_path(robot, shape, q, &note, |path| {
                check_pose_reachable(robot, path, &orientation)
            }) {
                Ok(path) => paths.push(path),
                Err(e) => {
                    last = Some(e);
                    continue 'centres;
                }
            }
        }
        return Ok((paths, orientation, q.clone()));
    }
    Err(last.expect("home is always tried"))
}

fn derive_path(
    robot: &Robot,
    shape: Shape,
    at: &[f64],
    note: &str,
    check: impl Fn(&Path) -> Result<(), String>,
) -> Result<Path, EvalError> {
    let fail = |reason: String| EvalError::NoAutoPath {
        robot: robot.name().to_string(),
        shape: shape.name().to_string(),
        reason,
    };
    let reach = robot.summed_reach();
    if reach <= 0.0 || !reach.is_finite() {
        return Err(fail("the arm has no link lengths".into()));
    }
    let n = robot.dof();
    let mut jac = vec![0.0; 3 * n];
    let centre = robot.fk_jacobian(at, &mut jac)?;
    let mut m = [[0.0; 3]; 3];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, cell) in row.iter_mut().enumerate() {
            *cell = (0..n).map(|i| jac[r * n + i] * jac[c * n + i]).sum();
        }
    }
    let axes = principal_axes(m);
    let planes = [(0, 1), (0, 2), (1, 2)];
    let mut last = String::new();
    for factor in AUTO_SHRINK {
        let size = AUTO_SIZE_FRACTION * reach * factor;
        for (a, b) in planes {
            let mut path = shape_path(shape, centre, size, axes[a], axes[b], SPEC_POINTS);
            match check(&path) {
                Ok(()) => {
                    path.name = shape.name().to_string();
                    return Ok(path);
                }
                Err(why) => last = format!("size {size:.4} m: {why}"),
            }
        }
    }
    Err(fail(format!(
        "no size down to {:.0} % of {:.0} % of the reach {reach:.3} m and no principal \
         plane around the home tool point {centre:?} works (last try, {last}){note}",
        AUTO_SHRINK[AUTO_SHRINK.len() - 1] * 100.0,
        AUTO_SIZE_FRACTION * 100.0,
    )))
}

/// Checks that damped least squares tracks `path` closed-loop from the
/// exact start with every point reached to [`AUTO_TOLERANCE`] inside the
/// limits and no joint step above [`AUTO_MAX_STEP`]; says why not.
pub fn check_reachable(robot: &Robot, path: &Path) -> Result<(), String> {
    let mut dls = Dls::new(robot, DlsConfig::default());
    let t = track(robot, &mut dls, path).map_err(|e| e.to_string())?;
    if let Some((k, e)) = t
        .errors_m
        .iter()
        .enumerate()
        .find(|(_, e)| e.is_nan() || **e > AUTO_TOLERANCE)
    {
        return Err(format!(
            "point {k} {:?} missed by {e:.3e} m",
            path.points[k]
        ));
    }
    check_joints(robot, &t.joints, "point")
}

/// Every tracked joint vector inside the limits and no joint moving more
/// than [`AUTO_MAX_STEP`] between consecutive `what`s (points, poses).
fn check_joints(robot: &Robot, joints: &[Vec<f64>], what: &str) -> Result<(), String> {
    if let Some(k) = joints.iter().position(|q| !robot.within_limits(q, 0.0)) {
        return Err(format!("{what} {k} needs joints outside the limits"));
    }
    for (k, w) in joints.windows(2).enumerate() {
        let step = w[0]
            .iter()
            .zip(&w[1])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if step > AUTO_MAX_STEP {
            return Err(format!(
                "the joints jump {step:.3} rad between {what}s {k} and {}",
                k + 1
            ));
        }
    }
    Ok(())
}

/// [`check_reachable`] for poses: every point with the tool orientation
/// `orientation`, tracked by [`PoseDls`](nik_kinematics::PoseDls) from the
/// exact start, to [`AUTO_TOLERANCE`] in m and rad, inside the limits, no
/// joint moving more than [`AUTO_MAX_STEP`] between points.
pub fn check_pose_reachable(
    robot: &Robot,
    path: &Path,
    orientation: &nik_kinematics::Mat3,
) -> Result<(), String> {
    let mut dls = nik_kinematics::PoseDls::new(
        robot.clone(),
        nik_kinematics::PoseDlsConfig {
            position_tolerance: AUTO_TOLERANCE,
            orientation_tolerance: AUTO_TOLERANCE,
            ..nik_kinematics::PoseDlsConfig::default()
        },
    );
    let t = crate::track::track_pose_with(
        robot,
        &mut dls,
        path,
        orientation,
        crate::track::FAILURE_TOLERANCE_M,
        crate::track::FAILURE_TOLERANCE_RAD,
    )
    .map_err(|e| e.to_string())?;
    let bad = t
        .errors_m
        .iter()
        .zip(&t.orientation_errors_rad)
        .enumerate()
        .find(|(_, (e, a))| {
            e.is_nan() || **e > AUTO_TOLERANCE || a.is_nan() || **a > AUTO_TOLERANCE
        });
    if let Some((k, (e, a))) = bad {
        return Err(format!(
            "pose {k} at {:?} missed by {e:.3e} m, {a:.3e} rad",
            path.points[k]
        ));
    }
    check_joints(robot, &t.joints, "pose")
}

/// Unit eigenvectors of a symmetric 3×3 matrix by decreasing eigenvalue
/// (cyclic Jacobi), each with its largest-magnitude component positive so
/// the choice is deterministic.
pub(crate) fn principal_axes(mut a: [[f64; 3]; 3]) -> [Vec3; 3] {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let scale: f64 = a.iter().flatten().map(|x| x * x).sum::<f64>().sqrt();
    for _sweep in 0..64 {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        if off.sqrt() <= 1e-15 * scale || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // a <- Gᵀ a G, v <- v G with the rotation G in the (p, q) plane.
            for row in a.iter_mut() {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (rp, rq) = (a[p], a[q]);
            for k in 0..3 {
                a[p][k] = c * rp[k] - s * rq[k];
                a[q][k] = s * rp[k] + c * rq[k];
            }
            for row in v.iter_mut() {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| a[j][j].total_cmp(&a[i][i]));
    order.map(|col| {
        let mut e: Vec3 = [v[0][col], v[1][col], v[2][col]];
        let big = (0..3)
            .max_by(|&i, &j| e[i].abs().total_cmp(&e[j].abs()))
            .unwrap_or(0);
        if e[big] < 0.0 {
            e = e.map(|x| -x);
        }
        e
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn principal_axes_diagonalise() {
        let m = [[4.0, 1.0, 0.5], [1.0, 3.0, -0.7], [0.5, -0.7, 1.0]];
        let axes = principal_axes(m);
        let mut last = f64::INFINITY;
        for e in axes {
            let me: Vec3 = std::array::from_fn(|r| (0..3).map(|c| m[r][c] * e[c]).sum());
            let lambda: f64 = (0..3).map(|i| me[i] * e[i]).sum();
            for i in 0..3 {
                assert!(
                    (me[i] - lambda * e[i]).abs() < 1e-12,
                    "{me:?} vs {lambda} {e:?}"
                );
            }
            assert!(lambda <= last + 1e-12);
            last = lambda;
        }
        for i in 0..3 {
            for j in 0..3 {
                let d: f64 = (0..3).map(|k| axes[i][k] * axes[j][k]).sum();
                assert!((d - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
    }
}
