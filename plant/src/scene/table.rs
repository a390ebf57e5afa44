//! The key table of the README, written from the declarations (a test
//! compares the README's copy with it).

use super::declare::{Range, Value};
use super::keys::{Scene, KEYS};

/// The line before the README's generated table.
pub const TABLE_START: &str =
    "<!-- scene keys: generated from plant/src/scene/keys.rs (plant::key_table); a test fails on drift -->";
/// The line after it.
pub const TABLE_END: &str = "<!-- end of scene keys -->";

/// The scene keys as a Markdown table: key, type, allowed values, default,
/// whether a family may vary it, help. One row per declaration, in file order.
pub fn key_table() -> String {
    let defaults = Scene::default();
    let mut md = String::from(
        "| key | type | allowed | default | in a family | what it is |\n|---|---|---|---|---|---|\n",
    );
    for key in KEYS {
        let kind = match key.range {
            Range::Positive | Range::NonNegative | Range::Start => "real",
            Range::Rings | Range::Count(..) => "count",
            Range::Word(_) => "word",
        };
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
    md
}

/// The README's table: the lines between [`TABLE_START`] and [`TABLE_END`]
/// (`None` without both markers).
pub fn readme_table(readme: &str) -> Option<&str> {
    let start = readme.find(TABLE_START)? + TABLE_START.len();
    let end = start + readme[start..].find(TABLE_END)?;
    Some(readme[start..end].trim_matches('\n'))
}
