//! AVX2 + FMA kernel: 8 lanes, 16 vector registers.
//!
//! Every function here is compiled with `avx2,fma` enabled and must only be
//! reached after `is_x86_feature_detected!` found both (see `Kernel`).

use std::arch::x86_64::*;

use super::expf;
use super::{Act, Packed};

/// Floats per vector.
pub(crate) const LANES: usize = 8;
/// Rows per batch tile: 4 rows x 2 panels = 8 accumulators, plus 2
/// weight vectors and a broadcast, fit the 16 registers.
pub(crate) const TILE_ROWS: usize = 4;

/// Runs all layers for `R` rows. Row `r` of the input starts at
/// `x + r * xs`; layer outputs go to `a` and `b` in turn (each
/// `R * stride` floats, 64-byte aligned). Returns the buffer holding the
/// last layer's output (row `r` at `r * stride`).
///
/// # Safety
/// The CPU has AVX2 and FMA; `x` holds `R` rows of `layers[0].inputs` floats at
/// stride `xs`; `a` and `b` are aligned and hold `R * stride` floats with
/// `stride >= panels * LANES` of every layer, a multiple of `LANES`.
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn forward<const R: usize>(
    layers: &[Packed],
    x: *const f32,
    xs: usize,
    a: *mut f32,
    b: *mut f32,
    stride: usize,
) -> *const f32 {
    let (mut src, mut src_stride) = (x, xs);
    let (mut dst, mut spare) = (a, b);
    for layer in layers {
        // SAFETY: the caller's guarantees cover every layer.
        unsafe { run_layer::<R>(layer, src, src_stride, dst, stride) };
        src = dst;
        src_stride = stride;
        std::mem::swap(&mut dst, &mut spare);
    }
    src
}

#[target_feature(enable = "avx2,fma")]
unsafe fn run_layer<const R: usize>(l: &Packed, x: *const f32, xs: usize, y: *mut f32, ys: usize) {
    let mut p0 = 0;
    // SAFETY (all calls): p0 + B <= panels, the rest is the caller's.
    while p0 < l.panels {
        let left = l.panels - p0;
        if R == 1 && left >= 8 {
            unsafe { group::<R, 8>(l, p0, x, xs, y, ys) };
            p0 += 8;
        } else if R == 1 && left >= 4 {
            unsafe { group::<R, 4>(l, p0, x, xs, y, ys) };
            p0 += 4;
        } else if left >= 2 {
            unsafe { group::<R, 2>(l, p0, x, xs, y, ys) };
            p0 += 2;
        } else {
            unsafe { group::<R, 1>(l, p0, x, xs, y, ys) };
            p0 += 1;
        }
    }
    for r in 0..R {
        // SAFETY: row r of y holds panels * LANES floats.
        unsafe { activate(l.act, y.add(r * ys), l.panels) };
    }
}

/// `B` panels (`8 B` outputs) of `R` rows, all accumulators in registers.
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn group<const R: usize, const B: usize>(
    l: &Packed,
    p0: usize,
    x: *const f32,
    xs: usize,
    y: *mut f32,
    ys: usize,
) {
    let np = l.panels;
    let w = l.weight.as_ptr();
    let bias = l.bias.as_ptr();
    let mut acc = [[_mm256_setzero_ps(); B]; R];
    for b in 0..B {
        // SAFETY: the bias holds panels * LANES floats, aligned.
        let v = unsafe { _mm256_load_ps(bias.add((p0 + b) * LANES)) };
        for row in acc.iter_mut() {
            row[b] = v;
        }
    }
    for i in 0..l.inputs {
        // SAFETY: weight row i holds panels * LANES aligned floats.
        let wrow = unsafe { w.add((i * np + p0) * LANES) };
        let mut wv = [_mm256_setzero_ps(); B];
        for (b, v) in wv.iter_mut().enumerate() {
            *v = unsafe { _mm256_load_ps(wrow.add(b * LANES)) };
        }
        for (r, row) in acc.iter_mut().enumerate() {
            // SAFETY: input row r holds `inputs` floats.
            let xv = _mm256_set1_ps(unsafe { *x.add(r * xs + i) });
            for b in 0..B {
                row[b] = _mm256_fmadd_ps(wv[b], xv, row[b]);
            }
        }
    }
    for (r, row) in acc.iter().enumerate() {
        for (b, &v) in row.iter().enumerate() {
            // SAFETY: output row r holds panels * LANES aligned floats.
            unsafe { _mm256_store_ps(y.add(r * ys + (p0 + b) * LANES), v) };
        }
    }
}

/// Applies `act` in place to `n` vectors at `y` (aligned).
#[target_feature(enable = "avx2,fma")]
unsafe fn activate(act: Act, y: *mut f32, n: usize) {
    macro_rules! each {
        ($f:expr) => {
            for k in 0..n {
                // SAFETY: the caller guarantees n aligned vectors at y.
                unsafe {
                    let p = y.add(k * LANES);
                    _mm256_store_ps(p, $f(_mm256_load_ps(p)));
                }
            }
        };
    }
    match act {
        Act::Identity => {}
        Act::Relu => each!(|v| _mm256_max_ps(v, _mm256_setzero_ps())),
        Act::Sigmoid => each!(sigmoid),
        Act::Swish => each!(swish),
        Act::Tanh => each!(tanh),
    }
}

/// `exp(x)`, the algorithm of `expf::exp` lane-wise.
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(crate) fn exp(x: __m256) -> __m256 {
    let x = _mm256_min_ps(
        _mm256_max_ps(x, _mm256_set1_ps(expf::LO)),
        _mm256_set1_ps(expf::HI),
    );
    let n = _mm256_round_ps::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(_mm256_mul_ps(
        x,
        _mm256_set1_ps(expf::LOG2E),
    ));
    let r = _mm256_fnmadd_ps(n, _mm256_set1_ps(expf::C1), x);
    let r = _mm256_fnmadd_ps(n, _mm256_set1_ps(expf::C2), r);
    let mut p = _mm256_set1_ps(expf::P[0]);
    for &c in &expf::P[1..] {
        p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(c));
    }
    let y = _mm256_add_ps(
        _mm256_fmadd_ps(p, _mm256_mul_ps(r, r), r),
        _mm256_set1_ps(1.0),
    );
    // y * 2^n, building the exponent bits of 2^n (n in [-126, 127]).
    let bits = _mm256_slli_epi32::<23>(_mm256_add_epi32(
        _mm256_cvtps_epi32(n),
        _mm256_set1_epi32(127),
    ));
    _mm256_mul_ps(y, _mm256_castsi256_ps(bits))
}

/// `1 / d`: the 12-bit estimate and one Newton step (about 2^-23 relative).
#[target_feature(enable = "avx2,fma")]
#[inline]
fn recip(d: __m256) -> __m256 {
    let r = _mm256_rcp_ps(d);
    let e = _mm256_fnmadd_ps(d, r, _mm256_set1_ps(1.0));
    _mm256_fmadd_ps(r, e, r)
}

#[target_feature(enable = "avx2,fma")]
#[inline]
pub(crate) fn sigmoid(x: __m256) -> __m256 {
    let one = _mm256_set1_ps(1.0);
    let e = exp(_mm256_sub_ps(_mm256_setzero_ps(), x));
    recip(_mm256_add_ps(one, e))
}

/// See `expf::SWISH_LO`.
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(crate) fn swish(x: __m256) -> __m256 {
    _mm256_mul_ps(_mm256_max_ps(x, _mm256_set1_ps(expf::SWISH_LO)), sigmoid(x))
}

#[target_feature(enable = "avx2,fma")]
#[inline]
pub(crate) fn tanh(x: __m256) -> __m256 {
    let one = _mm256_set1_ps(1.0);
    let sign_bit = _mm256_set1_ps(-0.0);
    let a = _mm256_andnot_ps(sign_bit, x);
    // Small |x|: odd polynomial (no cancellation near 0).
    let z = _mm256_mul_ps(x, x);
    let mut q = _mm256_set1_ps(expf::Q[0]);
    for &c in &expf::Q[1..] {
        q = _mm256_fmadd_ps(q, z, _mm256_set1_ps(c));
    }
    let small = _mm256_fmadd_ps(_mm256_mul_ps(q, z), x, x);
    // Large |x|: 1 - 2 / (exp(2|x|) + 1), with the sign of x.
    let e = exp(_mm256_add_ps(a, a));
    let t = _mm256_fnmadd_ps(_mm256_set1_ps(2.0), recip(_mm256_add_ps(e, one)), one);
    let large = _mm256_or_ps(t, _mm256_and_ps(x, sign_bit));
    let is_small = _mm256_cmp_ps::<_CMP_LT_OQ>(a, _mm256_set1_ps(expf::TANH_SMALL));
    _mm256_blendv_ps(large, small, is_small)
}
