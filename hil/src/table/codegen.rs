//! The Rust files generated from a table file: `q_table.rs` (the bits as a
//! `const` array for firmware on the controller crate) and `q_policy.rs`
//! (greedy windows and a lookup with no dependencies). The lookup's text
//! restates the controller's row rule and `Window::actuate`;
//! `hil/tests/q_policy_rs.rs` compiles it and holds it to the controller for
//! every row, window and ring.

use super::file::{LoadError, TableFile};
use super::state_labels;
use crate::learn::{ControllerKind, FixedTable, StateKind};
use controller::{StateSpace, Window};
use std::fmt::Write as _;

impl TableFile {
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
        let _ = writeln!(
            out,
            "{}",
            if self.controller == ControllerKind::Local {
                "//     let nodes = controller::NodePolicy::<STATES, 128>::from_table(nodes().unwrap(), &TABLE);"
            } else {
                "//     let ctl = controller::Controller::new(space().unwrap(), TABLE);"
            }
        );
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
        let local = self.controller == ControllerKind::Local;
        let _ = writeln!(
            out,
            "{}",
            if local {
                "/// The greedy muscle of each node row (every ring runs this table)."
            } else {
                "/// The greedy window of each row in the paper's notation (a(i-2)..a(i+2))."
            }
        );
        let _ = writeln!(out, "pub const POLICY: [&str; STATES] = [");
        for (name, label) in self.states.iter().zip(&labels) {
            let _ = writeln!(out, "    {:?}, // {label}", self.policy.get(name).map_or("", String::as_str));
        }
        let _ = writeln!(out, "];");
        let columns = if local { controller::Muscle::COUNT } else { Window::COUNT };
        let _ = writeln!(
            out,
            "/// The fixed-point values, raw {} bits, `Q_BITS[state][{}]`.",
            self.format,
            if local { "0 relax, 1 contract" } else { "window index" }
        );
        let _ = writeln!(out, "pub const Q_BITS: [[i32; {columns}]; STATES] = [");
        for (row, label) in self.bits.iter().zip(&labels) {
            let cells: Vec<String> = row.iter().map(i32::to_string).collect();
            let _ = writeln!(out, "    [{}], // {label}", cells.join(", "));
        }
        let _ = writeln!(out, "];");
        let _ = writeln!(out, "/// The table, greedy cache computed at compile time.");
        let shape = if local { ", 2" } else { "" };
        let _ = writeln!(out, "pub const TABLE: controller::QTable<controller::I8F24, STATES{shape}> = controller::QTable::from_bits(&Q_BITS);");
        let _ = writeln!(out, "/// The state space the table was trained on.");
        let _ = writeln!(out, "pub const fn space() -> Option<controller::StateSpace> {{\n    controller::StateSpace::{ctor}(RINGS{})\n}}",
            if ctor == "paper" { String::new() } else { ", &DWELL_EDGES".to_string() });
        if local {
            let _ = writeln!(
                out,
                "/// The node space: every ring of any tube of at least 5 rings runs the table."
            );
            let _ = writeln!(out, "pub const fn nodes() -> Option<controller::NodeSpace> {{\n    match space() {{\n        Some(space) => controller::NodeSpace::new(space),\n        None => None,\n    }}\n}}");
        }
        out
    }

    /// `q_policy.rs`: the greedy window of every row as a `const` array, the
    /// dwell edges and a lookup function, with no dependencies (not even the
    /// controller crate), for a firmware developer to paste. Checks the file
    /// first ([`TableFile::load_tables`]); a central table gives its windows, a local one its muscles.
    pub fn policy_source(&self) -> Result<String, LoadError> {
        Ok(self.policy_source_for(&self.load_tables(self.rings)?))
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
