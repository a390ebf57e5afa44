//! `q_table.json`: the schema, written from a trained pair of tables, read,
//! and checked against a scene before its tables are rebuilt.

use super::provenance::Provenance;
use super::{policy_map, state_labels, state_names};
use crate::learn::{Central, Config, ControllerKind, FixedTable, FloatTable, StateKind, Tables};
use controller::{DefaultFixed, QTable, StateSpace, Window, MAX_STATES, WINDOW_LEN};
use plant::Family;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The value format every exported table is in.
pub const FORMAT: &str = "I8F24";
/// Fractional bits of [`FORMAT`].
pub const FRAC_BITS: u32 = 24;

/// `q_table.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TableFile {
    /// Value format of `bits` (`I8F24`).
    pub format: String,
    /// Fractional bits of the format (value = bits / 2^frac_bits).
    pub frac_bits: u32,
    /// Rings on the tube the table was trained on.
    pub rings: u32,
    /// Rings in a window action (M).
    pub window_len: u32,
    /// Window notation: a(i-2) .. a(i+2), "1" = contract; the human window is "11000".
    pub window_notation: String,
    /// The state encoding.
    pub state: StateKind,
    /// Which controller runs the table: absent for the central one (older files read unchanged).
    #[serde(default, skip_serializing_if = "ControllerKind::is_central")]
    pub controller: ControllerKind,
    /// Row names, in row order (stable keys: "dwell 0" is dwell bucket 0).
    pub states: Vec<String>,
    /// The same rows named by the dwell range they cover ("dwell 1", "dwell 2-7", "dwell 8+", "none").
    #[serde(default)]
    pub state_labels: Vec<String>,
    /// Action (column) names in the window notation, in column order.
    pub actions: Vec<String>,
    /// The fixed-point table, raw bits, one row per state.
    pub bits: Vec<Vec<i32>>,
    /// The same values as float (bits / 2^frac_bits).
    pub values: Vec<Vec<Option<f64>>>,
    /// The f64 reference learner trained in lockstep on the same transitions.
    pub float_values: Vec<Vec<Option<f64>>>,
    /// The greedy window of the fixed table per state name.
    pub policy: BTreeMap<String, String>,
    /// The configuration trained.
    pub config: Config,
    /// The seed.
    pub seed: u64,
    /// The scenes and build it was trained with (absent in files from before it existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
}

/// The largest `q_table.json` (or `q_table.rs`) read: a table of today's largest state space is
/// well under 1 MiB.
pub const MAX_TABLE_BYTES: u64 = 16 << 20;

impl TableFile {
    /// The file for a trained pair of tables.
    pub fn new(config: &Config, seed: u64, family: &Family, rings: u32, tables: &Tables) -> TableFile {
        let provenance = Some(Provenance::of(family));
        TableFile::derived(config.clone(), seed, provenance, rings, tables)
    }

    /// The file whose every derived field (names, values, policy) comes from
    /// the tables: what [`TableFile::new`] writes, and what a shipped file
    /// must equal (`verify --results`).
    pub(super) fn derived(
        config: Config,
        seed: u64,
        provenance: Option<Provenance>,
        rings: u32,
        tables: &Tables,
    ) -> TableFile {
        let Central { space, fixed, float } = match tables {
            Tables::Central(c) => c,
            Tables::Local(l) => return TableFile::derived_local(config, seed, provenance, rings, l),
        };
        let space = *space;
        let rows = 0..space.count();
        let windows = || (0..Window::COUNT).filter_map(Window::from_index);
        TableFile {
            format: FORMAT.into(),
            frac_bits: FRAC_BITS,
            rings,
            window_len: WINDOW_LEN,
            window_notation: "a(i-2) a(i-1) a(i) a(i+1) a(i+2) around the firing ring i; 1 = contract".into(),
            state: config.state.clone(),
            controller: ControllerKind::Central,
            states: state_names(space),
            state_labels: state_labels(space),
            actions: windows().map(|w| w.to_string()).collect(),
            bits: rows.clone().map(|s| windows().map(|w| fixed.bits(s, w).unwrap_or(0)).collect()).collect(),
            values: rows.clone().map(|s| windows().map(|w| fixed.value_f64(s, w)).collect()).collect(),
            float_values: rows.map(|s| windows().map(|w| float.value_f64(s, w)).collect()).collect(),
            policy: policy_map(space, fixed),
            config,
            seed,
            provenance,
        }
    }

    /// Reads a `q_table.json`.
    pub fn read(path: &Path) -> Result<TableFile, ReadError> {
        let text = plant::capped::read_to_string(path, MAX_TABLE_BYTES)
            .map_err(|cause| ReadError::Io { path: path.to_path_buf(), cause: cause.into() })?;
        serde_json::from_str(&text).map_err(|cause| ReadError::Json { path: path.to_path_buf(), cause })
    }

    /// The value format and the window are this controller's.
    pub(super) fn check_format(&self) -> Result<(), LoadError> {
        if self.format != FORMAT || self.frac_bits != FRAC_BITS {
            return Err(LoadError::Format { format: self.format.clone(), frac_bits: self.frac_bits });
        }
        if self.window_len != WINDOW_LEN {
            return Err(LoadError::WindowLen(self.window_len));
        }
        Ok(())
    }

    /// The listed row names are `names`, the rows of the state on `rings` rings.
    pub(super) fn check_states(&self, names: &[String], rings: u32) -> Result<(), LoadError> {
        if self.states == names {
            return Ok(());
        }
        Err(LoadError::States {
            listed: self.states.len(),
            state: self.state.clone(),
            rings,
            expected: names.len(),
            first: names.iter().take(3).cloned().collect::<Vec<_>>().join(", ") + ", ...",
        })
    }

    /// The tables of either controller for a tube of `rings` rings: [`TableFile::load`] of a
    /// central table, the node table of a local one (on any tube of at least 5 rings).
    pub fn load_tables(&self, rings: u32) -> Result<Tables, LoadError> {
        match self.controller {
            ControllerKind::Local => self.load_local(rings).map(Tables::Local),
            ControllerKind::Central => {
                let (space, fixed, float) = self.load(rings)?;
                Ok(Tables::Central(Central { space, fixed, float }))
            }
        }
    }

    /// Checks the file against a scene of `rings` rings and rebuilds the
    /// space, the fixed table and the float reference table. Every mismatch
    /// is an error naming what is wrong.
    pub fn load(&self, rings: u32) -> Result<(StateSpace, Box<FixedTable>, Box<FloatTable>), LoadError> {
        if self.controller != ControllerKind::Central {
            return Err(LoadError::Controller { table: self.controller, wanted: ControllerKind::Central });
        }
        self.check_format()?;
        // A shared state's rows do not depend on the ring count: it runs on any tube.
        let shared = matches!(self.state, StateKind::Shared { .. } | StateKind::SharedSide { .. });
        if self.rings != rings && !shared {
            return Err(LoadError::Rings { table: self.rings, scene: rings });
        }
        let space = self.state.space(rings).ok_or_else(|| LoadError::State(self.state.clone()))?;
        let names = state_names(space);
        self.check_states(&names, rings)?;
        let actions: Vec<String> =
            (0..Window::COUNT).filter_map(Window::from_index).map(|w| w.to_string()).collect();
        if self.actions != actions {
            return Err(LoadError::Actions);
        }
        if space.count() > MAX_STATES {
            return Err(LoadError::TooManyStates(space.count()));
        }
        let shape = |name: &'static str, rows: usize, cols: &mut dyn Iterator<Item = usize>| {
            if rows != space.count() {
                return Err(LoadError::Rows { name, rows, expected: space.count() });
            }
            if let Some((row, values)) = cols.enumerate().find(|&(_, n)| n != Window::COUNT) {
                return Err(LoadError::Columns { name, row, values, expected: Window::COUNT });
            }
            Ok(())
        };
        shape("bits", self.bits.len(), &mut self.bits.iter().map(Vec::len))?;
        shape("values", self.values.len(), &mut self.values.iter().map(Vec::len))?;
        shape("float_values", self.float_values.len(), &mut self.float_values.iter().map(Vec::len))?;
        let mut fixed = [[DefaultFixed::ZERO; Window::COUNT]; MAX_STATES];
        let mut float = [[0.0f64; Window::COUNT]; MAX_STATES];
        for (s, ((bits, values), floats)) in
            self.bits.iter().zip(&self.values).zip(&self.float_values).enumerate()
        {
            for (a, ((&b, v), f)) in bits.iter().zip(values).zip(floats).enumerate() {
                let here = || {
                    format!(
                        "state {} ({}), action {}",
                        s,
                        names.get(s).map_or("?", String::as_str),
                        actions.get(a).map_or("?", String::as_str)
                    )
                };
                let f = checked_cell(b, *v, *f, here)?;
                if let (Some(row), Some(frow)) = (fixed.get_mut(s), float.get_mut(s)) {
                    if let (Some(slot), Some(fslot)) = (row.get_mut(a), frow.get_mut(a)) {
                        *slot = DefaultFixed::from_bits(b);
                        *fslot = f;
                    }
                }
            }
        }
        Ok((space, Box::new(QTable::from_values(fixed)), Box::new(QTable::from_values(float))))
    }

    /// The rows' dwell-range labels: the file's, or (older files) rebuilt from its state encoding.
    pub(super) fn labels(&self) -> Vec<String> {
        if self.state_labels.len() == self.states.len() {
            return self.state_labels.clone();
        }
        match self.state.space(self.rings) {
            Some(space) if space.count() == self.states.len() => state_labels(space),
            _ => self.states.clone(),
        }
    }
}

/// One cell of a table file: `value` must be `bits` exactly (within 1e-12) and the f64 twin
/// finite; the f64 value, or the error at `here()`.
pub(super) fn checked_cell(
    bits: i32,
    value: Option<f64>,
    float: Option<f64>,
    here: impl Fn() -> String,
) -> Result<f64, LoadError> {
    let exact = f64::from(bits) / f64::from(1u32 << FRAC_BITS);
    match value {
        Some(v) if v.is_finite() && (v - exact).abs() <= 1e-12 => {}
        Some(v) => return Err(LoadError::Value { at: here(), value: v, bits, exact }),
        None => return Err(LoadError::Missing { name: "values", at: here() }),
    }
    float.filter(|f| f.is_finite()).ok_or_else(|| LoadError::Missing { name: "float_values", at: here() })
}

/// A `q_table.json` that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file cannot be read.
    #[error("{}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        cause: std::io::Error,
    },
    /// Not the JSON of a table file.
    #[error("{}: not a q_table.json", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        cause: serde_json::Error,
    },
}

/// A `q_table.json` that does not fit the controller or the scene, and why.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// Another value format than the controller's.
    #[error("value format {format} with {frac_bits} fractional bits; this controller runs {FORMAT} ({FRAC_BITS} fractional bits)")]
    Format {
        /// The file's format.
        format: String,
        /// Its fractional bits.
        frac_bits: u32,
    },
    /// Another window length than the controller's.
    #[error("window of {0} rings; the controller's window has {WINDOW_LEN}")]
    WindowLen(u32),
    /// Trained on another tube.
    #[error("table trained on {table} rings, the scene has {scene}")]
    Rings {
        /// The table's rings.
        table: u32,
        /// The scene's.
        scene: u32,
    },
    /// A state encoding the scene cannot have.
    #[error("state {0} is not a valid state space")]
    State(StateKind),
    /// State names that are not the encoding's.
    #[error("states: {listed} names listed, state {state} on {rings} rings has {expected} ({first})")]
    States {
        /// Names in the file.
        listed: usize,
        /// The encoding.
        state: StateKind,
        /// The scene's rings.
        rings: u32,
        /// Names the encoding has.
        expected: usize,
        /// Its first names.
        first: String,
    },
    /// Actions not the 32 windows in index order.
    #[error("actions: expected the {} windows 00000, 10000, 01000, .. in index order", Window::COUNT)]
    Actions,
    /// More states than a table holds.
    #[error("{0} states, more than the controller's {MAX_STATES}")]
    TooManyStates(usize),
    /// A matrix with another number of rows than states.
    #[error("{name}: {rows} rows, expected {expected} (one per state)")]
    Rows {
        /// `bits`, `values` or `float_values`.
        name: &'static str,
        /// Rows in the file.
        rows: usize,
        /// States.
        expected: usize,
    },
    /// A row with another number of values than actions.
    #[error("{name}: row {row} has {values} values, expected {expected}")]
    Columns {
        /// `bits`, `values` or `float_values`.
        name: &'static str,
        /// The row.
        row: usize,
        /// Its values.
        values: usize,
        /// Actions per row.
        expected: usize,
    },
    /// A table of the other controller.
    #[error("a {table} table (controller = \"{table}\"); this takes a {wanted} one")]
    Controller {
        /// The table's controller.
        table: ControllerKind,
        /// The one wanted here.
        wanted: ControllerKind,
    },
    /// A local table whose state gives no node space on the tube.
    #[error(
        "local table of state {state}: no node space on {rings} rings (a shared state on at least 5 rings)"
    )]
    Nodes {
        /// The state.
        state: StateKind,
        /// The tube's rings.
        rings: u32,
    },
    /// A local table's actions are not the two muscle states.
    #[error("actions: a local table's are [\"relax\", \"contract\"]")]
    Muscles,
    /// A value that is not its bits.
    #[error("values at {at}: {value} is not bits {bits} / 2^{FRAC_BITS} = {exact}")]
    Value {
        /// State and action.
        at: String,
        /// The value in the file.
        value: f64,
        /// Its bits.
        bits: i32,
        /// The value of the bits.
        exact: f64,
    },
    /// A value that is null or NaN.
    #[error("{name} at {at}: null/NaN")]
    Missing {
        /// `values` or `float_values`.
        name: &'static str,
        /// State and action.
        at: String,
    },
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    #[test]
    fn read_errors_keep_their_cause() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("missing.json");
        let err = TableFile::read(&missing).unwrap_err();
        assert!(matches!(err, ReadError::Io { .. }), "{err:?}");
        assert!(err.source().is_some_and(|cause| cause.is::<std::io::Error>()));
        let bad = dir.path().join("bad.json");
        std::fs::write(&bad, "{").unwrap();
        let err = TableFile::read(&bad).unwrap_err();
        assert_eq!(err.to_string(), format!("{}: not a q_table.json", bad.display()));
        assert!(err.source().is_some_and(|cause| cause.is::<serde_json::Error>()));
    }
}
