//! AVX-512F kernel: 16 lanes, 32 vector registers.
//!
//! Every function here is compiled with `avx512f` enabled and must only be
//! reached after `is_x86_feature_detected!("avx512f")` (see `Kernel`).

use std::arch::x86_64::*;

use super::expf;
use super::{Act, Packed};

/// Floats per vector.
pub(crate) const LANES: usize = 16;
/// Rows per batch tile: 6 rows x 4 panels = 24 accumulators, plus 4
/// weight vectors and a broadcast, fit the 32 registers; each weight load
/// then feeds 6 FMAs.
pub(crate) const TILE_ROWS: usize = 6;

/// Runs all layers for `R` rows. Row `r` of the input starts at
/// `x + r * xs`; layer outputs go to `a` and `b` in turn (each
/// `R * stride` floats, 64-byte aligned). Returns the buffer holding the
/// last layer's output (row `r` at `r * stride`).
///
/// # Safety
/// The CPU has AVX-512F; `x` holds `R` rows of `layers[0].inputs` floats at
/// stride `xs`; `a` and `b` are aligned and hold `R * stride` floats with
/// `stride >= panels * LANES` of every layer, a multiple of `LANES`.
#[target_feature(enable = "avx512f")]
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

#[target_feature(enable = "avx512f")]
unsafe fn run_layer<const R: usize>(l: &Packed, x: *const f32, xs: usize, y: *mut f32, ys: usize) {
    let mut p0 = 0;
    // SAFETY (all calls): p0 + B <= panels, the rest is the caller's.
    while p0 < l.panels {
        let left = l.panels - p0;
        if R == 1 && left >= 8 {
            unsafe { group::<R, 8>(l, p0, x, xs, y, ys) };
            p0 += 8;
        } else if left >= 4 {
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
}

/// `B` panels (`16 B` outputs) of `R` rows, all accumulators in registers.
#[target_feature(enable = "avx512f")]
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
    let mut acc = [[_mm512_setzero_ps(); B]; R];
    for b in 0..B {
        // SAFETY: the bias holds panels * LANES floats, aligned.
        let v = unsafe { _mm512_load_ps(bias.add((p0 + b) * LANES)) };
        for row in acc.iter_mut() {
            row[b] = v;
        }
    }
    for i in 0..l.inputs {
        // SAFETY: weight row i holds panels * LANES aligned floats.
        let wrow = unsafe { w.add((i * np + p0) * LANES) };
        let mut wv = [_mm512_setzero_ps(); B];
        for (b, v) in wv.iter_mut().enumerate() {
            *v = unsafe { _mm512_load_ps(wrow.add(b * LANES)) };
        }
        for (r, row) in acc.iter_mut().enumerate() {
            // SAFETY: input row r holds `inputs` floats.
            let xv = _mm512_set1_ps(unsafe { *x.add(r * xs + i) });
            for b in 0..B {
                row[b] = _mm512_fmadd_ps(wv[b], xv, row[b]);
            }
        }
    }
    // The activation on the accumulators, before they leave the registers
    // (no second pass over the layer's outputs).
    for (r, row) in acc.iter().enumerate() {
        for (b, &v) in row.iter().enumerate() {
            let v = match l.act {
                Act::Identity => v,
                Act::Relu => _mm512_max_ps(v, _mm512_setzero_ps()),
                Act::Sigmoid => sigmoid(v),
                Act::Swish => swish(v),
                Act::Tanh => tanh(v),
            };
            // SAFETY: output row r holds panels * LANES aligned floats.
            unsafe { _mm512_store_ps(y.add(r * ys + (p0 + b) * LANES), v) };
        }
    }
}

/// `exp(x)`, the algorithm of `expf::exp` lane-wise.
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn exp(x: __m512) -> __m512 {
    let x = _mm512_min_ps(
        _mm512_max_ps(x, _mm512_set1_ps(expf::LO)),
        _mm512_set1_ps(expf::HI),
    );
    let n = _mm512_roundscale_ps::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(
        _mm512_mul_ps(x, _mm512_set1_ps(expf::LOG2E)),
    );
    let r = _mm512_fnmadd_ps(n, _mm512_set1_ps(expf::C1), x);
    let r = _mm512_fnmadd_ps(n, _mm512_set1_ps(expf::C2), r);
    let mut p = _mm512_set1_ps(expf::P[0]);
    for &c in &expf::P[1..] {
        p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(c));
    }
    let y = _mm512_add_ps(
        _mm512_fmadd_ps(p, _mm512_mul_ps(r, r), r),
        _mm512_set1_ps(1.0),
    );
    // y * 2^n, exact.
    _mm512_scalef_ps(y, n)
}

/// `1 / d` to about 1 ulp: the 14-bit estimate and one Newton step.
#[target_feature(enable = "avx512f")]
#[inline]
fn recip(d: __m512) -> __m512 {
    let r = _mm512_rcp14_ps(d);
    let e = _mm512_fnmadd_ps(d, r, _mm512_set1_ps(1.0));
    _mm512_fmadd_ps(r, e, r)
}

#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn sigmoid(x: __m512) -> __m512 {
    let one = _mm512_set1_ps(1.0);
    let e = exp(_mm512_sub_ps(_mm512_setzero_ps(), x));
    recip(_mm512_add_ps(one, e))
}

/// See `expf::SWISH_LO`.
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn swish(x: __m512) -> __m512 {
    _mm512_mul_ps(_mm512_max_ps(x, _mm512_set1_ps(expf::SWISH_LO)), sigmoid(x))
}

#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn tanh(x: __m512) -> __m512 {
    let one = _mm512_set1_ps(1.0);
    let a = _mm512_abs_ps(x);
    // Small |x|: odd polynomial (no cancellation near 0).
    let z = _mm512_mul_ps(x, x);
    let mut q = _mm512_set1_ps(expf::Q[0]);
    for &c in &expf::Q[1..] {
        q = _mm512_fmadd_ps(q, z, _mm512_set1_ps(c));
    }
    let small = _mm512_fmadd_ps(_mm512_mul_ps(q, z), x, x);
    // Large |x|: 1 - 2 / (exp(2|x|) + 1), with the sign of x.
    let e = exp(_mm512_add_ps(a, a));
    let t = _mm512_fnmadd_ps(_mm512_set1_ps(2.0), recip(_mm512_add_ps(e, one)), one);
    let sign = _mm512_and_si512(_mm512_castps_si512(x), _mm512_set1_epi32(i32::MIN));
    let large = _mm512_castsi512_ps(_mm512_or_si512(_mm512_castps_si512(t), sign));
    let is_small = _mm512_cmp_ps_mask::<_CMP_LT_OQ>(a, _mm512_set1_ps(expf::TANH_SMALL));
    _mm512_mask_blend_ps(is_small, large, small)
}
