//! The training losses' f64 references (hand formulas), for tests and
//! reporting; the engines' own forms are [`crate::cpu`]'s kernels and, with
//! the `gpu` feature, burn tensor functions.

use std::f64::consts::LN_2;

use crate::config::LossKind;

/// The loss of an error `e = pred - target` (hand formulas, f64).
pub fn loss_reference(kind: LossKind, e: f64) -> f64 {
    match kind {
        LossKind::Mse => e * e,
        LossKind::Mae => e.abs(),
        LossKind::Huber => {
            if e.abs() <= 1.0 {
                0.5 * e * e
            } else {
                e.abs() - 0.5
            }
        }
        LossKind::LogCosh => {
            let a = e.abs();
            a + (-2.0 * a).exp().ln_1p() - LN_2
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn losses_have_their_hand_values() {
        // huber(0.5) = 0.5², /2; huber(-3) = 3 - 1/2; log cosh(1) = ln(cosh 1).
        assert_eq!(loss_reference(LossKind::Mse, -3.0), 9.0);
        assert_eq!(loss_reference(LossKind::Mae, -3.0), 3.0);
        assert_eq!(loss_reference(LossKind::Huber, 0.5), 0.125);
        assert_eq!(loss_reference(LossKind::Huber, -3.0), 2.5);
        assert!((loss_reference(LossKind::LogCosh, 1.0) - 1f64.cosh().ln()).abs() < 1e-15);
        // Stable where cosh overflows f64.
        assert!((loss_reference(LossKind::LogCosh, 800.0) - (800.0 - LN_2)).abs() < 1e-12);
    }
}
