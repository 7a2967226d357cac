//! The general joint model: a serial chain of fixed transforms and joints
//! (revolute, continuous, prismatic; any unit axis), its full-pose forward
//! kinematics and its 6×n Jacobian.
//!
//! A chain is what a URDF file describes between a base and a tip link
//! (fixed joints folded into the neighbouring transforms), and a DH robot
//! is one way to build it ([`crate::Robot::to_chain`]). This module
//! depends only on [`crate::transform`] and the error types; [`crate::Robot`]
//! builds on it, never the other way round.

use crate::Vec3;
use crate::bounds::{MAX_ANGLE_RAD, MAX_LENGTH_M};
use crate::error::{IkError, RobotError};
use crate::lanes::{self, F64x4, Lane, M3, V3};
use crate::transform::{Mat3, Pose, add, cross, mat_mul, mat_vec};

/// The longest chain nik handles; per-query scratch lives on the stack.
pub const MAX_JOINTS: usize = 16;

/// Longest fixed transform of a chain, m: a DH joint plus a tool, or
/// several URDF fixed joints folded into one, stay below it, and
/// `(MAX_JOINTS + 1) * MAX_FIXED_M` stays below [`crate::MAX_POSITION_M`].
pub const MAX_FIXED_M: f64 = 5.0 * MAX_LENGTH_M;
const _: () = assert!((MAX_JOINTS as f64 + 1.0) * MAX_FIXED_M < crate::bounds::MAX_POSITION_M);

/// Limits given to a continuous joint (it has none), rad: two turns.
pub const CONTINUOUS_LIMIT_RAD: f64 = 2.0 * std::f64::consts::TAU;

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, with limits, rad.
    Revolute,
    /// Rotation about the axis without limits (nik gives it
    /// ±[`CONTINUOUS_LIMIT_RAD`] so solvers stay bounded).
    Continuous,
    /// Translation along the axis, m.
    Prismatic,
}

impl JointKind {
    /// URDF's name for it.
    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
        }
    }
    pub fn is_rotation(self) -> bool {
        !matches!(self, JointKind::Prismatic)
    }
}

/// One moving joint of a chain: the fixed transform from the previous
/// joint's (moved) frame to this joint's frame, then the motion
/// `q` along or about `axis` (a unit vector in this joint's frame).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    pub name: String,
    pub kind: JointKind,
    pub origin: Pose,
    pub axis: Vec3,
    /// Lower limit, rad or m.
    pub min: f64,
    /// Upper limit, rad or m.
    pub max: f64,
}

/// A validated serial chain: `T(q) = O_1 M_1(q_1) O_2 M_2(q_2) … O_n M_n(q_n) T_tip`.
///
/// Built with [`Chain::new`] (or from a robot or a URDF file), so every
/// chain has 1..=[`MAX_JOINTS`] joints, finite transforms with orthonormal
/// rotations, unit axes and `min <= max`.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    name: String,
    joints: Vec<ChainJoint>,
    tip: Pose,
    base_link: String,
    tip_link: String,
    /// Per joint, what the FK hot loop may skip (derived from `joints`).
    fast: Vec<Fast>,
}

/// Shortcuts of one joint for the FK hot loop.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Fast {
    /// The origin's rotation is exactly the identity (skip the product).
    identity_origin: bool,
    /// The axis is exactly ±x, ±y or ±z: the columns `(a, b)` a rotation
    /// about it mixes, and the sign of the axis.
    aligned: Option<(usize, usize, f64)>,
}

impl Fast {
    fn of(j: &ChainJoint) -> Fast {
        let aligned = match j.axis {
            [x, 0.0, 0.0] if x.abs() == 1.0 => Some((1, 2, x)),
            [0.0, y, 0.0] if y.abs() == 1.0 => Some((2, 0, y)),
            [0.0, 0.0, z] if z.abs() == 1.0 => Some((0, 1, z)),
            _ => None,
        };
        Fast {
            identity_origin: j.origin.rotation == crate::transform::IDENTITY,
            aligned,
        }
    }
}

/// `rot * R_axis(angle)` for an axis-aligned rotation: columns `a` and
/// `b` of `rot` turn, the third stays.
#[inline(always)]
fn turn_columns<T: Lane>(rot: &mut M3<T>, a: usize, b: usize, c: T, s: T) {
    for row in rot.iter_mut() {
        let (x, y) = (row[a], row[b]);
        row[a] = c * x + s * y;
        row[b] = c * y - s * x;
    }
}

fn check_pose(p: &Pose) -> Result<(), String> {
    if p.translation
        .iter()
        .chain(p.rotation.iter().flatten())
        .any(|v| !v.is_finite())
    {
        return Err("contains a non-finite number".into());
    }
    let t = p.translation;
    if (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt() > MAX_FIXED_M {
        return Err(format!(
            "translation {t:?} m is not plausible: it must be at most {MAX_FIXED_M} m long"
        ));
    }
    let r = &p.rotation;
    for i in 0..3 {
        for k in 0..3 {
            let dot: f64 = (0..3).map(|c| r[i][c] * r[k][c]).sum();
            let want = if i == k { 1.0 } else { 0.0 };
            if (dot - want).abs() > 1e-9 {
                return Err("rotation is not orthonormal".into());
            }
        }
    }
    Ok(())
}

impl Chain {
    /// Validates a chain. `base_link`/`tip_link` name its ends (URDF link
    /// names; free text for chains built otherwise).
    pub fn new(
        name: &str,
        joints: Vec<ChainJoint>,
        tip: Pose,
        base_link: &str,
        tip_link: &str,
    ) -> Result<Chain, RobotError> {
        let invalid = |field: String, message: String| RobotError::Invalid {
            path: name.to_string(),
            field,
            message,
        };
        let n = joints.len();
        if n == 0 {
            return Err(invalid(
                "joint".into(),
                format!("the chain from `{base_link}` to `{tip_link}` has no moving joint"),
            ));
        }
        if n > MAX_JOINTS {
            return Err(invalid(
                "joint".into(),
                format!("{n} moving joints; nik supports at most {MAX_JOINTS}"),
            ));
        }
        for (i, j) in joints.iter().enumerate() {
            let at = |f: &str| format!("joint \"{}\".{f}", j.name);
            check_pose(&j.origin).map_err(|m| invalid(at("origin"), m))?;
            let len =
                (j.axis[0] * j.axis[0] + j.axis[1] * j.axis[1] + j.axis[2] * j.axis[2]).sqrt();
            if !len.is_finite() || (len - 1.0).abs() > 1e-9 {
                return Err(invalid(
                    at("axis"),
                    format!("{:?} is not a unit vector", j.axis),
                ));
            }
            let bound = if j.kind.is_rotation() {
                MAX_ANGLE_RAD
            } else {
                MAX_LENGTH_M
            };
            for (f, v) in [("min", j.min), ("max", j.max)] {
                if !v.is_finite() || v.abs() > bound {
                    return Err(invalid(
                        at(f),
                        format!("{v} is not a finite limit of at most {bound} in magnitude"),
                    ));
                }
            }
            if j.min > j.max {
                return Err(invalid(
                    at("min"),
                    format!("min ({}) is greater than max ({})", j.min, j.max),
                ));
            }
            if j.name.trim().is_empty() || joints[..i].iter().any(|o| o.name == j.name) {
                return Err(invalid(
                    at("name"),
                    "joint names must be non-empty and unique".into(),
                ));
            }
        }
        check_pose(&tip).map_err(|m| invalid("tip".into(), m))?;
        Ok(Chain {
            name: name.to_string(),
            fast: joints.iter().map(Fast::of).collect(),
            joints,
            tip,
            base_link: base_link.to_string(),
            tip_link: tip_link.to_string(),
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
    pub fn joints(&self) -> &[ChainJoint] {
        &self.joints
    }
    /// The fixed transform from the last joint's frame to the tip.
    pub fn tip(&self) -> &Pose {
        &self.tip
    }
    pub fn base_link(&self) -> &str {
        &self.base_link
    }
    pub fn tip_link(&self) -> &str {
        &self.tip_link
    }

    /// An upper bound on the tip's distance from the base origin, m: the
    /// summed lengths of every fixed translation plus the prismatic
    /// travel.
    pub fn summed_reach(&self) -> f64 {
        let len = |v: Vec3| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        self.joints
            .iter()
            .map(|j| {
                len(j.origin.translation)
                    + if j.kind.is_rotation() {
                        0.0
                    } else {
                        j.min.abs().max(j.max.abs())
                    }
            })
            .sum::<f64>()
            + len(self.tip.translation)
    }

    /// Walks the chain, calling `visit(i, axis, origin)` with joint `i`'s
    /// world axis and frame origin, and returns the tip pose.
    #[inline]
    fn walk(&self, q: &[f64], visit: impl FnMut(usize, Vec3, Vec3)) -> Pose {
        let (rotation, translation) = self.walk_lanes(|i| q[i], visit);
        Pose {
            rotation,
            translation,
        }
    }

    /// The FK walk over one configuration (`T = f64`) or four side by side
    /// ([`F64x4`]): the same operations in the same order either way, so
    /// a lane's bits equal the `f64` walk's (the batch FK relies on it).
    #[inline(always)]
    fn walk_lanes<T: Lane>(
        &self,
        q: impl Fn(usize) -> T,
        mut visit: impl FnMut(usize, V3<T>, V3<T>),
    ) -> (M3<T>, V3<T>) {
        let mut rot: M3<T> = lanes::splat_mat(&crate::transform::IDENTITY);
        let mut p: V3<T> = [T::splat(0.0); 3];
        for (i, (j, f)) in self.joints.iter().zip(&self.fast).enumerate() {
            p = lanes::add(p, lanes::mat_vec_const(&rot, j.origin.translation));
            if !f.identity_origin {
                rot = lanes::mat_mul(&rot, &lanes::splat_mat(&j.origin.rotation));
            }
            let w = lanes::mat_vec_const(&rot, j.axis);
            visit(i, w, p);
            let qi = q(i);
            match (j.kind, f.aligned) {
                (JointKind::Prismatic, _) => {
                    p = [p[0] + w[0] * qi, p[1] + w[1] * qi, p[2] + w[2] * qi];
                }
                (_, Some((a, b, sign))) => {
                    let (s, c) = (T::splat(sign) * qi).sin_cos();
                    turn_columns(&mut rot, a, b, c, s);
                }
                (_, None) => {
                    rot = lanes::mat_mul(&rot, &lanes::axis_angle(j.axis, qi));
                }
            }
        }
        let tip_rot = lanes::splat_mat(&self.tip.rotation);
        (
            lanes::mat_mul(&rot, &tip_rot),
            lanes::add(p, lanes::mat_vec_const(&rot, self.tip.translation)),
        )
    }

    /// The tip pose of every configuration in `qs` (rows of `dof` joints,
    /// concatenated) and its unit quaternion, passed to
    /// `emit(row, pose, quaternion)` in order: four rows at a time in
    /// vector lanes, with exactly the bits [`Chain::fk_pose`] and
    /// [`Pose::quaternion`] give each row (tests/chain.rs). `qs.len()`
    /// must be a multiple of `dof`.
    pub fn fk_pose_rows(
        &self,
        qs: &[f64],
        emit: impl FnMut(usize, &Pose, [f64; 4]),
    ) -> Result<(), IkError> {
        let n = self.dof();
        if !qs.len().is_multiple_of(n) {
            return Err(IkError::WrongJointCount {
                expected: qs.len().div_ceil(n) * n,
                got: qs.len(),
            });
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked on the line above).
            unsafe { self.fk_pose_rows_avx2(qs, emit) };
            return Ok(());
        }
        self.fk_pose_rows_portable(qs, emit);
        Ok(())
    }

    /// [`Chain::fk_pose_rows`] compiled for AVX2: the lanes become 256-bit
    /// vectors (the same IEEE operations; FMA is not enabled, so nothing
    /// is fused).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn fk_pose_rows_avx2(&self, qs: &[f64], emit: impl FnMut(usize, &Pose, [f64; 4])) {
        self.fk_pose_rows_portable(qs, emit);
    }

    /// [`Chain::fk_pose_rows`] without the AVX2 build (what a CPU without
    /// AVX2 runs; public so tests run it on any CPU). The caller checks
    /// the length.
    #[doc(hidden)]
    #[inline(always)]
    pub fn fk_pose_rows_portable(&self, qs: &[f64], mut emit: impl FnMut(usize, &Pose, [f64; 4])) {
        let n = self.dof();
        let mut quads = qs.chunks_exact(4 * n);
        let mut row = 0;
        for quad in &mut quads {
            let (rot, p) = self.walk_lanes(
                |i| F64x4([quad[i], quad[n + i], quad[2 * n + i], quad[3 * n + i]]),
                |_, _, _| {},
            );
            let poses: [Pose; 4] = std::array::from_fn(|lane| Pose {
                rotation: lanes::unlane_mat(&rot, lane),
                translation: lanes::unlane_vec(&p, lane),
            });
            // Four quaternions side by side (mat_to_quat has no branch on
            // the data), so they vectorise too.
            let mut quats = [[0.0; 4]; 4];
            for lane in 0..4 {
                quats[lane] = crate::transform::mat_to_quat(&poses[lane].rotation);
            }
            for lane in 0..4 {
                emit(row, &poses[lane], quats[lane]);
                row += 1;
            }
        }
        for q in quads.remainder().chunks_exact(n) {
            let pose = self.walk(q, |_, _, _| {});
            emit(row, &pose, pose.quaternion());
            row += 1;
        }
    }

    fn check_dof(&self, q: &[f64]) -> Result<(), IkError> {
        if q.len() != self.dof() {
            return Err(IkError::WrongJointCount {
                expected: self.dof(),
                got: q.len(),
            });
        }
        Ok(())
    }

    /// The tip pose for joints `q` (rad for rotations, m for prismatic).
    pub fn fk_pose(&self, q: &[f64]) -> Result<Pose, IkError> {
        self.check_dof(q)?;
        Ok(self.walk(q, |_, _, _| {}))
    }

    /// The tip pose and the 6×n Jacobian in the world frame at the tip
    /// point, row-major into `jac`: rows 0–2 `d p / d q`, rows 3–5 the
    /// angular velocity per joint velocity.
    pub fn fk_pose_jacobian(&self, q: &[f64], jac: &mut [f64]) -> Result<Pose, IkError> {
        self.check_dof(q)?;
        let n = self.dof();
        if jac.len() != 6 * n {
            return Err(IkError::WrongJointCount {
                expected: 6 * n,
                got: jac.len(),
            });
        }
        let mut axes = [[0.0; 3]; MAX_JOINTS];
        let mut origins = [[0.0; 3]; MAX_JOINTS];
        let tip = self.walk(q, |i, w, o| {
            axes[i] = w;
            origins[i] = o;
        });
        let t = tip.translation;
        for (i, j) in self.joints.iter().enumerate() {
            let w = axes[i];
            let (lin, ang) = if j.kind.is_rotation() {
                let r = [
                    t[0] - origins[i][0],
                    t[1] - origins[i][1],
                    t[2] - origins[i][2],
                ];
                (cross(w, r), w)
            } else {
                (w, [0.0; 3])
            };
            for r in 0..3 {
                jac[r * n + i] = lin[r];
                jac[(3 + r) * n + i] = ang[r];
            }
        }
        Ok(tip)
    }

    /// The pose of each joint's child frame after its motion, `O_1 M_1(q_1)
    /// … O_i M_i(q_i)`, in the base frame (a URDF chain: the frame of the
    /// link each moving joint carries; the tool pose is the last frame
    /// times the tip transform). For drawing a link's geometry.
    pub fn link_frames(&self, q: &[f64]) -> Result<Vec<Pose>, IkError> {
        self.check_dof(q)?;
        let mut rot: Mat3 = crate::transform::IDENTITY;
        let mut p: Vec3 = [0.0; 3];
        let mut out = Vec::with_capacity(self.dof());
        for (i, j) in self.joints.iter().enumerate() {
            p = add(p, mat_vec(&rot, j.origin.translation));
            rot = mat_mul(&rot, &j.origin.rotation);
            if j.kind == JointKind::Prismatic {
                let w = mat_vec(&rot, j.axis);
                p = [p[0] + w[0] * q[i], p[1] + w[1] * q[i], p[2] + w[2] * q[i]];
            } else {
                rot = mat_mul(&rot, &crate::transform::axis_angle(j.axis, q[i]));
            }
            out.push(Pose {
                rotation: rot,
                translation: p,
            });
        }
        Ok(out)
    }

    /// The base origin, every joint's world origin and the tip point
    /// (`dof + 2` points, for drawing the arm).
    pub fn joint_positions(&self, q: &[f64]) -> Result<Vec<Vec3>, IkError> {
        self.check_dof(q)?;
        let mut points = Vec::with_capacity(self.dof() + 2);
        points.push([0.0; 3]);
        let tip = self.walk(q, |_, _, o| points.push(o));
        points.push(tip.translation);
        Ok(points)
    }
}
