//! The uncertainty of what a report prints: Wilson score intervals for success rates, a seeded
//! bootstrap over objects for the difference of two models' rates, and agreement with labels
//! (precision, recall, Cohen's κ) with its n.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::report::agreement::Confusion;

/// z of a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// A rate with its n and 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rate {
    pub n: u64,
    pub rate: f64,
    /// Wilson score interval, 95 %.
    pub low: f64,
    pub high: f64,
}

impl Rate {
    /// `successes` of `n`; `None` when `n` is 0 (no rate, rather than 0 %).
    pub fn of(successes: u64, n: u64) -> Option<Rate> {
        let (low, high) = wilson(successes, n, Z95)?;
        Some(Rate { n, rate: successes as f64 / n as f64, low, high })
    }
}

/// The Wilson score interval of `successes` in `n` trials at `z` standard errors.
pub fn wilson(successes: u64, n: u64, z: f64) -> Option<(f64, f64)> {
    if n == 0 || successes > n {
        return None;
    }
    let (n, p) = (n as f64, successes as f64 / n as f64);
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    // At 0 and n successes the bounds are 0 and 1 exactly (the formula leaves a rounding error).
    let low = if p == 0.0 { 0.0 } else { (centre - half).max(0.0) };
    let high = if p == 1.0 { 1.0 } else { (centre + half).min(1.0) };
    Some((low, high))
}

/// One object's count in each of two models' runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedObject {
    pub a: (u64, u64),
    pub b: (u64, u64),
}

/// The difference of two pooled success rates (a − b) over the objects both evaluated, with a
/// percentile bootstrap interval: objects drawn with replacement, `resamples` times, seeded.
/// `None` for fewer than two objects, over which no interval can be drawn.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Difference {
    pub objects: usize,
    pub difference: f64,
    pub low: f64,
    pub high: f64,
    pub resamples: usize,
    pub seed: u64,
}

pub fn bootstrap_difference(objects: &[PairedObject], resamples: usize, seed: u64) -> Option<Difference> {
    if objects.len() < 2 {
        return None;
    }
    let pooled = |picked: &mut dyn Iterator<Item = &PairedObject>| {
        let (mut a, mut b) = ((0u64, 0u64), (0u64, 0u64));
        for o in picked {
            (a.0, a.1, b.0, b.1) = (a.0 + o.a.0, a.1 + o.a.1, b.0 + o.b.0, b.1 + o.b.1);
        }
        (a.1 > 0 && b.1 > 0).then(|| a.0 as f64 / a.1 as f64 - b.0 as f64 / b.1 as f64)
    };
    let difference = pooled(&mut objects.iter())?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draws: Vec<f64> = (0..resamples)
        .filter_map(|_| pooled(&mut (0..objects.len()).map(|_| &objects[rng.random_range(0..objects.len())]).collect::<Vec<_>>().into_iter()))
        .collect();
    draws.sort_by(f64::total_cmp);
    let at = |q: f64| draws[((q * (draws.len() - 1) as f64).round() as usize).min(draws.len() - 1)];
    (!draws.is_empty()).then(|| Difference { objects: objects.len(), difference, low: at(0.025), high: at(0.975), resamples, seed })
}

/// A figure with its 95 % percentile bootstrap interval; no interval over fewer than two units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    pub value: f64,
    pub interval: Option<[f64; 2]>,
}

/// Accuracy, balanced accuracy and Cohen's κ of two verdict sets, pooled over units (objects,
/// or single grasps) with intervals from resampling the units: grasps of one object are not
/// independent, so a comparison over objects draws objects.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AgreementFigures {
    pub grasps: u64,
    /// What the interval resamples: `objects` or `grasps`, and how many.
    pub resampled: Resampled,
    pub units: usize,
    pub accuracy: Estimate,
    /// Null when one verdict is absent from the reference.
    pub balanced_accuracy: Option<Estimate>,
    /// Null when chance agreement is 1.
    pub cohen_kappa: Option<Estimate>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Resampled {
    Objects,
    Grasps,
}

/// The resamples and seed of every agreement interval.
pub const AGREEMENT_RESAMPLES: usize = 1000;
pub const AGREEMENT_SEED: u64 = 0;

impl AgreementFigures {
    pub fn of(units: &[Confusion], resampled: Resampled) -> Option<AgreementFigures> {
        let mut pooled = Confusion::default();
        units.iter().for_each(|u| pooled.merge(u));
        let agreement = pooled.agreement()?;
        let mut rng = ChaCha8Rng::seed_from_u64(AGREEMENT_SEED);
        let mut draws: [Vec<f64>; 3] = Default::default();
        if units.len() >= 2 {
            for _ in 0..AGREEMENT_RESAMPLES {
                let mut c = Confusion::default();
                (0..units.len()).for_each(|_| c.merge(&units[rng.random_range(0..units.len())]));
                let Some(a) = c.agreement() else { continue };
                draws[0].push(a.accuracy);
                draws[1].extend(a.balanced_accuracy);
                draws[2].extend(cohen_kappa(&c));
            }
        }
        let [accuracy, balanced, kappa] = draws.map(percentile_interval);
        Some(AgreementFigures {
            grasps: pooled.total(),
            resampled,
            units: units.len(),
            accuracy: Estimate { value: agreement.accuracy, interval: accuracy },
            balanced_accuracy: agreement.balanced_accuracy.map(|value| Estimate { value, interval: balanced }),
            cohen_kappa: cohen_kappa(&pooled).map(|value| Estimate { value, interval: kappa }),
        })
    }
}

/// The 2.5th and 97.5th percentiles of the draws.
fn percentile_interval(mut draws: Vec<f64>) -> Option<[f64; 2]> {
    if draws.is_empty() {
        return None;
    }
    draws.sort_by(f64::total_cmp);
    let at = |q: f64| draws[((q * (draws.len() - 1) as f64).round() as usize).min(draws.len() - 1)];
    Some([at(0.025), at(0.975)])
}

/// Agreement of simulated verdicts with labels, each figure with the n it is computed over.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LabelAgreement {
    /// Labelled grasps.
    pub n: u64,
    pub balanced_accuracy: Option<f64>,
    /// Of the simulated successes, how many are labelled good (n: simulated successes).
    pub precision: Option<Rate>,
    /// Of the labelled-good grasps, how many are simulated successes (n: labelled good).
    pub recall: Option<Rate>,
    pub cohen_kappa: Option<f64>,
}

impl LabelAgreement {
    pub fn of(c: &Confusion) -> Option<LabelAgreement> {
        let n = c.total();
        (n > 0).then(|| LabelAgreement {
            n,
            balanced_accuracy: c.agreement().and_then(|a| a.balanced_accuracy),
            precision: Rate::of(c.true_positive, c.true_positive + c.false_positive),
            recall: Rate::of(c.true_positive, c.true_positive + c.false_negative),
            cohen_kappa: cohen_kappa(c),
        })
    }
}

/// Cohen's κ = (p_o − p_e) / (1 − p_e), p_e the agreement expected from the two success rates
/// alone; `None` when chance agreement is total (one verdict everywhere in both).
pub fn cohen_kappa(c: &Confusion) -> Option<f64> {
    let n = c.total() as f64;
    if n == 0.0 {
        return None;
    }
    let observed = (c.true_positive + c.true_negative) as f64 / n;
    let a_yes = (c.true_positive + c.false_positive) as f64 / n;
    let b_yes = (c.true_positive + c.false_negative) as f64 / n;
    let chance = a_yes * b_yes + (1.0 - a_yes) * (1.0 - b_yes);
    (chance < 1.0).then(|| (observed - chance) / (1.0 - chance))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_the_closed_form_at_the_edges() {
        // 0 of 10: [0, z²/(n+z²)].
        let (low, high) = wilson(0, 10, Z95).unwrap();
        assert_eq!(low, 0.0);
        assert!((high - Z95 * Z95 / (10.0 + Z95 * Z95)).abs() < 1e-12, "{high}");
        assert_eq!(wilson(0, 0, Z95), None);
        let r = Rate::of(7, 10).unwrap();
        assert!(r.low < 0.7 && 0.7 < r.high);
    }

    #[test]
    fn the_bootstrap_is_seeded_and_brackets_the_difference() {
        let objects: Vec<PairedObject> = (0..12).map(|i| PairedObject { a: (8 + i % 3, 12), b: (5 + i % 4, 12) }).collect();
        let d = bootstrap_difference(&objects, 1000, 7).unwrap();
        assert_eq!(d, bootstrap_difference(&objects, 1000, 7).unwrap());
        assert!(d.low < d.difference && d.difference < d.high && d.low > 0.0, "{d:?}");
    }

    #[test]
    fn agreement_intervals_resample_units_and_contain_the_pooled_figure() {
        let unit = |tp, fp, tn, fn_| Confusion { true_positive: tp, false_positive: fp, true_negative: tn, false_negative: fn_ };
        let units = [unit(8, 1, 9, 2), unit(5, 3, 10, 2), unit(9, 0, 7, 4), unit(6, 2, 11, 1)];
        let figures = AgreementFigures::of(&units, Resampled::Objects).unwrap();
        assert_eq!((figures.grasps, figures.units), (80, 4));
        assert!((figures.accuracy.value - 65.0 / 80.0).abs() < 1e-12);
        for e in [figures.accuracy, figures.balanced_accuracy.unwrap(), figures.cohen_kappa.unwrap()] {
            let [low, high] = e.interval.unwrap();
            assert!(low <= e.value && e.value <= high && low < high, "{e:?}");
        }
        // One unit: the figure, no interval.
        let one = AgreementFigures::of(&units[..1], Resampled::Objects).unwrap();
        assert_eq!(one.accuracy.interval, None);
        assert_eq!(AgreementFigures::of(&[], Resampled::Grasps), None);
    }
}
