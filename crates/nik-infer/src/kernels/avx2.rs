//! AVX2 + FMA kernel: 8 lanes, 16 vector registers.
//!
//! Must only be reached after `is_x86_feature_detected!` found both (see
//! `Kernel`).

use std::arch::x86_64::__m256;

use super::Packed;
use super::panel::{self, Panel};

/// Floats per vector.
pub(crate) const LANES: usize = 8;
/// Rows per batch tile: 4 rows x 2 panels = 8 accumulators, plus 2
/// weight vectors and a broadcast, fit the 16 registers.
pub(crate) const TILE_ROWS: usize = 4;

impl Panel for __m256 {
    const GROUP_SINGLE: usize = 8;
    const GROUP_TILE: usize = 2;
    /// Too few registers for the activations' temporaries beside the
    /// accumulators: a second pass over the layer's outputs.
    const ACT_IN_REGISTERS: bool = false;
    type ActLane = Self;
}

/// Runs all layers for `R` rows: [`panel::forward`] on `__m256`.
///
/// # Safety
/// The CPU has AVX2 and FMA; the rest as `panel::forward`.
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn forward<const R: usize>(
    layers: &[Packed],
    x: *const f32,
    xs: usize,
    a: *mut f32,
    b: *mut f32,
    stride: usize,
) -> *const f32 {
    // SAFETY: the caller's guarantees.
    unsafe { panel::forward::<__m256, R>(layers, x, xs, a, b, stride) }
}
