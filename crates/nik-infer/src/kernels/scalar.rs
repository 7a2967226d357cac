//! Portable kernel (any CPU, e.g. aarch64): the panel algorithm on
//! `[f32; 8]` arrays, which the compiler vectorises for the baseline target.

use super::Packed;
use super::panel::{self, Panel};

pub(crate) const LANES: usize = 8;
pub(crate) const TILE_ROWS: usize = 4;

impl Panel for [f32; LANES] {
    const GROUP_SINGLE: usize = 2;
    const GROUP_TILE: usize = 2;
    const ACT_IN_REGISTERS: bool = false;
    type ActLane = f32;
}

/// Runs all layers for `R` rows: [`panel::forward`] on `[f32; 8]`.
///
/// # Safety
/// As `panel::forward` (no CPU features needed).
pub(crate) unsafe fn forward<const R: usize>(
    layers: &[Packed],
    x: *const f32,
    xs: usize,
    a: *mut f32,
    b: *mut f32,
    stride: usize,
) -> *const f32 {
    // SAFETY: the caller's guarantees; [f32; 8] needs no instructions.
    unsafe { panel::forward::<[f32; LANES], R>(layers, x, xs, a, b, stride) }
}
