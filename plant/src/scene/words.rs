//! The scene keys whose values are words: the integrator, what to do with
//! an unsafe step, what the sensor word tells and which neurons fire.

use super::declare::{KeyValue, Value};
use serde::{Deserialize, Serialize};

/// What the neuron layer puts in the sensor word.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sensor {
    /// The paper's: the firing ring's bit alone (the default).
    #[default]
    Firing,
    /// Each firing ring's bit, and its ahead bit when the next ring bulges
    /// more than the previous one (the bolus is ahead of the firing ring's
    /// centre): [`controller::SensorWord::firing_side`].
    Side,
}

/// Which neurons fire each step (each fires only above `sensor_threshold`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sensing {
    /// The paper's: only the most displaced neuron fires (ties to the lowest
    /// ring), so at most one does (the default).
    #[default]
    Max,
    /// Every neuron more displaced than both its neighbours (mod the ring
    /// count): the paper's rule applied to each bulge. On a plateau of equal
    /// displacements none of them is a strict peak, so a tie fires the
    /// plateau's first ring, as `max` would.
    Peaks,
    /// Every neuron above the threshold (a bolus of the paper's size fires
    /// about three neighbours).
    Threshold,
}

/// How the physics advances one substep.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Velocity Verlet (the paper's and LAMMPS's `fix nve`): second order,
    /// stable for omega h < 2 with omega the highest frequency of tethers
    /// plus contact. The default.
    #[default]
    Verlet,
    /// Strang splitting: the linear tether spring of each particle is solved
    /// exactly (a rotation in phase space), contact and contraction are
    /// half-kicks around it. Second order; the tether stiffness k_s no
    /// longer limits the step, only the contact does.
    TetherExact,
}

/// What [`crate::Oesophagus::new`] does when the scene's physics step
/// `dt / substeps` is above the safe step estimated from the scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UnsafeStep {
    /// Refuse the scene with an error naming the limit (the default).
    #[default]
    Refuse,
    /// Raise `substeps` to the fewest that make the step safe, and say so.
    Substep,
    /// Run it anyway (to study instability); blow-up is still detected.
    Allow,
}

/// The spellings of a word key, in variant order (serde's `snake_case`
/// names; a test checks each against serde).
macro_rules! spellings {
    ($ty:ty { $($variant:ident => $word:literal),* $(,)? }) => {
        impl $ty {
            /// The spellings a scene file accepts, in variant order.
            pub const SPELLINGS: &'static [&'static str] = &[$($word),*];

            /// This value's spelling in a scene file.
            pub fn spelling(self) -> &'static str {
                match self {
                    $(<$ty>::$variant => $word,)*
                }
            }
        }

        impl KeyValue for $ty {
            fn value(&self) -> Value {
                Value::Word(self.spelling())
            }
        }
    };
}

spellings!(Sensor { Firing => "firing", Side => "side" });
spellings!(Sensing { Max => "max", Peaks => "peaks", Threshold => "threshold" });
spellings!(Integrator { Verlet => "verlet", TetherExact => "tether_exact" });
spellings!(UnsafeStep { Refuse => "refuse", Substep => "substep", Allow => "allow" });

impl Sensor {
    /// Whether this is the paper's one-bit sensor.
    pub fn is_firing(&self) -> bool {
        *self == Sensor::Firing
    }
}

impl Sensing {
    /// Whether this is the paper's rule (at most one neuron fires).
    pub fn is_max(&self) -> bool {
        *self == Sensing::Max
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each spelling reads as serde reads it, as the value that spells it
    /// (`spelling` is an exhaustive match, so every variant has one).
    fn check<T: KeyValue + for<'de> Deserialize<'de>>(words: &[&'static str]) {
        for word in words {
            let value: T = toml::Value::String(word.to_string()).try_into().unwrap();
            assert_eq!(value.value(), Value::Word(word));
        }
    }

    #[test]
    fn the_spellings_are_serdes() {
        check::<Sensor>(Sensor::SPELLINGS);
        check::<Sensing>(Sensing::SPELLINGS);
        check::<Integrator>(Integrator::SPELLINGS);
        check::<UnsafeStep>(UnsafeStep::SPELLINGS);
    }
}
