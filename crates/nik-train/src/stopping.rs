//! SPEC 3's early-stopping rule, as Keras's `EarlyStopping` counts it.

/// SPEC 3 early stopping on the validation joint MAE: an epoch counts as
/// an improvement only if it beats the last counted value by at least
/// `min_delta` (as Keras does); `patience` epochs in a row without one stop
/// the run. (Which weights are kept — those of the lowest value — is the
/// caller's business, unlike Keras's `restore_best_weights`.)
#[derive(Debug, Clone)]
pub(crate) struct EarlyStopping {
    patience: usize,
    min_delta: f64,
    reference: f64,
    wait: usize,
}

impl EarlyStopping {
    pub(crate) fn new(patience: usize, min_delta: f64) -> EarlyStopping {
        EarlyStopping {
            patience,
            min_delta,
            reference: f64::INFINITY,
            wait: 0,
        }
    }

    /// Feeds one epoch's value; true when training should stop.
    pub(crate) fn update(&mut self, value: f64) -> bool {
        if value < self.reference - self.min_delta {
            self.reference = value;
            self.wait = 0;
            false
        } else {
            self.wait += 1;
            self.wait >= self.patience
        }
    }

    /// Epochs since the last counted improvement.
    pub(crate) fn wait(&self) -> usize {
        self.wait
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn early_stopping_follows_spec_3() {
        // Improvements smaller than min_delta do not reset the count, even
        // though each is a new lowest value.
        let mut s = EarlyStopping::new(3, 0.01);
        assert!(!s.update(1.0)); // first value always counts
        assert!(!s.update(0.995));
        assert!(!s.update(0.991));
        assert_eq!(s.wait(), 2);
        assert!(s.update(0.9905)); // third epoch without a 0.01 improvement
        let mut s = EarlyStopping::new(3, 0.01);
        for v in [1.0, 0.995, 0.989, 0.985, 0.984] {
            assert!(!s.update(v), "{v}"); // 0.989 < 1.0 - 0.01 resets the count
        }
        assert!(s.update(0.980)); // 0.980 is not below 0.989 - 0.01
        let mut s = EarlyStopping::new(2, 0.0);
        assert!(
            !s.update(f64::NAN) && s.update(f64::NAN),
            "NaN never improves"
        );
    }
}
