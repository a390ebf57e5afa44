//! The software twin of the controller on target: the same controller in
//! SIL (same table, or the same learner and seed), on the bus of the one
//! closed loop, so PIL can be checked against it bit for bit.

use crate::learn::{EpisodePlan, FixedTable};
use crate::sil::BusController;
use controller::rand_core::SeedableRng;
use controller::{
    Controller, DefaultFixed, Exploration, QTable, QValue, SensorWord, Session, StateSpace, Step, MAX_STATES,
};
use plant::BlowUp;
use rand_pcg::Pcg32;

/// The SIL controller: greedy on a table, or learning from a zero table, in
/// the same [`Session`] as the firmware's learner.
pub struct Twin {
    session: Box<Session<DefaultFixed, Pcg32, MAX_STATES>>,
    /// Whether this episode learns (`false`: a greedy episode).
    learning: bool,
}

impl Twin {
    /// Greedy on `table` over `space`; `None` if the space is too large.
    pub fn greedy(space: StateSpace, table: &FixedTable) -> Option<Twin> {
        Twin::over(Controller::new(space, *table)?, 0)
    }

    /// Learning over `space` from a zero table with the RNG seeded `seed`.
    pub fn learner(space: StateSpace, seed: u64) -> Option<Twin> {
        Twin::over(Controller::new(space, QTable::new())?, seed)
    }

    fn over(controller: Controller<DefaultFixed, MAX_STATES>, seed: u64) -> Option<Twin> {
        let session = Session::new(controller, Pcg32::seed_from_u64(seed), Exploration::PerStep);
        Some(Twin { session: Box::new(session), learning: false })
    }

    /// The next episode: learning with `plan`, or greedy (`None`).
    pub fn begin(&mut self, plan: Option<EpisodePlan>) {
        self.learning = plan.is_some();
        match plan {
            Some(plan) => {
                self.session.set_exploration(plan.exploration);
                self.session.start(plan.params(), plan.epsilon);
            }
            None => self.session.start(
                controller::Params { alpha: QValue::ZERO, gamma: QValue::ZERO },
                controller::Epsilon::ZERO,
            ),
        }
    }
}

impl crate::learn::driver::Learner for Twin {
    fn begin(&mut self, _episode: u32, plan: Option<EpisodePlan>) -> Result<(), BlowUp> {
        Twin::begin(self, plan);
        Ok(())
    }
}

impl BusController for Twin {
    type Error = BlowUp;

    fn step(&mut self, sensor: &SensorWord, reward: f64) -> Result<Step, BlowUp> {
        Ok(if self.learning {
            self.session.step(*sensor, DefaultFixed::from_f64(reward))
        } else {
            self.session.greedy_step(*sensor)
        })
    }

    fn end(&mut self, sensor: SensorWord, reward: f64) -> Result<(), BlowUp> {
        if self.learning {
            self.session.end(sensor, DefaultFixed::from_f64(reward));
        }
        Ok(())
    }
}
