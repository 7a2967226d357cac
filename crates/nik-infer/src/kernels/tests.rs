//! Every kernel's outputs, bit for bit, on fixed layers: the one panel
//! body must give what the three hand-written kernels it replaced gave
//! (the pins were taken from them).

use super::{Act, AlignedBuf, Packed, scalar};
use crate::SplitMix64;

/// FNV-1a over the bits.
fn fnv(h: &mut u64, v: f32) {
    for b in v.to_bits().to_le_bytes() {
        *h ^= b as u64;
        *h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
}

type Forward = unsafe fn(&[Packed], *const f32, usize, *mut f32, *mut f32, usize) -> *const f32;

/// Hash of the outputs of 3-layer networks (odd widths, every activation,
/// weights large enough to saturate), one row at a time and in tiles.
fn outputs_hash(lanes: usize, single: Forward, tile: Forward, tile_rows: usize) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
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
                // aligned and hold rows * stride floats; the caller checked
                // the kernel's CPU features.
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
                        fnv(&mut h, unsafe { *y.add(r * stride + o) });
                    }
                }
            }
        }
    }
    h
}

#[test]
fn scalar_outputs_are_pinned() {
    let h = outputs_hash(
        scalar::LANES,
        scalar::forward::<1>,
        scalar::forward::<{ scalar::TILE_ROWS }>,
        scalar::TILE_ROWS,
    );
    assert_eq!(h, 0x43bb_ec5e_c075_0140, "scalar: {h:#x}");
}

#[cfg(target_arch = "x86_64")]
#[test]
fn avx2_outputs_are_pinned() {
    use super::avx2;
    if !(std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma"))
    {
        eprintln!("note: no avx2+fma, skipped");
        return;
    }
    let h = outputs_hash(
        avx2::LANES,
        avx2::forward::<1>,
        avx2::forward::<{ avx2::TILE_ROWS }>,
        avx2::TILE_ROWS,
    );
    assert_eq!(h, 0xd330_0312_e54b_f530, "avx2: {h:#x}");
}

#[cfg(target_arch = "x86_64")]
#[test]
fn avx512_outputs_are_pinned() {
    use super::avx512;
    if !std::arch::is_x86_feature_detected!("avx512f") {
        eprintln!("note: no avx512f, skipped");
        return;
    }
    let h = outputs_hash(
        avx512::LANES,
        avx512::forward::<1>,
        avx512::forward::<{ avx512::TILE_ROWS }>,
        avx512::TILE_ROWS,
    );
    assert_eq!(h, 0xbdfb_c7ca_e471_4bf8, "avx512: {h:#x}");
}
