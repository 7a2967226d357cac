//! The exp / sigmoid / swish / tanh of every lane against f64 libm, and
//! their bits pinned (trained models and stored figures depend on them).

use super::{HI, LO, Lane, Variant};

/// A dense grid over the interesting range plus edge values.
fn grid() -> Vec<f32> {
    let mut xs: Vec<f32> = (-20_000..=20_000).map(|i| i as f32 * 0.005).collect();
    xs.extend((-120..=120).map(|i| i as f32));
    xs.extend([
        0.0, -0.0, 1e-30, -1e-30, 1e-8, -1e-8, 0.624_999, 0.625, -0.625, 0.625_001, 86.9, 87.0,
        87.1, 88.0, 88.1, -86.9, -87.0, -87.1, -88.0, -88.1, 1e6, -1e6, 3.4e38, -3.4e38,
    ]);
    xs
}

fn rel(got: f32, want: f64) -> f64 {
    let d = (got as f64 - want).abs();
    if want == 0.0 { d } else { d / want.abs() }
}

/// The function under test on 16 lanes: (exp, sigmoid, swish, tanh).
type Lanes = dyn Fn(&[f32; 16]) -> ([f32; 16], [f32; 16], [f32; 16], [f32; 16]);

fn check_all(name: &str, f: &Lanes) {
    let xs = grid();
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

#[cfg(target_arch = "x86_64")]
#[test]
fn avx512_math_is_accurate() {
    use std::arch::x86_64::*;
    if !std::arch::is_x86_feature_detected!("avx512f") {
        eprintln!("note: no avx512f, skipped");
        return;
    }
    #[target_feature(enable = "avx512f")]
    fn lanes(a: &[f32; 16]) -> ([f32; 16], [f32; 16], [f32; 16], [f32; 16]) {
        use super::{exp, sigmoid, swish, tanh};
        let mut out = [[0.0f32; 16]; 4];
        // SAFETY: avx512f is enabled here; arrays of 16 floats, unaligned
        // loads and stores.
        unsafe {
            let v = _mm512_loadu_ps(a.as_ptr());
            _mm512_storeu_ps(out[0].as_mut_ptr(), exp(Variant::Infer, v));
            _mm512_storeu_ps(out[1].as_mut_ptr(), sigmoid(Variant::Infer, v));
            _mm512_storeu_ps(out[2].as_mut_ptr(), swish(v));
            _mm512_storeu_ps(out[3].as_mut_ptr(), tanh(v));
        }
        (out[0], out[1], out[2], out[3])
    }
    // SAFETY: avx512f detected above.
    check_all("avx512", &|a| unsafe { lanes(a) });
}

#[cfg(target_arch = "x86_64")]
#[test]
fn avx2_math_is_accurate() {
    use std::arch::x86_64::*;
    if !(std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma"))
    {
        eprintln!("note: no avx2+fma, skipped");
        return;
    }
    #[target_feature(enable = "avx2,fma")]
    fn lanes(a: &[f32; 16]) -> ([f32; 16], [f32; 16], [f32; 16], [f32; 16]) {
        use super::{exp, sigmoid, swish, tanh};
        let mut out = [[0.0f32; 16]; 4];
        for h in 0..2 {
            // SAFETY: avx2 and fma are enabled here; 8 floats at offset 8h
            // of 16-float arrays.
            unsafe {
                let v = _mm256_loadu_ps(a.as_ptr().add(8 * h));
                _mm256_storeu_ps(out[0].as_mut_ptr().add(8 * h), exp(Variant::Infer, v));
                _mm256_storeu_ps(out[1].as_mut_ptr().add(8 * h), sigmoid(Variant::Infer, v));
                _mm256_storeu_ps(out[2].as_mut_ptr().add(8 * h), swish(v));
                _mm256_storeu_ps(out[3].as_mut_ptr().add(8 * h), tanh(v));
            }
        }
        (out[0], out[1], out[2], out[3])
    }
    // SAFETY: avx2 and fma detected above.
    check_all("avx2", &|a| unsafe { lanes(a) });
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

/// Every 65,537th bit pattern (NaNs, infinities, subnormals, both signs)
/// and the accuracy grid, in chunks of 16.
fn pin_chunks() -> Vec<[f32; 16]> {
    let mut xs: Vec<f32> = (0..1u64 << 32)
        .step_by(65_537)
        .map(|b| f32::from_bits(b as u32))
        .collect();
    xs.extend(grid());
    xs.chunks(16)
        .map(|c| {
            let mut a = [0.0f32; 16];
            a[..c.len()].copy_from_slice(c);
            a
        })
        .collect()
}

/// Hashes of `f` over [`pin_chunks`], one per output.
fn pin<const K: usize>(f: &dyn Fn(&[f32; 16]) -> [[f32; 16]; K]) -> [u64; K] {
    let mut h = [0xcbf2_9ce4_8422_2325u64; K];
    for a in pin_chunks() {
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
const PIN_AVX2_INFER: [u64; 4] = [
    0x628e_a77f_be94_e240,
    0xadc8_57a0_3754_24b4,
    0xc8b5_0d7a_1a17_3aef,
    0xf6be_9702_8256_4697,
];
const PIN_AVX512_INFER: [u64; 4] = [
    0x628e_a77f_be94_e240,
    0xf909_d90e_62c7_3d61,
    0x78f2_26be_378c_1f54,
    0x1f30_7046_f848_b095,
];
const PIN_AVX512_TRAIN_FMA: [u64; 2] = [0xe10c_7419_b925_8ae3, 0x3d55_89ca_b2c0_dcab];

#[cfg(target_arch = "x86_64")]
#[test]
fn avx2_bits_are_pinned() {
    use std::arch::x86_64::*;
    if !(std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma"))
    {
        eprintln!("note: no avx2+fma, skipped");
        return;
    }
    #[target_feature(enable = "avx2,fma")]
    fn lanes(a: &[f32; 16]) -> [[f32; 16]; 4] {
        use super::{exp, sigmoid, swish, tanh};
        let mut out = [[0.0f32; 16]; 4];
        for h in 0..2 {
            // SAFETY: avx2 and fma are enabled here; 8 floats at offset 8h
            // of 16-float arrays.
            unsafe {
                let v = _mm256_loadu_ps(a.as_ptr().add(8 * h));
                let r = [
                    exp(Variant::Infer, v),
                    sigmoid(Variant::Infer, v),
                    swish(v),
                    tanh(v),
                ];
                for (o, r) in out.iter_mut().zip(r) {
                    _mm256_storeu_ps(o.as_mut_ptr().add(8 * h), r);
                }
            }
        }
        out
    }
    // SAFETY: avx2 and fma detected above.
    let got = pin(&|a| unsafe { lanes(a) });
    assert_eq!(got, PIN_AVX2_INFER, "avx2 Infer: {got:#x?}");
}

#[cfg(target_arch = "x86_64")]
#[test]
fn avx512_bits_are_pinned() {
    use std::arch::x86_64::*;
    if !std::arch::is_x86_feature_detected!("avx512f") {
        eprintln!("note: no avx512f, skipped");
        return;
    }
    #[target_feature(enable = "avx512f")]
    fn lanes(a: &[f32; 16]) -> [[f32; 16]; 6] {
        use super::{exp, sigmoid, swish, tanh};
        let mut out = [[0.0f32; 16]; 6];
        // SAFETY: avx512f is enabled here; arrays of 16 floats, unaligned
        // loads and stores.
        unsafe {
            let v = _mm512_loadu_ps(a.as_ptr());
            let r = [
                exp(Variant::Infer, v),
                sigmoid(Variant::Infer, v),
                swish(v),
                tanh(v),
                exp(Variant::TrainFma, v),
                sigmoid(Variant::TrainFma, v),
            ];
            for (o, r) in out.iter_mut().zip(r) {
                _mm512_storeu_ps(o.as_mut_ptr(), r);
            }
        }
        out
    }
    // SAFETY: avx512f detected above.
    let got = pin(&|a| unsafe { lanes(a) });
    assert_eq!(got[..4], PIN_AVX512_INFER, "avx512 Infer: {got:#x?}");
    assert_eq!(got[4..], PIN_AVX512_TRAIN_FMA, "avx512 TrainFma: {got:#x?}");
}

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
    }
}
