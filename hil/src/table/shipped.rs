//! The set of files `train` ships (`q_table.json`, `q_table.rs`,
//! `q_policy.rs`, `summary.json`), checked against the table they were made
//! from: each generated file must be byte for byte what the table's bits
//! generate, and the summary must be whole and name the same run. An edit of
//! a file meant to be pasted into firmware (a window, a `POLICY` string, a
//! JSON `policy` entry) or a truncated summary is a mismatch, not a pass.

use super::{LoadError, ReadError, TableFile, MAX_TABLE_BYTES};
use std::path::{Path, PathBuf};

/// Why the shipped set could not be checked at all (a mismatch is not an error: see [`Shipped`]).
#[derive(Debug, thiserror::Error)]
pub enum ShippedError {
    #[error(transparent)]
    Table(#[from] ReadError),
    /// The directory could not be settled (a writer's commit rolled forward) before reading.
    #[error(transparent)]
    Settle(#[from] crate::output::OutputError),
    /// `q_table.json` is not a table for its own tube.
    #[error("{}", path.display())]
    Load {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        cause: LoadError,
    },
}

/// A results directory's table and what differs in the files shipped with it.
#[derive(Debug)]
pub struct Shipped {
    /// `q_table.json` as read.
    pub table: TableFile,
    /// One line per file that is not what the table generates, or is missing or damaged.
    pub mismatches: Vec<String>,
}

/// The files of the shipped set, `q_table.json` first.
const SHIPPED: [&str; 4] = ["q_table.json", "q_table.rs", "q_policy.rs", "summary.json"];

/// Reads `dir/q_table.json` and checks every shipped file against it, all
/// read as one set ([`crate::output::results::read_set`]: a commit killed
/// half-way is rolled forward first, one under way is waited for).
pub fn check_shipped(dir: &Path) -> Result<Shipped, ShippedError> {
    crate::output::results::read_set(dir, &SHIPPED, || check_files(dir))?
}

fn check_files(dir: &Path) -> Result<Shipped, ShippedError> {
    let json_path = dir.join("q_table.json");
    let table = TableFile::read(&json_path)?;
    let tables = table
        .load_tables(table.rings)
        .map_err(|cause| ShippedError::Load { path: json_path.clone(), cause })?;
    let expected =
        TableFile::derived(table.config.clone(), table.seed, table.provenance.clone(), table.rings, &tables);
    let generated = serde_json::to_string_pretty(&expected).unwrap_or_default();
    let policy = expected.policy_source_for(&tables);
    let mut mismatches: Vec<String> =
        [(SHIPPED[0], generated), (SHIPPED[1], expected.rust_source()), (SHIPPED[2], policy)]
            .into_iter()
            .filter_map(|(name, want)| {
                match plant::capped::read_to_string(&dir.join(name), MAX_TABLE_BYTES) {
                    Ok(text) if text == want => None,
                    Ok(_) => Some(format!("{name} is not what the table's bits generate (edited?)")),
                    Err(e) => Some(format!("{name}: {e}")),
                }
            })
            .collect();
    mismatches.extend(summary_mismatch(&dir.join(SHIPPED[3]), &expected));
    Ok(Shipped { table, mismatches })
}

/// `summary.json` is whole JSON and names the table's run: its seed, its
/// settings and its greedy policy.
fn summary_mismatch(path: &Path, table: &TableFile) -> Option<String> {
    let text = match plant::capped::read_to_string(path, MAX_TABLE_BYTES) {
        Ok(text) => text,
        Err(e) => return Some(format!("summary.json: {e}")),
    };
    let summary: serde_json::Value = match serde_json::from_str(&text) {
        Ok(v) => v,
        Err(e) => return Some(format!("summary.json is not whole JSON: {e}")),
    };
    let same = |key: &str, want: serde_json::Result<serde_json::Value>| {
        want.ok().is_some_and(|want| summary.get(key) == Some(&want))
    };
    let differing: Vec<&str> = [
        ("seed", same("seed", serde_json::to_value(table.seed))),
        ("settings", same("settings", serde_json::to_value(&table.config))),
        ("policy", same("policy", serde_json::to_value(&table.policy))),
    ]
    .into_iter()
    .filter_map(|(key, same)| (!same).then_some(key))
    .collect();
    (!differing.is_empty())
        .then(|| format!("summary.json: {} differ from q_table.json's", differing.join(", ")))
}
