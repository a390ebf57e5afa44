//! The controller on target as the closed loop's [`BusController`]: each
//! step one request and its reply through the [`Client`].

use super::client::{Client, WireError};
use super::cost::Measured;
use super::inject::Fault;
use crate::learn::driver::Learner;
use crate::learn::EpisodePlan;
use crate::sil::BusController;
use controller::{SensorWord, Step};
use std::time::{Duration, Instant};

/// The controller on target as a [`BusController`]. Counts the steps (for
/// faults and the cost per kind of step) and the round-trip time.
pub struct OnTarget {
    /// The client.
    pub wire: Client,
    /// This episode's steps are learning steps.
    pub learning: bool,
    /// The target computes each learning episode's plan itself (it was sent the schedule):
    /// a learning episode begins with `Begin` and its number, not `Start` and the plan.
    pub scheduled: bool,
    /// The fault to inject (at its global step index).
    pub fault: Option<Fault>,
    /// Steps sent so far over the run.
    pub steps: u32,
    /// Per instruction-count window on target (each step, each self-scheduled `Begin`): what it measured.
    pub kinds: Vec<Measured>,
    /// Summed round-trip time of the steps.
    pub round_trip: Duration,
}

impl Learner for OnTarget {
    fn begin(&mut self, episode: u32, plan: Option<EpisodePlan>) -> Result<(), WireError> {
        if self.scheduled && plan.is_some() {
            self.wire.begin(episode)?;
            self.kinds.push(Measured::Schedule);
        } else {
            self.wire.start(plan.as_ref())?;
        }
        self.learning = plan.is_some();
        Ok(())
    }
}

impl BusController for OnTarget {
    type Error = WireError;

    fn step(&mut self, sensor: &SensorWord, reward: f64) -> Result<Step, WireError> {
        let index = self.steps;
        let fault = self.fault.filter(|f| f.step() == index);
        let t = Instant::now();
        let step = self.wire.step(*sensor, reward, self.learning, fault);
        self.round_trip += t.elapsed();
        self.steps += 1;
        self.kinds.push(if self.learning { Measured::Learn } else { Measured::Greedy });
        step
    }

    fn end(&mut self, sensor: SensorWord, reward: f64) -> Result<(), WireError> {
        self.wire.end(sensor, reward)
    }
}
