//! What the closed loop needs from a plant: a sensor word now, one control
//! step under an actuator word, and the bolus's axial position for the
//! episode's distance. The native [`Oesophagus`] and the in-process LAMMPS
//! plant ([`crate::lammps::LammpsPlant`]) both sit behind it.

use crate::oesophagus::{BlowUp, Oesophagus, StepOutcome};
use controller::{ActuatorWord, SensorWord};

/// A plant on the bus: only words and the bolus's axial step cross it.
pub trait Plant {
    /// Rings of the tube (one sensor bit and one muscle bit each).
    fn rings(&self) -> u32;

    /// Control steps in one episode.
    fn steps(&self) -> u32;

    /// Control steps taken since the start of the episode.
    fn steps_done(&self) -> u64;

    /// The firing ring at the current state.
    fn sense(&self) -> SensorWord;

    /// Advances one control period with `actuator` held throughout (zero-order
    /// hold: a new word acts from the period's first half-kick on).
    /// (By reference: a word is a few hundred bytes, held for the step, not moved.)
    fn step(&mut self, actuator: &ActuatorWord) -> Result<StepOutcome, BlowUp>;

    /// [`Plant::step`] writing the outcome into `now` in place; a plant that
    /// can fill the sensor word where it lies saves the closed loop a copy of it.
    fn step_into(&mut self, actuator: &ActuatorWord, now: &mut StepOutcome) -> Result<(), BlowUp> {
        *now = self.step(actuator)?;
        Ok(())
    }

    /// The bolus centre's axial position, unwrapped (it keeps counting past
    /// the period); with several boluses, the mean of their centres.
    fn bolus_z(&self) -> f64;

    /// Boluses in the plant (one unless the scene lists several `[[bolus]]` tables).
    fn bolus_count(&self) -> usize {
        1
    }

    /// Bolus `i`'s centre (the mean of its beads'), axial and unwrapped; NaN past the last.
    fn bolus_z_of(&self, i: usize) -> f64 {
        if i == 0 {
            self.bolus_z()
        } else {
            f64::NAN
        }
    }
}

impl Plant for Oesophagus {
    fn rings(&self) -> u32 {
        self.scene().rings
    }

    fn steps(&self) -> u32 {
        self.scene().steps
    }

    fn steps_done(&self) -> u64 {
        Oesophagus::steps_done(self)
    }

    fn sense(&self) -> SensorWord {
        Oesophagus::sense(self)
    }

    fn step(&mut self, actuator: &ActuatorWord) -> Result<StepOutcome, BlowUp> {
        Oesophagus::step(self, actuator)
    }

    fn step_into(&mut self, actuator: &ActuatorWord, now: &mut StepOutcome) -> Result<(), BlowUp> {
        Oesophagus::step_into(self, actuator, now)
    }

    fn bolus_z(&self) -> f64 {
        match Oesophagus::bolus_count(self) {
            1 => self.bolus_position().z,
            n => (0..n).map(|i| self.bolus_z_of(i)).sum::<f64>() / n as f64,
        }
    }

    fn bolus_count(&self) -> usize {
        Oesophagus::bolus_count(self)
    }

    fn bolus_z_of(&self, i: usize) -> f64 {
        Oesophagus::bolus_z_of(self, i)
    }
}
