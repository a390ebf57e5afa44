//! The ceiling of a state space: the best greedy policy it can express (one window a row),
//! searched on the validation set and scored on the test set, so a learner's shortfall can be
//! told apart from its state space's.
//!
//! The search is exhaustive when the rows allow it ([`Search::exhaustive_limit`] policies), else
//! coordinate ascent: each pass tries every window of every row in turn, the others held, and
//! keeps one only when it is strictly better; it ends after a pass that changes nothing. It
//! starts from several policies (a table's, the human window's, random ones) and keeps the best
//! on validation. Every evaluation is deterministic, and ties go to the lower window index, so a
//! search is the same on any number of threads.

use super::{EpisodeSet, Score, TrainError};
use controller::{DefaultFixed, QTable, QValue, StateSpace, Window, ACTIONS, MAX_STATES};
use rand_pcg::Pcg32;
use rayon::prelude::*;
use serde::Serialize;

/// How far to search.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Search {
    /// Random starting policies besides the given ones.
    pub random_starts: usize,
    /// Their RNG's seed.
    pub seed: u64,
    /// Coordinate-ascent passes at most, per start.
    pub max_passes: usize,
    /// Search every policy when there are at most this many.
    pub exhaustive_limit: u64,
}

impl Default for Search {
    fn default() -> Self {
        Search { random_starts: 4, seed: 1, max_passes: 10, exhaustive_limit: 1 << 12 }
    }
}

/// One search's end: the policy (a choice per row), its value, and the evaluations it took.
#[derive(Clone, Debug, PartialEq)]
pub struct Found {
    /// The chosen index of every row.
    pub policy: Vec<usize>,
    /// Its value.
    pub value: f64,
    /// Policies evaluated.
    pub evaluations: u64,
}

/// The best of `candidates` by `value` (the first among equals).
fn best_of(
    candidates: Vec<Vec<usize>>,
    value: &(dyn Fn(&[usize]) -> f64 + Sync),
) -> Option<(Vec<usize>, f64)> {
    let values: Vec<f64> = candidates.par_iter().map(|p| value(p)).collect();
    let mut best: Option<(usize, f64)> = None;
    for (i, &v) in values.iter().enumerate() {
        if best.is_none_or(|(_, b)| v > b) {
            best = Some((i, v));
        }
    }
    best.and_then(|(i, v)| candidates.into_iter().nth(i).map(|p| (p, v)))
}

/// Coordinate ascent over `rows` (the others keep `start`'s choice), `choices` per row.
pub fn coordinate_ascent(
    rows: &[usize],
    choices: usize,
    start: Vec<usize>,
    max_passes: usize,
    value: &(dyn Fn(&[usize]) -> f64 + Sync),
) -> Found {
    let mut value_now = value(&start);
    let (mut policy, mut evaluations) = (start, 1u64);
    for _ in 0..max_passes {
        let mut changed = false;
        for &row in rows {
            let others: Vec<Vec<usize>> = (0..choices)
                .filter(|&c| c != policy[row])
                .map(|c| {
                    let mut p = policy.clone();
                    p[row] = c;
                    p
                })
                .collect();
            evaluations += others.len() as u64;
            if let Some((p, v)) = best_of(others, value).filter(|(_, v)| *v > value_now) {
                (policy, value_now, changed) = (p, v, true);
            }
        }
        if !changed {
            break;
        }
    }
    Found { policy, value: value_now, evaluations }
}

/// Every policy over `rows` (the others keep `base`'s choice): `choices ^ rows.len()` of them.
pub fn exhaustive(
    rows: &[usize],
    choices: usize,
    base: Vec<usize>,
    value: &(dyn Fn(&[usize]) -> f64 + Sync),
) -> Found {
    let count = choices.pow(rows.len() as u32);
    let all: Vec<Vec<usize>> = (0..count)
        .map(|mut n| {
            let mut p = base.clone();
            for &row in rows {
                p[row] = n % choices;
                n /= choices;
            }
            p
        })
        .collect();
    let (policy, value) = best_of(all, value).unwrap_or((base, f64::NEG_INFINITY));
    Found { policy, value, evaluations: count as u64 }
}

/// A starting policy, named.
#[derive(Clone, Debug)]
pub struct Start {
    /// What it is (`table`, `human`, `random 1`, ...).
    pub name: String,
    /// Its window per row.
    pub windows: Vec<Window>,
}

/// One start's search.
#[derive(Clone, Debug, Serialize)]
pub struct Climb {
    /// The start's name.
    pub start: String,
    /// The start's ratio on the validation set.
    pub start_validation_ratio: f64,
    /// Where the search ended: its window per row.
    pub windows: Vec<String>,
    /// Its ratio on the validation set.
    pub validation_ratio: f64,
    /// Policies evaluated.
    pub evaluations: u64,
}

/// The ceiling of a state space on a family.
#[derive(Clone, Debug, Serialize)]
pub struct Optimum {
    /// The rows' names (row order).
    pub rows: Vec<String>,
    /// Whether every policy was tried.
    pub exhaustive: bool,
    /// Every start's search.
    pub climbs: Vec<Climb>,
    /// The best on the validation set: its window per row.
    pub windows: Vec<String>,
    /// Its scores on the test set: the ceiling.
    pub test: Score,
}

/// A table whose greedy window in row `r` is `windows[r]` (value one there, zero elsewhere).
pub fn table_of(windows: &[Window]) -> QTable<DefaultFixed, MAX_STATES> {
    let mut values = [[DefaultFixed::ZERO; ACTIONS]; MAX_STATES];
    for (row, w) in values.iter_mut().zip(windows) {
        row[w.index()] = DefaultFixed::from_f64(1.0);
    }
    QTable::from_values(values)
}

fn windows_of(policy: &[usize]) -> Vec<Window> {
    policy.iter().map(|&i| Window::from_index(i).unwrap_or_default()).collect()
}

/// The greedy window of every row of `table`.
pub fn greedy_windows<V: QValue>(space: StateSpace, table: &QTable<V, MAX_STATES>) -> Vec<Window> {
    (0..space.count()).map(|r| table.greedy(r).unwrap_or_default()).collect()
}

/// The ceiling of `space`: searched from `starts` (and [`Search::random_starts`] random policies)
/// on `validation`, the best there scored on `test`. `progress` is told each start's end.
pub fn optimum(
    space: StateSpace,
    validation: &EpisodeSet,
    test: &EpisodeSet,
    mut starts: Vec<Start>,
    search: Search,
    progress: impl Fn(usize),
) -> Result<Optimum, TrainError> {
    let rows = space.count();
    // The "none" row's window places nothing (no neuron fires): only the others are searched.
    let searched: Vec<usize> = (0..rows).filter(|&r| r != space.none_index()).collect();
    let mut rng = <Pcg32 as controller::rand_core::SeedableRng>::seed_from_u64(search.seed);
    for k in 1..=search.random_starts {
        let windows = (0..rows)
            .map(|_| {
                Window::from_index(controller::rand_core::RngCore::next_u32(&mut rng) as usize % ACTIONS)
            })
            .map(Option::unwrap_or_default)
            .collect();
        starts.push(Start { name: format!("random {k}"), windows });
    }
    let human_mean = validation.human_mean();
    let value = |policy: &[usize]| -> f64 {
        let dz = validation.greedy_dz(space, &table_of(&windows_of(policy)));
        // A policy whose episode leaves the model is never the best.
        dz.map_or(f64::NEG_INFINITY, |dz| dz.iter().sum::<f64>() / dz.len().max(1) as f64 / human_mean)
    };
    let policies = (ACTIONS as u64).checked_pow(searched.len() as u32);
    let every = policies.is_some_and(|n| n <= search.exhaustive_limit);
    let mut climbs = Vec::new();
    let mut best: Option<(Vec<usize>, f64)> = None;
    for (k, start) in starts.iter().enumerate() {
        let policy: Vec<usize> = start.windows.iter().map(|w| w.index()).collect();
        let start_value = value(&policy);
        let found = if every {
            exhaustive(&searched, ACTIONS, policy, &value)
        } else {
            coordinate_ascent(&searched, ACTIONS, policy, search.max_passes, &value)
        };
        if best.as_ref().is_none_or(|(_, b)| found.value > *b) {
            best = Some((found.policy.clone(), found.value));
        }
        climbs.push(Climb {
            start: start.name.clone(),
            start_validation_ratio: start_value,
            windows: windows_of(&found.policy).iter().map(Window::to_string).collect(),
            validation_ratio: found.value,
            evaluations: found.evaluations,
        });
        progress(k + 1);
        if every {
            break; // every start ends at the same policy
        }
    }
    let policy = best.map_or_else(|| vec![Window::HUMAN.index(); rows], |(p, _)| p);
    let windows = windows_of(&policy);
    Ok(Optimum {
        rows: crate::table::state_labels(space),
        exhaustive: every,
        climbs,
        windows: windows.iter().map(Window::to_string).collect(),
        test: test.score(space, &table_of(&windows))?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A toy objective with a planted best policy, rows 0 and 1 coupled (a bonus when both are
    /// right), and a small cost per index so that no two policies tie.
    fn toy(planted: &[usize]) -> impl Fn(&[usize]) -> f64 + Sync + '_ {
        move |p: &[usize]| {
            let hits = p.iter().zip(planted).filter(|(a, b)| a == b).count() as f64;
            let coupled = if p[0] == planted[0] && p[1] == planted[1] { 1.0 } else { 0.0 };
            hits + coupled - 0.01 * p.iter().sum::<usize>() as f64
        }
    }

    #[test]
    fn coordinate_ascent_finds_a_planted_policy() {
        let planted = [5, 3, 7, 1];
        let found = coordinate_ascent(&[0, 1, 2, 3], 8, vec![0; 4], 10, &toy(&planted));
        assert_eq!(found.policy, planted);
        assert!(found.evaluations > 4 * 7, "at least one full pass");
    }

    #[test]
    fn exhaustive_search_finds_the_planted_policy_and_keeps_the_other_rows() {
        let planted = [2, 6, 0];
        let found = exhaustive(&[0, 2], 8, vec![1, 4, 1], &toy(&planted));
        assert_eq!(found.policy, [2, 4, 0], "row 1 is not searched");
        assert_eq!(found.evaluations, 64);
    }

    #[test]
    fn a_policy_table_is_greedy_on_its_windows() {
        let windows: Vec<Window> =
            [3usize, 31, 0, 17].iter().map(|&i| Window::from_index(i).unwrap()).collect();
        let table = table_of(&windows);
        for (row, w) in windows.iter().enumerate() {
            assert_eq!(table.greedy(row), Some(*w));
        }
    }
}
