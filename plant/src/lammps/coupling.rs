//! The coupling file: which LAMMPS groups are the neurons and muscles of a deck.
//!
//! Any deck can be a plant once a coupling file (TOML) says, per ring, the group whose mean
//! radial displacement is its neuron and the group its contraction acts on, which group is the
//! bolus (its axial step is the reward), the sensor threshold, and how the deck contracts: the
//! group `contract` that a `fix addforce` with the atom variables `force` acts on. The project's
//! own export comes with a generated one ([`Coupling::for_export`]), so every scene runs
//! without a hand-written file.
//!
//! ```toml
//! deck = "in.lammps"            # relative to the coupling file; must not `run`
//! commands = ["group ring_0 id 1:24"]   # run after the deck (optional)
//! steps = 400                   # control steps per episode
//! substeps = 1                  # LAMMPS steps per control step
//! threshold = 0.05              # a neuron fires above this mean displacement
//! sensor = "firing"             # or "side": the word also tells the bulging neighbour (optional)
//! sensing = "max"               # or "peaks", "threshold": which neurons fire (optional)
//! silent = [7]                  # rings whose neuron never fires (optional)
//! stuck = [3]                   # rings whose neuron fires every step (optional)
//! radius = 1.0                  # displacement = sqrt(x^2 + y^2) - radius (axis x = y = 0)
//! bolus = "bolus"
//! boluses = ["bolus1", "bolus2"]   # several boluses: a group each (optional)
//! contract = "contract"         # the group fix addforce acts on
//! force = ["cfx", "cfy", ""]    # atom variables of its force per atom ("" = no component)
//! [[ring]]                      # ring 0, then ring 1, ...: each by two groups
//! sense = "ring_0"
//! contract = "ring_0"
//! ```
//!
//! or every ring by its atoms' IDs, neuron and muscle alike (`[[ring]]` then `ids = "1:24"`,
//! LAMMPS's range syntax). A ring named by atom IDs needs no group of its own: LAMMPS allows
//! 32 groups in all, so a tube of more than about 25 rings must be coupled this way (the
//! project's export is).

use super::files::ring_ids;
use crate::scene::Scene;
use controller::MAX_RINGS;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One ring: its neuron and its muscle, as two groups or as one range of atom IDs.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RingGroups {
    /// The group whose mean outward radial displacement is the ring's neuron.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub sense: String,
    /// The group the ring's contraction acts on.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub contract: String,
    /// Instead of the two groups: the ring's atoms by ID, `"lo:hi"` or `"id"` (LAMMPS's
    /// range syntax), its neuron and its muscle alike.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub ids: String,
}

impl RingGroups {
    /// The ring's atom IDs `(lo, hi)`, when it is given by IDs and they parse (`lo <= hi`, from 1).
    pub fn id_range(&self) -> Option<(u64, u64)> {
        let (lo, hi) = self.ids.split_once(':').unwrap_or((&self.ids, &self.ids));
        let (lo, hi) = (lo.trim().parse::<u64>().ok()?, hi.trim().parse::<u64>().ok()?);
        (1 <= lo && lo <= hi).then_some((lo, hi))
    }
}

/// A coupling file (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Coupling {
    /// The input deck, relative to the coupling file's folder (where LAMMPS runs it).
    pub deck: PathBuf,
    /// Commands run after the deck.
    #[serde(default)]
    pub commands: Vec<String>,
    /// Control steps per episode.
    pub steps: u32,
    /// LAMMPS steps per control step.
    pub substeps: u32,
    /// A ring fires when its mean displacement is above this (and the largest).
    pub threshold: f64,
    /// The sensor word's kind (the scene's `sensor`): the firing ring alone, or with its side.
    #[serde(default)]
    pub sensor: crate::Sensor,
    /// Which neurons fire (the scene's `sensing`); left out when the paper's `max`.
    #[serde(default, skip_serializing_if = "crate::Sensing::is_max")]
    pub sensing: crate::Sensing,
    /// Rings whose neuron never fires (the scene's silent neurons).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub silent: Vec<u32>,
    /// Rings whose neuron fires every step (the scene's stuck neurons).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stuck: Vec<u32>,
    /// Radius the displacement is measured from.
    pub radius: f64,
    /// The bolus group (its centre of mass's unwrapped z is the bolus position).
    pub bolus: String,
    /// Several boluses: each one's group, in order (its centre of mass is its
    /// position; the plant's position is their mean). Empty: `bolus` is the one.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub boluses: Vec<String>,
    /// The group the deck's contraction `fix addforce` acts on.
    pub contract: String,
    /// The atom variables of that fix's force (x, y, z; "" for none).
    pub force: [String; 3],
    /// The rings, ring 0 first.
    pub ring: Vec<RingGroups>,
}

/// A LAMMPS group or variable name: letters, digits and underscores (LAMMPS's own rule).
fn valid_id(id: &str) -> bool {
    !id.is_empty() && id.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// A coupling field out of its range (named, with the range).
#[derive(Debug, thiserror::Error)]
pub enum FieldError {
    #[error("ring: {0} rings, allowed 1..={MAX_RINGS} (the sensor word's width)")]
    Rings(usize),
    #[error("steps = 0, allowed 1..")]
    NoSteps,
    #[error("substeps = 0, allowed 1..")]
    NoSubsteps,
    #[error("threshold = {0}, allowed: a finite number")]
    Threshold(f64),
    #[error("radius = {0}, allowed: finite and >= 0")]
    Radius(f64),
    #[error("ring {ring}: {field} = {id:?}, allowed: a LAMMPS group name ([A-Za-z0-9_]+)")]
    RingGroup { ring: usize, field: &'static str, id: String },
    #[error("ring {ring}: ids = {ids:?}, allowed: \"lo:hi\" or \"id\", atom IDs 1 <= lo <= hi, and then no sense or contract group")]
    RingIds { ring: usize, ids: String },
    #[error(
        "ring {ring}: the rings are given {first} (ring 0) and {this} here, allowed: one form for every ring"
    )]
    RingForms { ring: usize, first: &'static str, this: &'static str },
    #[error("{field} = {id:?}, allowed: a LAMMPS group name ([A-Za-z0-9_]+)")]
    Group { field: &'static str, id: String },
    #[error("force ({axis}) = {id:?}, allowed: an atom variable name or \"\"")]
    Force { axis: &'static str, id: String },
    #[error("{field} = [.., {ring}, ..], allowed: rings 0..={last}", last = .rings - 1)]
    FaultRing { field: &'static str, ring: u32, rings: usize },
}

/// Why a coupling file was refused.
#[derive(Debug, thiserror::Error)]
#[error("coupling file {}", path.display())]
pub struct CouplingError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    #[source]
    pub source: CouplingFault,
}

/// What was wrong with a coupling file.
#[derive(Debug, thiserror::Error)]
pub enum CouplingFault {
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Toml(#[from] toml::de::Error),
    #[error(transparent)]
    Field(#[from] FieldError),
}

impl Coupling {
    /// Reads and checks a coupling file; `deck` becomes absolute (beside the file).
    pub fn read(path: &Path) -> Result<Coupling, CouplingError> {
        let fail = |source: CouplingFault| CouplingError { path: path.to_path_buf(), source };
        let text =
            crate::capped::read_to_string(path, 1 << 20).map_err(|e| fail(CouplingFault::Io(e.into())))?;
        let mut coupling: Coupling = toml::from_str(&text).map_err(|e| fail(CouplingFault::Toml(e)))?;
        let dir = path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
        coupling.deck = dir.join(&coupling.deck);
        coupling.validate().map_err(|e| fail(e.into()))?;
        Ok(coupling)
    }

    /// The field that is out of range, named with its allowed range.
    pub fn validate(&self) -> Result<(), FieldError> {
        let rings = self.ring.len();
        if rings == 0 || rings > MAX_RINGS as usize {
            return Err(FieldError::Rings(rings));
        }
        if self.steps == 0 {
            return Err(FieldError::NoSteps);
        }
        if self.substeps == 0 {
            return Err(FieldError::NoSubsteps);
        }
        if !self.threshold.is_finite() {
            return Err(FieldError::Threshold(self.threshold));
        }
        if !(self.radius.is_finite() && self.radius >= 0.0) {
            return Err(FieldError::Radius(self.radius));
        }
        let form = |r: &RingGroups| if r.ids.is_empty() { "by groups" } else { "by atom IDs" };
        let first = form(&self.ring[0]);
        for (k, r) in self.ring.iter().enumerate() {
            if form(r) != first {
                return Err(FieldError::RingForms { ring: k, first, this: form(r) });
            }
            if !r.ids.is_empty() {
                if r.id_range().is_none() || !r.sense.is_empty() || !r.contract.is_empty() {
                    return Err(FieldError::RingIds { ring: k, ids: r.ids.clone() });
                }
                continue;
            }
            for (field, id) in [("sense", &r.sense), ("contract", &r.contract)] {
                if !valid_id(id) {
                    return Err(FieldError::RingGroup { ring: k, field, id: id.clone() });
                }
            }
        }
        let boluses = self.boluses.iter().map(|b| ("boluses", b));
        for (field, id) in [("bolus", &self.bolus), ("contract", &self.contract)].into_iter().chain(boluses) {
            if !valid_id(id) {
                return Err(FieldError::Group { field, id: id.clone() });
            }
        }
        for (field, faulty) in [("silent", &self.silent), ("stuck", &self.stuck)] {
            if let Some(&ring) = faulty.iter().find(|&&k| k as usize >= rings) {
                return Err(FieldError::FaultRing { field, ring, rings });
            }
        }
        for (axis, v) in ["x", "y", "z"].into_iter().zip(&self.force) {
            if !v.is_empty() && !valid_id(v) {
                return Err(FieldError::Force { axis, id: v.clone() });
            }
        }
        Ok(())
    }

    /// The faulty neurons, as the sensing rule takes them.
    pub fn neurons(&self) -> crate::NeuronFaults {
        crate::NeuronFaults::new(self.silent.clone(), self.stuck.clone())
    }

    /// The coupling of the project's own export of `scene` (deck `in.lammps` of an
    /// [`Actuation::Window`](super::Actuation::Window) export): each ring by its atom IDs, so
    /// a tube of any length fits LAMMPS's 32 groups.
    pub fn for_export(scene: &Scene) -> Coupling {
        let ring = (0..scene.rings)
            .map(|k| RingGroups { ids: ring_ids(scene, k), ..RingGroups::default() })
            .collect();
        // The deck's thermo line (pe, ke) would be computed at every control step's `run`.
        let commands = vec!["thermo_style custom step".to_string()];
        Coupling {
            deck: PathBuf::from("in.lammps"),
            commands,
            steps: scene.steps,
            substeps: scene.substeps,
            threshold: scene.sensor_threshold,
            sensor: scene.sensor,
            sensing: scene.sensing,
            silent: crate::NeuronFaults::of(scene).silent().to_vec(),
            stuck: crate::NeuronFaults::of(scene).stuck().to_vec(),
            radius: scene.radius,
            bolus: "bolus".into(),
            boluses: match scene.boluses().len() {
                1 => Vec::new(),
                n => (1..=n).map(|i| format!("bolus{i}")).collect(),
            },
            contract: "contract".into(),
            force: ["cfx".into(), "cfy".into(), String::new()],
            ring,
        }
    }

    /// The file's text (TOML).
    pub fn to_toml(&self) -> String {
        let head = "# peristalsis coupling: the deck's neurons and muscles (plant::lammps::Coupling)\n";
        format!("{head}{}", toml::to_string(self).unwrap_or_default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_export_coupling_round_trips_and_bad_fields_are_named() {
        let scene = Scene::default();
        let c = Coupling::for_export(&scene);
        assert_eq!(c.ring.len(), 20);
        assert_eq!(c.ring[8].ids, "193:216");
        assert_eq!(c.ring[8].id_range(), Some((193, 216)));
        let back: Coupling = toml::from_str(&c.to_toml()).unwrap();
        assert_eq!(back, c);
        assert!(c.validate().is_ok());
        let bad = Coupling { ring: Vec::new(), ..c.clone() };
        assert!(bad.validate().unwrap_err().to_string().contains(&format!("allowed 1..={MAX_RINGS}")));
        let mut bad = c.clone();
        bad.ring[3].ids = "9:2".into();
        assert!(bad.validate().unwrap_err().to_string().starts_with("ring 3: ids = \"9:2\", allowed"));
        let mut bad = c.clone();
        bad.ring[4].sense = "ring_4".into();
        assert!(bad.validate().unwrap_err().to_string().starts_with("ring 4: ids"));
        let mut groups = c.clone();
        for (k, r) in groups.ring.iter_mut().enumerate() {
            *r = RingGroups { sense: format!("ring_{k}"), contract: format!("ring_{k}"), ids: String::new() };
        }
        assert!(groups.validate().is_ok());
        groups.ring[3].sense = "ring 3".into();
        assert!(groups.validate().unwrap_err().to_string().starts_with("ring 3: sense"));
        groups.ring[5] = c.ring[5].clone();
        groups.ring[3].sense = "ring_3".into();
        assert!(groups
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("ring 5: the rings are given by groups"));
        let bad = Coupling { boluses: vec!["b 1".into()], ..c.clone() };
        assert!(bad.validate().unwrap_err().to_string().starts_with("boluses"));
        let bad = Coupling { stuck: vec![20], ..c.clone() };
        assert_eq!(bad.validate().unwrap_err().to_string(), "stuck = [.., 20, ..], allowed: rings 0..=19");
        let bad = Coupling { threshold: f64::NAN, ..c };
        assert!(bad.validate().unwrap_err().to_string().starts_with("threshold"));
    }
}
