//! Processor-in-the-loop: the plant on the host, the controller in QEMU (a
//! Cortex-M firmware from `hil/firmware`) or in any process that speaks the
//! frames of [`controller::frame`] on stdin/stdout; one frame each way per
//! control step. The same episodes run beside it in software-in-the-loop
//! (`controller::Controller` on the host, same table, same seed), and every
//! actuator word and bolus position must be bit-identical.

//!
//! Modules: [`link`] (the byte transport to the controller), [`client`]
//! (the frames, the only host code that speaks them), [`on_target`] (the
//! client as the loop's bus controller), [`qemu`] (launching the firmware),
//! [`elf`] (its symbols and sizes), [`cost`] (instructions, flash, RAM),
//! [`twin`] (the SIL controller), [`inject`] (one deliberate fault),
//! [`faults`] (the byte-fault sweep over the real link) and [`chain`] (the
//! local controller distributed over a chain of targets).

pub mod chain;
pub mod client;
pub mod cost;
pub mod elf;
pub mod error;
pub mod faults;
pub mod inject;
pub mod link;
pub mod on_target;
pub mod qemu;
mod setup;
pub mod twin;

pub use client::{table_fingerprint, Client, WireError};
pub use cost::{Cost, CostError};
pub use error::PilError;
pub use faults::{sweep, Direction, SweepOptions, SweepReport};
pub use inject::{Fault, FaultParseError};
pub use link::{Link, LinkError};
pub use qemu::{check_qemu, QemuError};

use crate::learn::driver::run_planned;
use crate::learn::Config;
use controller::Topology;
use on_target::OnTarget;
use plant::Oesophagus;
use serde::Serialize;
use setup::{connect, holds, Holds, Started};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use twin::Twin;

/// The workspace root (for default paths).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_default()
}

/// The Cortex-M targets and their QEMU boards.
pub const TARGETS: [(&str, &[&str]); 3] = [
    ("thumbv7m-none-eabi", &["-cpu", "cortex-m3", "-machine", "lm3s6965evb"]),
    ("thumbv6m-none-eabi", &["-machine", "microbit"]),
    ("thumbv7em-none-eabihf", &["-machine", "mps2-an386"]),
];

/// The target names, for the command line.
pub const TARGET_NAMES: [&str; 3] = [TARGETS[0].0, TARGETS[1].0, TARGETS[2].0];

/// Greedy (inference build) or learning on target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// The exported table, greedy steps (firmware `fw-greedy`).
    Greedy,
    /// Q-learning from a zero table (firmware `fw-learn`), then one greedy episode.
    Learn,
}

impl Mode {
    /// The firmware binary of this mode for a controller of `topology`.
    pub fn firmware_name(self, topology: Topology) -> &'static str {
        match (self, topology) {
            (Mode::Greedy, Topology::Central) => "fw-greedy",
            (Mode::Learn, Topology::Central) => "fw-learn",
            (Mode::Greedy, Topology::Local) => "fw-greedy-local",
            (Mode::Learn, Topology::Local) => "fw-learn-local",
        }
    }
}

/// The default firmware ELF for a mode, topology and target (where scripts/firmware-build.sh puts it).
pub fn default_firmware(mode: Mode, topology: Topology, target: &str) -> PathBuf {
    workspace_root().join("target/embedded").join(target).join("release").join(mode.firmware_name(topology))
}

/// The default greedy table: the project's reference table the firmware is built with.
pub fn default_table() -> PathBuf {
    workspace_root().join("hil/firmware/table/q_table.json")
}

/// Where scripts/firmware-setup.sh builds the instruction-count plugin.
pub fn default_plugin() -> PathBuf {
    match std::env::var_os("PERISTALSIS_QEMU_PLUGIN") {
        Some(p) => PathBuf::from(p),
        None => workspace_root().join("target/embedded/qemu-plugins/insncount.so"),
    }
}

/// What runs the controller.
#[derive(Clone, Debug)]
pub enum Via {
    /// QEMU with a firmware ELF.
    Qemu {
        /// `qemu-system-arm` (or a path to it).
        qemu: String,
        /// The firmware ELF.
        firmware: PathBuf,
        /// The target triple (picks the board).
        target: String,
        /// The instruction-count plugin; `None`: no instruction counts.
        plugin: Option<PathBuf>,
        /// Keep QEMU's defmt output (raw frames) in this file.
        defmt_log: Option<PathBuf>,
    },
    /// A process speaking frames on stdin/stdout (e.g. `peristalsis controller --stdio`).
    Process(Vec<String>),
}

/// One PIL run.
#[derive(Clone, Debug)]
pub struct Options {
    /// Greedy or learning.
    pub mode: Mode,
    /// Episodes (learning: training episodes, plus one greedy episode after).
    pub episodes: u32,
    /// Greedy: the table (a `q_table.json`); learning: not used.
    pub table: PathBuf,
    /// Learning: the configuration (its `episodes` is replaced by `episodes`).
    pub config: Config,
    /// Learning: the RNG seed.
    pub seed: u64,
    /// The controller side.
    pub via: Via,
    /// How long to wait for one reply.
    pub timeout: Duration,
    /// A fault to inject.
    pub fault: Option<Fault>,
    /// Learning: the table (and counts) to start from instead of zeros, loaded into the
    /// target entry by entry (`Load` frames) and into the twin.
    pub warm: Option<crate::table::WarmStart>,
}

/// One episode in the loop.
#[derive(Clone, Debug, Serialize)]
pub struct EpisodeReport {
    /// 0-based; in learn mode the last one is the greedy evaluation.
    pub episode: u32,
    /// `learn` or `greedy`.
    pub kind: &'static str,
    /// Bolus displacement over the episode, controller on target.
    pub final_dz: f64,
    /// The same in SIL.
    pub sil_final_dz: f64,
    /// Steps whose window was an exploring draw.
    pub explored_steps: u32,
}

/// The first place PIL and SIL differ.
#[derive(Clone, Debug, Serialize)]
pub struct Difference {
    /// Episode.
    pub episode: u32,
    /// Step in the episode.
    pub step: u32,
    /// What differs.
    pub what: String,
}

/// `peristalsis pil --json`.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Greedy or learn.
    pub mode: Mode,
    /// What ran the controller.
    pub controller: String,
    /// Target triple (QEMU) or null (process).
    pub target: Option<String>,
    /// The table (greedy).
    pub table: Option<String>,
    /// Learner configuration name (learn).
    pub config: Option<String>,
    /// Seed (learn).
    pub seed: Option<u64>,
    /// Learn: where epsilon and alpha were computed (`host`: sent per episode; `on_target*`: by
    /// the controller from one `Schedule` frame).
    pub schedule: Option<String>,
    /// Final dz of every episode, in order.
    pub final_dz: Vec<f64>,
    /// Per episode.
    pub episodes: Vec<EpisodeReport>,
    /// Actuator words, windows, rows and bolus trajectory bit-identical to SIL.
    pub identical_to_sil: bool,
    /// The first difference, if any.
    pub first_difference: Option<Difference>,
    /// Control steps in the loop.
    pub steps: u64,
    /// Host-side wall time of one request/reply round trip (mean, µs).
    pub round_trip_us_per_step: f64,
    /// Wall time of the whole run (s).
    pub wall_seconds: f64,
    /// Cost on target.
    pub cost: Cost,
}

/// One PIL run against `start` (the scene's episode start): every episode
/// runs on target, then in SIL (the [`Twin`]), both through the one closed
/// loop, and every step and bolus position is compared bit for bit.
pub fn run(start: &Oesophagus, options: &Options) -> Result<Report, PilError> {
    let clock = Instant::now();
    let rings = start.scene().rings;
    let total_episodes = match options.mode {
        Mode::Greedy => options.episodes,
        Mode::Learn => options.episodes + 1,
    };
    if let Some(fault) = options.fault {
        let steps = u64::from(total_episodes) * u64::from(start.scene().steps);
        if u64::from(fault.step()) >= steps {
            return Err(PilError::FaultBeyondRun { step: fault.step(), steps });
        }
    }
    let held = holds(options, rings)?;
    if held.topology == Topology::Central {
        // A central table reads one firing neuron; a local one any number.
        crate::learn::one_firing(start.scene()).map_err(PilError::SeveralFiring)?;
    }
    let Started { mut wire, qemu: qemu_run, elf, name: controller_name, target } = connect(options, &held)?;
    let Holds { rows, mut twin, table_name, .. } = held;

    if let (Mode::Learn, Some(warm)) = (options.mode, &options.warm) {
        wire.load(&warm.tables, warm.visits.as_deref(), rows)?;
    }
    // A self-scheduled run (`schedule = on_target*`): the controller gets the schedule once and
    // computes every learning episode's epsilon and alpha itself; the twin computes them with the
    // same code on the host (`Config::episode`).
    let schedule = match options.mode {
        Mode::Learn => options
            .config
            .schedule()
            .map_err(|cause| PilError::Config { name: options.config.name.clone(), cause })?,
        Mode::Greedy => None,
    };
    if let Some(schedule) = schedule {
        wire.schedule(schedule)?;
    }
    let mut on_target = OnTarget {
        wire,
        learning: false,
        scheduled: schedule.is_some(),
        fault: options.fault,
        steps: 0,
        kinds: Vec::new(),
        round_trip: Duration::ZERO,
    };
    let learning = |episode| options.mode == Mode::Learn && episode < options.episodes;
    let (episodes, first_difference) =
        against_sil(start, &options.config, total_episodes, learning, &mut on_target, &mut twin)?;
    let OnTarget { mut wire, steps, kinds, round_trip, .. } = on_target;
    let (stack_bytes, answered) = wire.finish_run()?;
    if answered != steps {
        return Err(PilError::StepCount { answered, sent: steps });
    }
    wire.close()?;
    let insn_log = qemu_run.as_ref().and_then(|q| q.insn_log.as_deref());
    let cost = Cost::measure(elf.as_ref(), stack_bytes, insn_log, &kinds)?;
    drop(qemu_run);

    let identical_to_sil = first_difference.is_none();
    Ok(Report {
        mode: options.mode,
        controller: controller_name,
        target,
        table: table_name,
        config: (options.mode == Mode::Learn).then(|| options.config.name.clone()),
        schedule: (options.mode == Mode::Learn).then(|| options.config.schedule.to_string()),
        seed: (options.mode == Mode::Learn).then_some(options.seed),
        final_dz: episodes.iter().map(|e| e.final_dz).collect(),
        episodes,
        identical_to_sil,
        first_difference,
        steps: u64::from(steps),
        round_trip_us_per_step: round_trip.as_secs_f64() * 1e6 / f64::from(steps.max(1)),
        wall_seconds: clock.elapsed().as_secs_f64(),
        cost,
    })
}

/// Episodes `0..total` on the controller side (every step and bolus position recorded), each then
/// in SIL (`twin`) through the one closed loop, compared step by step: the episodes and the first
/// difference. `learning(episode)`: a learning episode.
fn against_sil<C>(
    start: &Oesophagus,
    config: &Config,
    total: u32,
    learning: impl Fn(u32) -> bool,
    on_target: &mut C,
    twin: &mut Twin,
) -> Result<(Vec<EpisodeReport>, Option<Difference>), PilError>
where
    C: crate::learn::driver::Learner,
    PilError: From<C::Error>,
{
    let mut episodes = Vec::new();
    let mut first_difference: Option<Difference> = None;
    for episode in 0..total {
        let learning = learning(episode);
        // On target first, recording every step and bolus position ...
        let mut trace = Vec::with_capacity(start.scene().steps as usize);
        let mut explored_steps = 0;
        let pil = run_planned(config, episode, learning, &mut start.clone(), on_target, |moment| {
            if let Some(step) = moment.step {
                trace.push((*step, moment.plant.bolus_position().z.to_bits()));
                explored_steps += u32::from(step.explored);
            }
        })?;
        // ... then the twin, compared with the record step by step.
        let mut step_index = 0u32;
        let sil = run_planned(config, episode, learning, &mut start.clone(), twin, |moment| {
            let Some(sil_step) = moment.step else { return };
            if let Some((pil_step, z_bits)) = trace.get(step_index as usize) {
                let mut differ = |what: String| {
                    first_difference.get_or_insert(Difference { episode, step: step_index, what });
                };
                if pil_step != sil_step {
                    differ(format!("target {pil_step:?}, SIL {sil_step:?}"));
                }
                if *z_bits != moment.plant.bolus_position().z.to_bits() {
                    differ("bolus position".into());
                }
            }
            step_index += 1;
        })?;
        episodes.push(EpisodeReport {
            episode,
            kind: if learning { "learn" } else { "greedy" },
            final_dz: pil.final_dz,
            sil_final_dz: sil.final_dz,
            explored_steps,
        });
    }
    Ok((episodes, first_difference))
}
