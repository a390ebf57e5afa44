//! The learning half of [`Controller`] (`learning` feature): the reward of
//! each step updates the previous decision, then an epsilon-greedy window
//! is chosen. [`crate::Session`] wraps these with the RNG and settings.

use crate::bus::SensorWord;
use crate::controller::{Controller, Segment, Step};
use crate::explore;
use crate::settings::{Bootstrap, Epsilon, Exploration, Params, Rate};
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
    /// (and reported as explored) until another ring, or none, fires. With
    /// `Segments`, the decision is held while the row stays the same and
    /// updated once when it changes (see [`Exploration::Segments`]); it draws
    /// one `u32` per segment, where the row changes, and none while it holds
    /// (two learners fed the same sensor words change rows together, so they
    /// stay in step). Otherwise exactly one `u32` per step.
    pub fn learn_step_with<R: RngCore + ?Sized>(
        &mut self,
        sensor: SensorWord,
        reward: V,
        params: &Params<V>,
        epsilon: Epsilon,
        exploration: Exploration,
        rng: &mut R,
    ) -> Step {
        *self.learn_step_in(&sensor, reward, params, epsilon, exploration, rng)
    }

    /// [`Controller::learn_step_with`], the step held here (a step's
    /// actuator word is a few hundred bytes: a firmware reads it where it lies).
    pub fn learn_step_in<R: RngCore + ?Sized>(
        &mut self,
        sensor: &SensorWord,
        reward: V,
        params: &Params<V>,
        epsilon: Epsilon,
        exploration: Exploration,
        rng: &mut R,
    ) -> &Step {
        if let Exploration::Segments(bootstrap, rate) = exploration {
            let state = self.tracker.observe(sensor);
            if !self.hold_segment(state, reward, params) {
                let greedy = self.table.greedy(state).unwrap_or_default();
                let choice = explore::choose(greedy, epsilon, rng);
                self.segment_step(state, params, (bootstrap, rate), choice);
            }
            return self.last();
        }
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
        self.act(state, window, explored);
        self.last()
    }

    /// A learning step that takes `window` instead of choosing one: a shadow
    /// learner (e.g. the f64 reference beside the fixed-point one) fed the
    /// very transitions the acting learner produced. Draws no random number.
    pub fn follow_step(&mut self, sensor: SensorWord, reward: V, params: &Params<V>, window: Window) -> Step {
        let state = self.learn(&sensor, reward, params);
        self.act(state, window, false);
        *self.last()
    }

    /// [`Controller::follow_step`] under the update rule of `exploration`:
    /// with `Segments`, `window` starts a segment where the row changes and
    /// is ignored while it holds (the acting learner holds it too, its rows
    /// being the same). Any other exploration is the one-step rule.
    pub fn follow_step_with(
        &mut self,
        sensor: SensorWord,
        reward: V,
        params: &Params<V>,
        window: Window,
        exploration: Exploration,
    ) -> Step {
        match exploration {
            Exploration::Segments(bootstrap, rate) => {
                let state = self.tracker.observe(sensor);
                if !self.hold_segment(state, reward, params) {
                    self.segment_step(state, params, (bootstrap, rate), (window, false));
                }
                *self.last()
            }
            _ => self.follow_step(sensor, reward, params, window),
        }
    }

    /// Ends an episode: the last reward updates the last decision (the time
    /// limit is not a terminal state, so it bootstraps from `sensor`'s row),
    /// then resets as [`Controller::reset`] does.
    /// An open segment is closed with the last reward, bootstrapping from
    /// the best value of `sensor`'s row.
    pub fn end_episode(&mut self, sensor: SensorWord, reward: V, params: &Params<V>) {
        match self.segment.take() {
            Some(segment) => {
                let state = self.tracker.observe(sensor);
                let sum = segment.sum.add(segment.discount.mul(reward));
                let discount = segment.discount.mul(params.gamma);
                if let Some(next) = self.table.max_value(state) {
                    let target = sum.add(discount.mul(next));
                    let alpha = self.entry_rate(segment.row, segment.window, params, segment.rate);
                    let _ = self.table.update_toward(segment.row, segment.window, target, alpha);
                }
            }
            None => {
                self.learn(&sensor, reward, params);
            }
        }
        self.reset();
    }

    /// The learning rate of this update of (`row`, `window`), counting it:
    /// the episode's alpha, or under [`Rate::Visits`] `max(alpha, C/(C+n))`
    /// (one 32-bit division on target; on the M0, a table for n < 256).
    fn entry_rate(&mut self, row: usize, window: Window, params: &Params<V>, rate: Rate) -> V {
        let Rate::Visits = rate else {
            return params.alpha;
        };
        let Some(n) = self.visits.get_mut(row).and_then(|r| r.get_mut(window.index())) else {
            return params.alpha;
        };
        let visited = *n;
        *n = n.saturating_add(1);
        crate::rule::visit_rate(params.alpha, visited)
    }

    /// The segment rules' step while the row holds: `reward` joins the open
    /// segment's discounted sum; if `state` is still its row, its window is
    /// repeated (no table access, no draw). `None` when a new segment starts.
    fn hold_segment(&mut self, state: usize, reward: V, params: &Params<V>) -> bool {
        let Some(segment) = self.segment.as_mut() else { return false };
        segment.sum = segment.sum.add(segment.discount.mul(reward));
        segment.discount = segment.discount.mul(params.gamma);
        let (row, window, explored) = (segment.row, segment.window, segment.explored);
        if row == state {
            self.act(state, window, explored);
        }
        row == state
    }

    /// The row changed (or the episode began): the open segment, its reward
    /// already summed by [`Self::hold_segment`], is updated toward
    /// `sum + gamma^k Q(state, next)` and `choice` opens the next one.
    fn segment_step(
        &mut self,
        state: usize,
        params: &Params<V>,
        (bootstrap, rate): (Bootstrap, Rate),
        (window, explored): (Window, bool),
    ) {
        if let Some(segment) = self.segment.take() {
            let next = match bootstrap {
                Bootstrap::Sarsa => self.table.value(state, window),
                Bootstrap::Max => self.table.max_value(state),
            };
            if let Some(next) = next {
                let target = segment.sum.add(segment.discount.mul(next));
                let alpha = self.entry_rate(segment.row, segment.window, params, rate);
                // Rows come from the tracker, which stays below count() <= S.
                let _ = self.table.update_toward(segment.row, segment.window, target, alpha);
            }
        }
        self.segment = Some(Segment { row: state, window, explored, sum: V::ZERO, discount: V::ONE, rate });
        self.act(state, window, explored);
    }

    /// Maps `sensor` to its row and applies the pending update into it.
    fn learn(&mut self, sensor: &SensorWord, reward: V, params: &Params<V>) -> usize {
        let state = self.tracker.observe(sensor);
        if let Some((previous, window)) = self.previous.take() {
            // Rows come from the tracker, which stays below count() <= S.
            let _ = self.table.update(previous, window, reward, state, params);
        }
        state
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::StateSpace;
    use crate::table::QTable;
    use crate::value::I8F24;

    fn w0() -> Window {
        Window::from_index(0).unwrap()
    }

    use crate::test_rng::{Greedy as Zero, Lcg};

    /// Ring 10 fires for three steps (one row of the ring-invariant space),
    /// then none: one segment, one update, by hand:
    /// Q = alpha (r1 + g r2 + g^2 r3 + g^3 Q(none, 00000)).
    fn one_segment<V: QValue>(bootstrap: Bootstrap) -> (Controller<V, 2>, [Step; 4]) {
        let space = StateSpace::shared(20, &[]).unwrap();
        let mut c = Controller::<V, 2>::new(space, QTable::new()).unwrap();
        let p = Params::<V>::from_f64(0.5, 0.9);
        let e = Exploration::Segments(bootstrap, Rate::Schedule);
        let ring = SensorWord::firing(10).unwrap();
        let mut rng = Zero;
        let r = |x: f64| V::from_f64(x);
        let s0 = c.learn_step_with(ring, r(0.0), &p, Epsilon::ZERO, e, &mut rng);
        let s1 = c.learn_step_with(ring, r(0.1), &p, Epsilon::ZERO, e, &mut rng);
        let s2 = c.learn_step_with(ring, r(0.2), &p, Epsilon::ZERO, e, &mut rng);
        assert!(c.table().row(0).unwrap().iter().all(|&q| q == V::ZERO), "no update while the row holds");
        let s3 = c.learn_step_with(SensorWord::NONE, r(0.4), &p, Epsilon::ZERO, e, &mut rng);
        (c, [s0, s1, s2, s3])
    }

    #[test]
    fn a_segment_is_updated_once_with_its_discounted_return() {
        let (mut c, steps) = one_segment::<f64>(Bootstrap::Sarsa);
        assert_eq!(steps.map(|s| s.state), [0, 0, 0, 1]);
        let want = 0.5 * (0.1 + 0.9 * 0.2 + 0.81 * 0.4);
        let got = c.table().value(0, w0()).unwrap();
        assert!((got - want).abs() < 1e-15, "{got} vs {want}");
        // The episode ends in "none" with reward 0.8: that segment bootstraps from its own row.
        c.end_episode(SensorWord::NONE, 0.8, &Params::from_f64(0.5, 0.9));
        assert!((c.table().value(1, w0()).unwrap() - 0.4).abs() < 1e-15);
        assert_eq!(c.segment, None);

        let (fixed, _) = one_segment::<I8F24>(Bootstrap::Max);
        let got = fixed.table().value(0, w0()).unwrap().to_f64();
        assert!((got - want).abs() < 8.0 * I8F24::DELTA.to_num::<f64>(), "fixed {got} vs {want}");
    }

    /// Every step's actuator word is its window placed around its sensor
    /// word's ring, whether `act` placed it or repeated the last one: held
    /// segments, explored draws, side words, none, words of another tube,
    /// and a renewed controller on a tube of another length.
    #[test]
    fn every_actuator_word_is_the_window_around_the_ring() {
        use crate::bus::Side;
        use crate::settings::Rate;
        let mut rng = Lcg(7);
        let mut c =
            Controller::<I8F24, 9>::new(StateSpace::shared_side(20, &[2, 8, 32]).unwrap(), QTable::new())
                .unwrap();
        let p = Params::<I8F24>::from_f64(0.1, 0.9);
        let explorations = [Exploration::Segments(Bootstrap::Sarsa, Rate::Visits), Exploration::PerStep];
        for (rings, exploration) in [(20, explorations[0]), (20, explorations[1]), (7, explorations[0])] {
            assert!(c.renew(StateSpace::shared_side(rings, &[2, 8]).unwrap()));
            let mut ring = 0u32;
            for k in 0..4000u32 {
                let r = rng.next_u32();
                if r.is_multiple_of(4) {
                    ring = (r >> 8) % (rings + 2); // rings, rings + 1: none
                }
                let side = if r & 0x1000 == 0 { Side::Behind } else { Side::Ahead };
                let sensor = match r % 13 {
                    0 => SensorWord::firing(1).and_then(|w| w.and(3, side)), // two firing rings: none
                    1 => SensorWord::firing_side(ring, Side::Ahead, 32),     // another tube's word
                    _ => SensorWord::firing_side(ring, side, rings),
                }
                .unwrap_or(SensorWord::NONE);
                let epsilon = Epsilon::from_f64(0.3);
                let step = if k.is_multiple_of(97) {
                    c.greedy_step(sensor)
                } else {
                    c.learn_step_with(sensor, I8F24::from_f64(0.01), &p, epsilon, exploration, &mut rng)
                };
                // A central controller reads one firing ring: two of them are "none".
                let want = match sensor.ring_on(rings) {
                    Some(_) => step.window.actuate(sensor, rings),
                    None => crate::ActuatorWord::RELAXED,
                };
                assert_eq!(step.actuator, want, "{rings} rings, step {k}");
            }
        }
    }

    #[test]
    fn sarsa_and_max_bootstrap_from_different_values() {
        // Q(none, 10000) = 1 beforehand, the best there. The segment closes into "none" with
        // 00000 chosen: SARSA bootstraps from Q(none, 00000) = 0, Max from 1.
        let space = StateSpace::shared(20, &[]).unwrap();
        let mut values = [[0.0f64; 32]; 2];
        values[1][1] = 1.0;
        let mut c = Controller::<f64, 2>::new(space, QTable::from_values(values)).unwrap();
        let p = Params::from_f64(1.0, 0.5);
        let ring = SensorWord::firing(3).unwrap();
        let e = Exploration::Segments(Bootstrap::Sarsa, Rate::Schedule);
        c.follow_step_with(ring, 0.0, &p, w0(), e);
        // The follower is told to pick 00000 in "none" (Q = 0): SARSA bootstraps from 0.
        c.follow_step_with(SensorWord::NONE, 0.25, &p, w0(), e);
        assert_eq!(c.table().value(0, w0()), Some(0.25));
        let mut m = Controller::<f64, 2>::new(space, QTable::from_values(values)).unwrap();
        let e = Exploration::Segments(Bootstrap::Max, Rate::Schedule);
        m.follow_step_with(ring, 0.0, &p, w0(), e);
        m.follow_step_with(SensorWord::NONE, 0.25, &p, w0(), e);
        assert_eq!(m.table().value(0, w0()), Some(0.25 + 0.5 * 1.0));
    }
}
