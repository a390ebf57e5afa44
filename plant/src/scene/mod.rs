//! The scene: every physical and numerical parameter of one oesophagus model.
//!
//! Each key is declared once (`keys.rs`): its field, default, range, whether
//! a family may vary it and its help. The key lists, the defaults,
//! validation, the access by name, the fuzz's ranges and the README's key
//! table ([`key_table`]) derive from [`KEYS`]. Loaded from TOML (keys exactly
//! as the field names), with the paper's Table 1 as the default. Every way in
//! goes through [`Scene::validate`], so a `Scene` a caller holds is always
//! one the plant can run.

mod bolus;
mod bolus_check;
mod check;
mod declare;
mod error;
mod fault;
mod file;
mod keys;
mod skip;
mod table;
mod units;
mod words;

pub use bolus::{BolusKey, BolusSpec, BolusTable, BOLUS_KEYS, BOLUS_TABLE, MAX_BEADS};
pub use declare::{Fuzz, Key, Range, Value, MAX_OPEN_LOOP_RINGS};
pub use error::{FamilyError, FileError, SceneError, ValueError, FAMILY_TABLE};
pub(crate) use fault::{set_tether_stiffness, stiffness_range, tether_stiffness};
pub use fault::{Fault, FaultDraw, FaultError, FaultKey, Neuron, FAULTS_KEY, FAULT_KEYS};
pub(crate) use file::{in_file, parse_table, read_capped};
pub use keys::{key, Scene, FAMILY_KEYS, KEYS, MAX_SUBSTEPS, SCENE_KEYS};
pub use table::{key_table, readme_table, TABLE_END as KEY_TABLE_END, TABLE_START as KEY_TABLE_START};
pub use units::{UnitKey, Units, UnitsError, UNITS_TABLE, UNIT_KEYS};
pub use words::{Integrator, Sensing, Sensor, UnsafeStep};

#[cfg(test)]
mod tests;
