//! Validation: every key against its declared [`Range`], then the keys
//! against each other. Every way to a [`Scene`] goes through it, so a scene
//! a caller holds is always one the plant can run.

use super::declare::{Range, Value, MAGNITUDE, MAX_OPEN_LOOP_RINGS};
use super::error::SceneError;
use super::fault::{Fault, FaultError, Neuron};
use super::keys::{Scene, KEYS};

/// The thinnest membrane, as a share of the radius: thinner particles make a
/// Hertz contact too soft to stop the bolus (R_eff -> 0).
const MIN_THICKNESS: f64 = 0.01;

/// The pass of [`Range::pass`] at which the keys are checked against each other.
const GEOMETRY_PASS: u8 = 3;

fn out(key: &'static str, value: impl ToString, allowed: impl ToString) -> SceneError {
    SceneError::OutOfRange { key, value: value.to_string(), allowed: allowed.to_string() }
}

/// A real value as a person reads it: `1e308`, not its 309 digits.
fn shown(v: f64) -> String {
    let plain = v.to_string();
    if plain.len() > 20 {
        format!("{v:e}")
    } else {
        plain
    }
}

impl Scene {
    /// Checks every key against its allowed range, and the keys against each other.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.validate_up_to(controller::MAX_RINGS, "the bus words carry up to")
    }

    /// [`Self::validate`] for a plant driven open loop (no bus, see
    /// [`crate::Oesophagus::open_loop`]): rings up to [`MAX_OPEN_LOOP_RINGS`].
    pub fn validate_open_loop(&self) -> Result<(), SceneError> {
        self.validate_up_to(MAX_OPEN_LOOP_RINGS, "the open-loop plant takes up to")
    }

    /// The checks, with the largest ring count allowed and why (for the message: `why_max`
    /// followed by the count).
    fn validate_up_to(&self, max_rings: u32, why_max: &'static str) -> Result<(), SceneError> {
        let values = self.values();
        for pass in 0..=Range::Start.pass().unwrap_or(0) {
            if pass == GEOMETRY_PASS {
                self.check_geometry()?;
                continue;
            }
            for (key, value) in KEYS.iter().zip(values) {
                if key.range.pass() == Some(pass) {
                    self.check_key(key.name, &key.range, value, max_rings, why_max)?;
                }
            }
        }
        self.check_boluses()?;
        self.check_faults()?;
        if let Some(units) = &self.units {
            units.check()?;
        }
        Ok(())
    }

    /// One key against its own range.
    fn check_key(
        &self,
        key: &'static str,
        range: &Range,
        value: Value,
        max_rings: u32,
        why_max: &'static str,
    ) -> Result<(), SceneError> {
        let (lo, hi) = MAGNITUDE;
        match (range, value) {
            (Range::Positive, Value::Real(v)) if !(v.is_finite() && (lo..=hi).contains(&v)) => {
                Err(out(key, shown(v), format!("{lo:e} to {hi:e} (reduced units)")))
            }
            (Range::NonNegative, Value::Real(v)) if !(v.is_finite() && (0.0..=hi).contains(&v)) => {
                Err(out(key, shown(v), format!("0 to {hi:e} (reduced units)")))
            }
            (Range::Rings, Value::Count(v)) => {
                let min = controller::WINDOW_LEN;
                if (min..=max_rings).contains(&v) {
                    Ok(())
                } else {
                    Err(out(
                        key,
                        v,
                        format!("{min} to {max_rings} (a window spans {min} rings; {why_max} {max_rings})"),
                    ))
                }
            }
            (Range::Count(lo, hi), Value::Count(v)) if !(*lo..=*hi).contains(&v) => {
                Err(out(key, v, format!("{lo} to {hi}")))
            }
            (Range::Start, Value::Real(v)) if !(v.is_finite() && (0.0..self.length).contains(&v)) => {
                Err(out(key, shown(v), format!("in [0, length) = [0, {})", shown(self.length))))
            }
            _ => Ok(()),
        }
    }

    /// The keys against each other: the membrane has an inside and holds the
    /// bolus, and the bolus fits between a ring and its periodic image.
    fn check_geometry(&self) -> Result<(), SceneError> {
        if self.thickness < MIN_THICKNESS * self.radius {
            return Err(out(
                "thickness",
                self.thickness,
                format!(
                    ">= {MIN_THICKNESS} x radius ({}), so the contact can hold the bolus",
                    MIN_THICKNESS * self.radius
                ),
            ));
        }
        if self.thickness >= self.radius {
            return Err(out(
                "thickness",
                self.thickness,
                format!("< radius ({}), so the membrane has an inside", self.radius),
            ));
        }
        if self.thickness >= self.length {
            // No bolus diameter could pass the next check: the thickness is at fault, not the bolus.
            return Err(out(
                "thickness",
                shown(self.thickness),
                format!(
                    "< length ({}), so a bolus fits between a ring and its periodic image",
                    shown(self.length)
                ),
            ));
        }
        let reach = self.bolus_diameter + self.thickness;
        if reach >= self.length {
            return Err(out(
                "bolus_diameter",
                self.bolus_diameter,
                format!(
                    "< length - thickness ({}), so the bolus cannot touch a ring and its periodic image at once",
                    self.length - self.thickness
                ),
            ));
        }
        Ok(())
    }
}

impl Scene {
    /// The `faults` entries: each on its own, then no neuron both silent and stuck.
    pub(super) fn check_faults(&self) -> Result<(), SceneError> {
        for (index, fault) in self.faults.iter().enumerate() {
            let refuse = |reason| SceneError::Fault { index, ring: fault.ring, reason };
            fault.check(self.rings).map_err(refuse)?;
            if fault.neuron == Some(Neuron::Silent) {
                let stuck = |f: &Fault| f.ring == fault.ring && f.neuron == Some(Neuron::Stuck);
                if let Some(other) = self.faults.iter().position(stuck) {
                    return Err(refuse(FaultError::SilentAndStuck(other)));
                }
            }
        }
        Ok(())
    }
}
