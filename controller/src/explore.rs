//! Epsilon-greedy exploration without floats: one `u32` draw per decision.

use crate::window::Window;
use rand_core::RngCore;

/// The probability of a random action, in units of 2^-16 (0 ..= 65536), so
/// the target compares integers. Resolution 1.5e-5 is finer than any decay
/// schedule step that matters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Epsilon(u32);

const ONE_BITS: u32 = 1 << 16;

impl Epsilon {
    /// Never explore: the greedy policy.
    pub const ZERO: Epsilon = Epsilon(0);
    /// Always explore: uniform over the 32 windows.
    pub const ONE: Epsilon = Epsilon(ONE_BITS);

    /// `num / den`, clamped to 1; zero when `den` is zero.
    pub const fn from_ratio(num: u32, den: u32) -> Epsilon {
        if den == 0 {
            return Epsilon::ZERO;
        }
        let bits = (num as u64 * ONE_BITS as u64) / den as u64;
        Epsilon(if bits > ONE_BITS as u64 { ONE_BITS } else { bits as u32 })
    }

    /// From a probability, clamped to 0 ..= 1 (NaN gives 0).
    pub fn from_f64(p: f64) -> Epsilon {
        if p.is_nan() || p <= 0.0 {
            Epsilon::ZERO
        } else if p >= 1.0 {
            Epsilon::ONE
        } else {
            // 0 < p < 1, so the product is in 0 .. 65536.
            Epsilon((p * f64::from(ONE_BITS)) as u32)
        }
    }

    /// The linear schedule of the learning trials: 1 at episode 0, falling to
    /// 0 at `decay_episodes` and 0 from then on (integer-only, target-safe).
    pub const fn linear(episode: u32, decay_episodes: u32) -> Epsilon {
        if episode >= decay_episodes {
            Epsilon::ZERO
        } else {
            Epsilon::from_ratio(decay_episodes - episode, decay_episodes)
        }
    }

    /// The probability in units of 2^-16.
    pub const fn bits(self) -> u32 {
        self.0
    }

    /// The probability as `f64` (host side).
    pub fn to_f64(self) -> f64 {
        f64::from(self.0) / f64::from(ONE_BITS)
    }
}

/// How long an exploring (random) window lasts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Exploration {
    /// Textbook epsilon-greedy: every decision is greedy or random on its own.
    #[default]
    PerStep,
    /// Temporally extended: a random window, once drawn, is held for as long
    /// as the same ring keeps firing (every decision still draws one `u32`,
    /// which is ignored while the window is held). The membrane answers a
    /// contraction only after several steps, so a one-step random window
    /// barely changes any reward; a held one does.
    HoldWhileRingFires,
    /// Temporally extended, by count: a random window, once drawn, is held
    /// for this many decisions in all (whatever fires), then a new draw
    /// decides. `HoldFor(1)` is `PerStep`.
    HoldFor(u16),
}

/// Epsilon-greedy: one draw; its high 16 bits decide whether to explore and
/// its low 5 bits pick the random window. One draw per decision, explore or
/// not, keeps two learners on one seed in step.
pub(crate) fn choose<R: RngCore + ?Sized>(greedy: Window, epsilon: Epsilon, rng: &mut R) -> (Window, bool) {
    let draw = rng.next_u32();
    if (draw >> 16) < epsilon.0 {
        let index = (draw as usize) % Window::COUNT;
        (Window::from_index(index).unwrap_or(greedy), true)
    } else {
        (greedy, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_and_conversions() {
        assert_eq!(Epsilon::linear(0, 100), Epsilon::ONE);
        assert_eq!(Epsilon::linear(50, 100).to_f64(), 0.5);
        assert_eq!(Epsilon::linear(100, 100), Epsilon::ZERO);
        assert_eq!(Epsilon::linear(7, 0), Epsilon::ZERO);
        assert_eq!(Epsilon::from_ratio(3, 2), Epsilon::ONE);
        assert_eq!(Epsilon::from_f64(0.25).bits(), 16384);
        assert_eq!(Epsilon::from_f64(f64::NAN), Epsilon::ZERO);
        assert_eq!(Epsilon::from_f64(2.0), Epsilon::ONE);
    }
}
