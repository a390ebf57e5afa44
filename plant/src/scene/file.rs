//! The scene as text: a TOML file (keys exactly as the field names, the
//! missing ones at their defaults) and the command line's `--set key=value`.

use super::bolus::BOLUS_TABLE;
use super::error::{FileError, SceneError, ValueError, FAMILY_TABLE};
use super::fault::FAULTS_KEY;
use super::keys::{key, Scene};
use super::skip::Without;
use super::units::UNITS_TABLE;
use serde::Serialize;
use std::path::Path;

/// The largest scene file read (a scene is a few hundred bytes).
const MAX_FILE_BYTES: u64 = 1 << 20;

impl Scene {
    /// Parses and validates a scene from TOML text. Missing keys take the
    /// default scene's value, so a file only needs what it changes.
    pub fn from_toml_str(text: &str) -> Result<Scene, SceneError> {
        let table = parse_table(text)?;
        if table.contains_key(FAMILY_TABLE) {
            return Err(SceneError::FamilyFile);
        }
        Scene::default().with_table(table)
    }

    /// Reads a scene file (see [`Scene::from_toml_str`]).
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let text = read_capped(path)?;
        Scene::from_toml_str(&text).map_err(|e| in_file(path, e))
    }

    /// Applies one `key=value` override (the CLI's `--set`).
    pub fn with_override(&self, assignment: &str) -> Result<Scene, SceneError> {
        self.with_overrides(&[assignment])
    }

    /// Applies `key=value` overrides (the CLI's `--set`, in order; a later
    /// one of the same key wins), then validates the result once, so the
    /// order of keys that constrain each other does not matter. Each value
    /// is exactly one TOML value: a line break cannot smuggle in other keys.
    pub fn with_overrides<S: AsRef<str>>(&self, assignments: &[S]) -> Result<Scene, SceneError> {
        let mut table = toml::Table::new();
        for assignment in assignments {
            let (key, value) = override_value(assignment.as_ref())?;
            table.insert(key, value);
        }
        self.with_table(table)
    }

    /// This scene with the keys of `table` replaced, then validated.
    pub(crate) fn with_table(&self, table: toml::Table) -> Result<Scene, SceneError> {
        let whole = |k: &str| [BOLUS_TABLE, FAULTS_KEY, UNITS_TABLE].contains(&k);
        if let Some(bad) = table.keys().find(|k| key(k).is_none() && !whole(k)) {
            return Err(SceneError::UnknownKey(bad.clone()));
        }
        let table_keys: Vec<String> = table.keys().cloned().collect();
        let mut merged = toml::Table::try_from(self).unwrap_or_default();
        for (key, value) in table {
            // Integers are fine where a float is expected (`k_s = 100`).
            let value = match (merged.get(&key), value) {
                (Some(toml::Value::Float(_)), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
                (_, v) => v,
            };
            let check = value.clone();
            merged.insert(key.clone(), value);
            if let Err(e) = toml::Value::Table(merged.clone()).try_into::<Scene>() {
                return Err(SceneError::BadValue {
                    key,
                    value: check.to_string(),
                    reason: ValueError::Type(Box::new(e)),
                });
            }
        }
        let scene: Scene =
            toml::Value::Table(merged).try_into().map_err(|e| SceneError::Toml(Box::new(e)))?;
        // With tables the shorthand is not read: a value given for it would be silently dropped.
        if !scene.bolus.is_empty() {
            if let Some(key) = SHORTHAND.iter().find(|k| table_keys.iter().any(|t| t == *k)) {
                return Err(SceneError::ShorthandWithTables { key });
            }
        }
        scene.validate()?;
        Ok(scene)
    }

    /// The scene as TOML, every key, in file order (what `peristalsis scene` prints).
    pub fn to_toml(&self) -> String {
        // With tables the shorthand is not read, so it is not written either
        // (and the file reads back: a shorthand key beside tables is refused).
        let skip: &'static [&'static str] = if self.bolus.is_empty() { &[] } else { &SHORTHAND };
        let mut text = String::new();
        match self.serialize(Without { inner: toml::Serializer::new(&mut text), skip }) {
            Ok(()) => text,
            Err(_) => String::new(),
        }
    }
}

/// A scene file's text as a TOML table.
pub(crate) fn parse_table(text: &str) -> Result<toml::Table, SceneError> {
    text.parse().map_err(|e| SceneError::Toml(Box::new(e)))
}

/// The one-bolus shorthand keys, which `[[bolus]]` tables replace.
const SHORTHAND: [&str; 3] = ["bolus_diameter", "bolus_mass", "bolus_z0"];

/// `error`, found in the file at `path`.
pub(crate) fn in_file(path: &Path, error: SceneError) -> SceneError {
    SceneError::File { path: path.display().to_string(), source: FileError::Scene(Box::new(error)) }
}

/// One `--set key=value`: a known key and one TOML value of one line.
fn override_value(assignment: &str) -> Result<(String, toml::Value), SceneError> {
    let (name, value) = assignment
        .split_once('=')
        .map(|(k, v)| (k.trim(), v.trim()))
        .ok_or_else(|| SceneError::BadOverride(assignment.to_string()))?;
    let bad =
        |reason: ValueError| SceneError::BadValue { key: name.to_string(), value: value.to_string(), reason };
    if value.contains(['\n', '\r']) {
        return Err(bad(ValueError::MultiLine));
    }
    // The faults (an array of inline tables) and the units (an inline table): one TOML value, read as it is.
    if name == FAULTS_KEY || name == UNITS_TABLE {
        let mut parsed: toml::Table =
            format!("{name} = {value}").parse().map_err(|e| bad(ValueError::Type(Box::new(e))))?;
        return match (parsed.len(), parsed.remove(name)) {
            (1, Some(v @ toml::Value::Array(_))) if name == FAULTS_KEY => Ok((name.to_string(), v)),
            (1, Some(v @ toml::Value::Table(_))) if name == UNITS_TABLE => Ok((name.to_string(), v)),
            _ if name == FAULTS_KEY => Err(bad(ValueError::NotFaults)),
            _ => Err(bad(ValueError::NotUnits)),
        };
    }
    let declared = key(name).ok_or_else(|| SceneError::UnknownKey(name.to_string()))?;
    let is_word = declared.range.is_word();
    // Word keys may be given bare on a command line: `--set integrator=verlet`.
    let quoted = if is_word && !value.starts_with('"') { format!("{value:?}") } else { value.to_string() };
    let kind = || if is_word { ValueError::NotAWord } else { ValueError::NotANumber };
    let mut parsed: toml::Table = format!("{name} = {quoted}").parse().map_err(|_| bad(kind()))?;
    match (parsed.len(), parsed.remove(name)) {
        (1, Some(v)) => Ok((name.to_string(), v)),
        _ => Err(bad(kind())),
    }
}

/// A scene (or family) file's text, refusing files over [`MAX_FILE_BYTES`]
/// (`--scene /dev/zero` must not read forever).
pub(crate) fn read_capped(path: &Path) -> Result<String, SceneError> {
    let fail = |source: FileError| SceneError::File { path: path.display().to_string(), source };
    crate::capped::read_to_string(path, MAX_FILE_BYTES).map_err(|e| fail(e.into()))
}
