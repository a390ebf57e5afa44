//! A sick oesophagus: the scene's `faults`, a TOML array of inline tables
//! (so `--set` takes it on one line), each one fault of one ring.
//!
//! ```toml
//! faults = [{ ring = 7, neuron = "silent" }, { ring = 9, muscle = 0.5 }, { ring = 3, neuron = "stuck" },
//!           { ring = 12, k_s = 3.0 }]
//! ```
//!
//! A fault pins the neuron's reading before the sensing rule reads it: a
//! silent neuron never fires, and as a neighbour it decides no side or peak;
//! a stuck neuron reads above every ring, so it fires every step (under
//! `"max"` sensing it is the one that fires, masking the bolus; of two stuck
//! neurons, the rule's ties decide as for any reading). A muscle at
//! `muscle = s` contracts with `s f_c`; two muscle faults of one ring
//! multiply. A segment at `k_s = s` is stiffer (s > 1, a fibrotic or
//! sclerotic wall) or softer (s < 1) by that factor: its membrane
//! particles' tethers pull with `s k_s`; two stiffness faults of one ring
//! multiply, and the step check takes the stiffest ring (and the softest,
//! whose contact overlaps are the deepest). Validation refuses a fault on
//! a ring beyond the tube, a table with no fault or two, a factor outside
//! [`STIFFNESS_FACTOR`], and one neuron both silent and stuck.

use super::Scene;
use serde::{Deserialize, Serialize};

/// The name of the array in a scene file (and `--set faults=[...]`).
pub const FAULTS_KEY: &str = "faults";

/// What is wrong with a ring's neuron.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Neuron {
    /// Never fires, whatever its ring's displacement.
    Silent,
    /// Fires every step, whatever its ring's displacement.
    Stuck,
}

/// One fault, as the scene file gives it: the ring, and exactly one of
/// `neuron`, `muscle` and `k_s`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fault {
    /// The ring at fault, from 0.
    pub ring: u32,
    /// Its neuron silent or stuck.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub neuron: Option<Neuron>,
    /// Its muscle's force as a share of `f_c` (0: paralysed, 1: healthy).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub muscle: Option<f64>,
    /// Its membrane's tether stiffness as a factor of the scene's `k_s`
    /// (1: healthy; within [`STIFFNESS_FACTOR`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_s: Option<f64>,
}

/// One key of a fault table (for the README's key table).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultKey {
    pub name: &'static str,
    /// The values it takes, as the README states them.
    pub allowed: &'static str,
    pub help: &'static str,
}

/// The range of `muscle`: a share of `f_c`.
pub const MUSCLE_SHARE: (f64, f64) = (0.0, 1.0);

/// The range of a `k_s` fault's factor. Two decades either way: wall
/// stiffness in oesophageal disease (fibrosis, scleroderma, achalasia)
/// differs from the healthy wall's by up to about tenfold, so this leaves
/// room around it. Stiffer than 100 the ring's tether frequency is ten
/// times the healthy one and its period is far below a control step (the
/// step check then asks for ten times the substeps); softer than 0.01 the
/// contraction alone pushes a particle of the paper's tube f_c / (n 0.01
/// k_s) = 0.83 tube radii inward, so the ring no longer holds its shape.
pub const STIFFNESS_FACTOR: (f64, f64) = (0.01, 100.0);

/// Every key of a fault table, in table order.
pub const FAULT_KEYS: &[FaultKey] = &[
    FaultKey { name: "ring", allowed: "0 to rings - 1", help: "The ring at fault (required)." },
    FaultKey {
        name: "neuron",
        allowed: "`silent`, `stuck`",
        help: "Its neuron never fires, or fires every step (one of neuron, muscle and k_s).",
    },
    FaultKey {
        name: "muscle",
        allowed: "0 to 1",
        help: "Its muscle's force as a share of f_c (muscle faults of one ring multiply).",
    },
    FaultKey {
        name: "k_s",
        allowed: "0.01 to 100",
        help: "Its membrane's tether stiffness as a factor of k_s: a stiffer or softer segment \
               (k_s faults of one ring multiply; the step check takes the stiffest ring).",
    },
];

/// Why a `faults` entry was refused (the entry is [`SceneError::Fault`]'s).
#[derive(Debug, thiserror::Error)]
pub enum FaultError {
    #[error("key `ring` = {ring}: must be 0 to {last} (the tube's rings)", last = .rings.saturating_sub(1))]
    Ring { ring: u32, rings: u32 },
    #[error("key `muscle` = {0}: must be 0 to 1 (a share of f_c)")]
    Muscle(f64),
    #[error(
        "key `k_s` = {0}: must be {lo} to {hi} (a factor of the scene's k_s)",
        lo = STIFFNESS_FACTOR.0,
        hi = STIFFNESS_FACTOR.1
    )]
    Stiffness(f64),
    #[error("gives {0}: give exactly one of `neuron`, `muscle` and `k_s`")]
    Kinds(&'static str),
    #[error("neuron silent here, stuck in entry {other}: a neuron is one or the other", other = .0 + 1)]
    SilentAndStuck(usize),
    #[error("key `ring` = [{0}, {1}]: needs lo <= hi")]
    Reversed(u32, u32),
    #[error(
        "may fall on a ring of the {list}'s `faults` entry {n}, a neuron of the other kind \
         (a neuron is silent or stuck): give the two apart rings",
        list = if *.fixed { "scene" } else { "family" },
        n = .entry + 1
    )]
    MayMeet { entry: usize, fixed: bool },
}

/// A fault a family draws per episode ([`crate::Family`]): its kind fixed,
/// its ring uniform over `ring = [lo, hi]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultDraw {
    /// The rings it may fall on, both ends included.
    pub ring: [u32; 2],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub neuron: Option<Neuron>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub muscle: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_s: Option<f64>,
}

impl FaultDraw {
    /// This fault on ring `ring`.
    pub fn at(&self, ring: u32) -> Fault {
        Fault { ring, neuron: self.neuron, muscle: self.muscle, k_s: self.k_s }
    }

    /// The entry on its own (its kind, its share, both ends on the tube).
    pub(crate) fn check(&self, rings: u32) -> Result<(), FaultError> {
        let [lo, hi] = self.ring;
        if lo > hi {
            return Err(FaultError::Reversed(lo, hi));
        }
        self.at(lo).check(rings)?;
        self.at(hi).check(rings)
    }

    /// The rings its neuron may fall on, when it is a neuron fault of `kind`.
    fn neurons(&self, kind: Neuron) -> Option<std::ops::RangeInclusive<u32>> {
        (self.neuron == Some(kind)).then(|| self.ring[0]..=self.ring[1])
    }

    /// Entry `index` of `draws`: no ring of it may be drawn silent by one
    /// entry and stuck by another, nor meet a fixed fault of the other kind.
    pub(crate) fn check_apart(draws: &[FaultDraw], fixed: &[Fault], index: usize) -> Result<(), FaultError> {
        let Some(this) = draws.get(index) else { return Ok(()) };
        let other = match this.neuron {
            Some(Neuron::Silent) => Neuron::Stuck,
            Some(Neuron::Stuck) => Neuron::Silent,
            None => return Ok(()),
        };
        let rings = this.ring[0]..=this.ring[1];
        let meets = |r: std::ops::RangeInclusive<u32>| r.start() <= rings.end() && rings.start() <= r.end();
        if let Some(entry) = draws.iter().position(|d| d.neurons(other).is_some_and(meets)) {
            return Err(FaultError::MayMeet { entry, fixed: false });
        }
        match fixed.iter().position(|f| f.neuron == Some(other) && rings.contains(&f.ring)) {
            Some(entry) => Err(FaultError::MayMeet { entry, fixed: true }),
            None => Ok(()),
        }
    }
}

impl Fault {
    /// The kind of fault, for messages: `neuron "silent"`, `muscle 0.5`, `k_s 3`.
    pub fn kind(&self) -> String {
        match (self.neuron, self.muscle, self.k_s) {
            (Some(Neuron::Silent), _, _) => "neuron \"silent\"".into(),
            (Some(Neuron::Stuck), _, _) => "neuron \"stuck\"".into(),
            (None, Some(share), _) => format!("muscle {share}"),
            (None, None, Some(factor)) => format!("k_s {factor}"),
            (None, None, None) => "nothing".into(),
        }
    }

    /// This entry on its own, on a tube of `rings` rings.
    pub(crate) fn check(&self, rings: u32) -> Result<(), FaultError> {
        let kinds = usize::from(self.neuron.is_some())
            + usize::from(self.muscle.is_some())
            + usize::from(self.k_s.is_some());
        match kinds {
            0 => return Err(FaultError::Kinds("neither")),
            1 => {}
            2 => return Err(FaultError::Kinds("two")),
            _ => return Err(FaultError::Kinds("all three")),
        }
        if self.ring >= rings {
            return Err(FaultError::Ring { ring: self.ring, rings });
        }
        let within = |v: f64, (lo, hi): (f64, f64)| v.is_finite() && (lo..=hi).contains(&v);
        match (self.muscle, self.k_s) {
            (Some(share), _) if !within(share, MUSCLE_SHARE) => Err(FaultError::Muscle(share)),
            (_, Some(factor)) if !within(factor, STIFFNESS_FACTOR) => Err(FaultError::Stiffness(factor)),
            _ => Ok(()),
        }
    }
}

/// Per ring, its tether stiffness: the scene's `k_s` times the ring's
/// `k_s` factors (faults of one ring multiply); `None` when no ring has a
/// stiffness fault, so a healthy tube takes the one `k_s` of the scene.
/// A factor of 1 still gives the vector: its rings are `k_s * 1.0 = k_s`
/// exactly, so the results are the healthy tube's anyway.
pub(crate) fn tether_stiffness(scene: &Scene) -> Option<Vec<f64>> {
    let mut per_ring = None;
    set_tether_stiffness(scene, &mut per_ring);
    per_ring
}

/// [`tether_stiffness`] written into `per_ring`, its buffer kept (a training run's
/// restarts allocate nothing once it has held a tube's rings).
pub(crate) fn set_tether_stiffness(scene: &Scene, per_ring: &mut Option<Vec<f64>>) {
    if !scene.faults.iter().any(|f| f.k_s.is_some()) {
        *per_ring = None;
        return;
    }
    let k = per_ring.get_or_insert_with(Vec::new);
    k.clear();
    k.resize(scene.rings as usize, 1.0);
    for fault in &scene.faults {
        if let (Some(factor), Some(ring)) = (fault.k_s, k.get_mut(fault.ring as usize)) {
            *ring *= factor;
        }
    }
    for ring in k.iter_mut() {
        *ring *= scene.k_s; // k_s * factor: IEEE products commute, bit for bit
    }
}

/// The smallest and the largest tether stiffness of any ring of `scene`
/// (both `k_s` on a healthy tube): what the step check, the guards and the
/// equilibrium's bounds take.
pub(crate) fn stiffness_range(scene: &Scene) -> (f64, f64) {
    // Without a vector (the guards take it at every start): each faulty ring once, at its
    // first fault, its factors multiplied in fault order as [`tether_stiffness`] does.
    let faults = &scene.faults;
    let stiff = |f: &Fault| f.k_s.is_some() && f.ring < scene.rings;
    let (mut range, mut faulty_rings) = ((f64::INFINITY, f64::NEG_INFINITY), 0u32);
    for (i, fault) in faults.iter().enumerate() {
        if !stiff(fault) || faults[..i].iter().any(|g| stiff(g) && g.ring == fault.ring) {
            continue;
        }
        faulty_rings += 1;
        let factor =
            faults.iter().filter(|g| g.ring == fault.ring).filter_map(|g| g.k_s).fold(1.0, |p, x| p * x);
        let k = scene.k_s * factor;
        range = (range.0.min(k), range.1.max(k));
    }
    if faulty_rings < scene.rings {
        range = (range.0.min(scene.k_s), range.1.max(scene.k_s));
    }
    range
}
