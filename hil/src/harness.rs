//! One episode in the loop: plant -> sensor word (+ reward) -> controller ->
//! actuator word -> plant. Nothing else crosses between the two.

use controller::{ActuatorWord, SensorWord};
use plant::{BlowUp, Oesophagus};

/// Anything that can sit on the controller side of the bus.
pub trait BusController {
    /// The actuator word for the next control step, given the sensor word
    /// now and the reward (the bolus's axial step) earned by the last word.
    /// At the first step of an episode the reward is 0.
    fn act(&mut self, sensor: SensorWord, reward: f64) -> ActuatorWord;
}

/// What an episode did.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EpisodeSummary {
    /// Bolus's unwrapped axial displacement over the episode.
    pub final_dz: f64,
    /// Control steps taken.
    pub steps: u32,
    /// Steps at whose start no neuron fired.
    pub steps_without_firing: u32,
    /// Mean reward per step (final_dz / steps).
    pub mean_reward: f64,
}

/// Runs one episode of `plant.scene().steps` control steps. `observe` sees
/// the plant at the start and after every step, with the word just applied
/// (for dumps and pictures; pass `|_, _| {}` when nothing is watched).
/// A blow-up of the plant ends the episode with that error.
pub fn run_episode(
    plant: &mut Oesophagus,
    controller: &mut impl BusController,
    mut observe: impl FnMut(&Oesophagus, ActuatorWord),
) -> Result<EpisodeSummary, BlowUp> {
    let steps = plant.scene().steps;
    let z0 = plant.bolus_position().z;
    let mut sensor = plant.sense();
    let mut reward = 0.0;
    let mut steps_without_firing = 0;
    observe(plant, ActuatorWord::RELAXED);
    for _ in 0..steps {
        if sensor == SensorWord::NONE {
            steps_without_firing += 1;
        }
        let word = controller.act(sensor, reward);
        let outcome = plant.step(word)?;
        observe(plant, word);
        sensor = outcome.sensor;
        reward = outcome.dz;
    }
    let final_dz = plant.bolus_position().z - z0;
    Ok(EpisodeSummary { final_dz, steps, steps_without_firing, mean_reward: final_dz / f64::from(steps) })
}
