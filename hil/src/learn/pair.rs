//! The training learner on the bus: the fixed-point learner (a
//! [`Session`], as on target) decides every window (epsilon-greedy), the f64
//! controller follows it on the very same transitions. One [`BusController`], so training runs through the
//! one closed loop ([`crate::run_episode`]).

use super::config::EpisodePlan;
use super::tables::{Local, NodeFixed, NodeFloat};
use super::{FixedTable, FloatTable};
use crate::sil::BusController;
use controller::rand_core::SeedableRng;
use controller::{
    Controller, DefaultFixed, NodeLearner, NodeSpace, Params, QTable, QValue, SensorWord, Session,
    StateSpace, Step, ACTIONS, MAX_NODE_ROWS, MAX_RINGS, MAX_STATES,
};
use plant::BlowUp;
use rand_pcg::Pcg32;

/// The fixed-point learner deciding and the f64 learner following in lockstep.
pub struct Pair {
    fixed: Box<Session<DefaultFixed, Pcg32, MAX_STATES>>,
    float: Box<Controller<f64, MAX_STATES>>,
    plan: EpisodePlan,
    float_params: Params<f64>,
}

impl Pair {
    /// Zero tables over `space`, the exploration RNG seeded with `seed`,
    /// ready for an episode run with `plan`. `None` if the space has more
    /// rows than a table holds.
    pub fn new(space: StateSpace, seed: u64, plan: EpisodePlan) -> Option<Pair> {
        Pair::warm(space, seed, plan, &QTable::new(), &QTable::new(), 0)
    }

    /// As [`Pair::new`], both learners starting from the given tables
    /// (warm start) instead of zeros, every (row, window) entry counted as
    /// updated `prior_visits` times already ([`Controller::with_prior_visits`]:
    /// the visits rate of an entry's first update).
    pub fn warm(
        space: StateSpace,
        seed: u64,
        plan: EpisodePlan,
        fixed: &FixedTable,
        float: &FloatTable,
        prior_visits: u16,
    ) -> Option<Pair> {
        let controller = Controller::new(space, *fixed)?.with_prior_visits(prior_visits);
        let mut pair = Pair {
            fixed: Box::new(Session::new(controller, Pcg32::seed_from_u64(seed), plan.exploration)),
            float: Box::new(Controller::new(space, *float)?.with_prior_visits(prior_visits)),
            plan,
            float_params: plan.params(),
        };
        pair.begin(plan);
        Some(pair)
    }

    /// Both learners with the update counts `visits` (a continued run's, e.g. [`Pair::visits`]
    /// of the run whose tables this pair started from).
    pub fn with_visits(mut self, visits: &[[u16; ACTIONS]; MAX_STATES]) -> Pair {
        self.fixed.set_visits(visits);
        *self.float = self.float.with_visits(visits);
        self
    }

    /// The fixed-point learner's update count of every (row, window) entry.
    pub fn visits(&self) -> &[[u16; ACTIONS]; MAX_STATES] {
        self.fixed.controller().visits()
    }

    /// The next episode runs with `plan`.
    pub fn begin(&mut self, plan: EpisodePlan) {
        self.plan = plan;
        self.fixed.set_exploration(plan.exploration);
        self.fixed.start(plan.params(), plan.epsilon);
        self.float_params = plan.params();
    }

    /// The state space.
    pub fn space(&self) -> StateSpace {
        *self.fixed.controller().space()
    }

    /// The fixed-point table (the one exported and run on target).
    pub fn fixed(&self) -> &FixedTable {
        self.fixed.controller().table()
    }

    /// The f64 reference table.
    pub fn float(&self) -> &FloatTable {
        self.float.table()
    }
}

impl crate::learn::driver::Learner for Pair {
    /// A pair always learns: a greedy episode (`None`) keeps the last plan.
    fn begin(&mut self, _episode: u32, plan: Option<EpisodePlan>) -> Result<(), BlowUp> {
        if let Some(plan) = plan {
            Pair::begin(self, plan);
        }
        Ok(())
    }
}

impl BusController for Pair {
    type Error = BlowUp;

    fn step(&mut self, sensor: &SensorWord, reward: f64) -> Result<Step, BlowUp> {
        let step = self.fixed.step(*sensor, DefaultFixed::from_f64(reward));
        self.float.follow_step_with(*sensor, reward, &self.float_params, step.window, self.plan.exploration);
        Ok(step)
    }

    fn end(&mut self, sensor: SensorWord, reward: f64) -> Result<(), BlowUp> {
        self.fixed.end(sensor, DefaultFixed::from_f64(reward));
        self.float.end_episode(sensor, reward, &self.float_params);
        Ok(())
    }
}

/// The local learner on the bus: the fixed-point node learner decides every node's muscle
/// (epsilon-greedy), the f64 one follows on the very same transitions, as [`Pair`] does.
pub struct LocalPair {
    fixed: Box<NodeLearner<DefaultFixed, MAX_NODE_ROWS, { MAX_RINGS as usize }>>,
    float: Box<NodeLearner<f64, MAX_NODE_ROWS, { MAX_RINGS as usize }>>,
    rng: Pcg32,
    plan: EpisodePlan,
    /// The plan's Bellman parameters in both formats (converted once an episode).
    params: (Params<DefaultFixed>, Params<f64>),
}

impl LocalPair {
    /// Node tables over `space` starting from `init` (zeros when `None`), the exploration RNG
    /// seeded with `seed`, updated by `plan`'s rule; `None` if that rule holds central windows.
    pub fn new(
        space: NodeSpace,
        seed: u64,
        plan: EpisodePlan,
        init: Option<(&NodeFixed, &NodeFloat)>,
        prior_visits: u16,
    ) -> Option<LocalPair> {
        let (fixed, float) = init.map_or((QTable::new(), QTable::new()), |(f, d)| (*f, *d));
        let fixed = NodeLearner::new(space, fixed, plan.exploration)?.with_prior_visits(prior_visits);
        let float = NodeLearner::new(space, float, plan.exploration)?.with_prior_visits(prior_visits);
        Some(LocalPair {
            fixed: Box::new(fixed),
            float: Box::new(float),
            rng: Pcg32::seed_from_u64(seed),
            plan,
            params: (plan.params(), plan.params()),
        })
    }

    /// The tables now.
    pub fn tables(&self) -> Local {
        Local {
            space: *self.fixed.space(),
            fixed: Box::new(*self.fixed.table()),
            float: Box::new(*self.float.table()),
        }
    }

    /// Updates so far per node row.
    pub fn visits(&self) -> Vec<u64> {
        (0..self.fixed.space().count()).map(|row| u64::from(self.fixed.updates(row))).collect()
    }
}

impl crate::learn::driver::Learner for LocalPair {
    /// A greedy episode (`None`) keeps the last plan.
    fn begin(&mut self, _episode: u32, plan: Option<EpisodePlan>) -> Result<(), BlowUp> {
        if let Some(plan) = plan {
            self.plan = plan;
            self.params = (plan.params(), plan.params());
        }
        self.fixed.reset();
        self.float.reset();
        Ok(())
    }
}

impl BusController for LocalPair {
    type Error = BlowUp;

    fn step(&mut self, sensor: &SensorWord, reward: f64) -> Result<Step, BlowUp> {
        let (pf, pd) = &self.params;
        let act = *self.fixed.learn_step(
            sensor,
            DefaultFixed::from_f64(reward),
            pf,
            self.plan.epsilon,
            &mut self.rng,
        );
        self.float.follow_step(sensor, reward, pd, &act);
        Ok(Step::nodes(act, self.fixed.explored()))
    }

    fn end(&mut self, sensor: SensorWord, reward: f64) -> Result<(), BlowUp> {
        let (pf, pd) = &self.params;
        self.fixed.end_episode(&sensor, DefaultFixed::from_f64(reward), pf);
        self.float.end_episode(&sensor, reward, pd);
        Ok(())
    }
}
