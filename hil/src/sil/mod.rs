//! One episode in the loop: plant -> sensor word (+ reward) -> controller ->
//! actuator word -> plant. Nothing else crosses between the two. This is the
//! only closed loop in hil: simulation, training, the SIL twin of `pil`, and
//! the reports all run their episodes through [`run_episode`].

pub mod budget;
pub mod choice;
pub mod policy;
pub mod progress;

use controller::{ActuatorWord, SensorWord, Step, Window};
use plant::{BlowUp, Oesophagus, Plant, StepOutcome};

/// Anything that can sit on the controller side of the bus.
pub trait BusController {
    /// What can stop an episode: at least a blow-up of the plant.
    type Error: From<BlowUp>;

    /// The step decided for the next control step (its actuator word is
    /// what the plant gets), given the sensor word now and the reward (the
    /// bolus's axial step) earned by the last word. At the first step of an
    /// episode the reward is 0.
    fn step(&mut self, sensor: &SensorWord, reward: f64) -> Result<Step, Self::Error>;

    /// [`BusController::step`] written into `step` in place (what the loop calls: a step's
    /// actuator word is a few hundred bytes; a controller that can place it where it lies saves a
    /// copy). `step` is unchanged on an error.
    fn step_into(&mut self, sensor: &SensorWord, reward: f64, step: &mut Step) -> Result<(), Self::Error> {
        *step = self.step(sensor, reward)?;
        Ok(())
    }

    /// The episode is over: `sensor` and `reward` are what the last word
    /// led to (a learner credits its last decision with them). Default: nothing.
    fn end(&mut self, sensor: SensorWord, reward: f64) -> Result<(), Self::Error> {
        let _ = (sensor, reward);
        Ok(())
    }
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
    /// The most neurons that fired at once in the episode (1 at most under
    /// the paper's `"max"` sensing; 0 if none ever fired).
    pub max_firing: u32,
    /// Mean reward per step (final_dz / steps).
    pub mean_reward: f64,
}

/// What the observer of an episode sees: the plant at the start (no step
/// yet) and after every control step. Observers that draw or dump read the
/// native plant (`P = Oesophagus`); any [`Plant`] can be watched for words and rewards.
pub struct Moment<'a, P = Oesophagus> {
    /// The plant now.
    pub plant: &'a P,
    /// The step just applied; `None` at the start.
    pub step: Option<&'a Step>,
    /// The reward that step earned (the bolus's axial step); 0 at the start.
    pub reward: f64,
}

impl<P> Moment<'_, P> {
    /// The actuator word just applied (relaxed at the start).
    pub fn actuator(&self) -> ActuatorWord {
        self.step.map_or(ActuatorWord::RELAXED, |s| s.actuator)
    }
}

/// Runs one episode of `plant.steps()` control steps and ends it
/// ([`BusController::end`]). `observe` sees every [`Moment`] (for dumps,
/// pictures, statistics; pass `|_| {}` when nothing is watched). A blow-up
/// of the plant, or an error of the controller, ends the episode with it.
pub fn run_episode<P: Plant, C: BusController>(
    plant: &mut P,
    controller: &mut C,
    mut observe: impl FnMut(Moment<'_, P>),
) -> Result<EpisodeSummary, C::Error> {
    let steps = plant.steps();
    let z0 = plant.bolus_z();
    // The sensor word and the reward it came with, as the plant returned them: held in place, and
    // the step read where the controller wrote it (a word is a few hundred bytes: no copies).
    let mut now = StepOutcome { sensor: plant.sense(), dz: 0.0 };
    let mut step =
        Step { state: 0, window: Window::default(), actuator: ActuatorWord::RELAXED, explored: false };
    let (mut steps_without_firing, mut max_firing) = (0, 0);
    observe(Moment { plant, step: None, reward: now.dz });
    for _ in 0..steps {
        if now.sensor.is_none() {
            steps_without_firing += 1;
        }
        max_firing = max_firing.max(firing(&now.sensor));
        controller.step_into(&now.sensor, now.dz, &mut step)?;
        plant.step_into(&step.actuator, &mut now)?;
        observe(Moment { plant, step: Some(&step), reward: now.dz });
    }
    controller.end(now.sensor, now.dz)?;
    let final_dz = plant.bolus_z() - z0;
    let mean_reward = final_dz / f64::from(steps);
    Ok(EpisodeSummary { final_dz, steps, steps_without_firing, max_firing, mean_reward })
}

/// How many neurons fire in `sensor`: a compare and a bit test for a word
/// of at most one ring among the first 32 (every `"max"` word of the paper's
/// tube), a count over the words in use otherwise.
#[inline(always)]
fn firing(sensor: &SensorWord) -> u32 {
    let (fire, _) = sensor.low();
    match sensor.used_words() {
        0 => 0,
        1 if fire & fire.wrapping_sub(1) == 0 => 1,
        _ => sensor.count(),
    }
}
