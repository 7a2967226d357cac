//! Learning-rate schedules (see [`Schedule`]); the constants are the
//! measured choices documented in the crate docs.

use std::f64::consts::PI;

use crate::config::Schedule;

/// One-cycle peak = this factor × the base learning rate (1e-2 for Adam;
/// measured better than 3e-3, 2e-2 and 3e-2 over 170 epochs).
pub const ONE_CYCLE_PEAK_FACTOR: f64 = 10.0;
/// One-cycle: fraction of the steps spent warming up (PyTorch's `pct_start`).
pub const ONE_CYCLE_WARMUP: f64 = 0.3;
/// One-cycle: start rate = peak / this (PyTorch's `div_factor`).
pub const ONE_CYCLE_DIV: f64 = 25.0;
/// One-cycle: final rate = start rate / this (PyTorch's `final_div_factor`).
pub const ONE_CYCLE_FINAL_DIV: f64 = 1e4;
/// Cosine: the rate ends at base / this.
pub const COSINE_END_DIVISOR: f64 = 1000.0;
/// Plateau: the rate before the plateau = this factor × the base rate.
pub const PLATEAU_START_FACTOR: f64 = 3.0;
/// Plateau: epochs without an early-stopping improvement (`min_delta`)
/// that make a plateau.
pub const PLATEAU_PATIENCE: usize = 3;
/// Plateau: the rate is multiplied by this at the plateau...
pub const PLATEAU_DROP: f64 = 0.3;
/// ...and then cosine-annealed over this many epochs...
pub const PLATEAU_ANNEAL_EPOCHS: usize = 40;
/// ...down to (rate after the drop) / this.
pub const PLATEAU_END_DIVISOR: f64 = 1e5;

/// `end + (start - end) / 2 * (1 + cos(pi * pct))`, `pct` clamped to [0, 1].
fn cos_anneal(start: f64, end: f64, pct: f64) -> f64 {
    end + (start - end) / 2.0 * (1.0 + (PI * pct.clamp(0.0, 1.0)).cos())
}

/// The learning rate over a run: [`LrSchedule::lr`] before every batch,
/// [`LrSchedule::end_epoch`] after every epoch.
#[derive(Debug, Clone)]
pub(crate) struct LrSchedule {
    kind: Schedule,
    base: f64,
    steps_per_epoch: usize,
    total_steps: usize,
    /// Plateau: `(first step, rate)` of the annealing, once started.
    anneal: Option<(usize, f64)>,
}

impl LrSchedule {
    /// A schedule for `epochs * steps_per_epoch` batches at base rate `base`.
    pub(crate) fn new(
        kind: Schedule,
        base: f64,
        epochs: usize,
        steps_per_epoch: usize,
    ) -> LrSchedule {
        LrSchedule {
            kind,
            base,
            steps_per_epoch: steps_per_epoch.max(1),
            total_steps: (epochs * steps_per_epoch).max(1),
            anneal: None,
        }
    }

    /// The rate for batch `step` (0-based, counted over the whole run).
    pub(crate) fn lr(&self, step: usize) -> f64 {
        match self.kind {
            Schedule::Constant => self.base,
            Schedule::Cosine => {
                let end = self.base / COSINE_END_DIVISOR;
                cos_anneal(
                    self.base,
                    end,
                    step as f64 / (self.total_steps - 1).max(1) as f64,
                )
            }
            Schedule::OneCycle => {
                // PyTorch OneCycleLR (two phases, cosine): the phases end at
                // steps pct_start * total - 1 and total - 1.
                let peak = ONE_CYCLE_PEAK_FACTOR * self.base;
                let start = peak / ONE_CYCLE_DIV;
                let end = start / ONE_CYCLE_FINAL_DIV;
                let warm_end = ONE_CYCLE_WARMUP * self.total_steps as f64 - 1.0;
                let last = (self.total_steps - 1) as f64;
                let s = step as f64;
                if s <= warm_end {
                    cos_anneal(start, peak, if warm_end > 0.0 { s / warm_end } else { 1.0 })
                } else {
                    cos_anneal(peak, end, (s - warm_end) / (last - warm_end).max(1.0))
                }
            }
            Schedule::ReduceOnPlateau => match self.anneal {
                None => PLATEAU_START_FACTOR * self.base,
                Some((first, rate)) => {
                    let len = (PLATEAU_ANNEAL_EPOCHS * self.steps_per_epoch) as f64;
                    cos_anneal(
                        rate,
                        rate / PLATEAU_END_DIVISOR,
                        step.saturating_sub(first) as f64 / len,
                    )
                }
            },
        }
    }

    /// After an epoch: `stall` is the early-stopping count (epochs since the
    /// last `min_delta` improvement) and `next_step` the next batch's step.
    /// Only the plateau schedule uses them.
    pub(crate) fn end_epoch(&mut self, stall: usize, next_step: usize) {
        if self.kind == Schedule::ReduceOnPlateau
            && self.anneal.is_none()
            && stall >= PLATEAU_PATIENCE
        {
            self.anneal = Some((next_step, PLATEAU_START_FACTOR * self.base * PLATEAU_DROP));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * (1.0 + b.abs())
    }

    #[test]
    fn constant_and_cosine() {
        let c = LrSchedule::new(Schedule::Constant, 0.01, 10, 5);
        assert!((0..50).all(|s| c.lr(s) == 0.01));
        let c = LrSchedule::new(Schedule::Cosine, 0.001, 10, 5);
        assert!(close(c.lr(0), 0.001));
        assert!(close(c.lr(49), 1e-6));
        // Midpoint of the cosine: (start + end) / 2.
        let m = LrSchedule::new(Schedule::Cosine, 0.001, 1, 3);
        assert!(close(m.lr(1), (0.001 + 1e-6) / 2.0));
        assert!((1..50).all(|s| c.lr(s) < c.lr(s - 1)));
    }

    #[test]
    fn one_cycle_matches_pytorch_shape() {
        // 100 steps, base 1e-3: peak 1e-2 at step 29 (0.3 * 100 - 1), start
        // 1e-2 / 25, end 1e-2 / 25 / 1e4; rising, then falling.
        let s = LrSchedule::new(Schedule::OneCycle, 0.001, 10, 10);
        assert!(close(s.lr(0), 0.01 / 25.0));
        assert!(close(s.lr(29), 0.01));
        assert!(close(s.lr(99), 0.01 / 25.0 / 1e4));
        assert!((1..=29).all(|k| s.lr(k) > s.lr(k - 1)));
        assert!((30..100).all(|k| s.lr(k) < s.lr(k - 1)));
        // Step 10 of the warm-up: PyTorch's cosine at pct = 10 / 29.
        let want = 0.01 + (0.01 / 25.0 - 0.01) / 2.0 * (1.0 + (PI * 10.0 / 29.0).cos());
        assert!(close(s.lr(10), want));
    }

    #[test]
    fn plateau_anneals_after_a_stall() {
        let mut s = LrSchedule::new(Schedule::ReduceOnPlateau, 0.001, 100, 10);
        for (epoch, stall) in [0, 1, 2, 0, 1, 2].into_iter().enumerate() {
            s.end_epoch(stall, 10 * (epoch + 1));
            assert!(close(s.lr(10 * (epoch + 1)), 0.003), "epoch {epoch}");
        }
        s.end_epoch(3, 70); // the plateau: drop to 0.3 x 0.003, then anneal
        assert!(close(s.lr(70), 0.0009));
        let half = 70 + PLATEAU_ANNEAL_EPOCHS * 10 / 2;
        assert!(close(
            s.lr(half),
            (0.0009 + 0.0009 / PLATEAU_END_DIVISOR) / 2.0
        ));
        let end = 70 + PLATEAU_ANNEAL_EPOCHS * 10;
        assert!(close(s.lr(end), 0.0009 / PLATEAU_END_DIVISOR));
        assert!(close(s.lr(end + 500), 0.0009 / PLATEAU_END_DIVISOR));
        assert!((71..=end).all(|k| s.lr(k) < s.lr(k - 1)));
        // Later stalls do not restart it; other schedules ignore stalls.
        s.end_epoch(9, 500);
        assert!(close(s.lr(70), 0.0009));
        let mut c = LrSchedule::new(Schedule::Constant, 0.001, 10, 10);
        c.end_epoch(9, 10);
        assert_eq!(c.lr(10), 0.001);
    }
}
