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
    let mut rng = Pcg32::seed_from_u64(BOOTSTRAP_SEED);
    let n = values.len();
    let mut means: Vec<f64> = (0..resamples)
        .filter_map(|_| {
            let draw: Vec<f64> = (0..n).map(|_| values[(rng.next_u32() as usize) % n]).collect();
            iqm(&draw)
        })
        .collect();
    means.sort_by(f64::total_cmp);
    Some((nearest(&means, 0.025), nearest(&means, 0.975)))
}

/// The RNG seed of every bootstrap here: an interval is the same on every run.
pub const BOOTSTRAP_SEED: u64 = 0xB007_57A9;

/// The `q`-quantile of sorted `x` by the nearest rank (the bootstrap's percentiles).
fn nearest(sorted: &[f64], q: f64) -> f64 {
    sorted[((q * (sorted.len() - 1) as f64).round() as usize).min(sorted.len() - 1)]
}

/// One stratified resample of `runs` (a seed's test episodes each): the seeds drawn with
/// replacement, then within each drawn seed its episodes drawn with replacement.
fn resample(runs: &[Vec<f64>], rng: &mut Pcg32) -> Vec<Vec<f64>> {
    let n = runs.len();
    (0..n)
        .map(|_| {
            let run = &runs[(rng.next_u32() as usize) % n];
            let m = run.len();
            (0..m).map(|_| run[(rng.next_u32() as usize) % m]).collect()
        })
        .collect()
}

/// The IQM over every (seed, episode) pair of `runs` (one seed's per-episode scores each), as
/// rliable pools runs and tasks; `None` when there is none.
pub fn iqm_pooled(runs: &[Vec<f64>]) -> Option<f64> {
    iqm(&runs.concat())
}

/// The 95% stratified-bootstrap interval of [`iqm_pooled`]: `resamples` draws of [`resample`]
/// (seeds, then episodes within each seed) from the RNG seed `seed`, the 2.5th and 97.5th
/// percentiles of their pooled IQMs. `None` when there is nothing to draw.
pub fn iqm_pooled_interval(runs: &[Vec<f64>], resamples: usize, seed: u64) -> Option<(f64, f64)> {
    if runs.is_empty() || runs.iter().any(Vec::is_empty) || resamples == 0 {
        return None;
    }
    let mut rng = Pcg32::seed_from_u64(seed);
    let mut iqms: Vec<f64> = (0..resamples).filter_map(|_| iqm_pooled(&resample(runs, &mut rng))).collect();
    iqms.sort_by(f64::total_cmp);
    Some((nearest(&iqms, 0.025), nearest(&iqms, 0.975)))
}

/// The performance profile of `runs`: for each threshold, the share of (seed, episode) pairs
/// whose score is above it (Agarwal et al.'s run-score distribution).
pub fn profile(runs: &[Vec<f64>], thresholds: &[f64]) -> Vec<f64> {
    let mut all = runs.concat();
    all.sort_by(f64::total_cmp);
    let n = all.len().max(1) as f64;
    thresholds.iter().map(|&t| (all.len() - all.partition_point(|&v| v <= t)) as f64 / n).collect()
}

/// [`profile`] with its 95% stratified-bootstrap band at each threshold: (share, lo, hi).
pub fn profile_band(
    runs: &[Vec<f64>],
    thresholds: &[f64],
    resamples: usize,
    seed: u64,
) -> Vec<(f64, f64, f64)> {
    let point = profile(runs, thresholds);
    if runs.is_empty() || runs.iter().any(Vec::is_empty) || resamples == 0 {
        return point.iter().map(|&p| (p, p, p)).collect();
    }
    let mut rng = Pcg32::seed_from_u64(seed);
    let mut draws: Vec<Vec<f64>> = vec![Vec::with_capacity(resamples); thresholds.len()];
    for _ in 0..resamples {
        for (d, p) in draws.iter_mut().zip(profile(&resample(runs, &mut rng), thresholds)) {
            d.push(p);
        }
    }
    point
        .iter()
        .zip(&mut draws)
        .map(|(&p, d)| {
            d.sort_by(f64::total_cmp);
            (p, nearest(d, 0.025), nearest(d, 0.975))
        })
        .collect()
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

    /// Two seeds, each the same score on every episode (a and b): a resample holds a twice
    /// (1/4), b twice (1/4) or one of each (1/2, pooled IQM (a + b) / 2), so the interval is
    /// exactly [a, b]; the middle resamples are half of all.
    #[test]
    fn the_stratified_interval_of_two_constant_seeds_is_their_span() {
        let runs = vec![vec![1.0; 8], vec![2.0; 8]];
        assert_eq!(iqm_pooled(&runs), Some(1.5));
        assert_eq!(iqm_pooled_interval(&runs, 4000, BOOTSTRAP_SEED), Some((1.0, 2.0)));
        let mut rng = Pcg32::seed_from_u64(7);
        let middle = (0..4000).filter(|_| iqm_pooled(&resample(&runs, &mut rng)) == Some(1.5)).count();
        assert!((1850..=2150).contains(&middle), "{middle} of 4000 resamples mix the seeds");
        assert_eq!(iqm_pooled_interval(&vec![vec![0.5; 5]; 3], 100, 1), Some((0.5, 0.5)));
    }

    /// One seed: only its episodes are resampled. Episodes 0..=63 (IQM 31.5): the interval is
    /// about 31.5 +- 1.96 x 3.19, the 25%-trimmed mean's standard error from the winsorized
    /// variance (sqrt(162.75) / (0.5 sqrt(64))), and the same on every call of one seed.
    #[test]
    fn the_stratified_interval_of_one_seed_resamples_its_episodes_and_is_seeded() {
        let runs = vec![(0..64).map(f64::from).collect::<Vec<_>>()];
        let (lo, hi) = iqm_pooled_interval(&runs, 2000, BOOTSTRAP_SEED).unwrap();
        let half = 1.96 * 162.75f64.sqrt() / 4.0;
        assert!((lo - (31.5 - half)).abs() < 1.5 && (hi - (31.5 + half)).abs() < 1.5, "[{lo}, {hi}]");
        assert_eq!(iqm_pooled_interval(&runs, 2000, BOOTSTRAP_SEED), Some((lo, hi)));
        assert_ne!(iqm_pooled_interval(&runs, 2000, 2), Some((lo, hi)), "another seed, other draws");
    }

    #[test]
    fn the_profile_falls_from_one_to_zero_at_the_scores() {
        let runs = vec![vec![0.5, 1.0], vec![1.5, 2.0]];
        assert_eq!(profile(&runs, &[0.0, 0.5, 0.75, 1.9, 2.0]), [1.0, 0.75, 0.75, 0.25, 0.0]);
        let band = profile_band(&runs, &[0.0, 1.2, 2.0], 500, BOOTSTRAP_SEED);
        assert_eq!((band[0], band[2]), ((1.0, 1.0, 1.0), (0.0, 0.0, 0.0)));
        let (p, lo, hi) = band[1];
        assert!(p == 0.5 && lo < p && p < hi && lo >= 0.0 && hi <= 1.0, "{:?}", band[1]);
    }
}
