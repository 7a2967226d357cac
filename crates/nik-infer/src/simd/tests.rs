//! The exp / sigmoid / swish / tanh of the portable lanes and of the SIMD
//! lanes' reference (`Fused`) against f64 libm, and their bits pinned
//! (trained models and stored figures depend on them). The x86 lanes are
//! held bit-equal to `Fused` by `tests/kernels.rs` (its own harness, which
//! reports a lane this CPU lacks as ignored, never as passed), so these
//! pins, which any machine checks, pin the SIMD kernels' bits too.

use super::{Fused, HI, LO, Lane, Variant};
use crate::testing::{fused_lanes, lane_grid, lane_inputs};

fn rel(got: f32, want: f64) -> f64 {
    let d = (got as f64 - want).abs();
    if want == 0.0 { d } else { d / want.abs() }
}

/// The function under test on 16 lanes: (exp, sigmoid, swish, tanh).
type Lanes = dyn Fn(&[f32; 16]) -> ([f32; 16], [f32; 16], [f32; 16], [f32; 16]);

fn check_all(name: &str, f: &Lanes) {
    let xs = lane_grid();
    let (mut e_exp, mut e_sig, mut e_swish, mut e_tanh) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for chunk in xs.chunks(16) {
        let mut a = [0.0f32; 16];
        a[..chunk.len()].copy_from_slice(chunk);
        let (ex, sg, sw, th) = f(&a);
        for (l, &x) in chunk.iter().enumerate() {
            let xd = x as f64;
            let clamped = xd.clamp(LO as f64, HI as f64);
            e_exp = e_exp.max(rel(ex[l], clamped.exp()));
            let sig = 1.0 / (1.0 + (-xd).exp());
            // Relative where sigmoid is representable, absolute below
            // (inputs under -87 are clamped).
            let es = if xd > -80.0 {
                rel(sg[l], sig)
            } else {
                (sg[l] as f64 - sig).abs()
            };
            e_sig = e_sig.max(es);
            let sw_want = xd * sig;
            let ew = if xd > -80.0 {
                rel(sw[l], sw_want)
            } else {
                (sw[l] as f64 - sw_want).abs()
            };
            e_swish = e_swish.max(ew);
            e_tanh = e_tanh.max(rel(th[l], xd.tanh()));
            assert!(
                sg[l].is_finite() && sw[l].is_finite() && th[l].is_finite(),
                "{name} x={x}"
            );
        }
    }
    eprintln!(
        "{name}: max rel error exp {e_exp:.2e} sigmoid {e_sig:.2e} swish {e_swish:.2e} tanh {e_tanh:.2e}"
    );
    assert!(e_exp < 1.5e-7, "{name} exp {e_exp:e}");
    assert!(e_sig < 3e-7, "{name} sigmoid {e_sig:e}");
    assert!(e_swish < 3e-7, "{name} swish {e_swish:e}");
    assert!(e_tanh < 3e-7, "{name} tanh {e_tanh:e}");
}

#[test]
fn scalar_math_is_accurate() {
    // SAFETY (all calls): f32 and [f32; 16] need no instructions.
    check_all("f32", &|a| unsafe {
        (
            a.map(|x| super::exp(Variant::Infer, x)),
            a.map(|x| super::sigmoid(Variant::Infer, x)),
            a.map(|x| super::swish(x)),
            a.map(|x| super::tanh(x)),
        )
    });
    check_all("[f32; 16]", &|&a| unsafe {
        (
            super::exp(Variant::Infer, a),
            super::sigmoid(Variant::Infer, a),
            super::swish(a),
            super::tanh(a),
        )
    });
}

/// The SIMD lanes' arithmetic (their accuracy, since they are bit-equal
/// to it).
#[test]
fn fused_math_is_accurate() {
    check_all("Fused<16>", &|a| {
        let [e, s, w, t, ..] = fused_lanes(a);
        (e, s, w, t)
    });
}

/// FNV-1a over the bits (NaN as one canonical value: its payload means
/// nothing).
fn fnv(h: &mut u64, v: f32) {
    let bits = if v.is_nan() { 0x7fc0_0000 } else { v.to_bits() };
    for b in bits.to_le_bytes() {
        *h ^= b as u64;
        *h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
}

/// Hashes of `f` over [`lane_inputs`], one per output.
fn pin<const K: usize>(f: &dyn Fn(&[f32; 16]) -> [[f32; 16]; K]) -> [u64; K] {
    let mut h = [0xcbf2_9ce4_8422_2325u64; K];
    for a in lane_inputs() {
        for (hk, out) in h.iter_mut().zip(f(&a)) {
            out.iter().for_each(|&v| fnv(hk, v));
        }
    }
    h
}

/// The bits of today's results, so that no refactoring moves a trained
/// model or a stored figure. When the pins were taken, every lane and
/// variant here was checked bit-equal to the copy it replaced (nik-infer's
/// scalar, AVX2 and AVX-512 `exp`, nik-train's `exp_f32` and `exp16`) on
/// every 17th bit pattern of 2^32; the one designed difference is the
/// portable `f32` Infer path on NaN inputs, which now clamps NaN to `LO`
/// like the SIMD kernels (it returned NaN).
#[test]
fn portable_bits_are_pinned() {
    // SAFETY (all calls): f32 needs no instructions.
    let infer = pin(&|a| unsafe {
        [
            a.map(|x| super::exp(Variant::Infer, x)),
            a.map(|x| super::sigmoid(Variant::Infer, x)),
            a.map(|x| super::swish(x)),
            a.map(|x| super::tanh(x)),
        ]
    });
    let train = pin(&|a| unsafe {
        [
            a.map(|x| super::exp(Variant::Train, x)),
            a.map(|x| super::sigmoid(Variant::Train, x)),
        ]
    });
    // The portable kernel's arrays compute exactly f32's values.
    let arrays = pin(&|&a| unsafe {
        [
            super::exp(Variant::Infer, a),
            super::sigmoid(Variant::Infer, a),
            super::swish(a),
            super::tanh(a),
        ]
    });
    assert_eq!(arrays, infer);
    assert_eq!(infer, PIN_F32_INFER, "f32 Infer: {infer:#x?}");
    assert_eq!(train, PIN_F32_TRAIN, "f32 Train: {train:#x?}");
}

const PIN_F32_INFER: [u64; 4] = [
    0x58a6_167c_987f_7153,
    0x4db1_1d4b_a0cc_b442,
    0x6231_5ff0_677c_9916,
    0xdcf8_d055_f972_a9f6,
];
const PIN_F32_TRAIN: [u64; 2] = [0x7683_5ed4_c07c_2a2c, 0xb356_cc5f_6f81_9d48];

/// The SIMD lanes' bits, through their reference. Taken on an AVX2-only
/// AMD CPU, valid on any: `Fused` is exactly rounded IEEE arithmetic.
/// The two `exp` pins (no division in them) are the ones taken from the
/// AVX2 and AVX-512 lanes on an Intel CPU before `recip` became a
/// division, and so is `tanh`'s from AVX-512 (its refined `rcp14ps` was
/// the quotient on all these inputs); sigmoid and swish moved from the
/// vendor-dependent estimates to the IEEE quotient.
#[test]
fn fused_bits_are_pinned() {
    let got = pin(&fused_lanes);
    assert_eq!(got[..4], PIN_FUSED_INFER, "Fused Infer: {got:#x?}");
    assert_eq!(got[4..], PIN_FUSED_TRAIN_FMA, "Fused TrainFma: {got:#x?}");
}

const PIN_FUSED_INFER: [u64; 4] = [
    0x628e_a77f_be94_e240,
    0x52e2_ecd7_48bc_9d20,
    0xf475_6d3c_73f3_7676,
    0x1f30_7046_f848_b095,
];
const PIN_FUSED_TRAIN_FMA: [u64; 2] = [0xe10c_7419_b925_8ae3, 0xf89b_623b_9e33_7a22];

/// `f32` has the inherent `max`, `min`, `round`, `mul_add` with other
/// semantics; the lane's are x86's and Cephes'.
#[test]
fn f32_lane_semantics() {
    // SAFETY (all calls): f32 needs no instructions.
    unsafe {
        assert!(<f32 as Lane>::max(f32::NAN, 1.0) == 1.0);
        assert!(<f32 as Lane>::max(1.0, f32::NAN).is_nan());
        assert!(<f32 as Lane>::min(f32::NAN, 1.0) == 1.0);
        assert_eq!(<f32 as Lane>::round(2.5), 2.0);
        assert_eq!(<f32 as Lane>::round(-3.5), -4.0);
        assert!(super::exp(Variant::Train, f32::NAN).is_nan());
        assert!(super::exp(Variant::Infer, f32::NAN).is_finite());
        // Fused rounds a multiply-add once (as vfmadd), [f32; N] twice.
        let (a, b) = (1.0 + f32::EPSILON, 1.0 - f32::EPSILON);
        let fused = Fused([a]).mul_add(Fused([b]), Fused([-1.0])).0[0];
        let twice = [a].mul_add([b], [-1.0])[0];
        assert_eq!((fused, twice), (-f32::EPSILON * f32::EPSILON, 0.0));
        let neg = Fused([a]).neg_mul_add(Fused([b]), Fused([1.0])).0[0];
        assert_eq!(neg, f32::EPSILON * f32::EPSILON);
    }
}
