//! The vector math of every kernel, written once: a small [`Lane`] trait
//! (the operations the kernels need) for `f32`, `[f32; N]` (the portable
//! kernel) and, on x86-64, `__m256` (AVX2 + FMA) and `__m512` (AVX-512F);
//! the Cephes `expf` and the activations are generic over it.
//!
//! Every lane operation is exactly rounded IEEE arithmetic (or exact:
//! max, min, abs, sign bits, rounding to an integer, scaling by 2^n), never
//! an estimate instruction such as `rcpps` or `rcp14ps`, whose bits differ
//! between CPU vendors: the bits of each lane are the same on every CPU
//! that runs it. [`Fused`] computes the SIMD lanes' arithmetic in portable
//! code, so the tests check each x86 lane bit-equal to it and pin its bits
//! on any machine.
//!
//! Public but hidden: nik-train's CPU engine uses the same `exp` (its hidden
//! activations and its log-cosh loss), and nik-train depends on this crate,
//! not the other way round. It is not part of nik-infer's API.
//!
//! Every function here is `unsafe` for one reason: a SIMD lane's
//! instructions must exist on this CPU (see [`Lane`]). Everything is
//! `#[inline(always)]` so that it lands inside the caller's
//! `#[target_feature]` function, where the intrinsics compile to single
//! instructions.

#[cfg(target_arch = "x86_64")]
mod x86;

/// Inputs of [`exp`] are clamped to this range: `exp(-87)` is still a
/// normal float and `exp(88)` is finite (`round(88 * log2 e) = 127`).
pub const LO: f32 = -87.0;
pub const HI: f32 = 88.0;
/// `swish(x) = max(x, SWISH_LO) * sigmoid(x)`: below -88 the true value is
/// under 1e-36, but `x * sigmoid(x)` with the clamped exp would grow with |x|.
pub const SWISH_LO: f32 = -88.0;
const LOG2E: f32 = std::f32::consts::LOG2_E;
/// `ln 2 = C1 + C2`, C1 exact in few bits so `n * C1` is exact.
const C1: f32 = 0.693_359_4;
const C2: f32 = -0.000_212_194_44;
/// Cephes `expf`'s polynomial, highest degree first.
const P: [f32; 6] = [
    0.000_198_756_91,
    0.001_398_199_9,
    0.008_333_452,
    0.041_665_796,
    0.166_666_66,
    0.5,
];
/// 1.5 * 2^23: adding it rounds to the nearest integer (ties to even).
const ROUND_MAGIC: f32 = 12_582_912.0;
/// Cephes `tanhf` for `|x| < TANH_SMALL`: `x + x^3 * Q(x^2)`.
const TANH_SMALL: f32 = 0.625;
const Q: [f32; 5] = [
    -0.005_704_988_7,
    0.020_639_088,
    -0.053_739_715,
    0.133_314_42,
    -0.333_332_8,
];

/// One vector of `f32` lanes and the operations the kernels use on it.
///
/// `mul_add` and `neg_mul_add` round once on the SIMD lanes (FMA) and
/// twice on `f32` (no FMA on the portable path); `max` and `min` follow
/// x86's `maxps` / `minps` (the second operand when either is NaN);
/// `recip` is an IEEE division on every lane (a reciprocal estimate and a
/// Newton step would be cheaper, but the estimate's bits depend on the CPU
/// vendor).
///
/// # Safety
/// Every method may execute the lane's instructions: the caller
/// guarantees the CPU has them (AVX2 + FMA for `__m256`, AVX-512F for
/// `__m512`; nothing for `f32` and `[f32; N]`). `load` and `store` also
/// need `LANES` valid floats at the pointer, aligned to the vector size.
pub trait Lane: Copy {
    /// Floats per vector.
    const LANES: usize;
    unsafe fn splat(v: f32) -> Self;
    unsafe fn load(p: *const f32) -> Self;
    unsafe fn store(self, p: *mut f32);
    unsafe fn add(self, b: Self) -> Self;
    unsafe fn sub(self, b: Self) -> Self;
    unsafe fn mul(self, b: Self) -> Self;
    /// `self * b + c`.
    unsafe fn mul_add(self, b: Self, c: Self) -> Self;
    /// `c - self * b`.
    unsafe fn neg_mul_add(self, b: Self, c: Self) -> Self;
    unsafe fn max(self, b: Self) -> Self;
    unsafe fn min(self, b: Self) -> Self;
    unsafe fn abs(self) -> Self;
    /// `self` with the sign bit of `x` or-ed in (copysign for `self >= 0`).
    unsafe fn or_sign(self, x: Self) -> Self;
    /// To the nearest integer, ties to even.
    unsafe fn round(self) -> Self;
    /// `1 / self`.
    unsafe fn recip(self) -> Self;
    /// `self * 2^n` for integral `n` in [-126, 127].
    unsafe fn scale2(self, n: Self) -> Self;
    /// Per lane: `then` where `a < b`, else `otherwise`.
    unsafe fn select_lt(a: Self, b: Self, then: Self, otherwise: Self) -> Self;
}

/// How [`exp`] rounds its reduction and its last sum. One algorithm, but
/// its callers have always differed in these roundings, and trained models
/// and stored figures depend on their bits (a change would move every
/// figure by an ulp here and there, so it is a parameter, not a rewrite).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// nik-infer's kernels: `n` rounds the rounded product `x log2 e`; the
    /// sum is `(p r² + r) + 1`; NaN clamps to `LO`.
    Infer,
    /// nik-train's portable code: `n` by adding `ROUND_MAGIC` to
    /// `x log2 e` (one rounding where the lane fuses); the sum is
    /// `((p r) r + r) + 1`; NaN stays NaN.
    Train,
    /// nik-train's AVX-512 kernel: `n` as `Train`; the sum is
    /// `(p r) r + (r + 1)`, one FMA.
    TrainFma,
}

/// `exp(x)`, Cephes `expf` (Moshier): `x = n ln2 + r`, a degree-6
/// polynomial in `r`, times `2^n`. About 1 ulp over the clamped range.
///
/// # Safety
/// The CPU has `L`'s instructions.
#[inline(always)]
pub unsafe fn exp<L: Lane>(v: Variant, x: L) -> L {
    // SAFETY: the caller guarantees L's instructions.
    unsafe {
        let (lo, hi, one) = (L::splat(LO), L::splat(HI), L::splat(1.0));
        let (x, n) = match v {
            Variant::Infer => {
                let x = x.max(lo).min(hi);
                (x, x.mul(L::splat(LOG2E)).round())
            }
            Variant::Train | Variant::TrainFma => {
                let x = hi.min(lo.max(x));
                let m = L::splat(ROUND_MAGIC);
                (x, x.mul_add(L::splat(LOG2E), m).sub(m))
            }
        };
        let r = n.neg_mul_add(L::splat(C1), x);
        let r = n.neg_mul_add(L::splat(C2), r);
        let mut p = L::splat(P[0]);
        for &c in &P[1..] {
            p = p.mul_add(r, L::splat(c));
        }
        let y = match v {
            Variant::Infer => p.mul_add(r.mul(r), r).add(one),
            Variant::Train => p.mul(r).mul_add(r, r).add(one),
            Variant::TrainFma => p.mul(r).mul_add(r, r.add(one)),
        };
        y.scale2(n)
    }
}

/// `1 / (1 + exp(-x))`.
///
/// # Safety
/// The CPU has `L`'s instructions.
#[inline(always)]
pub unsafe fn sigmoid<L: Lane>(v: Variant, x: L) -> L {
    // SAFETY: the caller guarantees L's instructions.
    unsafe {
        let e = exp(v, L::splat(0.0).sub(x));
        L::splat(1.0).add(e).recip()
    }
}

/// `x * sigmoid(x)` as the inference kernels compute it (see [`SWISH_LO`]).
///
/// # Safety
/// The CPU has `L`'s instructions.
#[inline(always)]
pub unsafe fn swish<L: Lane>(x: L) -> L {
    // SAFETY: the caller guarantees L's instructions.
    unsafe { x.max(L::splat(SWISH_LO)).mul(sigmoid(Variant::Infer, x)) }
}

/// `tanh(x)` as the inference kernels compute it: Cephes `tanhf`'s odd
/// polynomial for small |x| (no cancellation near 0), else
/// `1 - 2 / (exp(2|x|) + 1)` with the sign of x.
///
/// # Safety
/// The CPU has `L`'s instructions.
#[inline(always)]
pub unsafe fn tanh<L: Lane>(x: L) -> L {
    // SAFETY: the caller guarantees L's instructions.
    unsafe {
        let one = L::splat(1.0);
        let a = x.abs();
        let z = x.mul(x);
        let mut q = L::splat(Q[0]);
        for &c in &Q[1..] {
            q = q.mul_add(z, L::splat(c));
        }
        let small = q.mul(z).mul_add(x, x);
        let e = exp(Variant::Infer, a.add(a));
        let t = L::splat(2.0).neg_mul_add(e.add(one).recip(), one);
        L::select_lt(a, L::splat(TANH_SMALL), small, t.or_sign(x))
    }
}

/// One float, no FMA: the reference the vector lanes are tested against
/// and the arithmetic of the portable paths.
impl Lane for f32 {
    const LANES: usize = 1;
    #[inline(always)]
    unsafe fn splat(v: f32) -> f32 {
        v
    }
    #[inline(always)]
    unsafe fn load(p: *const f32) -> f32 {
        // SAFETY: the caller guarantees a valid float at p.
        unsafe { *p }
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f32) {
        // SAFETY: the caller guarantees a valid float at p.
        unsafe { *p = self }
    }
    #[inline(always)]
    unsafe fn add(self, b: f32) -> f32 {
        self + b
    }
    #[inline(always)]
    unsafe fn sub(self, b: f32) -> f32 {
        self - b
    }
    #[inline(always)]
    unsafe fn mul(self, b: f32) -> f32 {
        self * b
    }
    #[inline(always)]
    unsafe fn mul_add(self, b: f32, c: f32) -> f32 {
        self * b + c
    }
    #[inline(always)]
    unsafe fn neg_mul_add(self, b: f32, c: f32) -> f32 {
        c - self * b
    }
    #[inline(always)]
    unsafe fn max(self, b: f32) -> f32 {
        if self > b { self } else { b }
    }
    #[inline(always)]
    unsafe fn min(self, b: f32) -> f32 {
        if self < b { self } else { b }
    }
    #[inline(always)]
    unsafe fn abs(self) -> f32 {
        f32::abs(self)
    }
    #[inline(always)]
    unsafe fn or_sign(self, x: f32) -> f32 {
        f32::from_bits(self.to_bits() | (x.to_bits() & 0x8000_0000))
    }
    #[inline(always)]
    unsafe fn round(self) -> f32 {
        self.round_ties_even()
    }
    #[inline(always)]
    unsafe fn recip(self) -> f32 {
        1.0 / self
    }
    #[inline(always)]
    unsafe fn scale2(self, n: f32) -> f32 {
        // 2^n by building the exponent bits.
        self * f32::from_bits(((n as i32 + 127) as u32) << 23)
    }
    #[inline(always)]
    unsafe fn select_lt(a: f32, b: f32, then: f32, otherwise: f32) -> f32 {
        if a < b { then } else { otherwise }
    }
}

/// `N` floats, each with `f32`'s arithmetic: the portable kernel's vector,
/// which the compiler vectorises for the baseline target.
impl<const N: usize> Lane for [f32; N] {
    const LANES: usize = N;
    #[inline(always)]
    unsafe fn splat(v: f32) -> Self {
        [v; N]
    }
    #[inline(always)]
    unsafe fn load(p: *const f32) -> Self {
        // SAFETY: the caller guarantees N valid floats at p.
        unsafe { p.cast::<[f32; N]>().read_unaligned() }
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f32) {
        // SAFETY: the caller guarantees N valid floats at p.
        unsafe { p.cast::<[f32; N]>().write_unaligned(self) }
    }
    #[inline(always)]
    unsafe fn add(self, b: Self) -> Self {
        std::array::from_fn(|i| self[i] + b[i])
    }
    #[inline(always)]
    unsafe fn sub(self, b: Self) -> Self {
        std::array::from_fn(|i| self[i] - b[i])
    }
    #[inline(always)]
    unsafe fn mul(self, b: Self) -> Self {
        std::array::from_fn(|i| self[i] * b[i])
    }
    #[inline(always)]
    unsafe fn mul_add(self, b: Self, c: Self) -> Self {
        std::array::from_fn(|i| self[i] * b[i] + c[i])
    }
    #[inline(always)]
    unsafe fn neg_mul_add(self, b: Self, c: Self) -> Self {
        std::array::from_fn(|i| c[i] - self[i] * b[i])
    }
    #[inline(always)]
    unsafe fn max(self, b: Self) -> Self {
        // SAFETY (here and below): f32's methods need no instructions.
        std::array::from_fn(|i| unsafe { <f32 as Lane>::max(self[i], b[i]) })
    }
    #[inline(always)]
    unsafe fn min(self, b: Self) -> Self {
        std::array::from_fn(|i| unsafe { <f32 as Lane>::min(self[i], b[i]) })
    }
    #[inline(always)]
    unsafe fn abs(self) -> Self {
        self.map(f32::abs)
    }
    #[inline(always)]
    unsafe fn or_sign(self, x: Self) -> Self {
        std::array::from_fn(|i| unsafe { <f32 as Lane>::or_sign(self[i], x[i]) })
    }
    #[inline(always)]
    unsafe fn round(self) -> Self {
        self.map(f32::round_ties_even)
    }
    #[inline(always)]
    unsafe fn recip(self) -> Self {
        self.map(|d| 1.0 / d)
    }
    #[inline(always)]
    unsafe fn scale2(self, n: Self) -> Self {
        std::array::from_fn(|i| unsafe { <f32 as Lane>::scale2(self[i], n[i]) })
    }
    #[inline(always)]
    unsafe fn select_lt(a: Self, b: Self, then: Self, otherwise: Self) -> Self {
        std::array::from_fn(|i| if a[i] < b[i] { then[i] } else { otherwise[i] })
    }
}

/// `N` floats with the x86 lanes' arithmetic in portable code:
/// `mul_add` and `neg_mul_add` fused (one rounding, [`f32::mul_add`]),
/// everything else as `[f32; N]`. Each operation of `__m256` and `__m512`
/// is an exactly rounded (or exact) IEEE operation that this lane
/// computes the same way, so the SIMD kernels' bits are this lane's on
/// every CPU: the reference the tests hold them to, bit for bit, and whose
/// bits they pin on any machine. Slow where the target has no FMA
/// (`f32::mul_add` is then libm's `fmaf`): for tests only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fused<const N: usize>(pub [f32; N]);

impl<const N: usize> Lane for Fused<N> {
    const LANES: usize = N;
    // SAFETY (every method): [f32; N] and f32 need no instructions, and
    // `load` and `store` pass the caller's pointer guarantee on.
    #[inline(always)]
    unsafe fn splat(v: f32) -> Self {
        Fused([v; N])
    }
    #[inline(always)]
    unsafe fn load(p: *const f32) -> Self {
        Fused(unsafe { <[f32; N] as Lane>::load(p) })
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f32) {
        unsafe { self.0.store(p) }
    }
    #[inline(always)]
    unsafe fn add(self, b: Self) -> Self {
        Fused(unsafe { self.0.add(b.0) })
    }
    #[inline(always)]
    unsafe fn sub(self, b: Self) -> Self {
        Fused(unsafe { self.0.sub(b.0) })
    }
    #[inline(always)]
    unsafe fn mul(self, b: Self) -> Self {
        Fused(unsafe { Lane::mul(self.0, b.0) })
    }
    #[inline(always)]
    unsafe fn mul_add(self, b: Self, c: Self) -> Self {
        Fused(std::array::from_fn(|i| self.0[i].mul_add(b.0[i], c.0[i])))
    }
    /// `-(a b) + c` rounded once, as `vfnmadd`: `(-a) b` is exact.
    #[inline(always)]
    unsafe fn neg_mul_add(self, b: Self, c: Self) -> Self {
        Fused(std::array::from_fn(|i| {
            (-self.0[i]).mul_add(b.0[i], c.0[i])
        }))
    }
    #[inline(always)]
    unsafe fn max(self, b: Self) -> Self {
        Fused(unsafe { Lane::max(self.0, b.0) })
    }
    #[inline(always)]
    unsafe fn min(self, b: Self) -> Self {
        Fused(unsafe { Lane::min(self.0, b.0) })
    }
    #[inline(always)]
    unsafe fn abs(self) -> Self {
        Fused(unsafe { Lane::abs(self.0) })
    }
    #[inline(always)]
    unsafe fn or_sign(self, x: Self) -> Self {
        Fused(unsafe { self.0.or_sign(x.0) })
    }
    #[inline(always)]
    unsafe fn round(self) -> Self {
        Fused(unsafe { Lane::round(self.0) })
    }
    #[inline(always)]
    unsafe fn recip(self) -> Self {
        Fused(unsafe { self.0.recip() })
    }
    /// Multiplies by the bits of `2^n`, as `__m256` does; `__m512`'s
    /// `scalef` gives the same product (exact for every result of `exp`).
    #[inline(always)]
    unsafe fn scale2(self, n: Self) -> Self {
        Fused(unsafe { self.0.scale2(n.0) })
    }
    #[inline(always)]
    unsafe fn select_lt(a: Self, b: Self, then: Self, otherwise: Self) -> Self {
        Fused(unsafe { <[f32; N] as Lane>::select_lt(a.0, b.0, then.0, otherwise.0) })
    }
}

#[cfg(test)]
mod tests;
