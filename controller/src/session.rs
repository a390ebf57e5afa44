//! A learning session: the one definition of "a controller that learns
//! episode by episode", shared by the host training loop, `peristalsis
//! controller --stdio` and the learning firmware.

use crate::bus::SensorWord;
use crate::controller::{Controller, Step};
use crate::settings::{Epsilon, Exploration, Params};
use crate::state::StateSpace;
use crate::table::QTable;
use crate::value::QValue;
use rand_core::RngCore;

/// A [`Controller`] together with everything its learning steps need: the
/// exploration RNG, how long a random window lasts ([`Exploration`]), and
/// the current episode's [`Params`] and [`Epsilon`].
///
/// Per episode: [`Session::start`] (the episode's settings; forgets the
/// dwell history), one [`Session::step`] per control step (the reward of
/// the previous step in, the actuator word out; the first step's reward is
/// ignored), and [`Session::end`] with the last sensor word and reward.
/// Each step draws exactly one `u32` from the RNG, so two sessions on one
/// seed stay in step whatever they decide.
///
/// ```
/// use controller::rand_core::{impls, RngCore};
/// use controller::{Controller, Epsilon, Exploration, Params, QTable, SensorWord, Session, StateSpace, I8F24};
/// # struct Lcg(u64);
/// # impl RngCore for Lcg {
/// #     fn next_u32(&mut self) -> u32 { self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1); (self.0 >> 32) as u32 }
/// #     fn next_u64(&mut self) -> u64 { impls::next_u64_via_u32(self) }
/// #     fn fill_bytes(&mut self, d: &mut [u8]) { impls::fill_bytes_via_next(self, d) }
/// # }
/// let space = StateSpace::shared(20, &[2, 8]).unwrap(); // 3 dwell buckets + "none"
/// let controller = Controller::<I8F24, 4>::new(space, QTable::new()).unwrap();
/// let mut session = Session::new(controller, Lcg(1), Exploration::HoldWhileRingFires);
/// let episodes = 50;
/// for episode in 0..episodes {
///     session.start(Params::from_f64(0.1, 0.99), Epsilon::linear(episode, episodes * 8 / 10));
///     let (mut sensor, mut dz) = (SensorWord::firing(10).unwrap(), I8F24::ZERO);
///     for _ in 0..400 {
///         let step = session.step(sensor, dz);
///         // The plant acts on step.actuator and senses again; here a toy
///         // plant that rewards the human window [1 1 0 0 0].
///         dz = if step.window == controller::Window::HUMAN { I8F24::from_num(0.01) } else { I8F24::ZERO };
///         sensor = SensorWord::firing(10).unwrap();
///     }
///     session.end(sensor, dz);
/// }
/// // The table that learnt (greedy windows, values, bits for export):
/// assert_eq!(session.controller().table().greedy(2), Some(controller::Window::HUMAN));
/// ```
#[derive(Clone, Debug)]
// Small fields first, at short offsets from the session's address: the
// learning step reads them all, and on Thumb-2 an offset past the 8 KiB
// table costs extra instructions per access.
#[repr(C)]
pub struct Session<V, R, const S: usize> {
    params: Params<V>,
    epsilon: Epsilon,
    exploration: Exploration,
    rng: R,
    controller: Controller<V, S>,
}

impl<V: QValue, R: RngCore, const S: usize> Session<V, R, S> {
    /// A session over `controller` (its table is where learning starts),
    /// drawing from `rng`. No episode yet: greedy (epsilon 0), alpha and
    /// gamma 0, until [`Session::start`].
    pub fn new(controller: Controller<V, S>, rng: R, exploration: Exploration) -> Self {
        Session {
            controller,
            rng,
            exploration,
            params: Params { alpha: V::ZERO, gamma: V::ZERO },
            epsilon: Epsilon::ZERO,
        }
    }

    /// Starts over in place: a zero table on `space`, a new `rng` and
    /// `exploration`, no episode yet (as [`Session::new`]). Builds nothing
    /// on the stack, so a firmware can keep one session in a static and
    /// renew it per `Setup`. False, and nothing changed, if `space` has more
    /// rows than the table.
    pub fn renew(&mut self, space: StateSpace, rng: R, exploration: Exploration) -> bool {
        if !self.controller.renew(space) {
            return false;
        }
        self.rng = rng;
        self.exploration = exploration;
        self.params = Params { alpha: V::ZERO, gamma: V::ZERO };
        self.epsilon = Epsilon::ZERO;
        true
    }

    /// As [`Session::renew`], starting from `table` instead of a zero table
    /// (what [`Session::new`] over `Controller::new(space, *table)` makes).
    pub fn renew_from(
        &mut self,
        space: StateSpace,
        table: &QTable<V, S>,
        rng: R,
        exploration: Exploration,
    ) -> bool {
        if !self.renew(space, rng, exploration) {
            return false;
        }
        self.controller.table = *table;
        true
    }

    /// Starts an episode with these settings: forgets the dwell history, the
    /// held window and the pending update (the table stays).
    pub fn start(&mut self, params: Params<V>, epsilon: Epsilon) {
        self.controller.reset();
        self.params = params;
        self.epsilon = epsilon;
    }

    /// One learning step: `reward` (the bolus's step since the previous
    /// call) updates the previous decision, then an epsilon-greedy window is
    /// chosen for `sensor`. Draws exactly one `u32`.
    pub fn step(&mut self, sensor: SensorWord, reward: V) -> Step {
        *self.step_in(&sensor, reward)
    }

    /// A greedy step inside a session (an evaluation episode): learns
    /// nothing, draws nothing.
    pub fn greedy_step(&mut self, sensor: SensorWord) -> Step {
        *self.greedy_step_in(&sensor)
    }

    /// [`Session::step`], the step held here (read where it lies: a firmware's).
    pub fn step_in(&mut self, sensor: &SensorWord, reward: V) -> &Step {
        self.controller.learn_step_in(
            sensor,
            reward,
            &self.params,
            self.epsilon,
            self.exploration,
            &mut self.rng,
        )
    }

    /// [`Session::greedy_step`], the step held here.
    pub fn greedy_step_in(&mut self, sensor: &SensorWord) -> &Step {
        self.controller.greedy_step_in(sensor)
    }

    /// Ends the episode: the last reward updates the last decision
    /// (bootstrapping from `sensor`'s row: the time limit is not terminal).
    pub fn end(&mut self, sensor: SensorWord, reward: V) {
        self.controller.end_episode(sensor, reward, &self.params);
    }

    /// Sets the controller's update counts (a continued run's:
    /// [`Controller::with_visits`]).
    pub fn set_visits(&mut self, visits: &[[u16; crate::table::ACTIONS]; S]) {
        self.controller.visits = *visits;
    }

    /// Sets one entry of the table and its update count (a warm start
    /// loaded entry by entry); `None`, nothing changed, outside the space.
    pub fn load(&mut self, row: usize, action: usize, value: V, visits: u16) -> Option<()> {
        self.controller.load(row, action, value, visits)
    }

    /// The controller (its table, state space).
    pub fn controller(&self) -> &Controller<V, S> {
        &self.controller
    }

    /// How long a random window lasts.
    pub fn exploration(&self) -> Exploration {
        self.exploration
    }

    /// Changes how long a random window lasts, from the next step on.
    pub fn set_exploration(&mut self, exploration: Exploration) {
        self.exploration = exploration;
    }

    /// The current episode's learning rate and discount.
    pub fn params(&self) -> &Params<V> {
        &self.params
    }

    /// The current episode's exploration probability.
    pub fn epsilon(&self) -> Epsilon {
        self.epsilon
    }

    /// Gives the controller and the RNG back.
    pub fn into_parts(self) -> (Controller<V, S>, R) {
        (self.controller, self.rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::value::I8F24;
    use rand_core::SeedableRng;
    use rand_pcg::Pcg32;

    fn fresh(space: StateSpace, seed: u64) -> Session<I8F24, Pcg32, 8> {
        let controller = Controller::new(space, QTable::new()).unwrap();
        Session::new(controller, Pcg32::seed_from_u64(seed), Exploration::HoldFor(3))
    }

    #[test]
    fn renew_is_new_in_place() {
        let shared = StateSpace::shared(20, &[2, 8, 32]).unwrap();
        let mut session = fresh(StateSpace::paper(1).unwrap(), 9);
        session.start(Params::from_f64(0.5, 0.9), Epsilon::ONE);
        for ring in 0..40u32 {
            session.step(SensorWord::firing(ring % 2).unwrap(), I8F24::from_num(0.25));
        }
        assert_ne!(session.controller().table(), &QTable::new(), "it learnt something");
        assert!(session.renew(shared, Pcg32::seed_from_u64(5), Exploration::HoldFor(3)));
        let mut reference = fresh(shared, 5);
        assert_eq!(session.controller(), reference.controller());
        assert_eq!((session.params(), session.epsilon()), (reference.params(), reference.epsilon()));
        // Same RNG and settings: both go on step for step.
        for s in [&mut session, &mut reference] {
            s.start(Params::from_f64(0.1, 0.99), Epsilon::ONE);
        }
        for k in 0..50u32 {
            let sensor = SensorWord::firing(k % 20).unwrap();
            assert_eq!(
                session.step(sensor, I8F24::from_num(0.01)),
                reference.step(sensor, I8F24::from_num(0.01))
            );
        }
        // 21 rows do not fit 8: refused, nothing changed.
        let before = *session.controller();
        assert!(!session.renew(
            StateSpace::paper(20).unwrap(),
            Pcg32::seed_from_u64(1),
            Exploration::PerStep
        ));
        assert_eq!(session.controller(), &before);
    }
}
