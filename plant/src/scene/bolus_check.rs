//! Validation of the `[[bolus]]` tables (part of [`Scene::validate`]): each
//! key against its declared range, the required ones given, each chain
//! inside its bounds, and no two boluses overlapping.

use super::bolus::{BolusKey, BolusSpec, BOLUS_KEYS};
use super::declare::{Range, Value, MAGNITUDE};
use super::error::SceneError;
use super::keys::Scene;

impl Scene {
    /// The `[[bolus]]` tables: each key against its range (in table
    /// order), the required ones given, the chain inside its bounds; then
    /// every pair of boluses apart (checked after every table is valid).
    pub(super) fn check_boluses(&self) -> Result<(), SceneError> {
        for (index, table) in self.bolus.iter().enumerate() {
            for (key, value) in BOLUS_KEYS.iter().zip(table.values()) {
                match value {
                    Some(value) => self.check_bolus_key(index, key, value)?,
                    None if key.default == "required" => {
                        return Err(SceneError::BolusMissing { index, key: key.name, why: key.default });
                    }
                    None => {}
                }
            }
            let Some(spec) = table.spec() else {
                return Err(SceneError::BolusMissing {
                    index,
                    key: "bond_k",
                    why: "required when beads > 1",
                });
            };
            self.check_chain(index, &spec)?;
        }
        let boluses = self.bolus_specs();
        for (first, a) in boluses.clone().enumerate() {
            for (second, b) in boluses.clone().enumerate().skip(first + 1) {
                self.check_apart((first, &a), (second, &b))?;
            }
        }
        Ok(())
    }

    /// One key of table `index` against its own range.
    fn check_bolus_key(&self, index: usize, key: &BolusKey, value: Value) -> Result<(), SceneError> {
        let (lo, hi) = MAGNITUDE;
        let out = |value: String, allowed: String| SceneError::BolusOutOfRange {
            index,
            key: key.name,
            value,
            allowed,
        };
        match (key.range, value) {
            (Range::Positive, Value::Real(v)) if !(v.is_finite() && (lo..=hi).contains(&v)) => {
                Err(out(v.to_string(), format!("{lo:e} to {hi:e} (reduced units)")))
            }
            (Range::NonNegative, Value::Real(v)) if !(v.is_finite() && (0.0..=hi).contains(&v)) => {
                Err(out(v.to_string(), format!("0 to {hi:e} (reduced units)")))
            }
            (Range::Count(lo, hi), Value::Count(v)) if !(lo..=hi).contains(&v) => {
                Err(out(v.to_string(), format!("{lo} to {hi}")))
            }
            (Range::Start, Value::Real(v)) if !(v.is_finite() && (0.0..self.length).contains(&v)) => {
                Err(out(v.to_string(), format!("in [0, length) = [0, {})", self.length)))
            }
            _ => Ok(()),
        }
    }

    /// The chain of bolus `index`: neighbours between diameter / 2 (so a
    /// bead and its second neighbour, which do touch, are exactly apart at
    /// rest) and one diameter apart, and the whole bolus short enough that
    /// it cannot touch a ring and its periodic image at once.
    fn check_chain(&self, index: usize, spec: &BolusSpec) -> Result<(), SceneError> {
        let out = |key: &'static str, value: String, allowed: String| SceneError::BolusOutOfRange {
            index,
            key,
            value,
            allowed,
        };
        if spec.beads > 1 && !(0.5 * spec.diameter..=spec.diameter).contains(&spec.spacing) {
            return Err(out(
                "spacing",
                spec.spacing.to_string(),
                format!("from diameter / 2 to diameter ({} to {})", 0.5 * spec.diameter, spec.diameter),
            ));
        }
        if spec.span() + self.thickness >= self.length {
            return Err(out(
                if spec.beads > 1 { "beads" } else { "diameter" },
                if spec.beads > 1 { spec.beads.to_string() } else { spec.diameter.to_string() },
                format!(
                    "such that (beads - 1) x spacing + diameter < length - thickness ({}), so the bolus \
                     cannot touch a ring and its periodic image at once",
                    self.length - self.thickness
                ),
            ));
        }
        Ok(())
    }

    /// Boluses `a` and `b` do not overlap: every bead of one is at least
    /// the two radii from every bead of the other, along the tube's period.
    fn check_apart(
        &self,
        (first, a): (usize, &BolusSpec),
        (second, b): (usize, &BolusSpec),
    ) -> Result<(), SceneError> {
        let contact = 0.5 * (a.diameter + b.diameter);
        for i in 0..a.beads {
            for j in 0..b.beads {
                let dz = (a.z0 + a.bead_offset(i)) - (b.z0 + b.bead_offset(j));
                let distance = (dz - self.length * (dz / self.length).round()).abs();
                if distance < contact {
                    return Err(SceneError::BolusOverlap { first, second, distance, contact });
                }
            }
        }
        Ok(())
    }
}
