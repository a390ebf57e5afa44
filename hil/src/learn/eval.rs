//! The evaluation protocol: episode sets drawn from seeds that nothing in
//! training uses, and the scores of a table on them.
//!
//! Training draws its scenes from the run seed (salted, [`TRAIN_SCENE_SALT`]);
//! the validation set (used, if at all, to choose among snapshots) and the
//! test set (used only to report) come from their own fixed seeds. For a
//! fixed family every set is the one scene.

use super::{greedy_dz, human_dz, TrainError};
use crate::motility::{EpisodeRecord, Motility};
use controller::{QTable, QValue, StateSpace, MAX_STATES};
use plant::{Family, Oesophagus};
use rand_pcg::Pcg32;
use serde::Serialize;

/// The seed of the test set's draws (no run seed is salted to it), used by
/// nothing else. Picked by a rule, not by results: the next of SHA-256's
/// initial hash words (H3, sqrt(7)'s fraction). H2 = 0x3C6EF372 before it was
/// retired, having reported two defaults (docs/learning.md).
pub const TEST_SEED: u64 = 0xA54F_F53A;
/// The seed of the validation set's draws. The learner's settings were
/// screened on episodes of this seed (issue 9's research), which is what a
/// validation set is for; it never picks a table unless a configuration
/// asks for `evaluations`.
pub const VALIDATION_SEED: u64 = 0x07E5_75E7;
/// XORed into the run seed for the training scenes' RNG, so the scene
/// draws are independent of the exploration RNG seeded with the run seed.
pub const TRAIN_SCENE_SALT: u64 = 0x5CE7E;
/// Axial travel counted as "propelled": half of what the human window does
/// from the paper's start (9.40).
pub const PROPELLED_DZ: f64 = 4.7;

/// How many episodes each set holds (a fixed family always has one).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Protocol {
    /// Test episodes (reported, never used to choose).
    pub test: usize,
    /// Validation episodes (the learning curve, and choosing a snapshot when
    /// the configuration asks for evaluations).
    pub validation: usize,
}

impl Default for Protocol {
    fn default() -> Self {
        Protocol { test: 64, validation: 16 }
    }
}

/// Episode starts with the human window's dz on each.
#[derive(Clone, Debug)]
pub struct EpisodeSet {
    /// The plants at their start (converged static equilibrium).
    pub starts: Vec<Oesophagus>,
    /// The human window's final dz from each start.
    pub human_dz: Vec<f64>,
}

impl EpisodeSet {
    /// `count` scenes drawn from `family` with an RNG seeded by `seed` (one
    /// scene when the family is fixed).
    pub fn draw(family: &Family, seed: u64, count: usize) -> Result<EpisodeSet, TrainError> {
        let scenes = if family.is_fixed() {
            vec![family.base().clone()]
        } else {
            let mut rng = <Pcg32 as controller::rand_core::SeedableRng>::seed_from_u64(seed);
            (0..count.max(1)).map(|_| family.draw(&mut rng)).collect()
        };
        let starts = scenes.iter().map(Oesophagus::new).collect::<Result<Vec<_>, _>>()?;
        let human_dz = starts.iter().map(human_dz).collect::<Result<Vec<_>, _>>()?;
        Ok(EpisodeSet { starts, human_dz })
    }

    /// The greedy final dz of `table` from every start.
    pub fn greedy_dz<V: QValue>(
        &self,
        space: StateSpace,
        table: &QTable<V, MAX_STATES>,
    ) -> Result<Vec<f64>, TrainError> {
        self.starts.iter().map(|s| greedy_dz(s, space, table)).collect()
    }

    /// The scores of `table` on this set.
    pub fn score<V: QValue>(
        &self,
        space: StateSpace,
        table: &QTable<V, MAX_STATES>,
    ) -> Result<Score, TrainError> {
        Ok(Score::of(&self.greedy_dz(space, table)?, &self.human_dz))
    }

    /// The score of either controller's fixed-point table: [`EpisodeSet::score`] of a central one.
    pub fn score_of(&self, tables: &super::Tables) -> Result<Score, TrainError> {
        let dz = self.starts.iter().map(|s| tables.greedy_dz(s)).collect::<Result<Vec<_>, _>>()?;
        Ok(Score::of(&dz, &self.human_dz))
    }

    /// Mean human dz.
    pub fn human_mean(&self) -> f64 {
        mean(&self.human_dz)
    }
}

/// The validation and test sets of one family.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// The protocol the sets were drawn with.
    pub protocol: Protocol,
    /// Chooses (if anything does) and draws the learning curve.
    pub validation: EpisodeSet,
    /// Only reports.
    pub test: EpisodeSet,
}

impl Evaluation {
    /// Draws both sets of `family`.
    pub fn new(family: &Family, protocol: Protocol) -> Result<Evaluation, TrainError> {
        Ok(Evaluation {
            protocol,
            validation: EpisodeSet::draw(family, VALIDATION_SEED, protocol.validation)?,
            test: EpisodeSet::draw(family, TEST_SEED, protocol.test)?,
        })
    }
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

/// A table's greedy episodes on a set, against the human window's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Score {
    /// Mean dz of the table over mean dz of the human window on the same episodes.
    pub ratio: f64,
    /// Mean dz of the table.
    pub mean_dz: f64,
    /// Mean dz of the human window.
    pub human_mean_dz: f64,
    /// The smallest dz of the table over the episodes.
    pub worst_dz: f64,
    /// Share of episodes with dz >= [`PROPELLED_DZ`].
    pub propelled_share: f64,
    /// The human window's share.
    pub human_propelled_share: f64,
    /// Episodes.
    pub episodes: usize,
}

impl Score {
    /// From the table's and the human window's dz per episode.
    pub fn of(dz: &[f64], human: &[f64]) -> Score {
        let share =
            |x: &[f64]| x.iter().filter(|&&d| d >= PROPELLED_DZ).count() as f64 / x.len().max(1) as f64;
        Score {
            ratio: mean(dz) / mean(human),
            mean_dz: mean(dz),
            human_mean_dz: mean(human),
            worst_dz: dz.iter().copied().fold(f64::INFINITY, f64::min),
            propelled_share: share(dz),
            human_propelled_share: share(human),
            episodes: dz.len(),
        }
    }
}

/// One greedy episode of `tables` from `start`, recorded (for the map and the wave metrics).
pub fn recorded_greedy(tables: &super::Tables, start: &Oesophagus) -> Result<EpisodeRecord, TrainError> {
    let mut record = EpisodeRecord::new(start);
    tables.greedy_watched(start, |m| record.record(m.plant, m.actuator()))?;
    Ok(record)
}

/// One episode of the human window from `start`, recorded.
pub fn recorded_human(start: &Oesophagus) -> Result<EpisodeRecord, TrainError> {
    let mut record = EpisodeRecord::new(start);
    let mut window = crate::FixedPolicy::Window(controller::Window::HUMAN).on(start.scene().rings);
    crate::run_episode(&mut start.clone(), &mut window, |m| record.record(m.plant, m.actuator()))?;
    Ok(record)
}

/// The wave metrics ([`Motility`]) of a learned table and of the human window from one start:
/// the test set's first, the one `train`'s maps show.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Waves {
    /// The shipped table, greedy.
    pub learned: Motility,
    /// The human window.
    pub human: Motility,
}
