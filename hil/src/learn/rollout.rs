//! The rollout pass (setting `rollouts`): one policy-improvement step by rollouts after the last
//! learning episode (Tesauro and Galperin's rollout; Bertsekas, "Rollout, policy iteration and
//! distributed reinforcement learning", 2020).
//!
//! Why: a row that only a stall reaches (dwell 32+) aliases many bolus positions, and late in
//! training it is entered only on the hard starts. Each of its windows is then valued on a
//! different set of starts (the greedy one on the hard starts, the others on all starts, when
//! they were last explored), so the learned values cannot compare them (docs/learning.md,
//! "Closing the gap"). A rollout compares them on the same starts: coordinate ascent from the
//! learned greedy policy over those rows (every visited row past the first dwell bucket: entered
//! only once a neuron has fired past the first dwell edge), each candidate scored by greedy
//! episodes from fresh draws of the training scenes (never the validation or test set),
//! propelled starts first, then mean dz. Each changed row's choice is written into the
//! fixed-point table and its f64 twin alike by swapping two values ([`Tables::promote`]), so
//! the shipped table is still the final one, and the two still agree.

use super::{optimum, EpisodeSet, RolloutRows, Tables, TrainError};
use plant::Family;
use serde::Serialize;

/// Salt of the rollout starts' seed (`run seed ^ TRAIN_SCENE_SALT ^ ROLLOUT_SALT`): draws of the
/// training scenes that are neither an episode's nor the validation or test set's.
pub const ROLLOUT_SALT: u64 = 0x0501_1007;

/// Coordinate-ascent passes at most.
const MAX_PASSES: usize = 10;

/// What a rollout pass did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Rollout {
    /// Starts every candidate policy was scored on.
    pub starts: usize,
    /// Candidate policies scored (each on every start).
    pub evaluations: u64,
    /// The learned policy's and the chosen one's ratio to the human window on those starts.
    pub ratio: (f64, f64),
    /// The rows whose greedy action changed: "row: learned -> chosen".
    pub changed: Vec<String>,
    /// Wall time of the pass.
    pub seconds: f64,
}

impl Rollout {
    /// One line for people.
    pub fn line(&self) -> String {
        let changed = if self.changed.is_empty() { "none".to_string() } else { self.changed.join(", ") };
        format!(
            "a rollout pass on {} training starts ({} policies, {:.1} s; ratio there {:.4} -> {:.4}; rows changed: {changed})",
            self.starts, self.evaluations, self.seconds, self.ratio.0, self.ratio.1
        )
    }
}

/// `tables` after a rollout pass on `starts` fresh draws of `family` (run `seed`), over the rows
/// of `which` with a visit in `visits` (past the first dwell bucket: a space without dwell edges
/// has none; or every row but "none").
pub fn improve(
    tables: &Tables,
    family: &Family,
    seed: u64,
    (starts, which): (u32, RolloutRows),
    visits: &[u64],
) -> Result<(Tables, Rollout), TrainError> {
    let clock = std::time::Instant::now();
    let set = EpisodeSet::draw(family, seed ^ super::eval::TRAIN_SCENE_SALT ^ ROLLOUT_SALT, starts as usize)?;
    let none = tables.rows().saturating_sub(1);
    let searched = |r: usize| match which {
        RolloutRows::Stall => tables.dwell_bucket(r).is_some_and(|b| b > 0),
        RolloutRows::Visited => r != none,
    };
    let rows: Vec<usize> =
        (0..tables.rows()).filter(|&r| searched(r) && visits.get(r).is_some_and(|&v| v > 0)).collect();
    let learned = tables.greedy_columns();
    let with = |policy: &[usize]| -> Option<Tables> {
        let mut t = tables.clone();
        rows.iter().all(|&r| policy[r] == learned[r] || t.promote(r, policy[r])).then_some(t)
    };
    // Propelled starts first (a share moves in steps of 1/starts, far above any ratio's change
    // here), then the ratio; a policy that leaves the model or cannot be written is never chosen.
    let value = |policy: &[usize]| -> f64 {
        with(policy)
            .and_then(|t| set.score_of(&t).ok())
            .map_or(f64::NEG_INFINITY, |s| s.propelled_share * 1e3 + s.ratio)
    };
    let found = optimum::coordinate_ascent(&rows, tables.actions(), learned.clone(), MAX_PASSES, &value);
    let chosen = with(&found.policy).unwrap_or_else(|| tables.clone());
    let names = tables.state_labels();
    let changed = rows
        .iter()
        .filter(|&&r| found.policy[r] != learned[r])
        .map(|&r| {
            let name = names.get(r).cloned().unwrap_or_default();
            format!("{name}: {} -> {}", tables.action_name(learned[r]), tables.action_name(found.policy[r]))
        })
        .collect();
    let ratio = |t: &Tables| set.score_of(t).map(|s| s.ratio);
    let rollout = Rollout {
        starts: set.starts.len(),
        evaluations: found.evaluations,
        ratio: (ratio(tables)?, ratio(&chosen)?),
        changed,
        seconds: clock.elapsed().as_secs_f64(),
    };
    Ok((chosen, rollout))
}
