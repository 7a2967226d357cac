//! One number or four side by side: the FK walk is written once over
//! [`Lane`] and runs on `f64` (one configuration) or on [`F64x4`] (four
//! configurations, one per lane, which the compiler turns into vector
//! instructions).
//!
//! Every [`F64x4`] operation is the `f64` operation applied lane by lane
//! in the same order — IEEE-754 additions, subtractions, multiplications
//! and [`crate::trig`]'s sine and cosine, never a fused multiply–add — so
//! each lane's result has exactly the bits the `f64` walk gives for that
//! configuration, on every CPU.

use std::ops::{Add, Mul, Neg, Sub};

/// A number type the FK walk runs on.
pub(crate) trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// The constant `v` in every lane.
    fn splat(v: f64) -> Self;
    /// [`crate::trig::sin_cos`], lane by lane.
    fn sin_cos(self) -> (Self, Self);
}

impl Lane for f64 {
    #[inline(always)]
    fn splat(v: f64) -> f64 {
        v
    }
    #[inline(always)]
    fn sin_cos(self) -> (f64, f64) {
        crate::trig::sin_cos(self)
    }
}

/// Four `f64`s, one configuration each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct F64x4(pub [f64; 4]);

macro_rules! lanewise {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $method(self, o: F64x4) -> F64x4 {
                let (a, b) = (self.0, o.0);
                F64x4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        let a = self.0;
        F64x4([-a[0], -a[1], -a[2], -a[3]])
    }
}

impl Lane for F64x4 {
    #[inline(always)]
    fn splat(v: f64) -> F64x4 {
        F64x4([v; 4])
    }
    #[inline(always)]
    fn sin_cos(self) -> (F64x4, F64x4) {
        // (Loops, not `array::map`: its closure is not always inlined,
        // and a call per lane would stop the vectorisation.)
        let (mut s, mut c) = ([0.0; 4], [0.0; 4]);
        let x = self.0;
        if x.iter().all(|v| v.abs() <= crate::trig::REDUCED_MAX) {
            for k in 0..4 {
                (s[k], c[k]) = crate::trig::reduced(x[k]);
            }
        } else {
            for k in 0..4 {
                (s[k], c[k]) = crate::trig::sin_cos(x[k]);
            }
        }
        (F64x4(s), F64x4(c))
    }
}

/// A 3-vector and a 3×3 matrix (rows first) of lanes.
pub(crate) type V3<T> = [T; 3];
pub(crate) type M3<T> = [[T; 3]; 3];

/// `m v` for a constant `v`, in [`crate::transform`]'s order.
#[inline(always)]
pub(crate) fn mat_vec_const<T: Lane>(m: &M3<T>, v: [f64; 3]) -> V3<T> {
    let v = [T::splat(v[0]), T::splat(v[1]), T::splat(v[2])];
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

/// `a b`, in [`crate::transform`]'s order.
#[inline(always)]
pub(crate) fn mat_mul<T: Lane>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    let cell = |i: usize, k: usize| a[i][0] * b[0][k] + a[i][1] * b[1][k] + a[i][2] * b[2][k];
    [
        [cell(0, 0), cell(0, 1), cell(0, 2)],
        [cell(1, 0), cell(1, 1), cell(1, 2)],
        [cell(2, 0), cell(2, 1), cell(2, 2)],
    ]
}

#[inline(always)]
pub(crate) fn add<T: Lane>(a: V3<T>, b: V3<T>) -> V3<T> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// A constant matrix in every lane.
#[inline(always)]
pub(crate) fn splat_mat<T: Lane>(m: &[[f64; 3]; 3]) -> M3<T> {
    let row = |i: usize| [T::splat(m[i][0]), T::splat(m[i][1]), T::splat(m[i][2])];
    [row(0), row(1), row(2)]
}

/// The rotation by `angle` about the constant unit `axis` (Rodrigues), in
/// [`crate::transform::axis_angle`]'s order.
#[inline(always)]
pub(crate) fn axis_angle<T: Lane>(axis: [f64; 3], angle: T) -> M3<T> {
    let (s, c) = angle.sin_cos();
    let t = T::splat(1.0) - c;
    let [x, y, z] = [T::splat(axis[0]), T::splat(axis[1]), T::splat(axis[2])];
    [
        [c + t * x * x, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, c + t * y * y, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, c + t * z * z],
    ]
}

/// Lane `lane` of a lane vector.
#[inline(always)]
pub(crate) fn unlane_vec(v: &V3<F64x4>, lane: usize) -> [f64; 3] {
    [v[0].0[lane], v[1].0[lane], v[2].0[lane]]
}

/// Lane `lane` of a lane matrix.
#[inline(always)]
pub(crate) fn unlane_mat(m: &M3<F64x4>, lane: usize) -> [[f64; 3]; 3] {
    [
        unlane_vec(&m[0], lane),
        unlane_vec(&m[1], lane),
        unlane_vec(&m[2], lane),
    ]
}
