//! Rigid transforms: 3×3 rotations, poses (rotation + translation), URDF
//! roll-pitch-yaw, unit quaternions and rotation vectors. A leaf module:
//! it depends on nothing else in the crate but the error type and
//! [`crate::trig`]'s sine and cosine.

use crate::Vec3;
use crate::error::IkError;

/// A 3×3 matrix, rows first (`m[row][col]`).
pub type Mat3 = [[f64; 3]; 3];

/// The identity rotation.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

#[inline]
pub(crate) fn mat_vec(m: &Mat3, v: Vec3) -> Vec3 {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

#[inline]
pub(crate) fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (k, cell) in row.iter_mut().enumerate() {
            *cell = a[i][0] * b[0][k] + a[i][1] * b[1][k] + a[i][2] * b[2][k];
        }
    }
    out
}

#[inline]
pub(crate) fn transpose(m: &Mat3) -> Mat3 {
    [
        [m[0][0], m[1][0], m[2][0]],
        [m[0][1], m[1][1], m[2][1]],
        [m[0][2], m[1][2], m[2][2]],
    ]
}

#[inline]
pub(crate) fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline]
pub(crate) fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The determinant.
pub fn det(r: &Mat3) -> f64 {
    r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
        - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
        + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0])
}

/// The rotation by `angle` rad about the unit vector `axis` (Rodrigues).
pub fn axis_angle(axis: Vec3, angle: f64) -> Mat3 {
    let (s, c) = crate::trig::sin_cos(angle);
    let t = 1.0 - c;
    let [x, y, z] = axis;
    [
        [c + t * x * x, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, c + t * y * y, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, c + t * z * z],
    ]
}

/// URDF's `rpy`: fixed-axis roll about x, then pitch about y, then yaw
/// about z, i.e. `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rpy(roll: f64, pitch: f64, yaw: f64) -> Mat3 {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// URDF's `rpy` of a rotation: `(roll, pitch, yaw)` with
/// `rpy(roll, pitch, yaw) == m` (to rounding); pitch in `[-pi/2, pi/2]`,
/// and at pitch ±pi/2 (gimbal lock) yaw is 0.
pub fn to_rpy(m: &Mat3) -> (f64, f64, f64) {
    let pitch = (-m[2][0]).atan2((m[0][0] * m[0][0] + m[1][0] * m[1][0]).sqrt());
    if pitch.cos() > 1e-9 {
        (m[2][1].atan2(m[2][2]), pitch, m[1][0].atan2(m[0][0]))
    } else {
        ((-m[1][2]).atan2(m[1][1]), pitch, 0.0)
    }
}

/// A rigid transform: `x -> rotation * x + translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub rotation: Mat3,
    /// m.
    pub translation: Vec3,
}

impl Default for Pose {
    fn default() -> Self {
        Pose::IDENTITY
    }
}

impl Pose {
    pub const IDENTITY: Pose = Pose {
        rotation: IDENTITY,
        translation: [0.0; 3],
    };

    pub fn new(rotation: Mat3, translation: Vec3) -> Pose {
        Pose {
            rotation,
            translation,
        }
    }

    /// A pose from a position and a quaternion `[qx, qy, qz, qw]`, which is
    /// normalised first. A quaternion with a non-finite component or a norm
    /// below 1e-9 (no rotation can be read from it) is
    /// [`IkError::BadQuaternion`].
    pub fn from_quaternion(position: Vec3, quaternion: [f64; 4]) -> Result<Pose, IkError> {
        if position.iter().any(|v| !v.is_finite()) {
            return Err(IkError::NonFiniteTarget { target: position });
        }
        Ok(Pose::new(
            quat_to_mat(normalize_quaternion(quaternion)?),
            position,
        ))
    }

    /// `self * other`: `other` expressed in the frame of `self`.
    #[inline]
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose {
            rotation: mat_mul(&self.rotation, &other.rotation),
            translation: add(self.translation, mat_vec(&self.rotation, other.translation)),
        }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Pose {
        let rt = transpose(&self.rotation);
        let t = mat_vec(&rt, self.translation);
        Pose {
            rotation: rt,
            translation: [-t[0], -t[1], -t[2]],
        }
    }

    /// Applies the transform to a point.
    #[inline]
    pub fn apply(&self, p: Vec3) -> Vec3 {
        add(self.translation, mat_vec(&self.rotation, p))
    }

    /// The orientation as a unit quaternion `[qx, qy, qz, qw]` with `qw >= 0`.
    pub fn quaternion(&self) -> [f64; 4] {
        mat_to_quat(&self.rotation)
    }
}

/// Checks and normalises a quaternion `[qx, qy, qz, qw]`.
pub fn normalize_quaternion(q: [f64; 4]) -> Result<[f64; 4], IkError> {
    if q.iter().any(|v| !v.is_finite()) {
        return Err(IkError::BadQuaternion {
            quaternion: q,
            reason: "has a non-finite component".into(),
        });
    }
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if !n.is_finite() || n < 1e-9 {
        return Err(IkError::BadQuaternion {
            quaternion: q,
            reason: format!("has norm {n:e}; a rotation needs a non-zero quaternion"),
        });
    }
    Ok(q.map(|v| v / n))
}

/// The rotation of a unit quaternion `[qx, qy, qz, qw]`.
pub fn quat_to_mat(q: [f64; 4]) -> Mat3 {
    let [x, y, z, w] = q;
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

/// The unit quaternion `[qx, qy, qz, qw]` (`qw >= 0`) of a rotation
/// (Shepperd's method: stable for every rotation).
///
/// Written with selects, not branches: which of Shepperd's four cases
/// applies is random for random rotations, and a mispredicted branch
/// costs more than the arithmetic; four calls side by side
/// ([`crate::Chain::fk_pose_rows`]) vectorise.
#[inline(always)]
pub fn mat_to_quat(m: &Mat3) -> [f64; 4] {
    let tr = m[0][0] + m[1][1] + m[2][2];
    // The case: 0 when the trace is positive, else 1, 2, 3 for the
    // largest diagonal entry.
    let case = if tr > 0.0 {
        0
    } else if m[0][0] > m[1][1] && m[0][0] > m[2][2] {
        1
    } else if m[1][1] > m[2][2] {
        2
    } else {
        3
    };
    let pick = |v: [f64; 4]| {
        let lo = if case == 0 { v[0] } else { v[1] };
        let hi = if case == 2 { v[2] } else { v[3] };
        if case < 2 { lo } else { hi }
    };
    let arg = pick([
        tr + 1.0,
        1.0 + m[0][0] - m[1][1] - m[2][2],
        1.0 + m[1][1] - m[0][0] - m[2][2],
        1.0 + m[2][2] - m[0][0] - m[1][1],
    ]);
    let s = arg.sqrt() * 2.0;
    let (a, b, c) = (m[2][1] - m[1][2], m[0][2] - m[2][0], m[1][0] - m[0][1]);
    let (d, e, f) = (m[0][1] + m[1][0], m[0][2] + m[2][0], m[1][2] + m[2][1]);
    // Per case, each component is a numerator over `s`, or `s / 4` for
    // the case's own axis.
    let own = 0.25 * s;
    let q = [
        pick([a / s, own, d / s, e / s]),
        pick([b / s, d / s, own, f / s]),
        pick([c / s, e / s, f / s, own]),
        pick([own, a / s, b / s, c / s]),
    ];
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let sign = if q[3] < 0.0 { -1.0 } else { 1.0 };
    [
        sign * q[0] / n,
        sign * q[1] / n,
        sign * q[2] / n,
        sign * q[3] / n,
    ]
}

/// The rotation vector (axis × angle, angle in `[0, pi]`) of a rotation:
/// the logarithm map, stable near 0 and near pi.
pub fn rotation_vector(m: &Mat3) -> Vec3 {
    let [x, y, z, w] = mat_to_quat(m);
    let s = (x * x + y * y + z * z).sqrt();
    if s < 1e-300 {
        return [0.0; 3];
    }
    let angle = 2.0 * s.atan2(w);
    let k = angle / s;
    [k * x, k * y, k * z]
}

/// The rotation taking `current` to `target`, as a rotation vector in the
/// world frame: `log(target * current^T)`. Its norm is the angle between
/// the two orientations, rad.
pub fn orientation_error(target: &Mat3, current: &Mat3) -> Vec3 {
    rotation_vector(&mat_mul(target, &transpose(current)))
}

/// The angle between two orientations, rad, in `[0, pi]`.
pub fn angle_between(a: &Mat3, b: &Mat3) -> f64 {
    let v = orientation_error(a, b);
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Mat3, b: &Mat3, tol: f64) -> bool {
        a.iter()
            .flatten()
            .zip(b.iter().flatten())
            .all(|(x, y)| (x - y).abs() <= tol)
    }

    #[test]
    fn rpy_is_yaw_pitch_roll_about_fixed_axes() {
        let (r, p, y) = (0.3, -0.7, 2.1);
        let want = mat_mul(
            &axis_angle([0.0, 0.0, 1.0], y),
            &mat_mul(
                &axis_angle([0.0, 1.0, 0.0], p),
                &axis_angle([1.0, 0.0, 0.0], r),
            ),
        );
        assert!(close(&rpy(r, p, y), &want, 1e-15));
    }

    #[test]
    fn to_rpy_inverts_rpy_also_at_gimbal_lock() {
        for (r, p, y) in [
            (0.3, -0.7, 2.1),
            (-3.0, 1.5, -0.2),
            (0.4, std::f64::consts::FRAC_PI_2, 0.9),
            (0.4, -std::f64::consts::FRAC_PI_2, -1.9),
            (0.0, 0.0, 0.0),
        ] {
            let m = rpy(r, p, y);
            let (a, b, c) = to_rpy(&m);
            assert!(close(&rpy(a, b, c), &m, 1e-15), "{r} {p} {y}: {a} {b} {c}");
        }
    }

    #[test]
    fn quaternion_round_trips_and_log_recovers_the_angle() {
        for (axis, angle) in [
            ([0.0, 0.0, 1.0], 0.0),
            ([0.6, 0.0, 0.8], 1.0),
            ([0.0, 1.0, 0.0], 3.0),
            ([1.0, 0.0, 0.0], std::f64::consts::PI),
            ([0.48, 0.6, 0.64], 1e-9),
        ] {
            let m = axis_angle(axis, angle);
            let q = mat_to_quat(&m);
            assert!(close(&quat_to_mat(q), &m, 1e-15), "{axis:?} {angle}");
            let v = rotation_vector(&m);
            let got = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            assert!((got - angle).abs() < 1e-14, "{got} vs {angle}");
            if angle > 1e-6 {
                for k in 0..3 {
                    assert!((v[k] / got - axis[k]).abs() < 1e-9 || angle == std::f64::consts::PI);
                }
            }
        }
    }

    /// Shepperd's method written with branches (the form before the
    /// select form above): the selects must give its bits exactly.
    fn mat_to_quat_branchy(m: &Mat3) -> [f64; 4] {
        let tr = m[0][0] + m[1][1] + m[2][2];
        let q = if tr > 0.0 {
            let s = (tr + 1.0).sqrt() * 2.0;
            [
                (m[2][1] - m[1][2]) / s,
                (m[0][2] - m[2][0]) / s,
                (m[1][0] - m[0][1]) / s,
                0.25 * s,
            ]
        } else if m[0][0] > m[1][1] && m[0][0] > m[2][2] {
            let s = (1.0 + m[0][0] - m[1][1] - m[2][2]).sqrt() * 2.0;
            [
                0.25 * s,
                (m[0][1] + m[1][0]) / s,
                (m[0][2] + m[2][0]) / s,
                (m[2][1] - m[1][2]) / s,
            ]
        } else if m[1][1] > m[2][2] {
            let s = (1.0 + m[1][1] - m[0][0] - m[2][2]).sqrt() * 2.0;
            [
                (m[0][1] + m[1][0]) / s,
                0.25 * s,
                (m[1][2] + m[2][1]) / s,
                (m[0][2] - m[2][0]) / s,
            ]
        } else {
            let s = (1.0 + m[2][2] - m[0][0] - m[1][1]).sqrt() * 2.0;
            [
                (m[0][2] + m[2][0]) / s,
                (m[1][2] + m[2][1]) / s,
                0.25 * s,
                (m[1][0] - m[0][1]) / s,
            ]
        };
        let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
        let sign = if q[3] < 0.0 { -1.0 } else { 1.0 };
        q.map(|v| sign * v / n)
    }

    #[test]
    fn quaternion_selects_equal_shepperds_branches_bit_for_bit() {
        let mut cases = vec![
            IDENTITY,
            rpy(std::f64::consts::PI, 0.0, 0.0),
            rpy(0.0, std::f64::consts::PI, 0.0),
        ];
        cases.push(rpy(0.0, 0.0, std::f64::consts::PI));
        let mut x = 0.1234f64;
        for _ in 0..20_000 {
            let mut next = || {
                x = (x * 3.7 + 0.31).fract();
                (x - 0.5) * 2.0 * std::f64::consts::PI
            };
            cases.push(rpy(next(), next(), next()));
        }
        let mut per_case = [0usize; 4];
        for m in &cases {
            let want = mat_to_quat_branchy(m);
            assert_eq!(
                mat_to_quat(m).map(f64::to_bits),
                want.map(f64::to_bits),
                "{m:?}"
            );
            let tr = m[0][0] + m[1][1] + m[2][2];
            per_case[if tr > 0.0 {
                0
            } else {
                1 + (0..3).max_by(|&a, &b| m[a][a].total_cmp(&m[b][b])).unwrap()
            }] += 1;
        }
        // Every one of Shepperd's cases was taken.
        assert!(per_case.iter().all(|&c| c > 100), "{per_case:?}");
    }

    #[test]
    fn bad_quaternions_are_refused() {
        for q in [
            [0.0, 0.0, 0.0, 0.0],
            [f64::NAN, 0.0, 0.0, 1.0],
            [0.0, f64::INFINITY, 0.0, 1.0],
            [1e-12, 0.0, 0.0, 0.0],
        ] {
            assert!(
                matches!(normalize_quaternion(q), Err(IkError::BadQuaternion { .. })),
                "{q:?}"
            );
        }
        let n = normalize_quaternion([0.0, 0.0, 2.0, 0.0]).unwrap();
        assert_eq!(n, [0.0, 0.0, 1.0, 0.0]);
    }

    #[test]
    fn inverse_undoes_compose() {
        let a = Pose::new(rpy(0.1, 0.2, 0.3), [1.0, -2.0, 0.5]);
        let i = a.compose(&a.inverse());
        assert!(close(&i.rotation, &IDENTITY, 1e-15));
        assert!(i.translation.iter().all(|v| v.abs() < 1e-15));
    }
}
