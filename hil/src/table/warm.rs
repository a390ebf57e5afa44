//! A warm start: the table a learning run starts from (`--init-table`), and
//! the update counts its run ended with (`visits.json`, `--init-visits`), read
//! and checked against the run's configuration. `train` starts its learners
//! from them; `pil` loads them into the target entry by entry (`Load` frames)
//! and into its SIL twin.

use super::{LoadError, ReadError, TableFile, MAX_TABLE_BYTES};
use crate::learn::{Config, ConfigError, ControllerKind, EntryVisits, Run, StateKind, Tables};
use controller::{ACTIONS, MAX_STATES};
use plant::capped::CappedReadError;
use std::path::{Path, PathBuf};

/// The tables to start from, and (central tables) the counts to go on from.
#[derive(Clone, Debug, PartialEq)]
pub struct WarmStart {
    pub tables: Tables,
    pub visits: Option<Box<EntryVisits>>,
}

/// Why a warm start cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum WarmError {
    #[error("--init-table")]
    Read(#[source] ReadError),
    #[error("--init-table: the config")]
    Config(#[from] ConfigError),
    #[error("--init-table {}: state {table} differs from the config's state {config} (give --state {table} or a table of that state)", path.display())]
    State { path: PathBuf, table: StateKind, config: StateKind },
    #[error("--init-table {}: a {table} table, but the config's controller is {config} (give --controller {table} or a {config} table)", path.display())]
    Controller { path: PathBuf, table: ControllerKind, config: ControllerKind },
    #[error("--init-table {}: {source}", path.display())]
    Load { path: PathBuf, source: LoadError },
    #[error("--init-table {}: its state space does not match the config's", path.display())]
    Space { path: PathBuf },
    #[error("--init-visits: the central learner's counts only")]
    LocalVisits,
    #[error("--init-visits {}: {source}", path.display())]
    VisitsRead { path: PathBuf, source: CappedReadError },
    #[error("--init-visits {}: {source}", path.display())]
    VisitsJson { path: PathBuf, source: serde_json::Error },
    #[error("--init-visits {}: its rows are not the --init-table's", path.display())]
    VisitsRows { path: PathBuf },
    #[error("--init-visits {}: a row of {got} windows, not {ACTIONS}", path.display())]
    VisitsRow { path: PathBuf, got: usize },
    #[error("--write-visits: a central table only")]
    NoCounts,
}

impl WarmStart {
    /// The table of `table` (and the counts of `visits`) for `config` on a
    /// tube of `rings` rings.
    pub fn read(
        table: &Path,
        visits: Option<&Path>,
        config: &Config,
        rings: u32,
    ) -> Result<WarmStart, WarmError> {
        let space = config.validate(rings)?;
        let path = table.to_path_buf();
        let file = TableFile::read(table).map_err(WarmError::Read)?;
        if file.state != config.state {
            return Err(WarmError::State { path, table: file.state, config: config.state.clone() });
        }
        if file.controller != config.controller {
            return Err(WarmError::Controller { path, table: file.controller, config: config.controller });
        }
        let tables =
            file.load_tables(rings).map_err(|source| WarmError::Load { path: path.clone(), source })?;
        if tables.central().is_some_and(|c| c.space != space) {
            return Err(WarmError::Space { path });
        }
        let visits = match visits {
            Some(_) if tables.central().is_none() => return Err(WarmError::LocalVisits),
            Some(counts) => Some(VisitsFile::read(counts, &tables.state_names())?),
            None => None,
        };
        Ok(WarmStart { tables, visits })
    }
}

/// `visits.json`: a central run's update count of every (row, window) entry.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct VisitsFile {
    /// The rows, in table order (the q_table.json's `states`).
    states: Vec<String>,
    /// Per row, the update count of each window (the q_table.json's `actions` order).
    visits: Vec<Vec<u16>>,
}

impl VisitsFile {
    /// The counts `run` ended with (`train --write-visits`).
    pub fn of(run: &Run) -> Result<VisitsFile, WarmError> {
        let counts = run.entry_visits.as_ref().ok_or(WarmError::NoCounts)?;
        let states = run.tables.state_names();
        let visits = counts.iter().take(states.len()).map(|row| row.to_vec()).collect();
        Ok(VisitsFile { states, visits })
    }

    /// The counts of `path` for a table of rows `states`.
    fn read(path: &Path, states: &[String]) -> Result<Box<EntryVisits>, WarmError> {
        let at = || path.to_path_buf();
        let text = plant::capped::read_to_string(path, MAX_TABLE_BYTES)
            .map_err(|source| WarmError::VisitsRead { path: at(), source })?;
        let file: VisitsFile =
            serde_json::from_str(&text).map_err(|source| WarmError::VisitsJson { path: at(), source })?;
        if file.states != states || file.visits.len() != states.len() {
            return Err(WarmError::VisitsRows { path: at() });
        }
        let mut counts = Box::new([[0u16; ACTIONS]; MAX_STATES]);
        for (slot, row) in counts.iter_mut().zip(&file.visits) {
            *slot =
                row.as_slice().try_into().map_err(|_| WarmError::VisitsRow { path: at(), got: row.len() })?;
        }
        Ok(counts)
    }
}
