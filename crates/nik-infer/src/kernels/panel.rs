//! The panel algorithm of every kernel, written once over [`Lane`]; the
//! kernel modules (`scalar`, `avx2`, `avx512`) choose a lane and its
//! register budget ([`Panel`]) and wrap [`forward`] in their
//! `#[target_feature]` entry point.
//!
//! Everything here is `#[inline(always)]`: it must compile inside that
//! entry point, where the lane's methods become single instructions.

use super::{Act, Packed};
use crate::simd::{self, Lane, Variant};

/// A lane and how many accumulators its registers hold.
pub(crate) trait Panel: Lane {
    /// Most panels computed together for a single row, and for a tile.
    const GROUP_SINGLE: usize;
    const GROUP_TILE: usize;
    /// The activation on the accumulators before they are stored (enough
    /// registers for its temporaries), else in a second pass.
    const ACT_IN_REGISTERS: bool;
    /// The lane of that second pass (`f32` on the portable kernel: a loop
    /// over the row, which the compiler vectorises better than the arrays).
    type ActLane: Lane;
}

/// Runs all layers for `R` rows. Row `r` of the input starts at
/// `x + r * xs`; layer outputs go to `a` and `b` in turn (each
/// `R * stride` floats, aligned to the vector size). Returns the buffer
/// holding the last layer's output (row `r` at `r * stride`).
///
/// # Safety
/// The CPU has `L`'s instructions; `x` holds `R` rows of
/// `layers[0].inputs` floats at stride `xs`; `a` and `b` are aligned and
/// hold `R * stride` floats with `stride >= panels * L::LANES` of every
/// layer, a multiple of `L::LANES`; every layer was packed for `L::LANES`.
#[inline(always)]
pub(crate) unsafe fn forward<L: Panel, const R: usize>(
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
        unsafe { run_layer::<L, R>(layer, src, src_stride, dst, stride) };
        src = dst;
        src_stride = stride;
        std::mem::swap(&mut dst, &mut spare);
    }
    src
}

#[inline(always)]
unsafe fn run_layer<L: Panel, const R: usize>(
    l: &Packed,
    x: *const f32,
    xs: usize,
    y: *mut f32,
    ys: usize,
) {
    let most = if R == 1 {
        L::GROUP_SINGLE
    } else {
        L::GROUP_TILE
    };
    let mut p0 = 0;
    // SAFETY (all calls): p0 + B <= panels, the rest is the caller's.
    while p0 < l.panels {
        let left = l.panels - p0;
        if most >= 8 && left >= 8 {
            unsafe { group::<L, R, 8>(l, p0, x, xs, y, ys) };
            p0 += 8;
        } else if most >= 4 && left >= 4 {
            unsafe { group::<L, R, 4>(l, p0, x, xs, y, ys) };
            p0 += 4;
        } else if left >= 2 {
            unsafe { group::<L, R, 2>(l, p0, x, xs, y, ys) };
            p0 += 2;
        } else {
            unsafe { group::<L, R, 1>(l, p0, x, xs, y, ys) };
            p0 += 1;
        }
    }
    if !L::ACT_IN_REGISTERS {
        for r in 0..R {
            // SAFETY: row r of y holds panels aligned vectors, the same
            // floats in ActLane's vectors (a whole number of them).
            let n = l.panels * L::LANES / L::ActLane::LANES;
            unsafe { activate_row::<L::ActLane>(l.act, y.add(r * ys), n) };
        }
    }
}

/// `B` panels (`B * LANES` outputs) of `R` rows, all accumulators in
/// registers: bias, then one multiply-add per input in order.
#[inline(always)]
unsafe fn group<L: Panel, const R: usize, const B: usize>(
    l: &Packed,
    p0: usize,
    x: *const f32,
    xs: usize,
    y: *mut f32,
    ys: usize,
) {
    let lanes = L::LANES;
    let np = l.panels;
    let w = l.weight.as_ptr();
    let bias = l.bias.as_ptr();
    // SAFETY: the caller guarantees L's instructions; the bias and every
    // weight row hold panels * LANES aligned floats, input row r holds
    // `inputs` floats and output row r panels * LANES aligned floats.
    unsafe {
        let mut acc = [[L::splat(0.0); B]; R];
        for b in 0..B {
            let v = L::load(bias.add((p0 + b) * lanes));
            for row in acc.iter_mut() {
                row[b] = v;
            }
        }
        for i in 0..l.inputs {
            let wrow = w.add((i * np + p0) * lanes);
            let mut wv = [L::splat(0.0); B];
            for (b, v) in wv.iter_mut().enumerate() {
                *v = L::load(wrow.add(b * lanes));
            }
            for (r, row) in acc.iter_mut().enumerate() {
                let xv = L::splat(*x.add(r * xs + i));
                for b in 0..B {
                    row[b] = wv[b].mul_add(xv, row[b]);
                }
            }
        }
        for (r, row) in acc.iter().enumerate() {
            for (b, &v) in row.iter().enumerate() {
                let v = if L::ACT_IN_REGISTERS {
                    activate(l.act, v)
                } else {
                    v
                };
                v.store(y.add(r * ys + (p0 + b) * lanes));
            }
        }
    }
}

/// `act(v)`.
///
/// # Safety
/// The CPU has `L`'s instructions.
#[inline(always)]
unsafe fn activate<L: Lane>(act: Act, v: L) -> L {
    // SAFETY: the caller guarantees L's instructions.
    unsafe {
        match act {
            Act::Identity => v,
            Act::Relu => v.max(L::splat(0.0)),
            Act::Sigmoid => simd::sigmoid(Variant::Infer, v),
            Act::Swish => simd::swish(v),
            Act::Tanh => simd::tanh(v),
        }
    }
}

/// Applies `act` in place to `n` aligned vectors at `y` (one `match`, then
/// a loop per activation).
///
/// # Safety
/// The CPU has `L`'s instructions; `y` holds `n` aligned vectors.
#[inline(always)]
unsafe fn activate_row<L: Lane>(act: Act, y: *mut f32, n: usize) {
    macro_rules! each {
        ($act:expr) => {
            for k in 0..n {
                // SAFETY: the caller's guarantees.
                unsafe {
                    let p = y.add(k * L::LANES);
                    activate($act, L::load(p)).store(p);
                }
            }
        };
    }
    match act {
        Act::Identity => {}
        Act::Relu => each!(Act::Relu),
        Act::Sigmoid => each!(Act::Sigmoid),
        Act::Swish => each!(Act::Swish),
        Act::Tanh => each!(Act::Tanh),
    }
}
