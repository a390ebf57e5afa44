//! A sick oesophagus: the scene's `faults`, a TOML array of inline tables
//! (so `--set` takes it on one line), each one fault of one ring.
//!
//! ```toml
//! faults = [{ ring = 7, neuron = "silent" }, { ring = 9, muscle = 0.5 }, { ring = 3, neuron = "stuck" }]
//! ```
//!
//! A fault pins the neuron's reading before the sensing rule reads it: a
//! silent neuron never fires, and as a neighbour it decides no side or peak;
//! a stuck neuron reads above every ring, so it fires every step (under
//! `"max"` sensing it is the one that fires, masking the bolus; of two stuck
//! neurons, the rule's ties decide as for any reading). A muscle at
//! `muscle = s` contracts with `s f_c`; two muscle faults of one ring
//! multiply. Validation refuses a fault on a ring beyond the tube, a table
//! with no fault or two, and one neuron both silent and stuck.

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
/// `neuron` and `muscle`.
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

/// Every key of a fault table, in table order.
pub const FAULT_KEYS: &[FaultKey] = &[
    FaultKey { name: "ring", allowed: "0 to rings - 1", help: "The ring at fault (required)." },
    FaultKey {
        name: "neuron",
        allowed: "`silent`, `stuck`",
        help: "Its neuron never fires, or fires every step (one of neuron and muscle).",
    },
    FaultKey {
        name: "muscle",
        allowed: "0 to 1",
        help: "Its muscle's force as a share of f_c (muscle faults of one ring multiply).",
    },
];

/// Why a `faults` entry was refused (the entry is [`SceneError::Fault`]'s).
#[derive(Debug, thiserror::Error)]
pub enum FaultError {
    #[error("key `ring` = {ring}: must be 0 to {last} (the tube's rings)", last = .rings.saturating_sub(1))]
    Ring { ring: u32, rings: u32 },
    #[error("key `muscle` = {0}: must be 0 to 1 (a share of f_c)")]
    Muscle(f64),
    #[error("gives {0}: give exactly one of `neuron` and `muscle`")]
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
}

impl FaultDraw {
    /// This fault on ring `ring`.
    pub fn at(&self, ring: u32) -> Fault {
        Fault { ring, neuron: self.neuron, muscle: self.muscle }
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
    /// The kind of fault, for messages: `neuron "silent"`, `muscle 0.5`.
    pub fn kind(&self) -> String {
        match (self.neuron, self.muscle) {
            (Some(Neuron::Silent), _) => "neuron \"silent\"".into(),
            (Some(Neuron::Stuck), _) => "neuron \"stuck\"".into(),
            (None, Some(share)) => format!("muscle {share}"),
            (None, None) => "nothing".into(),
        }
    }

    /// This entry on its own, on a tube of `rings` rings.
    pub(crate) fn check(&self, rings: u32) -> Result<(), FaultError> {
        match (self.neuron, self.muscle) {
            (None, None) => return Err(FaultError::Kinds("neither")),
            (Some(_), Some(_)) => return Err(FaultError::Kinds("both")),
            _ => {}
        }
        if self.ring >= rings {
            return Err(FaultError::Ring { ring: self.ring, rings });
        }
        match self.muscle {
            Some(share) if !(share.is_finite() && (MUSCLE_SHARE.0..=MUSCLE_SHARE.1).contains(&share)) => {
                Err(FaultError::Muscle(share))
            }
            _ => Ok(()),
        }
    }
}
