//! AVX-512 kernels: the register-tiled matrix product and the hidden
//! activations (x86-64 only; callers check for AVX-512F at run time).

use std::arch::x86_64::*;

use nik_infer::simd::{self, Variant};

/// Rows of a register tile for `v` vectors (16 floats each) of columns:
/// 24 accumulators of the 32 zmm registers where the width allows.
const fn tile_rows(v: usize) -> usize {
    match v {
        1 => 12,
        2 => 12,
        3 => 8,
        _ => 6,
    }
}

/// Widest tile, in vectors of 16 columns.
const MAX_V: usize = 4;

/// Depth of a block of `b`: its packed `KC × 64` panel (32 KB) stays in
/// L1 while every row tile of `a` passes over it (measured on this
/// project's AVX-512 machine: 128 a little ahead of 64 and 96).
const KC: usize = 128;

/// `c = a · b`, times `mul` element-wise unless it is null (see
/// [`super::kernels::matmul`]): for each block of up to 64 columns and `KC`
/// rows of `b`, packed contiguously, register tiles of up to
/// `tile_rows(v)` rows × `16 v` columns accumulated over the block (the
/// first block starts from zero, the next ones from `c`). Nothing is
/// allocated: the packed block lives on the stack.
///
/// # Safety
///
/// AVX-512F is available, and the matrices with these strides lie
/// inside their allocations.
#[target_feature(enable = "avx512f")]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn matmul(
    m: usize,
    n: usize,
    k: usize,
    c: *mut f32,
    c_rs: usize,
    a: *const f32,
    a_rs: usize,
    a_cs: usize,
    b: *const f32,
    b_rs: usize,
    mul: *const f32,
) {
    // Written before it is read (uninitialised: no 32 KB memset per call).
    let mut pack = std::mem::MaybeUninit::<Packed>::uninit();
    // SAFETY: a raw pointer to the field; nothing is read or referenced.
    let pack = unsafe { &raw mut (*pack.as_mut_ptr()).0 } as *mut f32;
    let mut n0 = 0;
    while n0 < n {
        let w = (n - n0).min(16 * MAX_V);
        let v = w.div_ceil(16);
        let mask: __mmask16 = if w.is_multiple_of(16) {
            0xFFFF
        } else {
            (1u16 << (w % 16)) - 1
        };
        let rows = tile_rows(v);
        let stride = 16 * v;
        let mut k0 = 0;
        while k0 < k {
            let kc = (k - k0).min(KC);
            // Pack the `kc × w` block of `b` contiguously (zero-padded to
            // whole vectors): rows of `b` at a power-of-two stride would
            // crowd a few cache sets.
            for kk in 0..kc {
                for j in 0..v {
                    // SAFETY: inside row `k0 + kk` of `b` (masked for the
                    // last vector) and inside `pack`.
                    unsafe {
                        let src = b.add((k0 + kk) * b_rs + n0 + 16 * j);
                        let x = if j + 1 == v {
                            _mm512_maskz_loadu_ps(mask, src)
                        } else {
                            _mm512_loadu_ps(src)
                        };
                        _mm512_store_ps(pack.add(kk * stride + 16 * j), x);
                    }
                }
            }
            let mut m0 = 0;
            while m0 < m {
                let h = (m - m0).min(rows);
                // SAFETY: the tile lies inside the matrices (caller's contract).
                unsafe {
                    let cp = c.add(m0 * c_rs + n0);
                    let ap = a.add(m0 * a_rs + k0 * a_cs);
                    let last = k0 + kc == k;
                    let mp = if last && !mul.is_null() {
                        mul.add(m0 * c_rs + n0)
                    } else {
                        std::ptr::null()
                    };
                    let t = Tile {
                        kc,
                        c: cp,
                        c_rs,
                        a: ap,
                        a_rs,
                        a_cs,
                        b: pack,
                        b_rs: stride,
                        mask,
                        accumulate: k0 > 0,
                        mul: mp,
                    };
                    tile_dispatch(h, v, t);
                }
                m0 += h;
            }
            k0 += kc;
        }
        n0 += w;
    }
}

/// A packed block of `b`: up to `KC` rows of up to `MAX_V` vectors.
#[repr(align(64))]
struct Packed([f32; KC * 16 * MAX_V]);

/// One tile's operands: `kc` steps along `a`'s rows and the packed `b`'s
/// rows (`b_rs` = its row length); `mask` selects the columns of the last
/// vector of `c`; `accumulate` adds to `c` instead of overwriting it.
#[derive(Clone, Copy)]
struct Tile {
    kc: usize,
    c: *mut f32,
    c_rs: usize,
    a: *const f32,
    a_rs: usize,
    a_cs: usize,
    b: *const f32,
    b_rs: usize,
    mask: __mmask16,
    accumulate: bool,
    /// Multiplies the result element-wise (laid out as `c`) unless null.
    mul: *const f32,
}

macro_rules! by_rows {
    ($h:expr, $v:literal, [$($r:literal),*], $t:expr) => {
        match $h {
            $($r => tile::<$r, $v>($t),)*
            _ => unreachable!("tile height"),
        }
    };
}

/// # Safety
///
/// As [`tile`], with `h <= tile_rows(v)` and `1 <= v <= MAX_V`.
#[target_feature(enable = "avx512f")]
unsafe fn tile_dispatch(h: usize, v: usize, t: Tile) {
    // SAFETY: forwarded contract.
    unsafe {
        match v {
            1 => by_rows!(h, 1, [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12], t),
            2 => by_rows!(h, 2, [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12], t),
            3 => by_rows!(h, 3, [1, 2, 3, 4, 5, 6, 7, 8], t),
            4 => by_rows!(h, 4, [1, 2, 3, 4, 5, 6], t),
            _ => unreachable!("tile width"),
        }
    }
}

/// One `R × 16 V` tile of `c (+)= a · b` (times `mul`); the last vector
/// of each row of `c` and `mul` is masked (nothing outside it is touched).
///
/// # Safety
///
/// AVX-512F; `a` has `R` rows of `kc` elements at strides `a_rs`,
/// `a_cs`; `b` is 64-byte aligned with `kc` rows of `16 V` floats at
/// stride `b_rs`; `c` (and `mul` unless null) has `R` rows at stride
/// `c_rs` of `16 (V - 1)` columns plus the masked ones.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn tile<const R: usize, const V: usize>(t: Tile) {
    let Tile {
        kc,
        c,
        c_rs,
        a,
        a_rs,
        a_cs,
        b,
        b_rs,
        mask,
        accumulate,
        mul,
    } = t;
    let mut acc = [[_mm512_setzero_ps(); V]; R];
    if accumulate {
        for (r, row) in acc.iter_mut().enumerate() {
            for (j, s) in row.iter_mut().enumerate() {
                // SAFETY: inside row `r` of `c` (masked for the last vector).
                *s = unsafe {
                    let p = c.add(r * c_rs + 16 * j);
                    if j + 1 == V {
                        _mm512_maskz_loadu_ps(mask, p)
                    } else {
                        _mm512_loadu_ps(p)
                    }
                };
            }
        }
    }
    let (mut ap, mut bp) = (a, b);
    for _ in 0..kc {
        let mut bv = [_mm512_setzero_ps(); V];
        for (j, x) in bv.iter_mut().enumerate() {
            // SAFETY: inside the current row of the packed, 64-byte
            // aligned and zero-padded block of `b`.
            *x = unsafe { _mm512_load_ps(bp.add(16 * j)) };
        }
        for (r, row) in acc.iter_mut().enumerate() {
            // SAFETY: element (r, current k) of `a`.
            let x = _mm512_set1_ps(unsafe { *ap.add(r * a_rs) });
            for (s, bj) in row.iter_mut().zip(&bv) {
                *s = _mm512_fmadd_ps(x, *bj, *s);
            }
        }
        // SAFETY: one step past the last row at most (never dereferenced then).
        unsafe {
            ap = ap.add(a_cs);
            bp = bp.add(b_rs);
        }
    }
    if !mul.is_null() {
        for (r, row) in acc.iter_mut().enumerate() {
            for (j, s) in row.iter_mut().enumerate() {
                // SAFETY: inside row `r` of `mul`, laid out as `c` (masked
                // for the last vector).
                let x = unsafe {
                    let p = mul.add(r * c_rs + 16 * j);
                    if j + 1 == V {
                        _mm512_maskz_loadu_ps(mask, p)
                    } else {
                        _mm512_loadu_ps(p)
                    }
                };
                *s = _mm512_mul_ps(*s, x);
            }
        }
    }
    for (r, row) in acc.iter().enumerate() {
        for (j, s) in row.iter().enumerate() {
            // SAFETY: inside row `r` of `c` (masked for the last vector).
            unsafe {
                let p = c.add(r * c_rs + 16 * j);
                if j + 1 == V {
                    _mm512_mask_storeu_ps(p, mask, *s)
                } else {
                    _mm512_storeu_ps(p, *s)
                }
            }
        }
    }
}

// ------------------------------------------------------------ activations

/// `1 / (1 + exp(-x))` on 16 lanes: nik-infer's one Cephes `exp`, rounded
/// as this kernel always has (`Variant::TrainFma`: same clamp, reduction
/// and polynomial as [`super::kernels::exp_f32`], with fused multiply-adds; NaN stays
/// NaN), and an IEEE division (no `rcp14` estimate: its bits differ
/// between CPU vendors).
#[inline]
#[target_feature(enable = "avx512f")]
fn sigmoid16(x: __m512) -> __m512 {
    // SAFETY: AVX-512F is enabled in this function.
    unsafe { simd::sigmoid(Variant::TrainFma, x) }
}

macro_rules! rows_loop {
    ($z:expr, $bias:expr, $d:expr, |$x:ident| $f:expr) => {{
        let w = $bias.len();
        for (zr, dr) in $z.chunks_exact_mut(w).zip($d.chunks_exact_mut(w)) {
            let mut j = 0;
            while j < w {
                let mask: __mmask16 = if w - j >= 16 {
                    0xFFFF
                } else {
                    (1u16 << (w - j)) - 1
                };
                // SAFETY: lanes `j..j + 16` of the rows, masked to `w`.
                unsafe {
                    let $x = _mm512_add_ps(
                        _mm512_maskz_loadu_ps(mask, zr.as_ptr().add(j)),
                        _mm512_maskz_loadu_ps(mask, $bias.as_ptr().add(j)),
                    );
                    let (y, dy): (__m512, __m512) = $f;
                    _mm512_mask_storeu_ps(zr.as_mut_ptr().add(j), mask, y);
                    _mm512_mask_storeu_ps(dr.as_mut_ptr().add(j), mask, dy);
                }
                j += 16;
            }
        }
    }};
}

/// `z = f(z + bias)`, `d = f'(z + bias)` row by row (`bias.len()` wide),
/// the formulas of [`super::kernels`]' portable activations on 16 lanes.
#[target_feature(enable = "avx512f")]
pub(super) fn activate(act: nik_infer::Activation, z: &mut [f32], bias: &[f32], d: &mut [f32]) {
    use nik_infer::Activation;
    assert!(!bias.is_empty() && z.len() == d.len() && z.len().is_multiple_of(bias.len()));
    let one = _mm512_set1_ps(1.0);
    match act {
        Activation::Relu => rows_loop!(z, bias, d, |x| {
            let pos = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(x, _mm512_setzero_ps());
            (_mm512_maskz_mov_ps(pos, x), _mm512_maskz_mov_ps(pos, one))
        }),
        Activation::Swish => rows_loop!(z, bias, d, |x| {
            let s = sigmoid16(x);
            // s (1 + x (1 - s))
            let d = _mm512_mul_ps(s, _mm512_fmadd_ps(x, _mm512_sub_ps(one, s), one));
            (_mm512_mul_ps(x, s), d)
        }),
        Activation::Sigmoid => rows_loop!(z, bias, d, |x| {
            let s = sigmoid16(x);
            (s, _mm512_mul_ps(s, _mm512_sub_ps(one, s)))
        }),
        Activation::Tanh => rows_loop!(z, bias, d, |x| {
            let two = _mm512_set1_ps(2.0);
            let t = _mm512_fmsub_ps(two, sigmoid16(_mm512_mul_ps(two, x)), one);
            (t, _mm512_fnmadd_ps(t, t, one))
        }),
    }
}

// -------------------------------------------------------------- transpose

/// Transposes the 16 × 16 block at `src` (row stride `src_rs`) into `dst`
/// (row stride `dst_rs`): unpack pairs, then quadruples, then 128-bit
/// lanes twice.
///
/// # Safety
///
/// AVX-512F; both blocks lie inside their allocations.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn transpose16(src: *const f32, src_rs: usize, dst: *mut f32, dst_rs: usize) {
    let mut r = [_mm512_setzero_ps(); 16];
    for (i, v) in r.iter_mut().enumerate() {
        // SAFETY: row `i` of the source block.
        *v = unsafe { _mm512_loadu_ps(src.add(i * src_rs)) };
    }
    let mut t = [_mm512_setzero_ps(); 16];
    for i in 0..8 {
        t[2 * i] = _mm512_unpacklo_ps(r[2 * i], r[2 * i + 1]);
        t[2 * i + 1] = _mm512_unpackhi_ps(r[2 * i], r[2 * i + 1]);
    }
    let pd = _mm512_castps_pd;
    let ps = _mm512_castpd_ps;
    for i in 0..4 {
        let b = 4 * i;
        r[b] = ps(_mm512_unpacklo_pd(pd(t[b]), pd(t[b + 2])));
        r[b + 1] = ps(_mm512_unpackhi_pd(pd(t[b]), pd(t[b + 2])));
        r[b + 2] = ps(_mm512_unpacklo_pd(pd(t[b + 1]), pd(t[b + 3])));
        r[b + 3] = ps(_mm512_unpackhi_pd(pd(t[b + 1]), pd(t[b + 3])));
    }
    for h in [0, 8] {
        for i in 0..4 {
            t[h + i] = _mm512_shuffle_f32x4::<0x88>(r[h + i], r[h + i + 4]);
            t[h + i + 4] = _mm512_shuffle_f32x4::<0xdd>(r[h + i], r[h + i + 4]);
        }
    }
    for i in 0..8 {
        r[i] = _mm512_shuffle_f32x4::<0x88>(t[i], t[i + 8]);
        r[i + 8] = _mm512_shuffle_f32x4::<0xdd>(t[i], t[i + 8]);
    }
    for (i, v) in r.iter().enumerate() {
        // SAFETY: row `i` of the destination block.
        unsafe { _mm512_storeu_ps(dst.add(i * dst_rs), *v) };
    }
}

/// `dst[c * rows + r] = src[r * cols + c]` in 16 × 16 blocks, the edges
/// element by element.
#[target_feature(enable = "avx512f")]
pub(super) fn transpose(src: &[f32], rows: usize, cols: usize, dst: &mut [f32]) {
    assert!(src.len() >= rows * cols && dst.len() >= rows * cols);
    let (r16, c16) = (rows / 16 * 16, cols / 16 * 16);
    for r0 in (0..r16).step_by(16) {
        for c0 in (0..c16).step_by(16) {
            // SAFETY: both 16 × 16 blocks lie inside the matrices (asserted).
            unsafe {
                transpose16(
                    src.as_ptr().add(r0 * cols + c0),
                    cols,
                    dst.as_mut_ptr().add(c0 * rows + r0),
                    rows,
                )
            };
        }
    }
    for r in 0..rows {
        let from = if r < r16 { c16 } else { 0 };
        for c in from..cols {
            dst[c * rows + r] = src[r * cols + c];
        }
    }
}
