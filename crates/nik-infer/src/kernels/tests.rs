//! The vectorised exp / sigmoid / tanh of every kernel against f64 libm.

use super::expf;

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
            let clamped = xd.clamp(expf::LO as f64, expf::HI as f64);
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
    check_all("scalar", &|a| {
        (
            a.map(expf::exp),
            a.map(expf::sigmoid),
            a.map(expf::swish),
            a.map(expf::tanh),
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
        use super::avx512::{exp, sigmoid, swish, tanh};
        let mut out = [[0.0f32; 16]; 4];
        // SAFETY: arrays of 16 floats, unaligned loads and stores.
        unsafe {
            let v = _mm512_loadu_ps(a.as_ptr());
            _mm512_storeu_ps(out[0].as_mut_ptr(), exp(v));
            _mm512_storeu_ps(out[1].as_mut_ptr(), sigmoid(v));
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
        use super::avx2::{exp, sigmoid, swish, tanh};
        let mut out = [[0.0f32; 16]; 4];
        for h in 0..2 {
            // SAFETY: 8 floats at offset 8h of 16-float arrays.
            unsafe {
                let v = _mm256_loadu_ps(a.as_ptr().add(8 * h));
                _mm256_storeu_ps(out[0].as_mut_ptr().add(8 * h), exp(v));
                _mm256_storeu_ps(out[1].as_mut_ptr().add(8 * h), sigmoid(v));
                _mm256_storeu_ps(out[2].as_mut_ptr().add(8 * h), swish(v));
                _mm256_storeu_ps(out[3].as_mut_ptr().add(8 * h), tanh(v));
            }
        }
        (out[0], out[1], out[2], out[3])
    }
    // SAFETY: avx2 and fma detected above.
    check_all("avx2", &|a| unsafe { lanes(a) });
}
