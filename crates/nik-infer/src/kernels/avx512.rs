//! AVX-512F kernel: 16 lanes, 32 vector registers.
//!
//! Must only be reached after `is_x86_feature_detected!("avx512f")` (see
//! `Kernel`).

use std::arch::x86_64::__m512;

use super::Packed;
use super::panel::{self, Panel};

/// Floats per vector.
pub(crate) const LANES: usize = 16;
/// Rows per batch tile: 6 rows x 4 panels = 24 accumulators, plus 4
/// weight vectors and a broadcast, fit the 32 registers; each weight load
/// then feeds 6 FMAs.
pub(crate) const TILE_ROWS: usize = 6;

impl Panel for __m512 {
    const GROUP_SINGLE: usize = 8;
    const GROUP_TILE: usize = 4;
    /// The activation on the accumulators, before they leave the
    /// registers (no second pass over the layer's outputs).
    const ACT_IN_REGISTERS: bool = true;
    type ActLane = Self;
}

/// Runs all layers for `R` rows: [`panel::forward`] on `__m512`.
///
/// # Safety
/// The CPU has AVX-512F; the rest as `panel::forward`.
#[target_feature(enable = "avx512f")]
pub(crate) unsafe fn forward<const R: usize>(
    layers: &[Packed],
    x: *const f32,
    xs: usize,
    a: *mut f32,
    b: *mut f32,
    stride: usize,
) -> *const f32 {
    // SAFETY: the caller's guarantees.
    unsafe { panel::forward::<__m512, R>(layers, x, xs, a, b, stride) }
}
