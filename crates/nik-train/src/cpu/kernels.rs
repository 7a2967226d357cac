//! The engine's kernels: matrix products (a hand-written AVX-512
//! microkernel, the `gemm` crate elsewhere), activations with their
//! derivatives, losses with theirs, and the small element-wise loops, each
//! compiled for AVX-512, AVX2 and the baseline and chosen at run time.
//!
//! The choice is nik-infer's [`Kernel::detect`]: the best this CPU runs,
//! or the one the `NIK_KERNEL` environment variable names (refused there,
//! with the variable and value, when this CPU lacks it), so one variable
//! picks every vector path of nik-infer and of this engine.
//!
//! Element-wise code is plain Rust (`a * b + c` is never contracted into an
//! FMA), so every instruction-set variant gives the same bits; the AVX-512
//! activations fuse their multiply-adds (a few ulp from the portable
//! ones) and the matrix products depend on the [`MatKernel`], both chosen
//! by the kernel. No kernel uses an estimate instruction (`rcp14ps`), so
//! for one kernel the bits do not depend on the CPU's vendor; the `gemm`
//! crate's own dispatch is its own (see [`MatKernel::Gemm`]).

use nik_infer::simd::{self, Variant};
use nik_infer::{Activation, Kernel};

use crate::config::LossKind;

/// The kernel of this process ([`Kernel::detect`], read once).
///
/// # Panics
/// If `NIK_KERNEL` is invalid or names a kernel this CPU lacks.
#[inline]
pub(crate) fn kernel() -> Kernel {
    Kernel::detect()
}

/// Compiles `$imp` (an `#[inline(always)]` function) for AVX-512F, AVX2 and
/// the baseline and defines `$name` to run the one of [`kernel`] (all
/// three give the same bits: plain Rust, no FMA contraction).
macro_rules! multiversion {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? => $imp:ident) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f")]
                fn wide($($arg: $ty),*) $(-> $ret)? {
                    $imp($($arg),*)
                }
                #[target_feature(enable = "avx2")]
                fn mid($($arg: $ty),*) $(-> $ret)? {
                    $imp($($arg),*)
                }
                match $crate::cpu::kernels::kernel() {
                    // SAFETY: `Kernel::detect` returns only a kernel this
                    // CPU has: AVX-512F for Avx512.
                    nik_infer::Kernel::Avx512 => return unsafe { wide($($arg),*) },
                    // SAFETY: as above: AVX2 and FMA for Avx2.
                    nik_infer::Kernel::Avx2 => return unsafe { mid($($arg),*) },
                    nik_infer::Kernel::Scalar => {}
                }
            }
            $imp($($arg),*)
        }
    };
}
pub(crate) use multiversion;

// ------------------------------------------------------------ matmul

/// Which implementation computes the matrix products.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MatKernel {
    /// nik's own AVX-512 register-tiled microkernel (x86-64 with AVX-512F):
    /// no packing, no allocation, no dispatch overhead. Fixed blocking
    /// (nothing read from the CPU but AVX-512F), so the same bits on every
    /// CPU that has it.
    Avx512,
    /// The `gemm` crate (the one burn's flex backend uses), single-threaded:
    /// portable, with its own run-time dispatch, which `NIK_KERNEL` does not
    /// reach: its AVX-512 microkernel where the CPU has AVX-512F (its
    /// `x86-v4` feature), its FMA one where it has FMA, else scalar code. Its
    /// depth blocking reads the cache sizes, but blocks are at least 512
    /// deep, so a product of depth up to 512 (a batch part of up to 512
    /// rows: the weight gradients) is one block on every CPU. It allocates
    /// its packing buffers on every call.
    Gemm,
}

impl MatKernel {
    /// The kernel of this process: [`MatKernel::Avx512`] where
    /// [`Kernel::detect`] (the best of this CPU, or `NIK_KERNEL`'s choice)
    /// is AVX-512, else [`MatKernel::Gemm`].
    ///
    /// # Panics
    /// If `NIK_KERNEL` is invalid or names a kernel this CPU lacks.
    pub fn detect() -> MatKernel {
        if kernel() == Kernel::Avx512 {
            MatKernel::Avx512
        } else {
            MatKernel::Gemm
        }
    }

    pub fn is_available(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            MatKernel::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            MatKernel::Avx512 => false,
            MatKernel::Gemm => true,
        }
    }
}

/// A read-only strided matrix: element `(r, c)` is `data[r * rs + c * cs]`.
#[derive(Clone, Copy)]
pub(crate) struct Mat<'a> {
    pub data: &'a [f32],
    pub rs: usize,
    pub cs: usize,
}

/// Elements a `rows × cols` matrix with strides `rs`, `cs` spans.
fn span(rows: usize, cols: usize, rs: usize, cs: usize) -> usize {
    if rows == 0 || cols == 0 {
        0
    } else {
        (rows - 1) * rs + (cols - 1) * cs + 1
    }
}

/// `dst = a · b`, or `dst = (a · b) * mul` element-wise with `mul` laid
/// out as `dst`, where `dst` is `m × n` (row stride `dst_rs`, unit column
/// stride), `a` `m × k`, `b` `k × n`. The AVX-512 kernel needs `b.cs == 1`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn matmul(
    kernel: MatKernel,
    m: usize,
    n: usize,
    k: usize,
    dst: &mut [f32],
    dst_rs: usize,
    a: Mat,
    b: Mat,
    mul: Option<&[f32]>,
) {
    assert!(dst.len() >= span(m, n, dst_rs, 1), "matmul: dst too short");
    if let Some(x) = mul {
        assert!(x.len() >= span(m, n, dst_rs, 1), "matmul: mul too short");
    }
    assert!(
        a.data.len() >= span(m, k, a.rs, a.cs),
        "matmul: lhs too short"
    );
    assert!(
        b.data.len() >= span(k, n, b.rs, b.cs),
        "matmul: rhs too short"
    );
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        for r in 0..m {
            dst[r * dst_rs..r * dst_rs + n].fill(0.0);
        }
        return;
    }
    match kernel {
        MatKernel::Avx512 => {
            assert!(kernel.is_available(), "matmul: the CPU lacks AVX-512F");
            assert_eq!(
                b.cs, 1,
                "matmul: the AVX-512 kernel needs rows of b contiguous"
            );
            #[cfg(target_arch = "x86_64")]
            // SAFETY: AVX-512F is available (asserted), and the spans asserted
            // above keep every access of the kernel inside the slices.
            unsafe {
                super::avx512::matmul(
                    m,
                    n,
                    k,
                    dst.as_mut_ptr(),
                    dst_rs,
                    a.data.as_ptr(),
                    a.rs,
                    a.cs,
                    b.data.as_ptr(),
                    b.rs,
                    mul.map_or(std::ptr::null(), |x| x.as_ptr()),
                )
            }
        }
        MatKernel::Gemm => {
            // SAFETY: the spans asserted above keep every access inside the slices.
            unsafe {
                gemm::gemm(
                    m,
                    n,
                    k,
                    dst.as_mut_ptr(),
                    1,
                    dst_rs as isize,
                    false,
                    a.data.as_ptr(),
                    a.cs as isize,
                    a.rs as isize,
                    b.data.as_ptr(),
                    b.cs as isize,
                    b.rs as isize,
                    0.0,
                    1.0,
                    false,
                    false,
                    false,
                    gemm::Parallelism::None,
                )
            };
            if let Some(x) = mul {
                for r in 0..m {
                    let row = r * dst_rs..r * dst_rs + n;
                    mul_assign(&mut dst[row.clone()], &x[row]);
                }
            }
        }
    }
}

// ------------------------------------------------------- element-wise

/// Branch-free `exp` for `f32`: nik-infer's one Cephes `expf`
/// (`x = n ln2 + r`, `exp(x) = 2^n p(r)`), rounded as nik-train always has
/// (`Variant::Train`). Inputs are clamped to [-87, 88] so the result stays
/// a normal float; NaN stays NaN.
#[inline(always)]
pub(crate) fn exp_f32(x: f32) -> f32 {
    // SAFETY: f32 needs no CPU features.
    unsafe { simd::exp(Variant::Train, x) }
}

#[inline(always)]
pub(crate) fn sigmoid_f32(x: f32) -> f32 {
    // SAFETY: f32 needs no CPU features.
    unsafe { simd::sigmoid(Variant::Train, x) }
}

/// `z = f(z + bias)` and `d = f'(z + bias)` row by row (`bias.len()` wide),
/// with [`sigmoid_f32`]'s polynomial `exp` (swish `x s`, sigmoid `s`, tanh
/// `2 sigmoid(2x) - 1`).
#[inline(always)]
fn activate_impl(act: Activation, z: &mut [f32], bias: &[f32], d: &mut [f32]) {
    #[inline(always)]
    fn rows(z: &mut [f32], bias: &[f32], d: &mut [f32], f: impl Fn(f32) -> (f32, f32)) {
        let w = bias.len();
        for (zr, dr) in z.chunks_exact_mut(w).zip(d.chunks_exact_mut(w)) {
            for ((z, d), &b) in zr.iter_mut().zip(dr.iter_mut()).zip(bias) {
                (*z, *d) = f(*z + b);
            }
        }
    }
    match act {
        Activation::Relu => rows(z, bias, d, |x| if x > 0.0 { (x, 1.0) } else { (0.0, 0.0) }),
        Activation::Swish => rows(z, bias, d, |x| {
            let s = sigmoid_f32(x);
            (x * s, s * (1.0 + x * (1.0 - s)))
        }),
        Activation::Sigmoid => rows(z, bias, d, |x| {
            let s = sigmoid_f32(x);
            (s, s * (1.0 - s))
        }),
        Activation::Tanh => rows(z, bias, d, |x| {
            let t = 2.0 * sigmoid_f32(2.0 * x) - 1.0;
            (t, 1.0 - t * t)
        }),
    }
}

multiversion!(
    fn activate_portable(act: Activation, z: &mut [f32], bias: &[f32], d: &mut [f32]) => activate_impl
);

/// Hidden-layer bias, activation and derivative in place: `z = f(z + b)`,
/// `d = f'(z + b)` row by row (`bias.len()` wide), on [`kernel`]'s path.
pub(crate) fn activate(act: Activation, z: &mut [f32], bias: &[f32], d: &mut [f32]) {
    activate_on(kernel(), act, z, bias, d)
}

/// [`activate`] on `kernel`'s path: with AVX-512 16 lanes whose `exp`
/// fuses its multiply-adds (a few ulp from the portable code), elsewhere
/// the portable formulas (the same bits on AVX2 and the baseline).
///
/// # Panics
/// If this CPU lacks `kernel`.
pub(crate) fn activate_on(
    kernel: Kernel,
    act: Activation,
    z: &mut [f32],
    bias: &[f32],
    d: &mut [f32],
) {
    assert!(kernel.is_available(), "activate: the CPU lacks {kernel}");
    #[cfg(target_arch = "x86_64")]
    if kernel == Kernel::Avx512 {
        // SAFETY: the CPU supports AVX-512F (asserted just above).
        return unsafe { super::avx512::activate(act, z, bias, d) };
    }
    activate_portable(act, z, bias, d)
}

#[inline(always)]
fn add_bias_impl(z: &mut [f32], bias: &[f32]) {
    for zr in z.chunks_exact_mut(bias.len()) {
        for (z, &b) in zr.iter_mut().zip(bias) {
            *z += b;
        }
    }
}

multiversion!(
    /// Adds `bias` to every row of `z`.
    pub(crate) fn add_bias(z: &mut [f32], bias: &[f32]) => add_bias_impl
);

#[inline(always)]
fn mul_assign_impl(x: &mut [f32], y: &[f32]) {
    for (x, &y) in x.iter_mut().zip(y) {
        *x *= y;
    }
}

multiversion!(
    /// `x *= y` element-wise.
    pub(crate) fn mul_assign(x: &mut [f32], y: &[f32]) => mul_assign_impl
);

#[inline(always)]
fn add_assign_impl(x: &mut [f32], y: &[f32]) {
    for (x, &y) in x.iter_mut().zip(y) {
        *x += y;
    }
}

multiversion!(
    /// `x += y` element-wise.
    pub(crate) fn add_assign(x: &mut [f32], y: &[f32]) => add_assign_impl
);

#[inline(always)]
fn column_sums_impl(x: &[f32], out: &mut [f32]) {
    out.fill(0.0);
    for row in x.chunks_exact(out.len()) {
        for (o, &v) in out.iter_mut().zip(row) {
            *o += v;
        }
    }
}

multiversion!(
    /// `out[j] = sum_r x[r][j]` over the rows of `x` (`out.len()` wide), in row order.
    pub(crate) fn column_sums(x: &[f32], out: &mut [f32]) => column_sums_impl
);

/// `dst[c * rows + r] = src[r * cols + c]`: a `rows × cols` row-major matrix transposed.
pub(crate) fn transpose(src: &[f32], rows: usize, cols: usize, dst: &mut [f32]) {
    transpose_on(kernel(), src, rows, cols, dst)
}

/// [`transpose`] on `kernel`'s path (exact on every path).
///
/// # Panics
/// If this CPU lacks `kernel`.
pub(crate) fn transpose_on(kernel: Kernel, src: &[f32], rows: usize, cols: usize, dst: &mut [f32]) {
    assert!(kernel.is_available(), "transpose: the CPU lacks {kernel}");
    #[cfg(target_arch = "x86_64")]
    if kernel == Kernel::Avx512 {
        // SAFETY: the CPU supports AVX-512F (asserted just above).
        return unsafe { super::avx512::transpose(src, rows, cols, dst) };
    }
    transpose_portable(src, rows, cols, dst)
}

fn transpose_portable(src: &[f32], rows: usize, cols: usize, dst: &mut [f32]) {
    assert!(src.len() >= rows * cols && dst.len() >= rows * cols);
    // Blocks of 8 × 8 keep both sides in a few cache lines.
    const B: usize = 8;
    for r0 in (0..rows).step_by(B) {
        for c0 in (0..cols).step_by(B) {
            for r in r0..(r0 + B).min(rows) {
                for c in c0..(c0 + B).min(cols) {
                    dst[c * rows + r] = src[r * cols + c];
                }
            }
        }
    }
}

/// `+1`, `-1` or `0` (burn's `sign`, unlike `f32::signum`, maps 0 to 0).
#[inline(always)]
fn sign(e: f32) -> f32 {
    if e > 0.0 {
        1.0
    } else if e < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The per-element loss of `e = pred - target` (crate::loss's formulas in f32)
/// and its derivative.
#[inline(always)]
fn loss_and_derivative(kind: LossKind, e: f32) -> (f32, f32) {
    match kind {
        LossKind::Mse => (e * e, 2.0 * e),
        LossKind::Mae => (e.abs(), sign(e)),
        LossKind::Huber => {
            let a = e.abs();
            let q = a.min(1.0);
            (q * q * 0.5 + (a - q), e.clamp(-1.0, 1.0))
        }
        LossKind::LogCosh => {
            // |e| + log1p(exp(-2|e|)) - ln 2; d/de = tanh e = sign(e) (1 - t) / (1 + t).
            let a = e.abs();
            let t = exp_f32(-2.0 * a);
            (
                a + t.ln_1p() - std::f32::consts::LN_2,
                sign(e) * ((1.0 - t) / (1.0 + t)),
            )
        }
    }
}

/// Loss sum of `pred - target` (in f64) and `d = loss'(pred - target) * scale`.
pub(crate) fn loss_gradient(
    kind: LossKind,
    pred: &[f32],
    target: &[f32],
    scale: f32,
    d: &mut [f32],
) -> f64 {
    assert!(pred.len() == target.len() && pred.len() == d.len());
    let mut sum = 0.0f64;
    for ((d, &p), &t) in d.iter_mut().zip(pred).zip(target) {
        let (l, g) = loss_and_derivative(kind, p - t);
        sum += l as f64;
        *d = g * scale;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_exp_is_accurate_over_the_whole_range() {
        let mut worst = 0.0f64;
        let mut x = -87.0f64;
        while x <= 88.0 {
            let got = exp_f32(x as f32) as f64;
            let want = (x as f32 as f64).exp();
            worst = worst.max(((got - want) / want).abs());
            x += 0.013;
        }
        assert!(worst < 3e-7, "worst relative error {worst}");
        // Saturation instead of overflow, NaN propagation.
        assert!(exp_f32(1000.0).is_finite() && exp_f32(-1000.0) > 0.0);
        assert!(exp_f32(f32::NAN).is_nan());
    }
}
