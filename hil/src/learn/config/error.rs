//! Why a learner configuration, or a settings file, cannot be used.

use super::{config_names, Range, StateKind, SETTINGS};
use controller::ScheduleError;
use std::path::PathBuf;

/// A learner configuration that cannot run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A dwell edge that is not a whole number of steps.
    #[error("state `{text}`: `{item}` is not a dwell edge (steps)")]
    DwellEdge {
        /// The whole state spelling.
        text: String,
        /// The edge that does not parse.
        item: String,
    },
    /// A state spelling of no known kind.
    #[error("state `{0}`: expected {spellings}", spellings = super::STATE_SPELLINGS)]
    StateSyntax(String),
    /// A word setting (update, schedule) of no known spelling.
    #[error("{key} `{word}`: expected {spellings}")]
    Spelling {
        /// The setting.
        key: &'static str,
        /// The word given.
        word: String,
        /// The spellings there are.
        spellings: String,
    },
    /// A state encoding the scene's tube cannot have.
    #[error("state {state}: not a valid state space on {rings} rings (edges strictly increasing, >= 2, at most 7)")]
    StateSpace {
        /// The encoding.
        state: StateKind,
        /// The scene's rings.
        rings: u32,
    },
    /// A local controller on a state whose rows are per ring, or on a tube shorter than a window.
    #[error(
        "controller local: state {state} on {rings} rings has no node space (the nodes read a shared state, shared:EDGES or side:EDGES, on a tube of at least 5 rings)"
    )]
    LocalState {
        /// The encoding.
        state: StateKind,
        /// The scene's rings.
        rings: u32,
    },
    /// A local controller with an exploration hold (a central window held while its ring fires).
    #[error("controller local: hold {hold} holds a central window; the nodes take hold 0 (per step, or a segment rule's own hold)")]
    LocalHold {
        /// The hold given.
        hold: u16,
    },
    /// A setting outside its declared range.
    #[error("{key} {value}: must be {range}")]
    Range {
        /// The setting.
        key: &'static str,
        /// The value given.
        value: String,
        /// What it takes.
        range: Range,
    },
    /// `on_target_exp` without a decay constant.
    #[error("tau missing: schedule on_target_exp needs tau, finite and > 0 (episodes)")]
    NoTau,
    /// Settings the controller's schedule refuses.
    #[error("schedule")]
    Schedule(#[source] ScheduleError),
    /// An override of no known setting.
    #[error("unknown setting `{key}`; the settings are {keys}")]
    UnknownSetting {
        /// The key given.
        key: String,
        /// The keys there are.
        keys: String,
    },
    /// An override of the wrong type or spelling.
    #[error("`{key}`: {cause}{}", takes.map_or(String::new(), |t| format!(" ({t})")))]
    Setting {
        /// The key.
        key: String,
        /// Why the value is none of the key's.
        cause: super::ValueError,
        /// What the key takes, when the cause does not say it.
        takes: Option<Range>,
    },
    /// An override that is no `key=value`.
    #[error("`{0}`: expected KEY=VALUE, one value on one line")]
    Assignment(String),
}

/// A learner settings file that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ConfigFileError {
    /// The file system refused, or the file is over its cap or not text.
    #[error("--config-file {}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        cause: plant::capped::CappedReadError,
    },
    /// Not TOML, or not JSON for a `.json` file.
    #[error("--config-file {}: {why}", path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        why: String,
    },
    /// A key that is no learner setting.
    #[error("--config-file {}: unknown setting `{key}`; the settings are name, {}", path.display(), keys())]
    UnknownKey {
        /// The file.
        path: PathBuf,
        /// The key.
        key: String,
    },
    /// A setting of the wrong type or spelling.
    #[error("--config-file {}", path.display())]
    Value {
        /// The file.
        path: PathBuf,
        /// The setting and why.
        #[source]
        cause: ConfigError,
    },
    /// `name` names no configuration and the file does not give every setting.
    #[error("--config-file {}: `name` = {name:?} is no named configuration ({}), so every setting must be given", path.display(), config_names().join(" | "))]
    UnknownBase {
        /// The file.
        path: PathBuf,
        /// The name given.
        name: String,
    },
}

fn keys() -> String {
    SETTINGS.iter().map(|s| s.key).collect::<Vec<_>>().join(", ")
}
