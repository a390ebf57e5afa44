//! The learning schedule computed where the learner runs: each episode's
//! exploration probability and learning rate from (episode, total episodes,
//! schedule parameters), in `f32`, so a device learns with no host sending
//! it per-episode bits. The host's SIL learner runs this same code when it
//! is asked to (bit-identical to the target); its own default schedule is
//! f64 (`hil`'s `Config::epsilon`), compared with this one in
//! `hil/tests/schedule.rs` and docs/firmware.md.
//!
//! The type is plain data in every build (it crosses the bus); computing
//! with it needs the `learning` feature (and `micromath`).

use crate::settings::{Epsilon, Exploration};
#[cfg(feature = "learning")]
use crate::settings::{Params, ONE_BITS};
use crate::value::DefaultFixed;

/// How epsilon falls over the episodes.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Decay {
    /// `start` at episode 0, falling linearly to 0 at `share * episodes`,
    /// 0 from then on (the shape of the host's default schedule).
    Linear {
        /// Epsilon at episode 0.
        start: Epsilon,
        /// Share of the episodes over which epsilon falls to 0, in `[0, 1]`.
        share: f32,
    },
    /// `start * exp(-episode / tau)`, with `exp` from `micromath`.
    Exponential {
        /// Epsilon at episode 0.
        start: Epsilon,
        /// Decay constant in episodes, positive and finite.
        tau: f32,
    },
}

/// Why schedule parameters were refused (a bus payload, a configuration).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ScheduleError {
    /// `episodes` is 0 (allowed: 1 ..= u32::MAX).
    NoEpisodes,
    /// A linear share outside `[0, 1]` or not finite.
    Share,
    /// An exponential `tau` that is not positive and finite.
    Tau,
    /// A learning rate (start or end) outside `[0, 1]`.
    Alpha,
}

impl core::fmt::Display for ScheduleError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            ScheduleError::NoEpisodes => "episodes must be at least 1",
            ScheduleError::Share => "linear decay share must be finite and in [0, 1]",
            ScheduleError::Tau => "exponential tau must be finite and > 0 (episodes)",
            ScheduleError::Alpha => "alpha and alpha_end must be in [0, 1]",
        })
    }
}

impl core::error::Error for ScheduleError {}

/// A whole learning run's settings, from which every episode's
/// [`Epsilon`] and [`Params`] follow: what a `Schedule` frame carries.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Schedule {
    episodes: u32,
    decay: Decay,
    alpha: DefaultFixed,
    alpha_end: DefaultFixed,
    gamma: DefaultFixed,
    exploration: Exploration,
}

impl Schedule {
    /// A run of `episodes` episodes: epsilon per `decay`; the learning rate
    /// linear from `alpha` at episode 0 to `alpha_end` at the last one;
    /// `gamma` and `exploration` fixed. Checks every range.
    pub fn new(
        episodes: u32,
        decay: Decay,
        alpha: DefaultFixed,
        alpha_end: DefaultFixed,
        gamma: DefaultFixed,
        exploration: Exploration,
    ) -> Result<Schedule, ScheduleError> {
        if episodes == 0 {
            return Err(ScheduleError::NoEpisodes);
        }
        // On the IEEE bits, not with float compares: a greedy build decodes (and refuses) this
        // frame too, and should not link soft-float routines for it. Positive floats order as
        // their bits; the sign bit, NaN and infinity are all above these bounds.
        match decay {
            Decay::Linear { share, .. } if share.to_bits() > 1.0f32.to_bits() => {
                return Err(ScheduleError::Share)
            }
            Decay::Exponential { tau, .. }
                if tau.to_bits() == 0 || tau.to_bits() >= f32::INFINITY.to_bits() =>
            {
                return Err(ScheduleError::Tau)
            }
            _ => {}
        }
        let unit = DefaultFixed::ZERO..=DefaultFixed::ONE;
        if !unit.contains(&alpha) || !unit.contains(&alpha_end) {
            return Err(ScheduleError::Alpha);
        }
        Ok(Schedule { episodes, decay, alpha, alpha_end, gamma, exploration })
    }

    /// Training episodes.
    pub fn episodes(&self) -> u32 {
        self.episodes
    }

    /// How epsilon falls.
    pub fn decay(&self) -> Decay {
        self.decay
    }

    /// Learning rate at episode 0 and at the last episode.
    pub fn alpha_range(&self) -> (DefaultFixed, DefaultFixed) {
        (self.alpha, self.alpha_end)
    }

    /// Discount.
    pub fn gamma(&self) -> DefaultFixed {
        self.gamma
    }

    /// How long a random window lasts, and the update rule.
    pub fn exploration(&self) -> Exploration {
        self.exploration
    }
}

#[cfg(feature = "learning")]
impl Schedule {
    /// Epsilon in `episode` (0-based; past the last episode the schedule
    /// goes on as its formula says).
    pub fn epsilon(&self, episode: u32) -> Epsilon {
        let e = episode as f32;
        let p = match self.decay {
            Decay::Linear { start, share } => {
                let end = share * self.episodes as f32;
                if e >= end {
                    return Epsilon::ZERO;
                }
                unit_f32(start) * (1.0 - e / end)
            }
            Decay::Exponential { start, tau } => unit_f32(start) * micromath::F32(-e / tau).exp().0,
        };
        epsilon_from_f32(p)
    }

    /// Learning rate in `episode`: `alpha + (alpha_end - alpha) * t`,
    /// `t = min(episode / (episodes - 1), 1)`, in f32, rounded to I8F24.
    pub fn alpha(&self, episode: u32) -> DefaultFixed {
        if self.alpha == self.alpha_end {
            return self.alpha;
        }
        let span = self.episodes.saturating_sub(1).max(1) as f32;
        let t = (episode as f32 / span).min(1.0);
        let (a, b) = (self.alpha.to_num::<f32>(), self.alpha_end.to_num::<f32>());
        // Between a and b, so in range; `checked_` rather than `saturating_`, whose NaN check
        // links a panic into the firmware.
        DefaultFixed::checked_from_num(a + (b - a) * t).unwrap_or(self.alpha_end)
    }

    /// The Bellman parameters of `episode`.
    pub fn params(&self, episode: u32) -> Params<DefaultFixed> {
        Params { alpha: self.alpha(episode), gamma: self.gamma }
    }
}

/// An epsilon as a probability in f32 (exact: at most 17 significant bits).
#[cfg(feature = "learning")]
fn unit_f32(epsilon: Epsilon) -> f32 {
    epsilon.bits() as f32 / ONE_BITS as f32
}

/// A probability to epsilon bits, truncated as `Epsilon::from_f64` does;
/// clamped to 0 ..= 1, NaN gives 0.
#[cfg(feature = "learning")]
fn epsilon_from_f32(p: f32) -> Epsilon {
    if p.is_nan() || p <= 0.0 {
        Epsilon::ZERO
    } else if p >= 1.0 {
        Epsilon::ONE
    } else {
        // 0 < p < 1: the product is below 65536, in range of u32.
        Epsilon::from_bits((p * ONE_BITS as f32) as u32).unwrap_or(Epsilon::ONE)
    }
}

#[cfg(all(test, feature = "learning"))]
mod tests {
    use super::*;

    fn fixed(x: f32) -> DefaultFixed {
        DefaultFixed::from_num(x)
    }

    fn schedule(decay: Decay) -> Schedule {
        Schedule::new(10_000, decay, fixed(0.1), fixed(0.001), fixed(0.99), Exploration::PerStep).unwrap()
    }

    #[test]
    fn linear_falls_to_zero_at_its_share() {
        let s = schedule(Decay::Linear { start: Epsilon::ONE, share: 0.9 });
        assert_eq!(s.epsilon(0), Epsilon::ONE);
        assert_eq!(s.epsilon(4500).bits(), 32768);
        assert_eq!(s.epsilon(8999).bits(), 7, "1/9000 of 65536, truncated");
        assert_eq!(s.epsilon(9000), Epsilon::ZERO);
        assert_eq!(s.epsilon(u32::MAX), Epsilon::ZERO);
        let none = schedule(Decay::Linear { start: Epsilon::ONE, share: 0.0 });
        assert_eq!(none.epsilon(0), Epsilon::ZERO);
    }

    #[test]
    fn exponential_decays_monotonically() {
        let s = schedule(Decay::Exponential { start: Epsilon::ONE, tau: 2000.0 });
        assert_eq!(s.epsilon(0), Epsilon::ONE);
        // exp(-1) = 0.36788: 24109.6 in units of 2^-16 (micromath is within 1e-3 relative).
        assert!(s.epsilon(2000).bits().abs_diff(24109) < 30, "{:?}", s.epsilon(2000));
        let mut last = u32::MAX;
        for e in 0..20_000 {
            let bits = s.epsilon(e).bits();
            assert!(bits <= last, "episode {e}: {bits} > {last}");
            last = bits;
        }
        assert_eq!(s.epsilon(u32::MAX), Epsilon::ZERO);
    }

    #[test]
    fn alpha_is_linear_and_exact_when_constant() {
        let s = schedule(Decay::Linear { start: Epsilon::ONE, share: 0.9 });
        assert_eq!(s.alpha(0), fixed(0.1));
        assert_eq!(s.alpha(9999), fixed(0.001));
        assert_eq!(s.alpha(u32::MAX), fixed(0.001));
        let constant = Schedule::new(
            5,
            Decay::Linear { start: Epsilon::ONE, share: 1.0 },
            fixed(0.005),
            fixed(0.005),
            fixed(0.99),
            Exploration::PerStep,
        )
        .unwrap();
        assert!((0..5).all(|e| constant.params(e) == Params { alpha: fixed(0.005), gamma: fixed(0.99) }));
    }

    #[test]
    fn bad_parameters_are_refused() {
        let one = Epsilon::ONE;
        let new = |episodes, decay, alpha| {
            Schedule::new(episodes, decay, alpha, fixed(0.0), fixed(0.9), Exploration::PerStep)
        };
        let lin = Decay::Linear { start: one, share: 0.5 };
        assert_eq!(new(0, lin, fixed(0.1)), Err(ScheduleError::NoEpisodes));
        for share in [-0.1, 1.5, f32::NAN, f32::INFINITY] {
            assert_eq!(new(9, Decay::Linear { start: one, share }, fixed(0.1)), Err(ScheduleError::Share));
        }
        for tau in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            assert_eq!(new(9, Decay::Exponential { start: one, tau }, fixed(0.1)), Err(ScheduleError::Tau));
        }
        assert_eq!(new(9, lin, fixed(1.5)), Err(ScheduleError::Alpha));
        assert_eq!(new(9, lin, fixed(-0.1)), Err(ScheduleError::Alpha));
    }
}
