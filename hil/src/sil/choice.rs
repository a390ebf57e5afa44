//! The controller a `--policy` names for one episode: a fixed policy, a trained table acting
//! greedily, or a replay of recorded windows. Every spelling is checked against the scene
//! before anything runs.

use super::policy::{FixedController, FixedPolicy, PolicyError, ReplayController, ReplayError, WindowReplay};
use super::BusController;
use crate::learn::{FixedTable, Greedy, Local, NodeGreedy, Tables};
use crate::table::{LoadError, ReadError, TableFile};
use controller::{DefaultFixed, SensorWord, StateSpace, Step};
use plant::{BlowUp, Scene};
use std::path::PathBuf;

/// What an episode runs: a fixed policy, a trained table, or a replay.
pub enum Choice {
    /// A fixed rule on a tube of this many rings.
    Fixed(FixedPolicy, u32),
    /// `table:FILE`: the table acting greedily over its space, and the rings it was trained on.
    Table(String, StateSpace, Box<FixedTable>, u32),
    /// A local node table (its text, the tables, the rings it was trained on).
    Nodes(String, Box<Local>, u32),
    /// `windows:FILE`: one recorded window per step, on a tube of this many rings.
    Replay(String, WindowReplay, u32),
}

/// A `--policy` that cannot run on the scene.
#[derive(Debug, thiserror::Error)]
pub enum ChoiceError {
    /// A fixed policy's spelling.
    #[error(transparent)]
    Policy(#[from] PolicyError),
    /// A table on a scene that fires several neurons at once.
    #[error("--policy {policy}")]
    SeveralFiring {
        /// The `--policy` given.
        policy: String,
        /// Why.
        #[source]
        cause: crate::learn::SeveralFiring,
    },
    /// Absolute rings past the scene's tube.
    #[error("--policy {policy}: ring {ring} does not exist; the scene has rings 0..{last}")]
    NoRing {
        /// The policy, as given.
        policy: String,
        /// The first ring past the tube.
        ring: u32,
        /// The scene's last ring.
        last: u32,
    },
    /// A replay that cannot be read.
    #[error("--policy windows")]
    Replay(#[source] ReplayError),
    /// A replay of another length than the episode.
    #[error("--policy windows:{file}: {windows} windows, but the episode has steps = {steps} (one window per control step)")]
    ReplayLength {
        /// The replay.
        file: String,
        /// Its windows.
        windows: usize,
        /// The episode's steps.
        steps: u32,
    },
    /// A table file that cannot be read.
    #[error("--policy table")]
    Table(#[source] ReadError),
    /// A table that does not fit the scene.
    #[error("--policy table:{}: does not fit the scene", path.display())]
    TableFit {
        /// The table file.
        path: PathBuf,
        /// Why.
        #[source]
        cause: LoadError,
    },
}

impl Choice {
    /// Reads `--policy`: `table:FILE`, `windows:FILE`, or a fixed policy ([`super::policy::POLICY_SYNTAX`]).
    pub fn parse(text: &str, scene: &Scene) -> Result<Choice, ChoiceError> {
        if let Some(file) = text.strip_prefix("windows:") {
            let replay = WindowReplay::read(std::path::Path::new(file)).map_err(ChoiceError::Replay)?;
            if replay.len() != scene.steps as usize {
                return Err(ChoiceError::ReplayLength {
                    file: file.into(),
                    windows: replay.len(),
                    steps: scene.steps,
                });
            }
            return Ok(Choice::Replay(text.to_string(), replay, scene.rings));
        }
        if let Some(file) = text.strip_prefix("table:") {
            let path = std::path::Path::new(file);
            let table = TableFile::read(path).map_err(ChoiceError::Table)?;
            let fit = |cause| ChoiceError::TableFit { path: path.into(), cause };
            return match table.load_tables(scene.rings).map_err(fit)? {
                Tables::Local(local) => Ok(Choice::Nodes(text.to_string(), Box::new(local), table.rings)),
                Tables::Central(c) => {
                    crate::learn::one_firing(scene)
                        .map_err(|cause| ChoiceError::SeveralFiring { policy: text.into(), cause })?;
                    Ok(Choice::Table(text.to_string(), c.space, c.fixed, table.rings))
                }
            };
        }
        Ok(Choice::Fixed(fixed_policy(text, scene)?, scene.rings))
    }

    /// A controller of this choice from its first step.
    pub fn controller(&self) -> Chosen {
        match self {
            Choice::Fixed(p, rings) => Chosen::Fixed(p.on(*rings)),
            Choice::Replay(_, replay, rings) => Chosen::Replay(replay.on(*rings)),
            Choice::Nodes(_, local, _) => {
                match NodeGreedy::new(local.space, &local.fixed, local.space.rings()) {
                    Ok(g) => Chosen::Nodes(g),
                    // `load_local` gave a node space on this tube, so this is not reached.
                    Err(_) => Chosen::Fixed(
                        FixedPolicy::Rings(controller::ActuatorWord::RELAXED).on(local.space.rings()),
                    ),
                }
            }
            Choice::Table(_, space, table, _) => match Greedy::new(*space, table) {
                Some(g) => Chosen::Table(g),
                // `load` refuses a space larger than the table, so this is not reached.
                None => {
                    Chosen::Fixed(FixedPolicy::Rings(controller::ActuatorWord::RELAXED).on(space.rings()))
                }
            },
        }
    }
}

impl std::fmt::Display for Choice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Choice::Fixed(p, _) => write!(f, "{p}"),
            Choice::Table(text, space, _, trained) if *trained != space.rings() => {
                write!(f, "{text} (trained on {trained} rings, run on {})", space.rings())
            }
            Choice::Table(text, _, _, _) | Choice::Replay(text, _, _) => f.write_str(text),
            Choice::Nodes(text, local, trained) if *trained != local.space.rings() => {
                write!(f, "{text} (local, trained on {trained} rings, run on {})", local.space.rings())
            }
            Choice::Nodes(text, _, _) => write!(f, "{text} (local)"),
        }
    }
}

/// A fixed policy whose absolute rings all exist in `scene`.
pub fn fixed_policy(text: &str, scene: &Scene) -> Result<FixedPolicy, ChoiceError> {
    let policy: FixedPolicy = text.parse()?;
    if let FixedPolicy::Rings(word) = policy {
        if let Some(ring) = word.rings().find(|&k| k >= scene.rings) {
            return Err(ChoiceError::NoRing { policy: policy.to_string(), ring, last: scene.rings - 1 });
        }
    }
    Ok(policy)
}

/// The controller of a [`Choice`], on the bus.
pub enum Chosen {
    /// A fixed policy.
    Fixed(FixedController),
    /// A table acting greedily.
    Table(Greedy<DefaultFixed>),
    /// A node table, every ring acting greedily.
    Nodes(NodeGreedy),
    /// A replay.
    Replay(ReplayController),
}

impl BusController for Chosen {
    type Error = BlowUp;

    fn step(&mut self, sensor: &SensorWord, reward: f64) -> Result<Step, BlowUp> {
        match self {
            Chosen::Fixed(c) => c.step(sensor, reward),
            Chosen::Table(c) => c.step(sensor, reward),
            Chosen::Nodes(c) => c.step(sensor, reward),
            Chosen::Replay(c) => c.step(sensor, reward),
        }
    }

    // Inline: a dispatch, not worth a call (and its register saves) every control step.
    #[inline]
    fn step_into(&mut self, sensor: &SensorWord, reward: f64, step: &mut Step) -> Result<(), BlowUp> {
        match self {
            Chosen::Fixed(c) => c.step_into(sensor, reward, step),
            Chosen::Table(c) => c.step_into(sensor, reward, step),
            Chosen::Nodes(c) => c.step_into(sensor, reward, step),
            Chosen::Replay(c) => c.step_into(sensor, reward, step),
        }
    }

    fn end(&mut self, sensor: SensorWord, reward: f64) -> Result<(), BlowUp> {
        match self {
            Chosen::Fixed(c) => c.end(sensor, reward),
            Chosen::Table(c) => c.end(sensor, reward),
            Chosen::Nodes(c) => c.end(sensor, reward),
            Chosen::Replay(c) => c.end(sensor, reward),
        }
    }
}
