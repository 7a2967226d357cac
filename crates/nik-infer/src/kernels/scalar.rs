//! Portable kernel (any CPU, e.g. aarch64): the same panel algorithm on
//! `[f32; 8]` arrays, which the compiler vectorises for the baseline target.

use super::expf;
use super::{Act, Packed};

pub(crate) const LANES: usize = 8;
pub(crate) const TILE_ROWS: usize = 4;

/// Runs all layers for `R` rows; the contract of `avx512::forward`, minus
/// the CPU features.
///
/// # Safety
/// `x` holds `R` rows of `layers[0].inputs` floats at stride `xs`; `a` and
/// `b` hold `R * stride` floats with `stride >= panels * LANES` of every
/// layer.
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

unsafe fn run_layer<const R: usize>(l: &Packed, x: *const f32, xs: usize, y: *mut f32, ys: usize) {
    let mut p0 = 0;
    // SAFETY (all calls): p0 + B <= panels, the rest is the caller's.
    while p0 < l.panels {
        if l.panels - p0 >= 2 {
            unsafe { group::<R, 2>(l, p0, x, xs, y, ys) };
            p0 += 2;
        } else {
            unsafe { group::<R, 1>(l, p0, x, xs, y, ys) };
            p0 += 1;
        }
    }
    for r in 0..R {
        // SAFETY: row r of y holds panels * LANES floats.
        let row = unsafe { std::slice::from_raw_parts_mut(y.add(r * ys), l.panels * LANES) };
        activate(l.act, row);
    }
}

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
    let w = l.weight.as_slice();
    let bias = l.bias.as_slice();
    let mut acc = [[[0.0f32; LANES]; B]; R];
    for row in acc.iter_mut() {
        for (b, v) in row.iter_mut().enumerate() {
            let at = (p0 + b) * LANES;
            v.copy_from_slice(&bias[at..at + LANES]);
        }
    }
    for i in 0..l.inputs {
        let wrow = &w[(i * np + p0) * LANES..(i * np + p0 + B) * LANES];
        for (r, row) in acc.iter_mut().enumerate() {
            // SAFETY: input row r holds `inputs` floats.
            let xv = unsafe { *x.add(r * xs + i) };
            for (b, v) in row.iter_mut().enumerate() {
                for (lane, a) in v.iter_mut().enumerate() {
                    *a += wrow[b * LANES + lane] * xv;
                }
            }
        }
    }
    for (r, row) in acc.iter().enumerate() {
        for (b, v) in row.iter().enumerate() {
            // SAFETY: output row r holds panels * LANES floats.
            unsafe {
                std::ptr::copy_nonoverlapping(v.as_ptr(), y.add(r * ys + (p0 + b) * LANES), LANES)
            };
        }
    }
}

fn activate(act: Act, y: &mut [f32]) {
    match act {
        Act::Identity => {}
        Act::Relu => y.iter_mut().for_each(|v| *v = v.max(0.0)),
        Act::Sigmoid => y.iter_mut().for_each(|v| *v = expf::sigmoid(*v)),
        Act::Swish => y.iter_mut().for_each(|v| *v = expf::swish(*v)),
        Act::Tanh => y.iter_mut().for_each(|v| *v = expf::tanh(*v)),
    }
}
