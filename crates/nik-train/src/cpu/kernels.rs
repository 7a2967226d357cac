//! The engine's kernels: matrix products (a hand-written AVX-512
//! microkernel, the `gemm` crate elsewhere), activations with their
//! derivatives, losses with theirs, and the small element-wise loops, each
//! compiled for AVX-512, AVX2 and the baseline and chosen at run time.
//!
//! Element-wise code is plain Rust (`a * b + c` is never contracted into an
//! FMA), so every instruction-set variant gives the same bits; the matrix
//! products depend on the kernel (see [`MatKernel`]), which depends on the
//! CPU only.

use nik_infer::Activation;

use crate::config::LossKind;
use crate::fused::{exp_f32, sigmoid_f32};

/// Compiles `$imp` (an `#[inline(always)]` function) for AVX-512F, AVX2 and
/// the baseline and defines `$name` to run the widest the CPU supports.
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
                if std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU supports AVX-512F (checked just above).
                    return unsafe { wide($($arg),*) };
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU supports AVX2 (checked just above).
                    return unsafe { mid($($arg),*) };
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
    /// no packing, no allocation, no dispatch overhead.
    Avx512,
    /// The `gemm` crate (the one burn's flex backend uses), single-threaded:
    /// portable, with its own run-time dispatch. It allocates its packing
    /// buffers on every call.
    Gemm,
}

impl MatKernel {
    /// The fastest kernel this CPU runs.
    pub fn detect() -> MatKernel {
        if MatKernel::Avx512.is_available() {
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

/// `z = f(z + bias)` and `d = f'(z + bias)` row by row (`bias.len()` wide),
/// with [`crate::fused`]'s formulas and polynomial `exp`.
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
/// `d = f'(z + b)` row by row (`bias.len()` wide). With AVX-512 the
/// sigmoid's division is a reciprocal estimate refined by a Newton step
/// (a few ulp from the portable code's exact division).
pub(crate) fn activate(act: Activation, z: &mut [f32], bias: &[f32], d: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU supports AVX-512F (checked just above).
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
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU supports AVX-512F (checked just above).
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

    fn random(n: usize, seed: u64) -> Vec<f32> {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
            })
            .collect()
    }

    #[test]
    fn matmul_kernels_match_f64_for_every_tile_shape_and_stride() {
        // Shapes covering every tile height and masked width, with a
        // transposed lhs (the weight-gradient product) and a padded dst.
        for &(m, n, k) in &[
            (1, 1, 1),
            (13, 3, 7),
            (25, 6, 225),
            (9, 17, 5),
            (30, 64, 128),
            (17, 128, 6),
            (225, 128, 128),
            (5, 80, 3),
            (64, 49, 33),
        ] {
            for transposed in [false, true] {
                let a = random(m * k, 1 + m as u64);
                let b = random(k * n, 2 + n as u64);
                let (a_rs, a_cs) = if transposed { (1, m) } else { (k, 1) };
                let dst_rs = n + 3;
                let mut want = vec![0.0f64; m * n];
                for r in 0..m {
                    for c in 0..n {
                        want[r * n + c] = (0..k)
                            .map(|i| a[r * a_rs + i * a_cs] as f64 * b[i * n + c] as f64)
                            .sum();
                    }
                }
                for kernel in [MatKernel::Avx512, MatKernel::Gemm] {
                    if !kernel.is_available() {
                        continue;
                    }
                    let mut dst = vec![f32::NAN; m * dst_rs];
                    matmul(
                        kernel,
                        m,
                        n,
                        k,
                        &mut dst,
                        dst_rs,
                        Mat {
                            data: &a,
                            rs: a_rs,
                            cs: a_cs,
                        },
                        Mat {
                            data: &b,
                            rs: n,
                            cs: 1,
                        },
                        None,
                    );
                    for r in 0..m {
                        for c in 0..dst_rs {
                            let got = dst[r * dst_rs + c];
                            if c < n {
                                let w = want[r * n + c];
                                assert!(
                                    (got as f64 - w).abs()
                                        <= 1e-5 * (1.0 + w.abs()) * (k as f64).sqrt(),
                                    "{kernel:?} {m}x{n}x{k} t={transposed} ({r},{c}): {got} vs {w}"
                                );
                            } else {
                                assert!(got.is_nan(), "{kernel:?} wrote outside dst's columns");
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn activations_agree_across_instruction_sets_and_with_f64() {
        // The AVX-512 kernel (reciprocal estimate + Newton step) against the
        // portable one (exact division) and the f64 formulas, bias included.
        let w = 37;
        let z0: Vec<f32> = random(w * 9, 3).iter().map(|v| 12.0 * v).collect();
        let bias = random(w, 4);
        for act in Activation::ALL {
            let (mut z, mut d) = (z0.clone(), vec![0.0; z0.len()]);
            activate(act, &mut z, &bias, &mut d);
            let (mut zp, mut dp) = (z0.clone(), vec![0.0; z0.len()]);
            activate_portable(act, &mut zp, &bias, &mut dp);
            for i in 0..z0.len() {
                let x = z0[i] as f64 + bias[i % w] as f64;
                let s = 1.0 / (1.0 + (-x).exp());
                let (fy, fd) = match act {
                    Activation::Relu => (x.max(0.0), if x > 0.0 { 1.0 } else { 0.0 }),
                    Activation::Swish => (x * s, s * (1.0 + x * (1.0 - s))),
                    Activation::Sigmoid => (s, s * (1.0 - s)),
                    Activation::Tanh => (x.tanh(), 1.0 - x.tanh().powi(2)),
                };
                for (got, want, what) in [
                    (z[i], fy, "value"),
                    (d[i], fd, "derivative"),
                    (zp[i], fy, "portable value"),
                    (dp[i], fd, "portable derivative"),
                ] {
                    assert!(
                        (got as f64 - want).abs() <= 2e-6 * (1.0 + want.abs()),
                        "{act} {what} at {x}: {got} vs {want}"
                    );
                }
                assert!(
                    (z[i] - zp[i]).abs() <= 4.0 * f32::EPSILON * (1.0 + zp[i].abs()),
                    "{act} at {x}"
                );
            }
        }
    }

    #[test]
    fn transposes_are_transposes() {
        for (rows, cols) in [
            (6, 13),
            (128, 6),
            (128, 128),
            (64, 128),
            (3, 64),
            (37, 50),
            (16, 16),
        ] {
            let src: Vec<f32> = (0..rows * cols).map(|v| v as f32).collect();
            for portable in [false, true] {
                let mut dst = vec![f32::NAN; rows * cols];
                if portable {
                    transpose_portable(&src, rows, cols, &mut dst);
                } else {
                    transpose(&src, rows, cols, &mut dst);
                }
                for r in 0..rows {
                    for c in 0..cols {
                        assert_eq!(
                            dst[c * rows + r],
                            src[r * cols + c],
                            "{rows}x{cols} ({r}, {c})"
                        );
                    }
                }
            }
        }
    }
}
