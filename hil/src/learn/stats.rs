//! Scores over seeds as the RL field reports them: the interquartile mean
//! (robust to one lucky or broken seed) with a percentile bootstrap
//! confidence interval over the seeds (Agarwal et al., "Deep RL at the edge
//! of the statistical precipice", NeurIPS 2021).

use controller::rand_core::{RngCore, SeedableRng};
use rand_pcg::Pcg32;

/// The interquartile mean: the mean of the values left once the lowest and
/// the highest quarter (`floor(n / 4)` each) are dropped; `None` when empty.
pub fn iqm(values: &[f64]) -> Option<f64> {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let cut = sorted.len() / 4;
    let kept = sorted.get(cut..sorted.len() - cut)?;
    (!kept.is_empty()).then(|| kept.iter().sum::<f64>() / kept.len() as f64)
}

/// The 95% percentile bootstrap interval of the IQM: `resamples` draws of
/// the seeds with replacement (from a fixed RNG seed, so the interval is
/// reproducible), the 2.5th and 97.5th percentiles of their IQMs.
pub fn iqm_interval(values: &[f64], resamples: usize) -> Option<(f64, f64)> {
    if values.is_empty() || resamples == 0 {
        return None;
    }
    let mut rng = Pcg32::seed_from_u64(0xB007_57A9);
    let n = values.len();
    let mut means: Vec<f64> = (0..resamples)
        .filter_map(|_| {
            let draw: Vec<f64> = (0..n).map(|_| values[(rng.next_u32() as usize) % n]).collect();
            iqm(&draw)
        })
        .collect();
    means.sort_by(f64::total_cmp);
    let at = |q: f64| means[((q * (means.len() - 1) as f64).round() as usize).min(means.len() - 1)];
    Some((at(0.025), at(0.975)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_iqm_drops_a_quarter_each_side() {
        // Ten seeds: the two lowest and the two highest are dropped.
        let v = [0.0, 100.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, -50.0, 7.0];
        assert_eq!(iqm(&v), Some((1.0 + 2.0 + 3.0 + 4.0 + 5.0 + 6.0) / 6.0));
        assert_eq!(iqm(&[2.0, 4.0]), Some(3.0));
        assert_eq!(iqm(&[]), None);
    }

    #[test]
    fn the_interval_holds_the_iqm_and_shrinks_to_a_point_for_equal_seeds() {
        let v: Vec<f64> = (0..10).map(|i| 1.0 + 0.01 * f64::from(i)).collect();
        let (lo, hi) = iqm_interval(&v, 2000).unwrap();
        let m = iqm(&v).unwrap();
        assert!(lo < m && m < hi && lo >= 1.0 && hi <= 1.09, "[{lo}, {hi}] around {m}");
        assert_eq!(iqm_interval(&[0.5; 10], 500), Some((0.5, 0.5)));
        assert_eq!(iqm_interval(&v, 2000), Some((lo, hi)), "a fixed RNG: the same interval");
    }
}
