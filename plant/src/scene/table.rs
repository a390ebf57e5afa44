//! The key table of the README, written from the declarations (a test
//! compares the README's copy with it).

use super::bolus::BOLUS_KEYS;
use super::declare::{Range, Value};
use super::fault::{FAULTS_KEY, FAULT_KEYS};
use super::keys::{Scene, KEYS};
use super::units::{UNITS_TABLE, UNIT_KEYS};

/// The line before the README's generated table.
pub const TABLE_START: &str =
    "<!-- scene keys: generated from plant/src/scene/keys.rs (plant::key_table); a test fails on drift -->";
/// The line after it.
pub const TABLE_END: &str = "<!-- end of scene keys -->";

/// The scene keys as a Markdown table: key, type, allowed values, default,
/// whether a family may vary it, help. One row per declaration, in file
/// order; then the keys of a `[[bolus]]` table, of a `faults` entry and of
/// the `[units]` table (their own declarations).
pub fn key_table() -> String {
    let defaults = Scene::default();
    let mut md = String::from(
        "| key | type | allowed | default | in a family | what it is |\n|---|---|---|---|---|---|\n",
    );
    for key in KEYS {
        let kind = kind(&key.range);
        let default = match defaults.value(key.name) {
            Some(Value::Real(v)) => format!("`{v:?}`"),
            Some(Value::Count(v)) => format!("`{v}`"),
            Some(Value::Word(w)) => format!("`{w}`"),
            None => String::new(),
        };
        let family = if key.family { "yes" } else { "no" };
        md += &format!(
            "| `{}` | {kind} | {} | {default} | {family} | {} |\n",
            key.name,
            key.range.describe(),
            key.help
        );
    }
    for key in BOLUS_KEYS {
        // A family draws every bolus's start (`bolus_z0 = [0, length]`), each in its own cell.
        let family = if key.name == "z0" { "yes (each in its cell)" } else { "no" };
        md += &format!(
            "| `[[bolus]] {}` | {} | {} | {} | {family} | {} |\n",
            key.name,
            kind(&key.range),
            key.range.describe(),
            key.default,
            key.help
        );
    }
    for key in FAULT_KEYS {
        // A family draws a fault's ring over a range: `faults = [{ ring = [lo, hi], .. }]` in `[family]`.
        let (kind, family) = match key.name {
            "ring" => ("count", "yes (`ring = [lo, hi]`)"),
            "neuron" => ("word", "no"),
            _ => ("real", "no"),
        };
        md += &format!(
            "| `{FAULTS_KEY} = [{{ {} }}]` | {kind} | {} | none | {family} | {} |\n",
            key.name, key.allowed, key.help
        );
    }
    for key in UNIT_KEYS {
        md += &format!(
            "| `[{UNITS_TABLE}] {}` | real | above 0 ({} per reduced unit) | none (no SI) | no | {} |\n",
            key.name, key.si, key.help
        );
    }
    md
}

/// The type column of a key of this range.
fn kind(range: &Range) -> &'static str {
    match range {
        Range::Positive | Range::NonNegative | Range::Start => "real",
        Range::Rings | Range::Count(..) => "count",
        Range::Word(_) => "word",
    }
}

/// The README's table: the lines between [`TABLE_START`] and [`TABLE_END`]
/// (`None` without both markers).
pub fn readme_table(readme: &str) -> Option<&str> {
    let start = readme.find(TABLE_START)? + TABLE_START.len();
    let end = start + readme[start..].find(TABLE_END)?;
    Some(readme[start..end].trim_matches('\n'))
}
