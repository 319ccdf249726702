//! Agreement between simulated verdicts and dataset labels: confusion matrix, accuracy and
//! balanced accuracy (mean of the true-positive and true-negative rates).

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Confusion {
    /// Simulated success, labelled success.
    pub true_positive: u64,
    /// Simulated success, labelled failure.
    pub false_positive: u64,
    pub true_negative: u64,
    pub false_negative: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Agreement {
    pub confusion: Confusion,
    pub accuracy: f64,
    /// Null when one class is absent from the labels.
    pub balanced_accuracy: Option<f64>,
}

impl Confusion {
    pub fn add(&mut self, predicted: bool, label: bool) {
        match (predicted, label) {
            (true, true) => self.true_positive += 1,
            (true, false) => self.false_positive += 1,
            (false, false) => self.true_negative += 1,
            (false, true) => self.false_negative += 1,
        }
    }

    pub fn merge(&mut self, other: &Confusion) {
        self.true_positive += other.true_positive;
        self.false_positive += other.false_positive;
        self.true_negative += other.true_negative;
        self.false_negative += other.false_negative;
    }

    pub fn total(&self) -> u64 {
        self.true_positive + self.false_positive + self.true_negative + self.false_negative
    }

    pub fn agreement(&self) -> Option<Agreement> {
        let total = self.total();
        if total == 0 {
            return None;
        }
        let positives = self.true_positive + self.false_negative;
        let negatives = self.true_negative + self.false_positive;
        let balanced_accuracy =
            (positives > 0 && negatives > 0).then(|| 0.5 * (self.true_positive as f64 / positives as f64 + self.true_negative as f64 / negatives as f64));
        Some(Agreement { confusion: *self, accuracy: (self.true_positive + self.true_negative) as f64 / total as f64, balanced_accuracy })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balanced_accuracy_weights_classes_equally() {
        let mut c = Confusion::default();
        // 9 positives all right, 1 negative wrong: accuracy 0.9, balanced 0.5.
        for _ in 0..9 {
            c.add(true, true);
        }
        c.add(true, false);
        let a = c.agreement().unwrap();
        assert!((a.accuracy - 0.9).abs() < 1e-12);
        assert!((a.balanced_accuracy.unwrap() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn single_class_has_no_balanced_accuracy() {
        let mut c = Confusion::default();
        c.add(true, true);
        assert_eq!(c.agreement().unwrap().balanced_accuracy, None);
        assert_eq!(Confusion::default().agreement(), None);
    }
}
