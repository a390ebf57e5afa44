//! The software twin of the controller on target: the same controller in
//! SIL (same table, or the same learner and seed), on the bus of the one
//! closed loop, so PIL can be checked against it bit for bit.

use crate::harness::BusController;
use crate::learner::{EpisodePlan, FixedTable};
use controller::rand_core::SeedableRng;
use controller::{Controller, DefaultFixed, QTable, QValue, SensorWord, StateSpace, Step, MAX_STATES};
use plant::BlowUp;
use rand_pcg::Pcg32;

/// The SIL controller: greedy on a table, or learning from a zero table.
pub struct Twin {
    controller: Box<Controller<DefaultFixed, MAX_STATES>>,
    rng: Pcg32,
    /// This episode's plan; `None`: a greedy episode.
    plan: Option<EpisodePlan>,
}

impl Twin {
    /// Greedy on `table` over `space`; `None` if the space is too large.
    pub fn greedy(space: StateSpace, table: &FixedTable) -> Option<Twin> {
        Some(Twin {
            controller: Box::new(Controller::new(space, *table)?),
            rng: Pcg32::seed_from_u64(0),
            plan: None,
        })
    }

    /// Learning over `space` from a zero table with the RNG seeded `seed`.
    pub fn learner(space: StateSpace, seed: u64) -> Option<Twin> {
        Some(Twin {
            controller: Box::new(Controller::new(space, QTable::new())?),
            rng: Pcg32::seed_from_u64(seed),
            plan: None,
        })
    }

    /// The next episode: learning with `plan`, or greedy (`None`).
    pub fn begin(&mut self, plan: Option<EpisodePlan>) {
        self.controller.reset();
        self.plan = plan;
    }
}

impl BusController for Twin {
    type Error = BlowUp;

    fn step(&mut self, sensor: SensorWord, reward: f64) -> Result<Step, BlowUp> {
        Ok(match &self.plan {
            Some(plan) => self.controller.learn_step_with(
                sensor,
                DefaultFixed::from_f64(reward),
                &plan.params(),
                plan.epsilon,
                plan.exploration,
                &mut self.rng,
            ),
            None => self.controller.greedy_step(sensor),
        })
    }

    fn end(&mut self, sensor: SensorWord, reward: f64) -> Result<(), BlowUp> {
        if let Some(plan) = &self.plan {
            self.controller.end_episode(sensor, DefaultFixed::from_f64(reward), &plan.params());
        }
        Ok(())
    }
}
