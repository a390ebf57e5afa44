//! Why a PIL run stops: one variant per cause, so callers branch on the
//! kind, never on message text.

use super::client::WireError;
use super::cost::CostError;
use super::elf::ElfError;
use super::qemu::QemuError;
use crate::learn::ConfigError;
use crate::table::{LoadError, ReadError};
use controller::MAX_STATES;
use plant::BlowUp;
use std::path::PathBuf;

/// Why a PIL run could not run to its end.
#[derive(Debug, thiserror::Error)]
pub enum PilError {
    /// `--fault KIND@STEP` names a step the run does not have.
    #[error("--fault: step {step} is beyond the run's {steps} control steps (0-based), so nothing would be injected")]
    FaultBeyondRun {
        /// The step asked for.
        step: u32,
        /// Control steps in the run.
        steps: u64,
    },
    /// The scene fires several neurons at once; a central table reads one.
    #[error("pil")]
    SeveralFiring(#[source] crate::learn::SeveralFiring),
    /// The greedy table cannot be read.
    #[error("--table")]
    TableRead(#[source] ReadError),
    /// The greedy table is not for this scene.
    #[error("--table {}: does not fit the scene: {why}", path.display())]
    TableFit {
        /// The table file.
        path: PathBuf,
        /// Why.
        why: LoadError,
    },
    /// The learner configuration does not fit the scene.
    #[error("--config {name}: {cause}")]
    Config {
        /// The configuration's name.
        name: String,
        /// Why.
        cause: ConfigError,
    },
    /// The state space has more rows than a table holds.
    #[error("the state space ({rows} rows) does not fit a table ({MAX_STATES} rows)")]
    SpaceTooLarge {
        /// Rows of the state space.
        rows: usize,
    },
    /// The firmware ELF is not there.
    #[error("firmware {} not found: build it with `bash scripts/firmware-build.sh{build_args}` (after `bash scripts/firmware-setup.sh`)", firmware.display())]
    FirmwareMissing {
        /// The ELF.
        firmware: PathBuf,
        /// Arguments of the build script for this target.
        build_args: String,
    },
    /// The instruction-count plugin is not there.
    #[error("instruction-count plugin {} not found: build it with `bash scripts/firmware-setup.sh` (or pass --no-cost)", .0.display())]
    PluginMissing(PathBuf),
    /// The firmware lacks a marker symbol of the instruction counts.
    #[error("firmware has no {0} symbol")]
    NoSymbol(&'static str),
    /// QEMU could not run.
    #[error(transparent)]
    Qemu(#[from] QemuError),
    /// The firmware ELF cannot be read.
    #[error(transparent)]
    Elf(#[from] ElfError),
    /// The link to the controller failed.
    #[error(transparent)]
    Wire(#[from] WireError),
    /// A greedy build where a learning one is needed.
    #[error("the {what} is a {build} build; --mode learn needs fw-learn")]
    WrongBuild {
        /// The controller side.
        what: String,
        /// Its build.
        build: String,
    },
    /// The controller holds another table than the one SIL runs.
    #[error("the {what} holds a different table than {} (policy fingerprint {got:#06x}, the table's {want:#06x}): {fix}", table.display())]
    Fingerprint {
        /// The controller side.
        what: String,
        /// How to give it the table (rebuild the firmware, or start the process with it).
        fix: String,
        /// The table SIL runs.
        table: PathBuf,
        /// The controller's fingerprint.
        got: u16,
        /// The table's.
        want: u16,
    },
    /// The controller's table has fewer rows than the state space.
    #[error("the {what} holds {capacity} rows, the state space has {rows}")]
    Capacity {
        /// The controller side.
        what: String,
        /// Its rows.
        capacity: usize,
        /// The state space's.
        rows: usize,
    },
    /// The controller refused `Setup`: the scene's state space (or its tube's length) is not its own.
    #[error("{cause}: the scene's state space {space} is not one this controller was built for (space, rows, tube length)")]
    SceneDoesNotFit {
        /// The refusal.
        cause: WireError,
        /// The scene's state space, debug-printed.
        space: String,
    },
    /// The fault sweep's fault-free reference run is unusable.
    #[error("fault sweep: {0}")]
    Sweep(String),
    /// The controller counted other steps than the host sent.
    #[error("the controller answered {answered} steps, the host sent {sent}")]
    StepCount {
        /// Steps the controller answered.
        answered: u32,
        /// Steps the host sent.
        sent: u32,
    },
    /// The instruction counts cannot be read.
    #[error(transparent)]
    Cost(#[from] CostError),
    /// The SIL plant blew up.
    #[error(transparent)]
    BlowUp(#[from] BlowUp),
    /// A chain of targets (`--chain`) that cannot run.
    #[error(transparent)]
    Chain(#[from] super::chain::ChainError),
}
