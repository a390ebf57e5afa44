//! Why a scene (or a family of scenes) was refused.

use super::keys::{FAMILY_KEYS, SCENE_KEYS};

/// The name of the table of ranges in a scene file.
pub const FAMILY_TABLE: &str = "family";

/// Why a scene was refused. Every variant names the key at fault; a cause
/// of another type is kept as the error's source (printed after it, as
/// `scene file F: cause`, by a caller that prints the chain).
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("scene key `{key}` = {value}: must be {allowed}")]
    OutOfRange { key: &'static str, value: String, allowed: String },
    /// A key of a `[[bolus]]` table out of its range (`index`: the table's, from 0).
    #[error("bolus {index} ([[bolus]] table {n}) key `{key}` = {value}: must be {allowed}", n = index + 1)]
    BolusOutOfRange { index: usize, key: &'static str, value: String, allowed: String },
    #[error("bolus {index} ([[bolus]] table {n}): key `{key}` is missing ({why})", n = index + 1)]
    BolusMissing { index: usize, key: &'static str, why: &'static str },
    #[error(
        "bolus {first} and bolus {second} overlap: beads of the two are {distance} apart along the tube, \
         closer than their radii's sum {contact}; move a z0"
    )]
    BolusOverlap { first: usize, second: usize, distance: f64, contact: f64 },
    /// A `faults` entry refused (`index`: the entry's, from 0).
    #[error("scene key `faults` entry {n} (ring {ring}): {reason}", n = index + 1)]
    Fault { index: usize, ring: u32, reason: super::fault::FaultError },
    #[error(transparent)]
    Units(#[from] super::units::UnitsError),
    #[error("unknown scene key `{0}`; the keys are: {keys}", keys = SCENE_KEYS.join(", "))]
    UnknownKey(String),
    #[error("--set expects key=value, got `{0}`")]
    BadOverride(String),
    #[error("scene key `{key}`: cannot read `{value}`: {reason}")]
    BadValue { key: String, value: String, reason: ValueError },
    #[error("scene file {path}")]
    File {
        path: String,
        #[source]
        source: FileError,
    },
    /// The text is not TOML (the parser's message, without its excerpt).
    #[error("scene: {}", .0.message())]
    Toml(Box<toml::de::Error>),
    /// A shorthand bolus key given to a scene with `[[bolus]]` tables, which replace it.
    #[error("scene key `{key}`: the scene has [[bolus]] tables, which replace the bolus_diameter, bolus_mass and bolus_z0 shorthand; set the tables' diameter, mass and z0 instead")]
    ShorthandWithTables { key: &'static str },
    #[error("scene: the file has a [{FAMILY_TABLE}] table, so it describes a family of scenes: read it with Family")]
    FamilyFile,
    #[error("family key `{key}`: {reason}")]
    Family { key: String, reason: FamilyError },
}

/// Why a value could not be read as its key's type.
#[derive(Debug, thiserror::Error)]
pub enum ValueError {
    #[error("must be one value on one line")]
    MultiLine,
    #[error("not a number")]
    NotANumber,
    #[error("not a word")]
    NotAWord,
    #[error("must be an array of fault tables, as in faults=[{{ ring = 7, neuron = \"silent\" }}]")]
    NotFaults,
    #[error("must be a table, as in units={{ length = 0.01, time = 0.25, mass = 0.0004 }}")]
    NotUnits,
    /// The reader's message (wrong type, unknown word).
    #[error("{}", .0.message())]
    Type(Box<toml::de::Error>),
}

/// Why a scene file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// Too large, or not text (the capped reader's refusal).
    #[error(transparent)]
    Read(#[from] crate::capped::CappedReadError),
    /// The text is read, but it is not a valid scene (or family).
    #[error(transparent)]
    Scene(Box<SceneError>),
}

/// Why a `[family]` table was refused (the key is [`SceneError::Family`]'s).
#[derive(Debug, thiserror::Error)]
pub enum FamilyError {
    #[error("must be a table of key = [lo, hi], got {0}")]
    NotATable(toml::Value),
    #[error("`{0}`: both ends must be numbers, as in {1} = [lo, hi]")]
    NotNumbers(toml::Value, String),
    #[error("`{0}`: must be a range [lo, hi]")]
    NotARange(toml::Value),
    #[error("cannot vary in a family; the keys that can: {}", FAMILY_KEYS.join(", "))]
    Fixed,
    #[error("unknown; the keys that can vary: {}", FAMILY_KEYS.join(", "))]
    Unknown,
    #[error("[{0}, {1}]: both ends must be finite")]
    NotFinite(f64, f64),
    #[error("[{0}, {1}]: needs lo <= hi")]
    Reversed(f64, f64),
    #[error(
        "[{lo}, {hi}]: on a scene with [[bolus]] tables the start range is [0, length] = [0, {length}], \
         which draws every bolus's start over its own cell"
    )]
    BolusCells { lo: f64, hi: f64, length: f64 },
    #[error("must stay in [0, length] (the tube is periodic); at {0}")]
    StartPastEnd(String),
    /// A corner of the ranges is not a valid scene (shown inline: the
    /// corner follows the scene's reason).
    #[error("{error}, at the range ends {at}")]
    Corner { error: Box<SceneError>, at: String },
    #[error(
        "at the range ends {at} the physics step {step} is above the safe step {safe} \
         (raise substeps, or set unsafe_step = \"substep\")"
    )]
    UnsafeCorner { at: String, step: f64, safe: f64 },
    #[error("entry {n} (ring [{lo}, {hi}]): {reason}", n = index + 1)]
    Fault { index: usize, lo: u32, hi: u32, reason: super::fault::FaultError },
    #[error(
        "{0}; give an array of fault tables, as in faults = [{{ ring = [0, 19], neuron = \"silent\" }}]"
    )]
    FaultTables(String),
}
