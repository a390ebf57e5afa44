//! What an episode learns with: the exploration probability, how long a
//! random window lasts, and the rule's learning rate and discount. Plain
//! data, so every build (greedy ones too) can carry them over the bus; the
//! code that uses them (`explore`, `rule`) is behind the `learning` feature.

use crate::value::QValue;

/// The probability of a random action, in units of 2^-16 (0 ..= 65536), so
/// the target compares integers. Resolution 1.5e-5 is finer than any decay
/// schedule step that matters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Epsilon(u32);

pub(crate) const ONE_BITS: u32 = 1 << 16;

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

    /// From units of 2^-16 as [`Epsilon::bits`] gives them; `None` above 1
    /// (65536), so a bad wire value is refused instead of clamped.
    pub const fn from_bits(bits: u32) -> Option<Epsilon> {
        if bits > ONE_BITS {
            None
        } else {
            Some(Epsilon(bits))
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

/// How long a decision lasts, and which update it gets.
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
    /// Segment (semi-Markov) learning: a decision, greedy or random, is held
    /// while the table row stays the same (a segment); its rewards are
    /// summed, discounted, over the segment, and the decision is updated once,
    /// when the row changes, bootstrapping from the next row. The greedy
    /// policy is one window per row, so a held decision is exactly what the
    /// table can express; the one-step rule instead bootstraps a row's many
    /// self-transitions from itself. One `u32` drawn per segment, at its start.
    Segments(Bootstrap, Rate),
}

/// What a segment update bootstraps from (see [`Exploration::Segments`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Bootstrap {
    /// SARSA: the value of the window actually chosen in the next row.
    Sarsa,
    /// Q-learning: the best value of the next row.
    Max,
}

/// The learning rate of a segment update (see [`Exploration::Segments`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Rate {
    /// The episode's [`Params::alpha`] for every entry.
    Schedule,
    /// Per entry: `max(alpha, C / (C + n))` with `n` the entry's earlier
    /// updates and `C` = [`VISIT_HALF_LIFE`]: the first update of an entry
    /// takes its return as it is, later ones average over more and more
    /// returns, down to the episode's alpha as a floor. A row reached only in
    /// stalls (dwell 32+) learns as fast as a busy one, which a per-episode
    /// schedule starves.
    Visits,
}

pub use crate::visit_rate::VISIT_HALF_LIFE;

/// The update rule a decision gets, apart from how long it lasts: the
/// `Start` and `Schedule` frames carry it in a byte of its own ([`Update::code`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Update {
    /// The one-step rule: each decision is updated on the next step.
    #[default]
    OneStep,
    /// A segment rule ([`Exploration::Segments`]).
    Segment(Bootstrap, Rate),
}

impl Update {
    /// Every rule, in the order of its wire code (0 ..= 4).
    pub const ALL: [Update; 5] = [
        Update::OneStep,
        Update::Segment(Bootstrap::Sarsa, Rate::Schedule),
        Update::Segment(Bootstrap::Max, Rate::Schedule),
        Update::Segment(Bootstrap::Sarsa, Rate::Visits),
        Update::Segment(Bootstrap::Max, Rate::Visits),
    ];

    /// The wire byte: 0 one-step, 1 segment SARSA, 2 segment Q-learning,
    /// 3 and 4 the same with [`Rate::Visits`].
    pub const fn code(self) -> u8 {
        match self {
            Update::OneStep => 0,
            Update::Segment(Bootstrap::Sarsa, Rate::Schedule) => 1,
            Update::Segment(Bootstrap::Max, Rate::Schedule) => 2,
            Update::Segment(Bootstrap::Sarsa, Rate::Visits) => 3,
            Update::Segment(Bootstrap::Max, Rate::Visits) => 4,
        }
    }

    /// The rule of a wire byte; `None` for a byte no rule has.
    pub const fn from_code(code: u8) -> Option<Update> {
        let mut rest: &[Update] = &Update::ALL;
        while let [update, more @ ..] = rest {
            if update.code() == code {
                return Some(*update);
            }
            rest = more;
        }
        None
    }
}

impl Exploration {
    /// The largest hold ([`Exploration::from_hold`]): the wire's hold field
    /// is a `u16` of which every value is a hold, since the update rule has
    /// a field of its own.
    pub const MAX_HOLD: u16 = u16::MAX;

    /// The one-step rule with the one encoding of "hold" used by the CLI,
    /// the training configuration and the bus: 0 = per step, 1 = hold while
    /// the ring fires, n > 1 = hold for n decisions (any n up to
    /// [`Exploration::MAX_HOLD`]).
    pub const fn from_hold(hold: u16) -> Exploration {
        match hold {
            0 => Exploration::PerStep,
            1 => Exploration::HoldWhileRingFires,
            n => Exploration::HoldFor(n),
        }
    }

    /// `hold` under rule `update`: [`Exploration::from_hold`] for the
    /// one-step rule; a segment rule holds each decision for its segment,
    /// so it takes no hold (pass 0).
    pub const fn new(hold: u16, update: Update) -> Exploration {
        match update {
            Update::OneStep => Exploration::from_hold(hold),
            Update::Segment(bootstrap, rate) => Exploration::Segments(bootstrap, rate),
        }
    }

    /// The "hold" number of this exploration ([`Exploration::from_hold`]'s
    /// inverse). `HoldFor(0)` and `HoldFor(1)` act as `PerStep` and give 0;
    /// a segment rule gives 0.
    pub const fn hold(self) -> u16 {
        match self {
            Exploration::PerStep | Exploration::HoldFor(0 | 1) | Exploration::Segments(..) => 0,
            Exploration::HoldWhileRingFires => 1,
            Exploration::HoldFor(n) => n,
        }
    }

    /// The update rule ([`Exploration::new`]'s second half).
    pub const fn update(self) -> Update {
        match self {
            Exploration::Segments(bootstrap, rate) => Update::Segment(bootstrap, rate),
            _ => Update::OneStep,
        }
    }
}

/// Learning rate and discount, stored in the table's value type so the
/// target's update needs no float.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Params<V> {
    /// Learning rate alpha (the paper: 0.8).
    pub alpha: V,
    /// Discount gamma (the paper: 0.9).
    pub gamma: V,
}

impl<V: QValue> Params<V> {
    /// From float settings (host side), saturated into `V`.
    pub fn from_f64(alpha: f64, gamma: f64) -> Self {
        Params { alpha: V::from_f64(alpha), gamma: V::from_f64(gamma) }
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
        assert_eq!(Epsilon::from_bits(65536), Some(Epsilon::ONE));
        assert_eq!(Epsilon::from_bits(65537), None);
    }

    #[test]
    fn hold_and_update_round_trip() {
        for hold in [0u16, 1, 2, 7, u16::MAX - 3, u16::MAX - 1, Exploration::MAX_HOLD] {
            assert_eq!(Exploration::from_hold(hold).hold(), hold);
            assert_eq!(Exploration::from_hold(hold).update(), Update::OneStep, "a hold is never a rule");
        }
        assert_eq!(Exploration::from_hold(1), Exploration::HoldWhileRingFires);
        assert_eq!(Exploration::HoldFor(1).hold(), 0);
        assert_eq!(Exploration::from_hold(u16::MAX), Exploration::HoldFor(u16::MAX));
        for (code, update) in Update::ALL.into_iter().enumerate() {
            assert_eq!(usize::from(update.code()), code);
            assert_eq!(Update::from_code(update.code()), Some(update));
            let e = Exploration::new(0, update);
            assert_eq!((Exploration::new(e.hold(), e.update()), e.update()), (e, update));
        }
        assert_eq!(Update::from_code(5), None);
        assert_eq!(
            Exploration::new(9, Update::Segment(Bootstrap::Max, Rate::Visits)),
            Exploration::Segments(Bootstrap::Max, Rate::Visits)
        );
    }
}
