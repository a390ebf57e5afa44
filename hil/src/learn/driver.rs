//! The one episode driver of a learning run: episode `k` of a configuration begins with its plan
//! ([`Config::episode`]: alpha, gamma, epsilon, the exploration rule), then runs in the loop.
//! Training, the formats report, and both sides of `pil` (the target and its SIL twin) drive
//! their episodes through [`run_planned`], so they read the schedules at one place.

use super::{Config, EpisodePlan};
use crate::sil::{run_episode, BusController, EpisodeSummary, Moment};
use plant::Plant;

/// A controller that learns over episodes: told, before each one, which episode it is and its
/// plan (`None`: a greedy episode, nothing learnt).
pub trait Learner: BusController {
    /// Episode `episode` (0-based) starts, with `plan`.
    fn begin(&mut self, episode: u32, plan: Option<EpisodePlan>) -> Result<(), Self::Error>;
}

/// Episode `episode` of `config` (a learning episode when `learning`, greedy otherwise) on
/// `plant`: the learner begins it with its plan, then [`run_episode`] runs it.
pub fn run_planned<P: Plant, L: Learner>(
    config: &Config,
    episode: u32,
    learning: bool,
    plant: &mut P,
    learner: &mut L,
    observe: impl FnMut(Moment<'_, P>),
) -> Result<EpisodeSummary, L::Error> {
    learner.begin(episode, learning.then(|| config.episode(episode)))?;
    run_episode(plant, learner, observe)
}
