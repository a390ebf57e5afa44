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

/// Coordinate ascent over `rows` (the others keep `start`'s choice), `choices` per row. A row is
/// tried again only after another row has changed: it ends once every row has been tried, in
/// turn, against the others' present choices without a change (a full pass that would change
/// nothing is not run), or after `max_passes` passes.
pub fn coordinate_ascent(
    rows: &[usize],
    choices: usize,
    start: Vec<usize>,
    max_passes: usize,
    value: &(dyn Fn(&[usize]) -> f64 + Sync),
) -> Found {
    let mut value_now = value(&start);
    let (mut policy, mut evaluations) = (start, 1u64);
    // Rows tried in a row, cyclically, since the last change (the changed row counts: it is
    // the best choice against the others as they are).
    let mut settled = 0;
    'passes: for _ in 0..max_passes {
        for &row in rows {
            if settled >= rows.len() {
                break 'passes;
            }
            let others: Vec<Vec<usize>> = (0..choices)
                .filter(|&c| c != policy[row])
                .map(|c| {
                    let mut p = policy.clone();
                    p[row] = c;
                    p
                })
                .collect();
            evaluations += others.len() as u64;
            match best_of(others, value).filter(|(_, v)| *v > value_now) {
                Some((p, v)) => (policy, value_now, settled) = (p, v, 1),
                None => settled += 1,
            }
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

/// The most searched rows (every row but "none") [`near_table`] climbs: a pass costs 31
/// evaluations of the validation set a row, and a space past this is left to `peristalsis
/// optimum` (the default `side:32` has 4; the paper's firing-ring space on 20 rings has 20).
pub const NEAR_TABLE_MAX_ROWS: usize = 8;

/// The ceiling near a table, as `train` reports it (`summary.json` `ceiling`), or why it was not
/// searched.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Ceiling {
    /// Searched: coordinate ascent from the table's policy.
    Found {
        /// The best policy found on the validation set: its window per row.
        windows: Vec<String>,
        /// Its ratio on the validation set.
        validation_ratio: f64,
        /// Its scores on the test set.
        test: Score,
        /// The table's test ratio over the ceiling's.
        share: f64,
    },
    /// Not searched: the space has more than [`NEAR_TABLE_MAX_ROWS`] searched rows.
    Skipped {
        /// Searched rows of the space.
        rows: usize,
        /// The most that are searched here.
        limit: usize,
        /// The command that searches it (the table beside this summary, the same sets).
        command: String,
    },
}

impl Ceiling {
    /// The ceiling's test ratio, if searched.
    pub fn test_ratio(&self) -> Option<f64> {
        match self {
            Ceiling::Found { test, .. } => Some(test.ratio),
            Ceiling::Skipped { .. } => None,
        }
    }

    /// One line for people: the ceiling and the table's share, or why it was skipped.
    pub fn line(&self, state: &str) -> String {
        match self {
            Ceiling::Found { windows, test, share, .. } => format!(
                "ratio {:.4} on the test set: state {state}'s best policy found on validation, from the shipped table ({}); shipped at {share:.3} of it",
                test.ratio,
                windows.join(" ")
            ),
            Ceiling::Skipped { rows, limit, command, .. } => format!(
                "not searched: state {state} has {rows} searched rows, more than the {limit} searched here (it would take a long climb); run `{command}`"
            ),
        }
    }
}

/// The rows [`optimum`] searches: every row but "none" (its window places nothing).
pub fn searched_rows(space: StateSpace) -> usize {
    space.count().saturating_sub(1)
}

/// `peristalsis optimum --table TABLE` with `evaluation`'s sets, one start (the table's);
/// `table` is what follows `--table`: the file, then the scene's flags if any.
pub fn command(table: &str, evaluation: &super::Evaluation) -> String {
    format!(
        "peristalsis optimum --table {table} --validation-episodes {} --test-episodes {} --random-starts 0",
        evaluation.validation.starts.len(),
        evaluation.test.starts.len()
    )
}

/// The ceiling near `table`: coordinate ascent from its greedy policy alone on `evaluation`'s
/// validation set, scored on its test set (`peristalsis optimum` searches from more starts);
/// skipped past [`NEAR_TABLE_MAX_ROWS`] searched rows, naming the [`command`] that searches it
/// (`flags`: the table's file and the scene's flags).
pub fn near_table<V: QValue>(
    space: StateSpace,
    table: &QTable<V, MAX_STATES>,
    evaluation: &super::Evaluation,
    flags: &str,
) -> Result<Ceiling, TrainError> {
    let rows = searched_rows(space);
    if rows > NEAR_TABLE_MAX_ROWS {
        let command = command(flags, evaluation);
        return Ok(Ceiling::Skipped { rows, limit: NEAR_TABLE_MAX_ROWS, command });
    }
    let start = Start { name: "table".into(), windows: greedy_windows(space, table) };
    let search = Search { random_starts: 0, ..Search::default() };
    let found = optimum(space, &evaluation.validation, &evaluation.test, vec![start], search, |_, _| {})?;
    let own = evaluation.test.score(space, table)?;
    Ok(Ceiling::Found {
        windows: found.windows,
        validation_ratio: found.climbs.first().map_or(f64::NAN, |c| c.validation_ratio),
        share: own.ratio / found.test.ratio,
        test: found.test,
    })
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
/// on `validation`, the best there scored on `test`. `progress` is told each start's end: the
/// starts done and the starts that run (one when the search is exhaustive: every start ends at
/// the same policy).
pub fn optimum(
    space: StateSpace,
    validation: &EpisodeSet,
    test: &EpisodeSet,
    mut starts: Vec<Start>,
    search: Search,
    progress: impl Fn(usize, usize),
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
    let runs = if every { starts.len().min(1) } else { starts.len() };
    progress(0, runs);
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
        progress(k + 1, runs);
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
        // Every row changes once in the first pass, then rows 0-2 are tried once more against
        // row 3's new choice (row 3 is settled by its own change): 1 + 7 x (4 + 3).
        assert_eq!(found.evaluations, 1 + 7 * 7, "no pass that changes nothing");
        // From the planted policy nothing changes: one try of every row.
        let still = coordinate_ascent(&[0, 1, 2, 3], 8, planted.to_vec(), 10, &toy(&planted));
        assert_eq!((still.policy, still.evaluations), (planted.to_vec(), 1 + 7 * 4));
    }

    #[test]
    fn exhaustive_search_finds_the_planted_policy_and_keeps_the_other_rows() {
        let planted = [2, 6, 0];
        let found = exhaustive(&[0, 2], 8, vec![1, 4, 1], &toy(&planted));
        assert_eq!(found.policy, [2, 4, 0], "row 1 is not searched");
        assert_eq!(found.evaluations, 64);
    }

    /// The exhaustive search runs one start whatever the starts, and `progress` counts that one.
    #[test]
    fn progress_counts_the_starts_that_run() {
        let set = EpisodeSet::draw(&plant::Family::fixed(plant::Scene::default()), 1, 1).unwrap();
        let space = StateSpace::shared(20, &[]).unwrap();
        let starts = vec![Start { name: "human".into(), windows: vec![Window::HUMAN; space.count()] }];
        let search = Search { random_starts: 2, ..Search::default() };
        let calls = std::sync::Mutex::new(Vec::new());
        let found = optimum(space, &set, &set, starts, search, |done, runs| {
            calls.lock().unwrap().push((done, runs));
        })
        .unwrap();
        assert!(found.exhaustive && found.climbs.len() == 1, "{found:?}");
        assert_eq!(*calls.lock().unwrap(), [(0, 1), (1, 1)]);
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
