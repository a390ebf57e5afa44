//! The learning half of [`Controller`] (`learning` feature): the reward of
//! each step updates the previous decision, then an epsilon-greedy window
//! is chosen. [`crate::Session`] wraps these with the RNG and settings.

use crate::bus::SensorWord;
use crate::controller::{Controller, Step};
use crate::explore;
use crate::settings::{Epsilon, Exploration, Params};
use crate::value::QValue;
use crate::window::Window;
use rand_core::RngCore;

impl<V: QValue, const S: usize> Controller<V, S> {
    /// One learning step. `reward` is the bolus's axial step over the plant
    /// step since the previous call (ignored on an episode's first step): it
    /// updates the previous row and window, then an epsilon-greedy window
    /// is chosen for this sensor word. Draws exactly one `u32` from `rng`.
    ///
    /// A training episode, with an f64 shadow learner in lockstep:
    /// ```
    /// use controller::{Controller, Epsilon, Params, QTable, QValue, SensorWord, StateSpace, I8F24};
    /// # struct Lcg(u64);
    /// # impl controller::rand_core::RngCore for Lcg {
    /// #     fn next_u32(&mut self) -> u32 { self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1); (self.0 >> 32) as u32 }
    /// #     fn next_u64(&mut self) -> u64 { u64::from(self.next_u32()) << 32 | u64::from(self.next_u32()) }
    /// #     fn fill_bytes(&mut self, d: &mut [u8]) { d.iter_mut().for_each(|b| *b = self.next_u32() as u8) }
    /// # }
    /// # let mut rng = Lcg(1);
    /// let space = StateSpace::paper(20).unwrap();
    /// let mut fixed = Controller::<I8F24, 21>::new(space, QTable::new()).unwrap();
    /// let mut float = Controller::<f64, 21>::new(space, QTable::new()).unwrap();
    /// let (pf, pd) = (Params::from_f64(0.8, 0.9), Params::from_f64(0.8, 0.9));
    /// let epsilon = Epsilon::linear(0, 5000); // episode 0 of a 5000-episode decay
    /// let (mut sensor, mut dz) = (SensorWord::firing(10).unwrap(), 0.0);
    /// for _ in 0..400 {
    ///     let step = fixed.learn_step(sensor, I8F24::from_f64(dz), &pf, epsilon, &mut rng);
    ///     float.follow_step(sensor, dz, &pd, step.window);
    ///     // ... plant.step(step.actuator) gives the next sensor word and dz
    ///     # (sensor, dz) = (SensorWord::firing(10).unwrap(), 1e-3);
    /// }
    /// fixed.end_episode(sensor, I8F24::from_f64(dz), &pf);
    /// float.end_episode(sensor, dz, &pd);
    /// let greedy = fixed.table().greedy(10).unwrap(); // export: also bits(), value_f64()
    /// assert!(fixed.table().value_f64(10, greedy).unwrap() > 0.0);
    /// ```
    pub fn learn_step<R: RngCore + ?Sized>(
        &mut self,
        sensor: SensorWord,
        reward: V,
        params: &Params<V>,
        epsilon: Epsilon,
        rng: &mut R,
    ) -> Step {
        self.learn_step_with(sensor, reward, params, epsilon, Exploration::PerStep, rng)
    }

    /// [`Controller::learn_step`] with a choice of [`Exploration`]. With
    /// `HoldWhileRingFires`, a random window drawn on some ring is repeated
    /// (and reported as explored) until another ring, or none, fires. Draws
    /// exactly one `u32` from `rng` either way.
    pub fn learn_step_with<R: RngCore + ?Sized>(
        &mut self,
        sensor: SensorWord,
        reward: V,
        params: &Params<V>,
        epsilon: Epsilon,
        exploration: Exploration,
        rng: &mut R,
    ) -> Step {
        let state = self.learn(sensor, reward, params);
        let greedy = self.table.greedy(state).unwrap_or_default();
        let (drawn, explored) = explore::choose(greedy, epsilon, rng);
        let held = match (exploration, self.held) {
            (Exploration::HoldWhileRingFires, Some(h)) if self.tracker.same_ring() => Some(h),
            (Exploration::HoldFor(_), Some((w, left))) if left > 0 => Some((w, left)),
            _ => None,
        };
        let (window, explored, left) = match held {
            Some((w, left)) => (w, true, left.saturating_sub(1)),
            None => (drawn, explored, 0),
        };
        self.held = match exploration {
            Exploration::HoldWhileRingFires if explored && sensor.ring().is_some() => Some((window, 0)),
            Exploration::HoldFor(n) if explored && held.is_none() && n > 1 => Some((window, n - 1)),
            Exploration::HoldFor(_) if held.is_some() && left > 0 => Some((window, left)),
            _ => None,
        };
        self.act(sensor, state, window, explored)
    }

    /// A learning step that takes `window` instead of choosing one: a shadow
    /// learner (e.g. the f64 reference beside the fixed-point one) fed the
    /// very transitions the acting learner produced. Draws no random number.
    pub fn follow_step(&mut self, sensor: SensorWord, reward: V, params: &Params<V>, window: Window) -> Step {
        let state = self.learn(sensor, reward, params);
        self.act(sensor, state, window, false)
    }

    /// Ends an episode: the last reward updates the last decision (the time
    /// limit is not a terminal state, so it bootstraps from `sensor`'s row),
    /// then resets as [`Controller::reset`] does.
    pub fn end_episode(&mut self, sensor: SensorWord, reward: V, params: &Params<V>) {
        self.learn(sensor, reward, params);
        self.reset();
    }

    /// Maps `sensor` to its row and applies the pending update into it.
    fn learn(&mut self, sensor: SensorWord, reward: V, params: &Params<V>) -> usize {
        let state = self.tracker.observe(sensor);
        if let Some((previous, window)) = self.previous.take() {
            // Rows come from the tracker, which stays below count() <= S.
            let _ = self.table.update(previous, window, reward, state, params);
        }
        state
    }
}
