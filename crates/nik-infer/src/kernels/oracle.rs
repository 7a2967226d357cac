//! The kernels' reference: the panel algorithm on [`Fused`] lanes (the
//! SIMD kernels' arithmetic in portable code), and the fixed networks
//! whose outputs the tests compare and pin (`kernels/tests.rs`,
//! `tests/kernels.rs` through [`crate::testing`]).

use super::panel::{self, Panel};
use super::{Act, AlignedBuf, Packed};
use crate::network::ForwardFn;
use crate::rng::SplitMix64;
use crate::simd::Fused;

impl<const N: usize> Panel for Fused<N> {
    // Any grouping gives the same bits (one accumulator per output lane,
    // bias then inputs in order); speed does not matter here.
    const GROUP_SINGLE: usize = 2;
    const GROUP_TILE: usize = 2;
    const ACT_IN_REGISTERS: bool = false;
    type ActLane = Self;
}

/// Runs all layers for `R` rows on `Fused<N>`: what the SIMD kernel with
/// `N` lanes computes, on any CPU.
///
/// # Safety
/// As `panel::forward` (no CPU features needed).
pub(crate) unsafe fn forward<const N: usize, const R: usize>(
    layers: &[Packed],
    x: *const f32,
    xs: usize,
    a: *mut f32,
    b: *mut f32,
    stride: usize,
) -> *const f32 {
    // SAFETY: the caller's guarantees; Fused needs no instructions.
    unsafe { panel::forward::<Fused<N>, R>(layers, x, xs, a, b, stride) }
}

/// The outputs of 3-layer test networks (odd widths, every activation,
/// weights large enough to saturate), one row at a time and in tiles of
/// `tile_rows`, for a kernel with `lanes` floats per vector whose passes
/// are `single` and `tile`.
///
/// # Safety
/// The CPU has the instructions of the kernel of `single` and `tile`,
/// which take `tile_rows` rows and layers packed for `lanes`.
pub(crate) unsafe fn outputs(
    lanes: usize,
    single: ForwardFn,
    tile: ForwardFn,
    tile_rows: usize,
) -> Vec<f32> {
    let mut out = Vec::new();
    let mut rng = SplitMix64::new(12);
    let acts = [Act::Relu, Act::Tanh, Act::Swish, Act::Sigmoid];
    for (k, widths) in [[6, 37, 5, 3], [9, 128, 64, 3], [6, 17, 33, 2]]
        .iter()
        .enumerate()
    {
        for act in acts {
            let layers: Vec<Packed> = widths
                .windows(2)
                .enumerate()
                .map(|(j, w)| {
                    let (i, o) = (w[0], w[1]);
                    let s = 2.5 / (i as f64).sqrt();
                    let wt: Vec<f32> = (0..i * o).map(|_| rng.uniform(-s, s) as f32).collect();
                    let b: Vec<f32> = (0..o).map(|_| rng.uniform(-0.5, 0.5) as f32).collect();
                    let a = if j == 1 + k % 2 { Act::Identity } else { act };
                    Packed::new(i, o, &wt, &b, a, lanes)
                })
                .collect();
            let stride = layers.iter().map(|l| l.panels * lanes).max().unwrap();
            let inputs = widths[0];
            for (rows, f) in [(1, single), (tile_rows, tile)] {
                let x: Vec<f32> = (0..rows * inputs)
                    .map(|_| rng.uniform(-6.0, 6.0) as f32)
                    .collect();
                let (mut a, mut b) = (
                    AlignedBuf::zeros(rows * stride),
                    AlignedBuf::zeros(rows * stride),
                );
                // SAFETY: x holds `rows` rows of `inputs` floats; a and b are
                // aligned and hold rows * stride floats; the caller
                // guarantees the kernel's instructions.
                let y = unsafe {
                    f(
                        &layers,
                        x.as_ptr(),
                        inputs,
                        a.as_mut_ptr(),
                        b.as_mut_ptr(),
                        stride,
                    )
                };
                for r in 0..rows {
                    for o in 0..widths[3] {
                        // SAFETY: row r of the result holds the last layer's outputs.
                        out.push(unsafe { *y.add(r * stride + o) });
                    }
                }
            }
        }
    }
    out
}

/// The passes on `Fused<lanes>` for one row and for a tile of
/// `tile_rows` (the SIMD kernels' shapes: 8 lanes in tiles of 4, 16 in
/// tiles of 6).
pub(crate) fn forwards(lanes: usize, tile_rows: usize) -> (ForwardFn, ForwardFn) {
    match (lanes, tile_rows) {
        (8, 4) => (forward::<8, 1>, forward::<8, 4>),
        (16, 6) => (forward::<16, 1>, forward::<16, 6>),
        _ => panic!("no Fused passes for {lanes} lanes in tiles of {tile_rows}"),
    }
}
