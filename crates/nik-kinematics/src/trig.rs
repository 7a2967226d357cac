//! Sine and cosine for the chain FK: both from one argument reduction,
//! with no libm call and no branch on the data.
//!
//! A 6-joint chain's FK spends most of its time in libm's `sin` and `cos`
//! (two calls per joint, each reducing its argument and branching on it).
//! [`sin_cos`] reduces once (Cody–Waite, π/2 in two parts), evaluates
//! fdlibm's kernel polynomials for both on `[-π/4, π/4]` and picks the
//! quadrant with selects, so it costs a few tens of flops, and the same
//! code runs lane by lane on four angles at once
//! ([`crate::lanes::F64x4`]) with the same bits.
//! It uses only IEEE-754 additions and multiplications in a fixed order
//! (no fused multiply–add, no approximate reciprocal), so every x86 CPU,
//! Intel or AMD, and every other IEEE machine gives the same bits.
//!
//! Accuracy: within 1 ulp of the true values for |x| ≤ [`REDUCED_MAX`]
//! (tests/trig.rs checks it against libm over that range, and the absolute
//! error is at most 2⁻⁵³ near the zeros); beyond it (no joint turns a
//! million radians) and for non-finite input it defers to libm.

/// The largest |x| reduced here; larger arguments go to libm.
pub const REDUCED_MAX: f64 = 1.0e6;

// π/2 split so that `n * PIO2_HI` is exact for |n| < 2²⁰ (fdlibm's
// `pio2_1`, 33 significant bits) and its tail `PIO2_LO` (`pio2_1t`);
// fdlibm's constants by their bits.
const PIO2_HI: f64 = f64::from_bits(0x3ff9_21fb_5440_0000);
const PIO2_LO: f64 = f64::from_bits(0x3dd0_b461_1a62_6331);
const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
// 1.5 · 2⁵²: adding and subtracting it rounds to the nearest integer in
// the default rounding mode, without a libm `round` call.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

// fdlibm's __kernel_sin and __kernel_cos minimax coefficients, by their
// bits (k_sin.c, k_cos.c).
const S1: f64 = f64::from_bits(0xbfc5_5555_5555_5549);
const S2: f64 = f64::from_bits(0x3f81_1111_1110_f8a6);
const S3: f64 = f64::from_bits(0xbf2a_01a0_19c1_61d5);
const S4: f64 = f64::from_bits(0x3ec7_1de3_57b1_fe7d);
const S5: f64 = f64::from_bits(0xbe5a_e5e6_8a2b_9ceb);
const S6: f64 = f64::from_bits(0x3de5_d93a_5acf_d57c);
const C1: f64 = f64::from_bits(0x3fa5_5555_5555_554c);
const C2: f64 = f64::from_bits(0xbf56_c16c_16c1_5177);
const C3: f64 = f64::from_bits(0x3efa_01a0_19cb_1590);
const C4: f64 = f64::from_bits(0xbe92_7e4f_809c_52ad);
const C5: f64 = f64::from_bits(0x3e21_ee9e_bdb4_b1c4);
const C6: f64 = f64::from_bits(0xbda8_fae9_be88_38d4);

/// `(sin x, cos x)`, the same bits on every IEEE-754 machine.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // NaN fails the comparison and goes to libm too.
    if x.abs() <= REDUCED_MAX {
        reduced(x)
    } else {
        x.sin_cos()
    }
}

/// [`sin_cos`] for |x| ≤ [`REDUCED_MAX`], written with selects only (no
/// branch on `x`), so four of them side by side vectorise.
#[inline(always)]
pub(crate) fn reduced(x: f64) -> (f64, f64) {
    let t = x * INV_PIO2 + ROUNDER;
    let n = t - ROUNDER;
    let r = (x - n * PIO2_HI) - n * PIO2_LO;
    let (ks, kc) = kernel(r);
    // The low bits of `t` hold n mod 4 (|n| < 2⁵¹), the quadrant: bit 0
    // swaps sine and cosine; the sine is negated in quadrants 2 and 3,
    // the cosine in 1 and 2.
    let q = t.to_bits();
    let swap = q & 1 == 1;
    let (a, b) = if swap { (kc, ks) } else { (ks, kc) };
    let neg_s = q & 2 == 2;
    let neg_c = (q ^ (q >> 1)) & 1 == 1;
    (if neg_s { -a } else { a }, if neg_c { -b } else { b })
}

/// sin and cos of `r`, |r| ≤ π/4 (+ a rounding): fdlibm's kernels with no
/// tail (the reduction's error is below 2⁻⁵³ absolute).
#[inline(always)]
fn kernel(r: f64) -> (f64, f64) {
    let z = r * r;
    let v = z * r;
    let ps = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    let sin = r + v * (S1 + z * ps);
    let pc = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let cos = w + (((1.0 - w) - hz) + z * pc);
    (sin, cos)
}
