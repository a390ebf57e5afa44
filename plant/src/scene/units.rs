//! What a reduced unit is in SI: the scene's optional `[units]` table.
//!
//! ```toml
//! [units]
//! length = 0.01    # metres per reduced length unit (here: the lumen radius R = 1 is 1 cm)
//! time = 0.25      # seconds per reduced time unit
//! mass = 0.0004    # kilograms per reduced mass unit
//! ```
//!
//! The plant runs in reduced units whatever the table says (LAMMPS's
//! `units lj` too); outputs that know the scene's units also report in SI.
//! Without the table a scene has no SI reading, and nothing is converted.

use serde::{Deserialize, Serialize};

/// The name of the table in a scene file (and `--set units={ .. }`).
pub const UNITS_TABLE: &str = "units";

/// SI per reduced unit of length, time and mass.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Units {
    /// Metres per reduced length unit.
    pub length: f64,
    /// Seconds per reduced time unit.
    pub time: f64,
    /// Kilograms per reduced mass unit.
    pub mass: f64,
}

/// One key of the `[units]` table (for the README's key table).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitKey {
    pub name: &'static str,
    /// The SI unit a reduced unit is given in.
    pub si: &'static str,
    pub help: &'static str,
}

/// Every key of the `[units]` table, in table order.
pub const UNIT_KEYS: &[UnitKey] = &[
    UnitKey {
        name: "length",
        si: "m",
        help: "Metres per reduced length unit (the lumen radius R is R of them).",
    },
    UnitKey { name: "time", si: "s", help: "Seconds per reduced time unit (a control step is dt of them)." },
    UnitKey { name: "mass", si: "kg", help: "Kilograms per reduced mass unit." },
];

/// A `[units]` key that is not a positive finite number.
#[derive(Debug, thiserror::Error)]
#[error(
    "scene key `[{UNITS_TABLE}] {key}` = {value}: must be a positive finite number ({si} per reduced unit)"
)]
pub struct UnitsError {
    pub key: &'static str,
    pub value: f64,
    pub si: &'static str,
}

impl Units {
    /// Every key positive and finite.
    pub(crate) fn check(&self) -> Result<(), UnitsError> {
        for (key, value) in [("length", self.length), ("time", self.time), ("mass", self.mass)] {
            if !(value.is_finite() && value > 0.0) {
                let si = UNIT_KEYS.iter().find(|k| k.name == key).map_or("", |k| k.si);
                return Err(UnitsError { key, value, si });
            }
        }
        Ok(())
    }

    /// Metres per second per reduced velocity unit.
    pub fn velocity(&self) -> f64 {
        self.length / self.time
    }

    /// Newtons per reduced force unit.
    pub fn force(&self) -> f64 {
        self.mass * self.length / (self.time * self.time)
    }

    /// Pascals per reduced pressure unit (force per length squared).
    pub fn pressure(&self) -> f64 {
        self.force() / (self.length * self.length)
    }
}
