//! The software twin of the controller on target: the same controller in
//! SIL (same table, or the same learner and seed), on the bus of the one
//! closed loop, so PIL can be checked against it bit for bit.

use crate::learn::{EntryVisits, EpisodePlan, FixedTable, NodeFixed};
use crate::sil::BusController;
use controller::rand_core::SeedableRng;
use controller::{
    Controller, DefaultFixed, Epsilon, Exploration, NodeLearner, NodeSpace, Params, QTable, QValue,
    SensorWord, Session, StateSpace, Step, MAX_NODE_ROWS, MAX_RINGS, MAX_STATES,
};
use plant::BlowUp;
use rand_pcg::Pcg32;

/// The SIL controller: greedy on a table, or learning from a zero table, in
/// the same [`Session`] (central) or [`NodeLearner`] (local) as the
/// firmware's learner, with the same RNG.
pub struct Twin {
    brain: Brain,
    /// Whether this episode learns (`false`: a greedy episode).
    learning: bool,
}

enum Brain {
    Central(Box<Session<DefaultFixed, Pcg32, MAX_STATES>>),
    Local {
        learner: Box<NodeLearner<DefaultFixed, MAX_NODE_ROWS, { MAX_RINGS as usize }>>,
        rng: Pcg32,
        /// The episode's settings.
        params: Params<DefaultFixed>,
        epsilon: Epsilon,
    },
}

impl Twin {
    /// Greedy on `table` over `space`; `None` if the space is too large.
    pub fn greedy(space: StateSpace, table: &FixedTable) -> Option<Twin> {
        Twin::over(Controller::new(space, *table)?, 0)
    }

    /// Learning over `space` with the RNG seeded `seed`, from a zero table or from `from`'s
    /// table and update counts (a warm start, as the target is loaded).
    pub fn learner(
        space: StateSpace,
        seed: u64,
        from: Option<(&FixedTable, Option<&EntryVisits>)>,
    ) -> Option<Twin> {
        let controller = match from {
            None => Controller::new(space, QTable::new())?,
            Some((table, None)) => Controller::new(space, *table)?,
            Some((table, Some(visits))) => Controller::new(space, *table)?.with_visits(visits),
        };
        Twin::over(controller, seed)
    }

    /// The local controller over `space` (on the scene's tube) from `table` (a zero table when
    /// `None`), the RNG seeded `seed`; `None` if it does not fit.
    pub fn nodes(space: NodeSpace, table: Option<&NodeFixed>, seed: u64) -> Option<Twin> {
        let table = table.copied().unwrap_or_else(QTable::new);
        let learner = Box::new(NodeLearner::new(space, table, Exploration::PerStep)?);
        let params = Params { alpha: DefaultFixed::ZERO, gamma: DefaultFixed::ZERO };
        let brain = Brain::Local { learner, rng: Pcg32::seed_from_u64(seed), params, epsilon: Epsilon::ZERO };
        Some(Twin { brain, learning: false })
    }

    fn over(controller: Controller<DefaultFixed, MAX_STATES>, seed: u64) -> Option<Twin> {
        let session = Session::new(controller, Pcg32::seed_from_u64(seed), Exploration::PerStep);
        Some(Twin { brain: Brain::Central(Box::new(session)), learning: false })
    }

    /// The next episode: learning with `plan`, or greedy (`None`), as the
    /// `Start` the target gets (greedy: every setting 0, per-step rule).
    pub fn begin(&mut self, plan: Option<EpisodePlan>) {
        self.learning = plan.is_some();
        let (params, epsilon, exploration) = match plan {
            Some(plan) => (plan.params(), plan.epsilon, plan.exploration),
            None => {
                (Params { alpha: QValue::ZERO, gamma: QValue::ZERO }, Epsilon::ZERO, Exploration::PerStep)
            }
        };
        match &mut self.brain {
            Brain::Central(session) => {
                if plan.is_some() {
                    session.set_exploration(exploration);
                }
                session.start(params, epsilon);
            }
            Brain::Local { learner, params: p, epsilon: e, .. } => {
                // As the target's `Start`: a central rule is refused before the run (Config).
                learner.set_exploration(exploration);
                learner.reset();
                (*p, *e) = (params, epsilon);
            }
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
        let reward = DefaultFixed::from_f64(reward);
        Ok(match (&mut self.brain, self.learning) {
            (Brain::Central(session), true) => session.step(*sensor, reward),
            (Brain::Central(session), false) => session.greedy_step(*sensor),
            (Brain::Local { learner, rng, params, epsilon }, true) => {
                let actuator = *learner.learn_step(sensor, reward, params, *epsilon, rng);
                Step::nodes(actuator, learner.explored())
            }
            (Brain::Local { learner, .. }, false) => Step::nodes(*learner.greedy_step(sensor), false),
        })
    }

    fn end(&mut self, sensor: SensorWord, reward: f64) -> Result<(), BlowUp> {
        let reward = DefaultFixed::from_f64(reward);
        match (&mut self.brain, self.learning) {
            (Brain::Central(session), true) => session.end(sensor, reward),
            (Brain::Local { learner, params, .. }, true) => learner.end_episode(&sensor, reward, params),
            (_, false) => {}
        }
        Ok(())
    }
}
