//! `peristalsis sweep`: a grid of scenes times seeds, each cell trained by
//! the ordinary training run and written as its own results directory.
//!
//! The cells have a fixed order, so `--shard I/N` (cells with index % N ==
//! I) splits a sweep over the tasks of a Slurm array without any of them
//! talking to another. Each cell commits as a whole (the results directory
//! of [`crate::output`]); a cell whose committed result is there is skipped,
//! so a killed sweep resumes where it stopped. [`merge`] gathers the cells
//! into one CSV and a plot.

pub mod grid;
pub mod merge;

pub use grid::{Cell, LearnerSettings, Point, Sweep};
pub use merge::{merge, Merged};

use crate::learn::train;
use crate::output::{json, write_atomic, OutputError, Results};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The plan of a sweep in its directory (the cells in order), shared by all its shards.
pub const PLAN_FILE: &str = "sweep.json";
/// The directory of the cells inside a sweep's directory.
pub const CELLS_DIR: &str = "cells";
/// What a cell's directory records of the cell (written in the cell's commit).
pub const CELL_FILE: &str = "cell.json";

/// Why a sweep could not be read, run or merged. Each names the file, key or cell at fault.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The grid file could not be read.
    #[error("grid file {}", path.display())]
    FileRead {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        cause: plant::capped::CappedReadError,
    },
    /// What is wrong inside the grid file.
    #[error("grid file {}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        #[source]
        cause: Box<SweepError>,
    },
    /// Not TOML.
    #[error("line {line}: {message}")]
    Toml {
        /// The line (from 1).
        line: usize,
        /// The parser's message.
        message: String,
    },
    /// No `[grid]` table.
    #[error("the file needs a [grid] table of scene keys and their values, e.g. k_s = [60, 100]")]
    NoGrid,
    /// A key of the `[grid]` table.
    #[error("[grid] {key}: {reason}")]
    Grid {
        /// The key.
        key: String,
        /// Why.
        reason: String,
    },
    /// The base scene (the file's keys outside `[grid]` and `[learner]`).
    #[error("base scene")]
    Base(#[source] plant::SceneError),
    /// A grid point whose scene is not valid.
    #[error("grid cell {cell}")]
    Cell {
        /// The point's values.
        cell: String,
        /// Why (the scene's error, naming the key and its range).
        #[source]
        cause: plant::SceneError,
    },
    /// The learner configuration does not fit the base scene or is out of range.
    #[error("[learner] config")]
    Config(#[source] crate::learn::ConfigError),
    /// A learner setting.
    #[error("[learner] {key}: {reason}")]
    Learner {
        /// The setting.
        key: String,
        /// Why.
        reason: String,
    },
    /// A learner setting of the `[learner]` table (its message names the key and what it takes).
    #[error("[learner] {0}")]
    Setting(crate::learn::ConfigError),
    /// The `[learner]` table itself (an unknown setting, not a table).
    #[error("[learner]: {0}")]
    LearnerTable(String),
    /// The seeds.
    #[error("seeds: {0}")]
    Seeds(String),
    /// `--shard`.
    #[error("--shard {0}: must be I/N with 0 <= I < N, e.g. 0/4 (Slurm: $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT)")]
    Shard(String),
    /// The directory holds another sweep or a cell trained otherwise.
    #[error("{}: {reason}", path.display())]
    Mismatch {
        /// The file that differs.
        path: PathBuf,
        /// How.
        reason: String,
    },
    /// A file of the sweep directory could not be read.
    #[error("{}: {reason}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Writing results failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Cells of the plan without a committed result.
    #[error("{missing} of {cells} cells have no committed result yet (the first: cells/{first}); run the sweep again, it resumes")]
    Missing {
        /// How many.
        missing: usize,
        /// Cells in the plan.
        cells: usize,
        /// The first one missing.
        first: String,
    },
    /// A cell's evaluation sets could not be drawn.
    #[error("training: drawing the evaluation sets")]
    Evaluation(#[source] crate::learn::TrainError),
    /// A cell's training failed.
    #[error("training")]
    Train(#[source] crate::learn::TrainError),
    /// The worker threads could not be started.
    #[error("cannot start the worker threads")]
    Threads(#[source] rayon::ThreadPoolBuildError),
    /// Cells whose training failed (the others were written).
    #[error("{} cell(s) failed: {}", failures.len(), failures.join("; "))]
    Failed {
        /// `name: why` per failed cell.
        failures: Vec<String>,
    },
}

/// Which part of the cells a process runs: index % count == index_of_shard.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 0-based.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N`.
    pub fn parse(text: &str) -> Result<Shard, SweepError> {
        let bad = || SweepError::Shard(text.to_string());
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether this shard runs cell `index`.
    pub fn takes(&self, index: usize) -> bool {
        index % self.count == self.index
    }
}

/// The plan file: the sweep's keys, and its cells in order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The grid's keys, in file order.
    pub keys: Vec<String>,
    /// The cells, in order.
    pub cells: Vec<PlannedCell>,
    /// What every cell is trained with (the learner and the evaluation sets).
    pub setup: String,
}

/// One cell of the plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannedCell {
    /// Its directory under `cells/`.
    pub name: String,
    /// The value of each key (TOML text).
    pub values: Vec<String>,
    /// The seed.
    pub seed: u64,
}

/// What a cell's directory records (`cell.json`): enough to tell that a
/// result there is this cell's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellRecord {
    /// The directory name.
    pub name: String,
    /// The value of each key (TOML text).
    pub values: Vec<String>,
    /// The seed.
    pub seed: u64,
    /// The scenes trained on (a scene file with a `[family]` table).
    pub scenes: String,
    /// The learner and evaluation sets (the plan's `setup`).
    pub setup: String,
}

impl Sweep {
    /// The learner configuration and the evaluation sets, as one canonical text.
    pub fn setup(&self) -> String {
        let value = serde_json::json!({ "config": self.config, "protocol": self.protocol });
        value.to_string()
    }

    /// The plan of the whole sweep.
    pub fn plan(&self) -> Plan {
        Plan {
            keys: self.keys.clone(),
            cells: self
                .cells()
                .map(|c| PlannedCell {
                    name: self.cell_name(&c),
                    values: c.point.values.clone(),
                    seed: c.seed,
                })
                .collect(),
            setup: self.setup(),
        }
    }

    fn record(&self, cell: &Cell<'_>) -> CellRecord {
        CellRecord {
            name: self.cell_name(cell),
            values: cell.point.values.clone(),
            seed: cell.seed,
            scenes: cell.point.family.to_toml(),
            setup: self.setup(),
        }
    }
}

/// What happened to the cells of a shard.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Outcome {
    /// Cells trained now.
    pub trained: Vec<String>,
    /// Cells whose committed result was already there.
    pub skipped: Vec<String>,
    /// Cells another live process holds (it is training them).
    pub busy: Vec<String>,
}

/// What a running sweep reports.
#[derive(Clone, Copy, Debug)]
pub enum Event<'a> {
    /// One training episode done (in any cell).
    Episode,
    /// A cell finished: trained, skipped or busy.
    Cell {
        /// Its name.
        name: &'a str,
        /// `trained`, `skipped` or `busy`.
        what: &'a str,
    },
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, SweepError> {
    let read = |reason: String| SweepError::Read { path: path.to_path_buf(), reason };
    // The plan and the cells' summaries: a few KiB each.
    let text = plant::capped::read_to_string(path, 16 << 20).map_err(|e| read(e.to_string()))?;
    serde_json::from_str(&text).map_err(|e| read(e.to_string()))
}

/// Whether `out` has this sweep's plan (`Ok(true)`), none yet (`Ok(false)`),
/// or another sweep's (an error naming it).
pub fn check_plan(sweep: &Sweep, out: &Path) -> Result<bool, SweepError> {
    let path = out.join(PLAN_FILE);
    if !path.exists() {
        return Ok(false);
    }
    let there: Plan = read_json(&path)?;
    if there != sweep.plan() {
        return Err(SweepError::Mismatch {
            path,
            reason: "holds another sweep (other grid, seeds or learner settings); use another --out".into(),
        });
    }
    Ok(true)
}

/// Writes the plan into `out` (or checks that the one there is the same
/// sweep), so every shard and the merge agree on the cells.
fn write_plan(sweep: &Sweep, out: &Path) -> Result<(), SweepError> {
    std::fs::create_dir_all(out.join(CELLS_DIR)).map_err(|e| OutputError::io(out, e))?;
    if !check_plan(sweep, out)? {
        let path = out.join(PLAN_FILE);
        write_atomic(&path, json(&path, &sweep.plan())?.as_bytes())?;
    }
    Ok(())
}

/// Runs `shard`'s cells of `sweep` into `out` on `threads` threads (each
/// cell on one), skipping the cells already committed there.
pub fn run(
    sweep: &Sweep,
    out: &Path,
    shard: Shard,
    threads: usize,
    report: &(dyn Fn(Event<'_>) + Sync),
) -> Result<Outcome, SweepError> {
    write_plan(sweep, out)?;
    let cells: Vec<Cell<'_>> = sweep.cells().filter(|c| shard.takes(c.index)).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.clamp(1, cells.len().max(1)))
        .build()
        .map_err(SweepError::Threads)?;
    let done: Vec<(String, Result<Done, SweepError>)> = pool.install(|| {
        cells
            .par_iter()
            .with_max_len(1)
            .map(|cell| {
                let name = sweep.cell_name(cell);
                let what = run_cell(sweep, cell, &out.join(CELLS_DIR).join(&name), report);
                if let Ok(what) = &what {
                    report(Event::Cell { name: &name, what: what.word() });
                }
                (name, what)
            })
            .collect()
    });
    let mut outcome = Outcome::default();
    // In cell order, so the message lists the failures the same way on every run.
    let mut failures = Vec::new();
    for (name, what) in done {
        match what {
            Ok(Done::Trained) => outcome.trained.push(name),
            Ok(Done::Skipped) => outcome.skipped.push(name),
            Ok(Done::Busy) => outcome.busy.push(name),
            Err(e) => failures.push(format!("{name}: {e}")),
        }
    }
    if !failures.is_empty() {
        return Err(SweepError::Failed { failures });
    }
    for list in [&mut outcome.trained, &mut outcome.skipped, &mut outcome.busy] {
        list.sort();
    }
    Ok(outcome)
}

enum Done {
    Trained,
    Skipped,
    Busy,
}

impl Done {
    fn word(&self) -> &'static str {
        match self {
            Done::Trained => "trained",
            Done::Skipped => "skipped",
            Done::Busy => "busy",
        }
    }
}

/// Trains one cell into `dir` unless its committed result is there.
fn run_cell(
    sweep: &Sweep,
    cell: &Cell<'_>,
    dir: &Path,
    report: &(dyn Fn(Event<'_>) + Sync),
) -> Result<Done, SweepError> {
    // Opening recovers what a killed run left: a committed cell is rolled forward, a half-written one discarded.
    let mut results = match Results::open(dir) {
        Ok(r) => r,
        Err(OutputError::Locked { .. }) => return Ok(Done::Busy),
        Err(e) => return Err(e.into()),
    };
    let record = sweep.record(cell);
    let record_path = dir.join(CELL_FILE);
    if record_path.exists() {
        let there: CellRecord = read_json(&record_path)?;
        if there != record {
            return Err(SweepError::Mismatch {
                path: record_path,
                reason: "this cell was trained with other scenes or learner settings; use another --out"
                    .into(),
            });
        }
        // Nothing staged: the commit only clears the stage that opening made.
        results.commit()?;
        return Ok(Done::Skipped);
    }
    let family = &cell.point.family;
    let evaluation = sweep.config.evaluation(family, sweep.protocol).map_err(SweepError::Evaluation)?;
    let run = train(family, &evaluation, &sweep.config, cell.seed, |_| report(Event::Episode))
        .map_err(SweepError::Train)?;
    crate::learn::files::write_run(&mut results, Path::new(""), &run, family.base().rings, None, None)?;
    // The record goes last: a cell with its record has every file of its run.
    results.write(Path::new(CELL_FILE), json(&record_path, &record)?.as_bytes())?;
    results.commit()?;
    Ok(Done::Trained)
}
