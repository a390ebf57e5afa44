//! `q_table.json` of a local controller: one node table (two muscle
//! actions per row) that every ring runs, written and read back.

use super::file::{checked_cell, LoadError, TableFile, FORMAT, FRAC_BITS};
use super::provenance::Provenance;
use crate::learn::{Config, ControllerKind, Local, NodeFixed, NodeFloat, Tables};
use controller::{DefaultFixed, Muscle, NodeSpace, QTable, MAX_NODE_ROWS, WINDOW_LEN};

/// The names of a node space's rows ([`controller::NodeState`]'s), in row order.
pub fn node_names(space: NodeSpace) -> Vec<String> {
    (0..space.count()).filter_map(|s| space.decode(s).map(|d| d.to_string())).collect()
}

/// The labels of a node space's rows: the reach pattern with the nearest one's dwell range and
/// side (its central row's label), in row order.
pub fn node_labels(space: NodeSpace) -> Vec<String> {
    (0..space.count())
        .map(|row| match (space.decode(row), space.central_row(row)) {
            (Some(state), Some((central, _))) => {
                let name = state.to_string();
                let pattern = name.split(" dwell").next().unwrap_or(&name).to_string();
                let label = space.central().label(central).map(|l| l.to_string()).unwrap_or_default();
                format!("{pattern} {label}")
            }
            _ => "none".to_string(),
        })
        .collect()
}

impl TableFile {
    /// The file of a trained local pair of tables ([`TableFile::derived`] for nodes).
    pub(super) fn derived_local(
        config: Config,
        seed: u64,
        provenance: Option<Provenance>,
        rings: u32,
        local: &Local,
    ) -> TableFile {
        let rows = 0..local.space.count();
        let names = node_names(local.space);
        TableFile {
            format: FORMAT.into(),
            frac_bits: FRAC_BITS,
            rings,
            window_len: WINDOW_LEN,
            window_notation: "a node per ring reads the neurons i-2 .. i+2 around its ring i (reach 01000: ring \
                              i-1 fires) and the nearest one's dwell and side; it contracts or relaxes its own ring"
                .into(),
            state: config.state.clone(),
            controller: ControllerKind::Local,
            states: names.clone(),
            state_labels: node_labels(local.space),
            actions: Muscle::ALL.iter().map(|m| m.name().to_string()).collect(),
            bits: rows.clone().map(|s| Muscle::ALL.iter().map(|&m| local.fixed.bits(s, m).unwrap_or(0)).collect()).collect(),
            values: rows.clone().map(|s| Muscle::ALL.iter().map(|&m| local.fixed.value_f64(s, m)).collect()).collect(),
            float_values: rows.clone().map(|s| Muscle::ALL.iter().map(|&m| local.float.value_f64(s, m)).collect()).collect(),
            policy: names
                .into_iter()
                .zip(rows)
                .map(|(name, row)| (name, local.fixed.greedy_muscle(row).unwrap_or_default().name().to_string()))
                .collect(),
            config,
            seed,
            provenance,
        }
    }

    /// The node table of a local file, on a tube of `rings` rings (its rows do not depend on
    /// the ring count; any tube of at least 5 rings takes it).
    pub(super) fn load_local(&self, rings: u32) -> Result<Local, LoadError> {
        self.check_format()?;
        let nodes = || LoadError::Nodes { state: self.state.clone(), rings };
        let space = self.state.space(rings).and_then(NodeSpace::new).ok_or_else(nodes)?;
        let names = node_names(space);
        self.check_states(&names, rings)?;
        if self.actions.iter().map(String::as_str).ne(Muscle::ALL.iter().map(|m| m.name())) {
            return Err(LoadError::Muscles);
        }
        let count = space.count();
        for (name, rows) in [
            ("bits", self.bits.len()),
            ("values", self.values.len()),
            ("float_values", self.float_values.len()),
        ] {
            if rows != count {
                return Err(LoadError::Rows { name, rows, expected: count });
            }
        }
        let mut fixed = [[DefaultFixed::ZERO; Muscle::COUNT]; MAX_NODE_ROWS];
        let mut float = [[0.0f64; Muscle::COUNT]; MAX_NODE_ROWS];
        for (s, ((bits, values), floats)) in
            self.bits.iter().zip(&self.values).zip(&self.float_values).enumerate()
        {
            for (name, n) in [("bits", bits.len()), ("values", values.len()), ("float_values", floats.len())]
            {
                if n != Muscle::COUNT {
                    return Err(LoadError::Columns { name, row: s, values: n, expected: Muscle::COUNT });
                }
            }
            for (a, ((&b, v), f)) in bits.iter().zip(values).zip(floats).enumerate() {
                let here = || {
                    format!(
                        "state {s} ({}), action {}",
                        names.get(s).map_or("?", String::as_str),
                        Muscle::ALL.get(a).map_or("?", |m| m.name())
                    )
                };
                let f = checked_cell(b, *v, *f, here)?;
                if let (Some(slot), Some(fslot)) =
                    (fixed.get_mut(s).and_then(|r| r.get_mut(a)), float.get_mut(s).and_then(|r| r.get_mut(a)))
                {
                    *slot = DefaultFixed::from_bits(b);
                    *fslot = f;
                }
            }
        }
        let fixed: NodeFixed = QTable::from_values(fixed);
        let float: NodeFloat = QTable::from_values(float);
        Ok(Local { space, fixed: Box::new(fixed), float: Box::new(float) })
    }
}

impl TableFile {
    /// `q_policy.rs` of either table: [`TableFile::policy_source_of`] of a central one,
    /// [`TableFile::node_policy_source`] of a local one.
    pub fn policy_source_for(&self, tables: &Tables) -> String {
        match tables {
            Tables::Central(c) => self.policy_source_of(c.space, &c.fixed),
            Tables::Local(l) => self.node_policy_source(l),
        }
    }

    /// `q_policy.rs` of a local table: the greedy muscle of every node row and the node's row
    /// rule, with no dependencies (`hil/tests/local.rs` compiles it and holds it to the
    /// controller's rows).
    pub fn node_policy_source(&self, local: &Local) -> String {
        use std::fmt::Write as _;
        let space = local.space;
        let central = space.central();
        let edges = central.edges();
        let mut out = String::new();
        let _ = writeln!(
            out,
            "// Greedy node policy exported by `peristalsis train`: configuration `{}`, seed {}.",
            self.config.name, self.seed
        );
        let _ = writeln!(
            out,
            "// State {}, local controller: every ring runs this table. No dependencies (no_std as is).",
            self.state
        );
        let _ = writeln!(out, "// Per control step and node n: pattern = bit k set if ring (n - 2 + k) mod rings fires (k = 0..5);");
        let _ = writeln!(out, "// the nearest firing ring is the first of offsets 0, -1, +1, -2, +2; dwell = the steps it has fired");
        let _ = writeln!(out, "// in a row (1 on the first), ahead = its side bit; ring n contracts iff CONTRACT[row(pattern, dwell, ahead)].");
        let _ = writeln!(out, "// Any tube of at least 5 rings (periodic) takes it.\n");
        let _ = writeln!(
            out,
            "/// Dwell edges (steps): the nearest ring's dwell bucket is the number of edges <= its dwell."
        );
        let _ = writeln!(out, "pub const DWELL_EDGES: [u16; {}] = {:?};", edges.len(), edges);
        let _ = writeln!(out, "/// Whether rows are split by the nearest ring's side.");
        let _ = writeln!(out, "pub const SIDE: bool = {};", central.has_side());
        let _ = writeln!(
            out,
            "/// Rows: `((pattern - 1) * sides + ahead) * buckets + bucket`, then \"none\" (pattern 0)."
        );
        let _ = writeln!(out, "pub const CONTRACT: [bool; {}] = [", space.count());
        for (row, label) in node_labels(space).iter().enumerate() {
            let _ = writeln!(
                out,
                "    {}, // {label}",
                local.fixed.greedy_muscle(row).is_some_and(Muscle::contracts)
            );
        }
        let _ = writeln!(out, "];");
        out.push_str(NODE_ROW);
        out
    }
}

/// The node row rule, as `q_policy.rs` states it.
const NODE_ROW: &str = r#"
/// The row of a node that sees `pattern` (bit k: ring node - 2 + k fires), its nearest firing
/// ring having fired `dwell` steps in a row, `ahead` its side bit.
pub const fn row(pattern: u32, dwell: u16, ahead: bool) -> usize {
    let sides = if SIDE { 2 } else { 1 };
    let buckets = DWELL_EDGES.len() + 1;
    if pattern == 0 || pattern > 31 {
        return CONTRACT.len() - 1;
    }
    let mut bucket = 0;
    while bucket < DWELL_EDGES.len() && DWELL_EDGES[bucket] <= dwell {
        bucket += 1;
    }
    let side = if SIDE && ahead { 1 } else { 0 };
    ((pattern as usize - 1) * sides + side) * buckets + bucket
}

/// The offset of the nearest firing ring of a nonzero `pattern` (0, -1, +1, -2, +2 in turn).
pub const fn nearest(pattern: u32) -> i32 {
    let order = [0, -1, 1, -2, 2];
    let mut k = 0;
    while k < 5 {
        if (pattern >> (order[k] + 2)) & 1 == 1 {
            return order[k];
        }
        k += 1;
    }
    0
}
"#;
