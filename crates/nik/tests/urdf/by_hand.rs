//! An independent oracle: the six-axis URDF's rotations and their products,
//! composed by hand.

use super::*;

// ---- an independent oracle: rotations and their products, by hand ----

fn rx(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}
pub(crate) fn ry(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}
pub(crate) fn rz(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}
fn mul(a: &M3, b: &M3) -> M3 {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (k, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|j| a[i][j] * b[j][k]).sum();
        }
    }
    m
}
fn apply(a: &M3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (0..3).map(|j| a[i][j] * v[j]).sum())
}

/// A rigid transform (rotation, translation).
#[derive(Clone, Copy)]
pub(crate) struct T(pub(crate) M3, pub(crate) [f64; 3]);

impl T {
    pub(crate) fn then(self, o: T) -> T {
        let p = apply(&self.0, o.1);
        T(
            mul(&self.0, &o.0),
            [self.1[0] + p[0], self.1[1] + p[1], self.1[2] + p[2]],
        )
    }
}
pub(crate) fn shift(x: f64, y: f64, z: f64) -> T {
    T(rz(0.0), [x, y, z])
}
pub(crate) fn turn(r: M3) -> T {
    T(r, [0.0; 3])
}

/// robots/six-axis.urdf from `world` to `tool0`, written out joint by
/// joint from the file: mount (xyz 0.1 0 0, yaw 0.5), joint_1 (z 0.4, about
/// z), joint_2 (x 0.025, about y), joint_3 (z 0.455, about y), joint_4 (x
/// 0.42 z 0.035, about x), joint_5 (about y), joint_6 (x 0.08, about x),
/// flange (pitch pi/2).
pub(crate) fn six_axis_by_hand(q: &[f64; 6]) -> T {
    shift(0.1, 0.0, 0.0)
        .then(turn(rz(0.5)))
        .then(shift(0.0, 0.0, 0.4))
        .then(turn(rz(q[0])))
        .then(shift(0.025, 0.0, 0.0))
        .then(turn(ry(q[1])))
        .then(shift(0.0, 0.0, 0.455))
        .then(turn(ry(q[2])))
        .then(shift(0.42, 0.0, 0.035))
        .then(turn(rx(q[3])))
        .then(turn(ry(q[4])))
        .then(shift(0.08, 0.0, 0.0))
        .then(turn(rx(q[5])))
        .then(turn(ry(std::f64::consts::FRAC_PI_2)))
}

/// The rotation of a unit quaternion `[qx, qy, qz, qw]`.
pub(crate) fn quat_to_mat(q: &[f64]) -> M3 {
    let (x, y, z, w) = (q[0], q[1], q[2], q[3]);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

pub(crate) fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

pub(crate) fn mat_diff(a: &M3, b: &M3) -> f64 {
    max_diff(
        &a.iter().flatten().copied().collect::<Vec<_>>(),
        &b.iter().flatten().copied().collect::<Vec<_>>(),
    )
}

/// Two FK answers agree: positions and rotation matrices to `tol`.
pub(crate) fn assert_same_pose(
    a: &(Vec<f64>, Vec<f64>),
    b: &(Vec<f64>, Vec<f64>),
    tol: f64,
    what: &str,
) {
    let dp = max_diff(&a.0, &b.0);
    let dr = mat_diff(&quat_to_mat(&a.1), &quat_to_mat(&b.1));
    assert!(
        dp <= tol && dr <= tol,
        "{what}: {a:?} vs {b:?} ({dp:e} m, {dr:e})"
    );
}

pub(crate) const SIX_AXIS_QS: [[f64; 6]; 4] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.5, 0.5, 0.0, 0.3, 0.0],
    [0.7, -0.4, 1.1, -2.0, 1.3, 4.0],
    [-2.5, 2.0, -2.4, 3.0, -1.9, -5.5],
];
