//! The scenes a configuration runs on get the sensor its state reads (the side sensor for a
//! side state): training, its evaluation sets, and `simulate`/`pil` on a table. And they fire
//! one neuron at a time: a central table reads one ([`one_firing`]).

use super::Config;
use crate::learn::{EpisodeSet, Evaluation, Protocol, TrainError};
use plant::{Family, Scene, SceneError, Sensing};

/// A scene whose sensing can fire several neurons at once, for a central table, which reads one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "scene `sensing = \"{}\"` fires several neurons at once, and a central table reads one firing neuron \
     (`sensing = \"max\"`): such a scene is for the local controller (`controller = \"local\"`, the next issue) \
     or a fixed window (`--policy human`, `window:BBBBB`, placed around every firing neuron)",
    sensing.spelling()
)]
pub struct SeveralFiring {
    /// The scene's sensing.
    pub sensing: Sensing,
}

/// Refuses a scene that can fire several neurons at once for a central table (every state space
/// of today's: the firing ring, its dwell and side), before anything runs: such a table would read
/// every step of several firing neurons as "none".
pub fn one_firing(scene: &Scene) -> Result<(), SeveralFiring> {
    match scene.sensing {
        Sensing::Max => Ok(()),
        sensing => Err(SeveralFiring { sensing }),
    }
}

impl Config {
    /// `family` with the sensor this configuration's state reads ([`super::StateKind::sensor`])
    /// in its base scene, so in every scene drawn from it; the ranges kept. A family that already
    /// has it is returned as it is. Training applies it itself ([`crate::learn::train_on`]), and
    /// so do [`Config::evaluation`] and [`Config::episode_set`]: callers pass the scenes as they are.
    pub fn sensing(&self, family: &Family) -> Result<Family, SceneError> {
        let base = self.sensed(family.base().clone());
        if base == *family.base() {
            return Ok(family.clone());
        }
        let ranges: Vec<(&str, f64, f64)> = family.ranges().iter().map(|r| (r.key, r.lo, r.hi)).collect();
        let draws = family.fault_draws().to_vec();
        Ok(if family.is_fixed() {
            Family::fixed(base)
        } else {
            Family::new(base, &ranges)?.with_faults(draws)?
        })
    }

    /// `scene` with the sensor this configuration's state reads (a state of the one-bit word leaves
    /// the scene's own): the one scene of `simulate` or `pil` on a table of this configuration.
    pub fn sensed(&self, scene: Scene) -> Scene {
        match self.state.sensor() {
            sensor if sensor.is_firing() => scene,
            sensor => Scene { sensor, ..scene },
        }
    }

    /// The validation and test sets this configuration is judged on: [`Evaluation::new`] on
    /// `family` with the sensor the configuration's state reads, as [`crate::learn::train`]
    /// gives its scenes.
    pub fn evaluation(&self, family: &Family, protocol: Protocol) -> Result<Evaluation, TrainError> {
        Evaluation::new(&self.sensing(family)?, protocol)
    }

    /// [`EpisodeSet::draw`] on `family` with this configuration's sensor: a set of other seeds
    /// or size than [`Config::evaluation`]'s.
    pub fn episode_set(&self, family: &Family, seed: u64, count: usize) -> Result<EpisodeSet, TrainError> {
        EpisodeSet::draw(&self.sensing(family)?, seed, count)
    }
}
