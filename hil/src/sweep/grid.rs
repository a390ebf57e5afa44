//! The grid file of a sweep: a base scene (any scene keys, optionally a
//! `[family]` table, as in a scene file), a `[grid]` of scene keys and the
//! values each takes, and optional `[learner]` settings.
//!
//! ```toml
//! k_n = 1000            # base scene (optional)
//! [grid]                # required: the cells are every combination, in file order
//! k_s = [60, 100, 150]
//! f_c = [15, 30]
//! [learner]             # optional: as `peristalsis train`'s flags
//! episodes = 2000
//! test_episodes = 64
//! ```
//!
//! Every cell's scene is checked when the file is read (by the scene's own
//! validation), so a bad value fails before anything trains.

use super::SweepError;
use crate::learn::config::override_keys;
use crate::learn::{config_names, Config, Overrides, Protocol};
use plant::{Family, Scene, SCENE_KEYS};
use serde::Deserialize;
use std::path::Path;

/// The table of the grid in a grid file.
pub const GRID_TABLE: &str = "grid";
/// The table of learner settings in a grid file.
pub const LEARNER_TABLE: &str = "learner";
/// The most cells (grid points x seeds) a sweep may hold.
pub const MAX_CELLS: usize = 1_000_000;
/// The largest grid file read.
const MAX_FILE_BYTES: u64 = 1 << 20;
/// The range of test and validation episodes (as `train` allows).
const SET_EPISODES: std::ops::RangeInclusive<u32> = 1..=10_000;

/// The keys of a `[learner]` table that are the sweep's own (the rest are [`Overrides`]).
const SWEEP_KEYS: [&str; 4] = ["config", "test_episodes", "validation_episodes", "fixed_start"];

/// Learner settings of a sweep: a named configuration with overrides (as `train`'s flags), and
/// the evaluation sets. Unset fields keep the configuration's or `train`'s defaults.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnerSettings {
    /// Named learner configuration (default: the default configuration).
    pub config: Option<String>,
    /// The configuration's settings changed (read from the table by [`Overrides::from_table`]).
    #[serde(skip)]
    pub overrides: Overrides,
    /// Test episodes per cell (default 64).
    pub test_episodes: Option<u32>,
    /// Validation episodes per cell (default 16).
    pub validation_episodes: Option<u32>,
    /// Train from each scene's own start only (default: starts drawn over the tube).
    pub fixed_start: Option<bool>,
}

impl LearnerSettings {
    /// Reads a `[learner]` table: the sweep's own keys, and [`Overrides`] for the rest.
    pub fn from_table(mut table: toml::Table) -> Result<LearnerSettings, SweepError> {
        if let Some(key) = table.keys().find(|k| !SWEEP_KEYS.contains(&k.as_str()) && !is_override(k)) {
            let keys: Vec<String> =
                SWEEP_KEYS.into_iter().chain(override_keys()).map(|k| format!("`{k}`")).collect();
            return Err(SweepError::LearnerTable(format!(
                "unknown field `{key}`, expected one of {}",
                keys.join(", ")
            )));
        }
        let own: toml::Table =
            SWEEP_KEYS.iter().filter_map(|k| table.remove(*k).map(|v| (k.to_string(), v))).collect();
        let own: LearnerSettings = toml::Value::Table(own)
            .try_into()
            .map_err(|e: toml::de::Error| SweepError::LearnerTable(e.message().trim().to_string()))?;
        let overrides = Overrides::from_table(&table).map_err(SweepError::Setting)?;
        Ok(LearnerSettings { overrides, ..own })
    }

    /// These settings, with `under`'s wherever these leave a field unset
    /// (the command line over the file).
    pub fn over(self, under: LearnerSettings) -> LearnerSettings {
        LearnerSettings {
            config: self.config.or(under.config),
            overrides: self.overrides.over(under.overrides),
            test_episodes: self.test_episodes.or(under.test_episodes),
            validation_episodes: self.validation_episodes.or(under.validation_episodes),
            fixed_start: self.fixed_start.or(under.fixed_start),
        }
    }

    /// The configuration: the named one (default: the default configuration)
    /// with the overrides applied; named `NAME+custom` when anything but the
    /// episodes changed, as `train` names it.
    pub fn config(&self) -> Result<Config, SweepError> {
        let name = self.config.as_deref().unwrap_or(config_names()[0]);
        let c = Config::named(name).ok_or_else(|| SweepError::Learner {
            key: "config".into(),
            reason: format!("unknown configuration `{name}`; one of {}", config_names().join(", ")),
        })?;
        Ok(self.overrides.apply(c))
    }

    /// The evaluation sets' sizes, checked.
    pub fn protocol(&self) -> Result<Protocol, SweepError> {
        let count = |key: &'static str, value: Option<u32>, default: u32| {
            let v = value.unwrap_or(default);
            if SET_EPISODES.contains(&v) {
                Ok(v as usize)
            } else {
                Err(SweepError::Learner {
                    key: key.into(),
                    reason: format!("{v}: must be {} to {}", SET_EPISODES.start(), SET_EPISODES.end()),
                })
            }
        };
        Ok(Protocol {
            test: count("test_episodes", self.test_episodes, 64)?,
            validation: count("validation_episodes", self.validation_episodes, 16)?,
        })
    }
}

/// One grid point: a value per grid key, and the scenes it trains on.
#[derive(Clone, Debug)]
pub struct Point {
    /// The value of each grid key as TOML (`60`, `1.5`, `"verlet"`).
    pub values: Vec<String>,
    /// The scenes of the point: the base with the values set; the start
    /// drawn over the tube unless the learner says `fixed_start`.
    pub family: Family,
}

/// One unit of work: a grid point and a seed.
#[derive(Clone, Copy, Debug)]
pub struct Cell<'a> {
    /// Position in the sweep's order (points in file order, the last key
    /// fastest; seeds fastest of all).
    pub index: usize,
    /// The grid point.
    pub point: &'a Point,
    /// The exploration seed.
    pub seed: u64,
}

/// A sweep: grid points x seeds, all trained with one configuration.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The grid's keys, in file order.
    pub keys: Vec<String>,
    /// Every combination of the keys' values.
    pub points: Vec<Point>,
    /// The seeds each point trains with.
    pub seeds: Vec<u64>,
    /// The learner configuration.
    pub config: Config,
    /// The evaluation sets' sizes.
    pub protocol: Protocol,
}

/// The part of a grid file read for its order (the rest is read as a table).
#[derive(Deserialize)]
struct GridOnly {
    grid: Option<indexmap::IndexMap<String, toml::Value>>,
}

/// A value as a label: TOML text without a string's quotes.
pub fn label(value: &str) -> &str {
    value.strip_prefix('"').and_then(|v| v.strip_suffix('"')).unwrap_or(value)
}

/// Whether `key` is a setting of [`Overrides`].
fn is_override(key: &str) -> bool {
    override_keys().any(|k| k == key)
}

/// A label usable in a file name: anything but `A-Z a-z 0-9 . + -` becomes `_`.
fn file_safe(text: &str) -> String {
    text.chars().map(|c| if c.is_ascii_alphanumeric() || ".+-".contains(c) { c } else { '_' }).collect()
}

impl Sweep {
    /// Reads a grid file; `cli` learner settings win over the file's.
    pub fn from_file(path: &Path, cli: LearnerSettings, seeds: Vec<u64>) -> Result<Sweep, SweepError> {
        let text = plant::capped::read_to_string(path, MAX_FILE_BYTES)
            .map_err(|cause| SweepError::FileRead { path: path.to_path_buf(), cause })?;
        Sweep::from_toml_str(&text, cli, seeds).map_err(|e| match e {
            SweepError::Seeds(_) => e,
            other => SweepError::File { path: path.to_path_buf(), cause: Box::new(other) },
        })
    }

    /// Parses a grid file's text (see the module's doc).
    pub fn from_toml_str(text: &str, cli: LearnerSettings, seeds: Vec<u64>) -> Result<Sweep, SweepError> {
        let toml_error = |e: toml::de::Error| {
            let line = e.span().and_then(|s| text.get(..s.start)).map_or(1, |t| t.matches('\n').count() + 1);
            SweepError::Toml { line, message: e.message().trim().replace('\n', "; ") }
        };
        let mut table: toml::Table = text.parse().map_err(toml_error)?;
        let learner = match table.remove(LEARNER_TABLE) {
            None => LearnerSettings::default(),
            Some(toml::Value::Table(learner)) => LearnerSettings::from_table(learner)?,
            Some(other) => {
                return Err(SweepError::LearnerTable(format!("must be a table of settings, got {other}")))
            }
        };
        table.remove(GRID_TABLE);
        let grid = toml::from_str::<GridOnly>(text).map_err(toml_error)?.grid.unwrap_or_default();
        if grid.is_empty() {
            return Err(SweepError::NoGrid);
        }
        // The table was read from TOML, so it writes back as TOML.
        let base_text = toml::to_string(&table).unwrap_or_default();
        let base = Family::from_toml_str(&base_text).map_err(SweepError::Base)?;
        let settings = cli.over(learner);
        let config = settings.config()?;
        config.validate(base.base().rings).map_err(SweepError::Config)?;
        // Training gives the scenes the configuration's sensor itself; the points hold them with it
        // too, so the plan and each cell.json record the scenes trained on.
        let base = config.sensing(&base).map_err(SweepError::Base)?;
        let protocol = settings.protocol()?;
        let fixed_start = settings.fixed_start.unwrap_or(false);
        if seeds.is_empty() {
            return Err(SweepError::Seeds("no seeds: give --seeds N or --seed-list S1,S2,..".into()));
        }
        let mut sorted = seeds.clone();
        sorted.sort_unstable();
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(SweepError::Seeds(format!("seed {} is listed twice", w[0])));
        }

        let mut keys = Vec::new();
        let mut columns: Vec<Vec<String>> = Vec::new();
        let mut points_total: usize = 1;
        for (key, values) in &grid {
            let bad = |reason: String| SweepError::Grid { key: key.clone(), reason };
            if !SCENE_KEYS.contains(&key.as_str()) {
                return Err(bad(format!("not a scene key; the keys are: {}", SCENE_KEYS.join(", "))));
            }
            let toml::Value::Array(values) = values else {
                return Err(bad(format!("`{values}`: must be a list of values, as in {key} = [v1, v2]")));
            };
            if values.is_empty() {
                return Err(bad("the list of values is empty".into()));
            }
            let mut texts: Vec<String> = Vec::new();
            for v in values {
                if matches!(v, toml::Value::Array(_) | toml::Value::Table(_) | toml::Value::Datetime(_)) {
                    return Err(bad(format!("`{v}`: each value must be a number or a word")));
                }
                let text = v.to_string();
                let same_number = |t: &String| match (t.parse::<f64>(), text.parse::<f64>()) {
                    (Ok(a), Ok(b)) => a == b,
                    _ => false,
                };
                if let Some(same) =
                    texts.iter().find(|t| same_number(t) || file_safe(label(t)) == file_safe(label(&text)))
                {
                    return Err(bad(format!("values {same} and {text} name the same cell")));
                }
                texts.push(text);
            }
            points_total = points_total.saturating_mul(texts.len());
            keys.push(key.clone());
            columns.push(texts);
        }
        let cells = points_total.saturating_mul(seeds.len());
        if cells > MAX_CELLS {
            return Err(SweepError::Grid {
                key: GRID_TABLE.into(),
                reason: format!("{cells} cells (points x seeds): at most {MAX_CELLS}"),
            });
        }
        let mut points = Vec::with_capacity(points_total);
        for i in 0..points_total {
            // Mixed radix, the last key fastest.
            let mut rest = i;
            let mut values = vec![String::new(); keys.len()];
            for (k, column) in columns.iter().enumerate().rev() {
                let n = column.len().max(1);
                if let (Some(slot), Some(v)) = (values.get_mut(k), column.get(rest % n)) {
                    slot.clone_from(v);
                }
                rest /= n;
            }
            let family = point_family(&base, &keys, &values, fixed_start)?;
            points.push(Point { values, family });
        }
        Ok(Sweep { keys, points, seeds, config, protocol })
    }

    /// Every cell, in order.
    pub fn cells(&self) -> impl Iterator<Item = Cell<'_>> + '_ {
        let per = self.seeds.len();
        self.points.iter().enumerate().flat_map(move |(p, point)| {
            self.seeds.iter().enumerate().map(move |(s, &seed)| Cell { index: p * per + s, point, seed })
        })
    }

    /// How many cells.
    pub fn len(&self) -> usize {
        self.points.len() * self.seeds.len()
    }

    /// Whether the sweep has no cells (never, for a sweep read from a file).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The name of a cell's directory: `key=value,..,seed=S`.
    pub fn cell_name(&self, cell: &Cell<'_>) -> String {
        let mut parts: Vec<String> = self
            .keys
            .iter()
            .zip(&cell.point.values)
            .map(|(k, v)| format!("{k}={}", file_safe(label(v))))
            .collect();
        parts.push(format!("seed={}", cell.seed));
        parts.join(",")
    }
}

/// The scenes of one grid point: `base` with the values set (fixing any
/// range of those keys), the start over the tube unless `fixed_start` or
/// the base file has its own ranges.
fn point_family(
    base: &Family,
    keys: &[String],
    values: &[String],
    fixed_start: bool,
) -> Result<Family, SweepError> {
    let assignments: Vec<String> = keys.iter().zip(values).map(|(k, v)| format!("{k}={v}")).collect();
    let cell = || assignments.join(", ");
    let scene: Scene =
        base.base().with_overrides(&assignments).map_err(|cause| SweepError::Cell { cell: cell(), cause })?;
    let has_ranges = !base.ranges().is_empty();
    let mut ranges: Vec<(&str, f64, f64)> = base
        .ranges()
        .iter()
        .filter(|r| !keys.iter().any(|k| k == r.key))
        .map(|r| (r.key, r.lo, r.hi))
        .collect();
    if fixed_start {
        ranges.retain(|r| r.0 != "bolus_z0");
    } else if !has_ranges && !keys.iter().any(|k| k == "bolus_z0") {
        ranges = vec![("bolus_z0", 0.0, scene.length)];
    }
    Family::new(scene, &ranges)
        .and_then(|family| family.with_faults(base.fault_draws().to_vec()))
        .map_err(|cause| SweepError::Cell { cell: cell(), cause })
}
