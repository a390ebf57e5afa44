//! The trained table on disk: `q_table.json` (for tools and `simulate
//! --policy table:FILE`), `q_table.rs` (a `const` array of the fixed-point
//! bits, for firmware built on the controller crate) and `q_policy.rs` (the
//! greedy window per row and a lookup function, no dependencies: for firmware
//! that does not use the controller crate).
//!
//! - `file`: the `q_table.json` schema, written, read and checked.
//! - `nodes`: the same for a local controller's node table.
//! - `provenance`: where a table comes from (scenes, build).
//! - `codegen`: the two Rust files generated from a table file.
//! - `parse`: the bits read back from a `q_table.rs`.
//! - `shipped`: the shipped set checked against its table (`verify --results`).
//! - `warm`: a warm start (`--init-table`, `--init-visits`: the table and counts a run goes on from).
//!
//! Row names and labels are the state space's ([`StateSpace::decode`],
//! [`StateSpace::label`]); this module only collects them.

mod codegen;
mod file;
mod nodes;
mod parse;
mod provenance;
mod shipped;
mod warm;

pub use file::{LoadError, ReadError, TableFile, FORMAT, FRAC_BITS, MAX_TABLE_BYTES};
pub use nodes::{node_labels, node_names};
pub use parse::{parse_rust_bits, ParseError};
pub use provenance::Provenance;
pub use shipped::{check_shipped, Shipped, ShippedError};
pub use warm::{VisitsFile, WarmError, WarmStart};

use crate::learn::FixedTable;
use controller::StateSpace;
use std::collections::BTreeMap;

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

/// The labels of a space's rows ([`StateSpace::label`]: the dwell range
/// each covers), in row order.
pub fn state_labels(space: StateSpace) -> Vec<String> {
    (0..space.count()).filter_map(|s| space.label(s).map(|l| l.to_string())).collect()
}
