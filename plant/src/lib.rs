//! The plant: a discrete-multiphysics model of the oesophagus (MODEL.md).
//!
//! Lattice springs tether each membrane particle to its place on a ring; the
//! bolus is one sphere touching them through Hertzian contact; a contracting
//! ring pulls its particles towards the axis. Each control step the plant
//! takes an [`ActuatorWord`](controller::ActuatorWord) and reports a
//! [`SensorWord`](controller::SensorWord) and the bolus's axial step.

pub mod capped;
mod contact;
mod equilibrium;
mod family;
pub mod lammps;
mod oesophagus;
mod plant;
mod scene;
pub mod stability;

pub use equilibrium::EquilibriumError;
pub use family::{Family, KeyRange};
/// The vector type of the plant's API (positions, velocities), so callers need no nalgebra.
pub use nalgebra::Vector3;
pub use oesophagus::{
    firing_ring, sensor_word, BeadState, BlowUp, Cause, Energy, NeuronFaults, Oesophagus, PlantError,
    RingSet, StepOutcome, ENERGY_CHECK_EVERY,
};
pub use plant::Plant;
pub use scene::{
    key_table, readme_table, FamilyError, FileError, Fuzz, Integrator, Key, Range, Scene, SceneError,
    Sensing, Sensor, UnsafeStep, Value, ValueError, FAMILY_KEYS, KEYS, KEY_TABLE_END, KEY_TABLE_START,
    MAX_OPEN_LOOP_RINGS, MAX_SUBSTEPS, SCENE_KEYS,
};
pub use scene::{BolusKey, BolusSpec, BolusTable, BOLUS_KEYS, BOLUS_TABLE, MAX_BEADS};
pub use scene::{Fault, FaultDraw, FaultError, FaultKey, Neuron, FAULTS_KEY, FAULT_KEYS};
pub use scene::{UnitKey, Units, UnitsError, UNITS_TABLE, UNIT_KEYS};
pub use stability::{StepCheck, StepEstimate};
