//! nik's sine and cosine against libm (glibc's, which is within an ulp of
//! the true values): within 1 ulp for values not near a zero, within 2⁻⁵³
//! absolute near the zeros, exact at 0, and libm's own answer beyond the
//! reduced range and for non-finite input.

use nik_kinematics::trig::{REDUCED_MAX, sin_cos};

mod common;
use common::Rng;

/// The error of `got` against libm's `want`: in ulps of `want` when
/// |want| ≥ 2⁻⁴ (where 1 ulp is a fair bound), else absolute.
fn check(x: f64, got: f64, want: f64, what: &str) {
    if want.abs() >= 0.0625 {
        let ulp = f64::EPSILON * want.abs().max(f64::MIN_POSITIVE);
        let ulps = (got - want).abs() / ulp;
        assert!(
            ulps <= 1.0,
            "{what}({x:e}) = {got:e}, libm {want:e}: {ulps} ulp"
        );
    } else {
        assert!(
            (got - want).abs() <= f64::EPSILON / 2.0,
            "{what}({x:e}) = {got:e}, libm {want:e}: |diff| {:e}",
            (got - want).abs()
        );
    }
}

#[test]
fn within_an_ulp_of_libm_over_the_joint_range_and_beyond() {
    let mut rng = Rng(3);
    let mut worst = 0.0f64;
    for scale in [1e-6, 0.1, 1.0, 4.0, 8.0, 100.0, 1e4, REDUCED_MAX] {
        for _ in 0..200_000 {
            let x = (rng.unit() - 0.5) * 2.0 * scale;
            let (s, c) = sin_cos(x);
            let (ws, wc) = x.sin_cos();
            check(x, s, ws, "sin");
            check(x, c, wc, "cos");
            worst = worst.max((s - ws).abs()).max((c - wc).abs());
        }
    }
    println!("worst absolute difference from libm: {worst:e}");
}

#[test]
fn near_multiples_of_a_quarter_turn() {
    for k in -400i32..=400 {
        let centre = k as f64 * std::f64::consts::FRAC_PI_2;
        let mut x = centre;
        for _ in 0..20 {
            let (s, c) = sin_cos(x);
            let (ws, wc) = x.sin_cos();
            check(x, s, ws, "sin");
            check(x, c, wc, "cos");
            x = x.next_up();
        }
    }
}

#[test]
fn exact_where_it_must_be_and_libm_outside_the_range() {
    assert_eq!(sin_cos(0.0), (0.0, 1.0));
    assert_eq!(sin_cos(-0.0).1, 1.0);
    for x in [REDUCED_MAX * 1.5, -1e300, f64::INFINITY, f64::NEG_INFINITY] {
        let (s, c) = sin_cos(x);
        let (ws, wc) = x.sin_cos();
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (ws.to_bits(), wc.to_bits()),
            "{x}"
        );
    }
    let (s, c) = sin_cos(f64::NAN);
    assert!(s.is_nan() && c.is_nan());
}
