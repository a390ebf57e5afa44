//! The training learner on the bus: the fixed-point controller decides
//! every window (epsilon-greedy), the f64 controller follows it on the very
//! same transitions. One [`BusController`], so training runs through the
//! one closed loop ([`crate::run_episode`]).

use super::config::EpisodePlan;
use super::{FixedTable, FloatTable};
use crate::harness::BusController;
use controller::rand_core::SeedableRng;
use controller::{
    Controller, DefaultFixed, Params, QTable, QValue, SensorWord, StateSpace, Step, MAX_STATES,
};
use plant::BlowUp;
use rand_pcg::Pcg32;

/// The fixed-point learner deciding and the f64 learner following in lockstep.
pub struct Pair {
    fixed: Box<Controller<DefaultFixed, MAX_STATES>>,
    float: Box<Controller<f64, MAX_STATES>>,
    rng: Pcg32,
    plan: EpisodePlan,
    fixed_params: Params<DefaultFixed>,
    float_params: Params<f64>,
}

impl Pair {
    /// Zero tables over `space`, the exploration RNG seeded with `seed`,
    /// ready for an episode run with `plan`. `None` if the space has more
    /// rows than a table holds.
    pub fn new(space: StateSpace, seed: u64, plan: EpisodePlan) -> Option<Pair> {
        Some(Pair {
            fixed: Box::new(Controller::new(space, QTable::new())?),
            float: Box::new(Controller::new(space, QTable::new())?),
            rng: Pcg32::seed_from_u64(seed),
            plan,
            fixed_params: plan.params(),
            float_params: plan.params(),
        })
    }

    /// The next episode runs with `plan`.
    pub fn begin(&mut self, plan: EpisodePlan) {
        self.plan = plan;
        self.fixed_params = plan.params();
        self.float_params = plan.params();
    }

    /// The fixed-point table (the one exported and run on target).
    pub fn fixed(&self) -> &FixedTable {
        self.fixed.table()
    }

    /// The f64 reference table.
    pub fn float(&self) -> &FloatTable {
        self.float.table()
    }
}

impl BusController for Pair {
    type Error = BlowUp;

    fn step(&mut self, sensor: SensorWord, reward: f64) -> Result<Step, BlowUp> {
        let step = self.fixed.learn_step_with(
            sensor,
            DefaultFixed::from_f64(reward),
            &self.fixed_params,
            self.plan.epsilon,
            self.plan.exploration,
            &mut self.rng,
        );
        self.float.follow_step_with(sensor, reward, &self.float_params, step.window, self.plan.exploration);
        Ok(step)
    }

    fn end(&mut self, sensor: SensorWord, reward: f64) -> Result<(), BlowUp> {
        self.fixed.end_episode(sensor, DefaultFixed::from_f64(reward), &self.fixed_params);
        self.float.end_episode(sensor, reward, &self.float_params);
        Ok(())
    }
}
