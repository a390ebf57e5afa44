//! The trained table on disk: `q_table.json` (for tools and `simulate
//! --policy table:FILE`), `q_table.rs` (a `const` array of the fixed-point
//! bits, for firmware built on the controller crate) and `q_policy.rs` (the
//! greedy window per row and a lookup function, no dependencies: for firmware
//! that does not use the controller crate).

use crate::learn::{Config, FixedTable, FloatTable, StateKind};
use controller::{DefaultFixed, QTable, State, StateSpace, Window, MAX_STATES, WINDOW_LEN};
use plant::{Family, Scene};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The value format every exported table is in.
pub const FORMAT: &str = "I8F24";
/// Fractional bits of [`FORMAT`].
pub const FRAC_BITS: u32 = 24;

/// The greedy window ("11000") per state name.
pub fn policy_map(space: StateSpace, table: &FixedTable) -> BTreeMap<String, String> {
    (0..space.count())
        .filter_map(|s| Some((space.decode(s)?.to_string(), table.greedy(s)?.to_string())))
        .collect()
}

/// The names of a space's rows, in row order.
pub fn state_names(space: StateSpace) -> Vec<String> {
    (0..space.count()).filter_map(|s| space.decode(s).map(|d| d.to_string())).collect()
}

/// The dwell times (consecutive steps the ring has fired, 1 on the first)
/// of `bucket` under `edges`: "1", "2-7", "32+"; empty when there are no edges.
fn dwell_range(edges: &[u16], bucket: u8) -> String {
    let bucket = usize::from(bucket);
    let lo = if bucket == 0 { 1 } else { edges.get(bucket - 1).copied().unwrap_or(1) };
    match edges.get(bucket) {
        None if edges.is_empty() => String::new(),
        None => format!("{lo}+"),
        Some(&next) if next - 1 == lo => format!("{lo}"),
        Some(&next) => format!("{lo}-{}", next - 1),
    }
}

/// The name of row `s` with the dwell range it covers: "dwell 1", "dwell 2-7",
/// "ring 3 dwell 32+", "ring 3", "any ring", "dwell 8-31 ahead", "none".
pub fn state_label(space: StateSpace, s: usize) -> Option<String> {
    Some(match space.decode(s)? {
        State::Dwell { bucket } => format!("dwell {}", dwell_range(space.edges(), bucket)),
        State::DwellSide { side, .. } if space.edges().is_empty() => side.name().to_string(),
        State::DwellSide { bucket, side } => {
            format!("dwell {} {}", dwell_range(space.edges(), bucket), side.name())
        }
        State::RingDwell { ring, bucket } => {
            format!("ring {ring} dwell {}", dwell_range(space.edges(), bucket))
        }
        other => other.to_string(),
    })
}

/// [`state_label`] of every row, in row order.
pub fn state_labels(space: StateSpace) -> Vec<String> {
    (0..space.count()).filter_map(|s| state_label(space, s)).collect()
}

/// Where a table comes from: the scenes it was trained on and the build.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The base scene, every key (the whole scene when `family` is empty).
    pub scene: Scene,
    /// The family's uniform ranges, key -> [lo, hi] (empty: the one scene).
    pub family: BTreeMap<String, [f64; 2]>,
    /// The `hil` crate version that trained it.
    pub crate_version: String,
    /// The git commit it was built from (`-dirty` with uncommitted changes; "unknown" outside git).
    pub git_commit: String,
}

impl Provenance {
    /// The provenance of a table trained on `family` by this build.
    pub fn of(family: &Family) -> Provenance {
        Provenance {
            scene: family.base().clone(),
            family: family.ranges().iter().map(|r| (r.key.to_string(), [r.lo, r.hi])).collect(),
            crate_version: env!("CARGO_PKG_VERSION").to_string(),
            git_commit: env!("PERISTALSIS_GIT_COMMIT").to_string(),
        }
    }

    /// The family trained on, rebuilt.
    pub fn family(&self) -> Result<Family, plant::SceneError> {
        let ranges: Vec<(&str, f64, f64)> =
            self.family.iter().map(|(k, [lo, hi])| (k.as_str(), *lo, *hi)).collect();
        Family::new(self.scene.clone(), &ranges)
    }

    /// Whether `scene` lies in the trained family: every key equal to the
    /// base scene's or inside its range. Returns the keys that do not.
    pub fn untrained_keys(&self, scene: &Scene) -> Vec<String> {
        let (ours, theirs) = (scene_keys(&self.scene), scene_keys(scene));
        theirs
            .iter()
            .filter(|(key, value)| {
                let inside = self
                    .family
                    .get(key.as_str())
                    .is_some_and(|[lo, hi]| value.as_f64().is_some_and(|v| (*lo..=*hi).contains(&v)));
                ours.get(key.as_str()) != Some(value) && !inside
            })
            .map(|(key, _)| key.clone())
            .collect()
    }
}

fn scene_keys(scene: &Scene) -> BTreeMap<String, serde_json::Value> {
    serde_json::to_value(scene)
        .ok()
        .and_then(|v| v.as_object().map(|o| o.iter().map(|(k, v)| (k.clone(), v.clone())).collect()))
        .unwrap_or_default()
}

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

impl TableFile {
    /// The file for a trained pair of tables.
    pub fn new(
        config: &Config,
        seed: u64,
        family: &Family,
        rings: u32,
        space: StateSpace,
        fixed: &FixedTable,
        float: &FloatTable,
    ) -> TableFile {
        let rows = 0..space.count();
        let windows = || (0..Window::COUNT).filter_map(Window::from_index);
        TableFile {
            format: FORMAT.into(),
            frac_bits: FRAC_BITS,
            rings,
            window_len: WINDOW_LEN,
            window_notation: "a(i-2) a(i-1) a(i) a(i+1) a(i+2) around the firing ring i; 1 = contract".into(),
            state: config.state.clone(),
            states: state_names(space),
            state_labels: state_labels(space),
            actions: windows().map(|w| w.to_string()).collect(),
            bits: rows.clone().map(|s| windows().map(|w| fixed.bits(s, w).unwrap_or(0)).collect()).collect(),
            values: rows.clone().map(|s| windows().map(|w| fixed.value_f64(s, w)).collect()).collect(),
            float_values: rows.map(|s| windows().map(|w| float.value_f64(s, w)).collect()).collect(),
            policy: policy_map(space, fixed),
            config: config.clone(),
            seed,
            provenance: Some(Provenance::of(family)),
        }
    }

    /// Reads a `q_table.json`.
    pub fn read(path: &Path) -> Result<TableFile, TableError> {
        let text = std::fs::read_to_string(path)
            .map_err(|cause| TableError::Read { path: path.to_path_buf(), cause })?;
        serde_json::from_str(&text).map_err(|cause| TableError::Json { path: path.to_path_buf(), cause })
    }

    /// Checks the file against a scene of `rings` rings and rebuilds the
    /// space, the fixed table and the float reference table. Every mismatch
    /// is an error naming what is wrong.
    pub fn load(&self, rings: u32) -> Result<(StateSpace, Box<FixedTable>, Box<FloatTable>), TableError> {
        if self.format != FORMAT || self.frac_bits != FRAC_BITS {
            return Err(TableError::Format { format: self.format.clone(), frac_bits: self.frac_bits });
        }
        if self.window_len != WINDOW_LEN {
            return Err(TableError::WindowLen(self.window_len));
        }
        if self.rings != rings {
            return Err(TableError::Rings { table: self.rings, scene: rings });
        }
        let space = self.state.space(rings).ok_or_else(|| TableError::State(self.state.clone()))?;
        let names = state_names(space);
        if self.states != names {
            return Err(TableError::States {
                listed: self.states.len(),
                state: self.state.clone(),
                rings,
                expected: names.len(),
                first: names.iter().take(3).cloned().collect::<Vec<_>>().join(", ") + ", ...",
            });
        }
        let actions: Vec<String> =
            (0..Window::COUNT).filter_map(Window::from_index).map(|w| w.to_string()).collect();
        if self.actions != actions {
            return Err(TableError::Actions);
        }
        if space.count() > MAX_STATES {
            return Err(TableError::TooManyStates(space.count()));
        }
        let shape = |name: &'static str, rows: usize, cols: &mut dyn Iterator<Item = usize>| {
            if rows != space.count() {
                return Err(TableError::Rows { name, rows, expected: space.count() });
            }
            if let Some((row, values)) = cols.enumerate().find(|&(_, n)| n != Window::COUNT) {
                return Err(TableError::Columns { name, row, values });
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
                let exact = f64::from(b) / f64::from(1u32 << FRAC_BITS);
                match v {
                    Some(v) if v.is_finite() && (v - exact).abs() <= 1e-12 => {}
                    Some(v) => return Err(TableError::Value { at: here(), value: *v, bits: b, exact }),
                    None => return Err(TableError::Missing { name: "values", at: here() }),
                }
                let f = f
                    .filter(|f| f.is_finite())
                    .ok_or_else(|| TableError::Missing { name: "float_values", at: here() })?;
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

    /// `q_table.rs`: the bits as a `const` array plus what rebuilds the controller.
    pub fn rust_source(&self) -> String {
        let (ctor, edges) = match &self.state {
            StateKind::Paper => ("paper", Vec::new()),
            StateKind::Dwell { edges } => ("dwell", edges.clone()),
            StateKind::Shared { edges } => ("shared", edges.clone()),
            StateKind::SharedSide { edges } => ("shared_side", edges.clone()),
        };
        let n = self.bits.len();
        let mut out = String::new();
        let _ = writeln!(
            out,
            "// Q-table exported by `peristalsis train`: configuration `{}`, seed {}.",
            self.config.name, self.seed
        );
        let _ = writeln!(
            out,
            "// State {} on {} rings; values are {} bits (value = bits / 2^{}).",
            self.state, self.rings, self.format, self.frac_bits
        );
        let _ = writeln!(out, "// Include it in a crate that depends on `controller`:");
        let _ = writeln!(out, "//     include!(\"q_table.rs\");");
        let _ = writeln!(out, "//     let ctl = controller::Controller::new(space().unwrap(), TABLE);");
        let _ = writeln!(out, "\n/// Rings on the tube.\npub const RINGS: u32 = {};", self.rings);
        let _ = writeln!(
            out,
            "/// Dwell bucket edges of the state space (steps).\npub const DWELL_EDGES: [u16; {}] = {:?};",
            edges.len(),
            edges
        );
        let _ = writeln!(out, "/// Table rows: one per state.\npub const STATES: usize = {n};");
        let _ = writeln!(out, "/// Row names, in row order.\npub const STATE_NAMES: [&str; STATES] = [");
        for name in &self.states {
            let _ = writeln!(out, "    {name:?},");
        }
        let _ = writeln!(out, "];");
        let labels = self.labels();
        let _ = writeln!(
            out,
            "/// The rows by the dwell range they cover (consecutive steps the ring has fired, 1 on the first)."
        );
        let _ = writeln!(out, "pub const STATE_LABELS: [&str; STATES] = [");
        for label in &labels {
            let _ = writeln!(out, "    {label:?},");
        }
        let _ = writeln!(out, "];");
        let _ = writeln!(out, "/// The greedy window of each row in the paper's notation (a(i-2)..a(i+2)).");
        let _ = writeln!(out, "pub const POLICY: [&str; STATES] = [");
        for (name, label) in self.states.iter().zip(&labels) {
            let _ = writeln!(out, "    {:?}, // {label}", self.policy.get(name).map_or("", String::as_str));
        }
        let _ = writeln!(out, "];");
        let _ = writeln!(
            out,
            "/// The fixed-point values, raw {} bits, `Q_BITS[state][window index]`.",
            self.format
        );
        let _ = writeln!(out, "pub const Q_BITS: [[i32; {}]; STATES] = [", Window::COUNT);
        for (row, label) in self.bits.iter().zip(&labels) {
            let cells: Vec<String> = row.iter().map(i32::to_string).collect();
            let _ = writeln!(out, "    [{}], // {label}", cells.join(", "));
        }
        let _ = writeln!(out, "];");
        let _ = writeln!(out, "/// The table, greedy cache computed at compile time.");
        let _ = writeln!(out, "pub const TABLE: controller::QTable<controller::I8F24, STATES> = controller::QTable::from_bits(&Q_BITS);");
        let _ = writeln!(out, "/// The state space the table was trained on.");
        let _ = writeln!(out, "pub const fn space() -> Option<controller::StateSpace> {{\n    controller::StateSpace::{ctor}(RINGS{})\n}}",
            if ctor == "paper" { String::new() } else { ", &DWELL_EDGES".to_string() });
        out
    }
}

impl TableFile {
    /// The rows' dwell-range labels: the file's, or (older files) rebuilt from its state encoding.
    fn labels(&self) -> Vec<String> {
        if self.state_labels.len() == self.states.len() {
            return self.state_labels.clone();
        }
        match self.state.space(self.rings) {
            Some(space) if space.count() == self.states.len() => state_labels(space),
            _ => self.states.clone(),
        }
    }

    /// `q_policy.rs`: the greedy window of every row as a `const` array, the
    /// dwell edges and a lookup function, with no dependencies (not even the
    /// controller crate), for a firmware developer to paste. Checks the file
    /// first ([`TableFile::load`]); the windows are the fixed table's greedy ones.
    pub fn policy_source(&self) -> Result<String, TableError> {
        let (space, fixed, _) = self.load(self.rings)?;
        Ok(self.policy_source_of(space, &fixed))
    }

    /// [`TableFile::policy_source`] of the table this file was made from (no check).
    pub fn policy_source_of(&self, space: StateSpace, fixed: &FixedTable) -> String {
        let labels = state_labels(space);
        let mut out = String::new();
        let _ = writeln!(
            out,
            "// Greedy policy exported by `peristalsis train`: configuration `{}`, seed {}.",
            self.config.name, self.seed
        );
        let _ = writeln!(
            out,
            "// State {} on {} rings. No dependencies (no_std as is): paste it, then per control step",
            self.state, self.rings
        );
        if space.has_side() {
            let _ = writeln!(
                out,
                "// `actuator(ring, window(Some(ring), dwell, ahead))`, dwell = consecutive steps `ring` has fired"
            );
            let _ = writeln!(
                out,
                "// (1 on the first), ahead = the sensor word also has bit (ring + 1) % RINGS (ring + 1 bulges"
            );
            let _ = writeln!(out, "// more than ring - 1); with no ring firing, nothing contracts.");
        } else {
            let _ = writeln!(
                out,
                "// `actuator(ring, window(Some(ring), dwell))`, dwell = consecutive steps `ring` has fired"
            );
            let _ = writeln!(out, "// (1 on the first); with no ring firing, nothing contracts.");
        }
        let _ = writeln!(out, "\n/// Rings on the tube (periodic: ring RINGS - 1 neighbours ring 0).");
        let _ = writeln!(out, "pub const RINGS: u32 = {};", self.rings);
        let _ = writeln!(
            out,
            "/// Dwell edges (steps): a firing ring's dwell bucket is the number of edges <= its dwell."
        );
        let _ = writeln!(out, "pub const DWELL_EDGES: [u16; {}] = {:?};", space.edges().len(), space.edges());
        let _ = writeln!(
            out,
            "/// One row per dwell bucket for all rings (true), or per ring and bucket (false)."
        );
        let _ = writeln!(out, "pub const SHARED: bool = {};", space.is_shared());
        let _ = writeln!(
            out,
            "/// The greedy window per row, bit d = a(i-2+d) around the firing ring i (\"11000\" = 0b00011);"
        );
        let _ = writeln!(
            out,
            "/// rows `ring * (DWELL_EDGES.len() + 1) + bucket` (or `bucket` if SHARED{}), then \"none\".",
            if space.has_side() { "; `+ DWELL_EDGES.len() + 1` when ahead" } else { "" }
        );
        let _ = writeln!(out, "pub const WINDOWS: [u8; {}] = [", space.count());
        for (s, label) in labels.iter().enumerate() {
            let w = fixed.greedy(s).unwrap_or_default();
            let _ = writeln!(out, "    0b{:05b}, // {label}: {w}", w.index());
        }
        let _ = writeln!(out, "];");
        out.push_str(if space.has_side() { POLICY_LOOKUP_SIDE } else { POLICY_LOOKUP });
        out.push_str(ACTUATOR_LOOKUP);
        out
    }
}

/// The lookup functions of `q_policy.rs` (the same for every table).
const POLICY_LOOKUP: &str = "
/// The window for `ring` firing for the `dwell`-th step in a row (`None`: no ring fires).
pub fn window(ring: Option<u32>, dwell: u16) -> u8 {
    let last = WINDOWS.len() - 1; // the \"none\" row
    let row = match ring {
        None => last,
        Some(ring) if ring >= RINGS => return 0,
        Some(ring) => {
            let bucket = DWELL_EDGES.iter().filter(|&&edge| edge <= dwell).count();
            if SHARED { bucket } else { ring as usize * (DWELL_EDGES.len() + 1) + bucket }
        }
    };
    WINDOWS.get(row).copied().unwrap_or(0)
}
";

/// `window` of a side state space's `q_policy.rs` (rows split by side).
const POLICY_LOOKUP_SIDE: &str = "
/// The window for `ring` firing for the `dwell`-th step in a row, with the bolus ahead of its
/// centre or not (`None`: no ring fires).
pub fn window(ring: Option<u32>, dwell: u16, ahead: bool) -> u8 {
    let last = WINDOWS.len() - 1; // the \"none\" row
    let row = match ring {
        None => last,
        Some(ring) if ring >= RINGS => return 0,
        Some(_) => {
            let bucket = DWELL_EDGES.iter().filter(|&&edge| edge <= dwell).count();
            if ahead { DWELL_EDGES.len() + 1 + bucket } else { bucket }
        }
    };
    WINDOWS.get(row).copied().unwrap_or(0)
}
";

/// The `actuator` function of `q_policy.rs` (the same for every table).
const ACTUATOR_LOOKUP: &str = "
/// The rings to contract (bit r = ring r): `window` placed on rings ring-2 .. ring+2, wrapping round.
pub fn actuator(ring: u32, window: u8) -> u32 {
    let rings = (0..5u32).filter(|d| (window >> d) & 1 == 1).map(|d| (ring + d + 2 * RINGS - 2) % RINGS);
    if ring < RINGS { rings.fold(0, |word, r| word | (1 << r)) } else { 0 }
}
";

/// Parses the `Q_BITS` rows of a `q_table.rs` (for `verify` on a results
/// dir), as Rust source: layout and comments do not matter.
pub fn parse_rust_bits(source: &str) -> Result<Vec<Vec<i32>>, TableError> {
    let file = syn::parse_file(source).map_err(|e| TableError::RustSyntax(e.to_string()))?;
    let table = file
        .items
        .iter()
        .find_map(|item| match item {
            syn::Item::Const(c) if c.ident == "Q_BITS" => Some(&*c.expr),
            _ => None,
        })
        .ok_or(TableError::NoRustBits)?;
    let syn::Expr::Array(rows) = table else { return Err(TableError::NoRustBits) };
    rows.elems
        .iter()
        .map(|row| match row {
            syn::Expr::Array(cells) => cells.elems.iter().map(rust_i32).collect(),
            other => Err(rust_bit(other)),
        })
        .collect()
}

/// An `i32` literal of a `q_table.rs` cell (`7`, `-7`, `7i32`).
fn rust_i32(cell: &syn::Expr) -> Result<i32, TableError> {
    let int = |e: &syn::Expr| match e {
        syn::Expr::Lit(syn::ExprLit { lit: syn::Lit::Int(i), .. }) => i.base10_parse::<i64>().ok(),
        _ => None,
    };
    let value = match cell {
        syn::Expr::Unary(syn::ExprUnary { op: syn::UnOp::Neg(_), expr, .. }) => int(expr).map(|v| -v),
        other => int(other),
    };
    value.and_then(|v| i32::try_from(v).ok()).ok_or_else(|| rust_bit(cell))
}

fn rust_bit(cell: &syn::Expr) -> TableError {
    TableError::RustBit(quote::ToTokens::to_token_stream(cell).to_string())
}

/// A `q_table.json` (or `q_table.rs`) that cannot be used, and why.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// The file cannot be read.
    #[error("{}: {cause}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        cause: std::io::Error,
    },
    /// Not the JSON of a table file.
    #[error("{}: not a q_table.json: {cause}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// Why.
        cause: serde_json::Error,
    },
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
    /// A row with another number of values than windows.
    #[error("{name}: row {row} has {values} values, expected {}", Window::COUNT)]
    Columns {
        /// `bits`, `values` or `float_values`.
        name: &'static str,
        /// The row.
        row: usize,
        /// Its values.
        values: usize,
    },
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
    /// A `q_table.rs` without the table.
    #[error("q_table.rs: no `pub const Q_BITS: [[i32; 32]; STATES] = [ .. ];`")]
    NoRustBits,
    /// A `q_table.rs` that is not Rust.
    #[error("q_table.rs: not Rust source: {0}")]
    RustSyntax(String),
    /// A `q_table.rs` cell that is not an i32.
    #[error("q_table.rs: `{0}` is not an i32")]
    RustBit(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rust_bits_parse_back() {
        let src =
            "pub const Q_BITS: [[i32; 2]; STATES] = [\n    [1, -2], // ring 0\n    [3, 4], // none\n];\n";
        assert_eq!(parse_rust_bits(src).unwrap(), vec![vec![1, -2], vec![3, 4]]);
        // Any layout of the same Rust, with the extremes of i32.
        let src =
            "/// doc\npub const Q_BITS: [[i32; 2]; 2] = [[-2147483648, 2147483647i32], /* x */\n [0,\n 5]];";
        assert_eq!(parse_rust_bits(src).unwrap(), vec![vec![i32::MIN, i32::MAX], vec![0, 5]]);
        assert!(matches!(parse_rust_bits("nothing"), Err(TableError::RustSyntax(_))));
        assert!(matches!(parse_rust_bits("pub const RINGS: u32 = 3;"), Err(TableError::NoRustBits)));
        for (cell, shown) in [("2147483648", "2147483648"), ("1.5", "1.5"), ("x", "x"), ("--1", "- - 1")] {
            let src = format!("pub const Q_BITS: [[i32; 1]; 1] = [[{cell}]];");
            match parse_rust_bits(&src) {
                Err(TableError::RustBit(s)) => assert_eq!(s, shown),
                other => panic!("{cell}: {other:?}"),
            }
        }
    }
}
