//! Several boluses: the `[[bolus]]` tables of a scene file, each key
//! declared once here (as `keys.rs` declares the scene's keys; the README's
//! key table lists them after those), and the one-bolus shorthand.
//!
//! ```toml
//! [[bolus]]
//! diameter = 2.5
//! mass = 12.0
//! z0 = 4.2
//!
//! [[bolus]]            # a soft bolus: three beads joined by harmonic bonds
//! diameter = 2.0
//! mass = 9.0
//! z0 = 12.0
//! beads = 3
//! bond_k = 200.0
//! ```
//!
//! A scene without a `[[bolus]]` table has one bolus, one bead, built from
//! `bolus_diameter`, `bolus_mass` and `bolus_z0`; with tables, those three
//! keys are not read.

use super::declare::{KeyValue, Range, Value};
use serde::{Deserialize, Serialize};

/// The name of the array of tables in a scene file.
pub const BOLUS_TABLE: &str = "bolus";

/// The most beads of one bolus (a bolus a few rings long needs a handful).
pub const MAX_BEADS: u32 = 256;

/// One key of a `[[bolus]]` table, as declared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BolusKey {
    /// The key inside the table.
    pub name: &'static str,
    /// The values it takes on its own (the spacing's bounds against the
    /// diameter are [`super::Scene::validate`]'s).
    pub range: Range,
    /// What a table that leaves it out means.
    pub default: &'static str,
    /// One line of help (the field's first doc line).
    pub help: &'static str,
}

/// Declares the `[[bolus]]` table: every key optional in the file (a
/// missing required one is refused by validation, naming it), its range,
/// what leaving it out means, and its help.
macro_rules! declare_bolus {
    ($(
        #[doc = $help:literal]
        $field:ident: $ty:ty, $range:expr, default: $default:literal;
    )*) => {
        /// One `[[bolus]]` table as the file gives it (the keys it leaves out
        /// are `None`; [`BolusSpec`] is the resolved bolus).
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct BolusTable {
            $(
                #[doc = $help]
                #[serde(default, skip_serializing_if = "Option::is_none")]
                pub $field: Option<$ty>,
            )*
        }

        /// Every `[[bolus]]` key's declaration, in table order.
        pub const BOLUS_KEYS: &[BolusKey] = &[
            $(BolusKey { name: stringify!($field), range: $range, default: $default, help: $help.trim_ascii() },)*
        ];

        impl BolusTable {
            /// Every key's value (`None`: left out), in table order (as [`BOLUS_KEYS`]).
            pub(super) fn values(&self) -> [Option<Value>; BOLUS_KEYS.len()] {
                [$(self.$field.as_ref().map(KeyValue::value),)*]
            }
        }
    };
}

declare_bolus! {
    /// Diameter of the bolus, or of each of its beads.
    diameter: f64, Range::Positive, default: "required";
    /// Mass of the bolus, shared equally by its beads.
    mass: f64, Range::Positive, default: "required";
    /// Initial axial position of the bolus centre (the mean of its bead centres).
    z0: f64, Range::Start, default: "required";
    /// Beads along the axis: 1 is a rigid sphere, more a soft bolus (a chain joined by harmonic bonds).
    beads: u32, Range::Count(1, MAX_BEADS), default: "1";
    /// Stiffness k_b of each bond between neighbouring beads (force k_b (r - spacing)).
    bond_k: f64, Range::NonNegative, default: "required when beads > 1";
    /// Distance between neighbouring bead centres at rest (from diameter / 2 to diameter).
    spacing: f64, Range::Positive, default: "diameter / 2";
}

/// One bolus as the plant builds it: `beads` spheres of diameter `diameter`
/// and mass `mass / beads` on the axis, centred on `z0`, neighbours
/// `spacing` apart and joined by bonds of stiffness `bond_k`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BolusSpec {
    pub diameter: f64,
    pub mass: f64,
    pub z0: f64,
    pub beads: u32,
    pub bond_k: f64,
    pub spacing: f64,
}

impl BolusSpec {
    /// Mass of one bead: `mass / beads`.
    pub fn bead_mass(&self) -> f64 {
        self.mass / f64::from(self.beads)
    }

    /// Axial offset of bead `j` from the bolus centre at rest: the chain is
    /// centred on `z0`, (j - (beads - 1) / 2) spacing.
    pub fn bead_offset(&self, j: u32) -> f64 {
        (f64::from(j) - 0.5 * f64::from(self.beads - 1)) * self.spacing
    }

    /// Where bead `j` starts on the axis: `z0` itself for a one-bead bolus
    /// (bit for bit, also -0.0), else `z0` plus [`Self::bead_offset`].
    pub fn bead_z0(&self, j: u32) -> f64 {
        if self.beads == 1 {
            self.z0
        } else {
            self.z0 + self.bead_offset(j)
        }
    }

    /// Axial extent of the bolus at rest, from its first bead's surface to its last's.
    pub fn span(&self) -> f64 {
        f64::from(self.beads - 1) * self.spacing + self.diameter
    }
}

impl BolusTable {
    /// The resolved bolus; `None` for a table missing a required key
    /// (validation refuses it, naming the key).
    pub fn spec(&self) -> Option<BolusSpec> {
        let diameter = self.diameter?;
        let beads = self.beads.unwrap_or(1);
        let bond_k = match (self.bond_k, beads) {
            (Some(k), _) => k,
            (None, 1) => 0.0,
            (None, _) => return None,
        };
        Some(BolusSpec {
            diameter,
            mass: self.mass?,
            z0: self.z0?,
            beads,
            bond_k,
            spacing: self.spacing.unwrap_or(0.5 * diameter),
        })
    }
}
