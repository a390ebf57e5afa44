//! The command-line side of `peristalsis pil` and `peristalsis controller --stdio`.

use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, ValueEnum};
use hil::learn::{config_names, Config};
use hil::pil::{self, Fault, Mode, Options, Via, TARGET_NAMES};
use hil::table::{TableFile, WarmStart};
use plant::Oesophagus;
use std::path::PathBuf;
use std::time::Duration;

/// `--mode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    /// The inference build: the table's greedy windows compiled into the firmware.
    Greedy,
    /// Learning on target (fixed-point learner + RNG), then one greedy episode.
    Learn,
}

/// `peristalsis pil`.
#[derive(Args, Debug)]
pub struct PilArgs {
    /// Greedy steps on the exported table, or learning on target.
    #[arg(long, value_enum, default_value = "greedy")]
    pub mode: ModeArg,
    /// Episodes (learn: training episodes; one greedy episode follows).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub episodes: u32,
    /// Greedy: the table (q_table.json from `peristalsis train`); the firmware must have been
    /// built with it (scripts/firmware-build.sh --table FILE). Default: the reference table
    /// hil/firmware/table/q_table.json.
    #[arg(long, value_name = "FILE")]
    pub table: Option<PathBuf>,
    /// Learn: start from this q_table.json (its state, controller and rings the config's and
    /// the scene's) instead of zeros: loaded into the target entry by entry (`Load` frames), and
    /// into the SIL twin. Default: a zero table.
    #[arg(long, value_name = "FILE")]
    pub init_table: Option<PathBuf>,
    /// With --init-table: the update counts its run ended with (`visits.json` of `train
    /// --write-visits`; central tables), so the visits rate goes on from there.
    #[arg(long, value_name = "FILE", requires = "init_table")]
    pub init_visits: Option<PathBuf>,
    /// Learn: the learner configuration (its episodes are replaced by --episodes).
    #[arg(long, default_value = config_names()[0], value_parser = clap::builder::PossibleValuesParser::new(config_names()))]
    pub config: String,
    /// Learn: override the configuration's state encoding (as `train --state`), e.g. shared:2,8.
    #[arg(long, value_name = "STATE")]
    pub state: Option<String>,
    /// Learn: where each episode's epsilon and alpha are computed: host (f64, sent as bits in
    /// each Start) | on_target (a Schedule frame once, then the controller computes them itself,
    /// linear) | on_target_exp (the same, epsilon exponential with --tau).
    #[arg(long, default_value = "host")]
    pub schedule: String,
    /// Learn: the decay constant of --schedule on_target_exp, in episodes.
    #[arg(long)]
    pub tau: Option<f64>,
    /// Learn: the exploration seed (the SIL learner gets the same).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Cortex-M target (picks the QEMU board and the default firmware).
    #[arg(long, default_value = TARGET_NAMES[0], value_parser = clap::builder::PossibleValuesParser::new(TARGET_NAMES))]
    pub target: String,
    /// Firmware ELF (default: target/embedded/TARGET/release/fw-greedy or fw-learn, or for a local
    /// table or configuration fw-greedy-local or fw-learn-local).
    #[arg(long, value_name = "ELF")]
    pub firmware: Option<PathBuf>,
    /// The QEMU executable.
    #[arg(long, default_value = "qemu-system-arm")]
    pub qemu: String,
    /// The instruction-count plugin (default: target/embedded/qemu-plugins/insncount.so,
    /// built by scripts/firmware-setup.sh; or $PERISTALSIS_QEMU_PLUGIN).
    #[arg(long, value_name = "SO")]
    pub plugin: Option<PathBuf>,
    /// Run without the instruction-count plugin (no instruction counts).
    #[arg(long)]
    pub no_cost: bool,
    /// Instead of QEMU, run this command (split at spaces), which speaks the frames on
    /// stdin/stdout, e.g. "peristalsis controller --stdio --table FILE".
    #[arg(long, value_name = "COMMAND")]
    pub process: Option<String>,
    /// Decode the firmware's defmt log with defmt-print and show it on stderr.
    #[arg(long)]
    pub log: bool,
    /// Keep the firmware's raw defmt log (decode: defmt-print -e ELF < FILE).
    #[arg(long, value_name = "FILE")]
    pub defmt_log: Option<PathBuf>,
    /// Seconds to wait for one reply (default 20; with --fault-sweep 0.15, the sender then resends).
    #[arg(long)]
    pub timeout: Option<f64>,
    /// Instead of episodes, the byte-fault sweep: every single-byte drop, duplicate, flip and
    /// insert at every position of a short conversation, both directions, against the
    /// fault-free replies (docs/reliability.md). Exits non-zero on any violation.
    #[arg(long, conflicts_with = "fault")]
    pub fault_sweep: bool,
    /// --fault-sweep: control steps of a case (after Setup and Start).
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u16).range(2..=64))]
    pub sweep_steps: u16,
    /// --fault-sweep: damage only the requests (host to controller) or only the replies; both
    /// by default. The halves can run side by side: the sweep mostly waits on reply timeouts.
    #[arg(long, value_name = "WAY", value_parser = ["requests", "replies"])]
    pub sweep_only: Option<String>,
    /// Greedy, a local table: the controller distributed over a chain of N targets (N QEMU
    /// instances, or N of --process), each owning a segment of consecutive rings and getting
    /// only its neighbours' boundary neurons besides its own; compared with one SIL controller on
    /// the whole tube, bit for bit. No instruction counts.
    #[arg(long, value_name = "N", conflicts_with_all = ["fault_sweep", "fault"], value_parser = clap::value_parser!(u32).range(1..=64))]
    pub chain: Option<u32>,
    /// --chain's negative control: the boundary neurons each target gets from each neighbour
    /// (default: a node's reach, 2); fewer must make the chain differ from SIL.
    #[arg(long, value_name = "K", requires = "chain", hide = true)]
    pub chain_boundary: Option<u32>,
    /// Inject a fault into one step's request: corrupt@STEP | repeat@STEP | skip@STEP.
    #[arg(long, value_name = "KIND@STEP", hide = true)]
    pub fault: Option<Fault>,
    /// Scene file (TOML); keys it leaves out keep the built-in default.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// Override one scene key, e.g. --set steps=100 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// `peristalsis controller`.
#[derive(Args, Debug)]
pub struct ControllerArgs {
    /// Speak the frames (docs/firmware.md) on stdin/stdout.
    #[arg(long, required = true)]
    pub stdio: bool,
    /// The trained table to act on (q_table.json); without it, a zero table (learning from scratch).
    #[arg(long, value_name = "FILE")]
    pub table: Option<PathBuf>,
}

/// `peristalsis controller --stdio`.
pub fn controller(args: ControllerArgs) -> Result<()> {
    let table = match &args.table {
        Some(path) => {
            let file = TableFile::read(path).map_err(|e| anyhow::Error::new(e).context("--table"))?;
            Some(file.load_tables(file.rings).map_err(|e| anyhow!("--table {}: {e}", path.display()))?)
        }
        None => None,
    };
    let served = hil::serve::serve(table.as_ref(), std::io::stdin().lock(), std::io::stdout().lock())
        .context("controller --stdio")?;
    eprintln!("controller: {} steps answered, {} requests rejected", served.steps, served.errors);
    Ok(())
}

/// `peristalsis pil`.
pub fn pil(args: PilArgs) -> Result<()> {
    // Greedy runs on the table's own scene unless --scene says otherwise; --set applies on top.
    let trained = match (&args.mode, &args.table) {
        (ModeArg::Greedy, table) => TableFile::read(&table.clone().unwrap_or_else(pil::default_table)).ok(),
        (ModeArg::Learn, _) => None,
    };
    let provenance = trained.as_ref().and_then(|t| t.provenance.clone());
    let scene = match &provenance {
        Some(p) => crate::scene::for_table(args.scene.as_deref(), &args.set, Some(p))?,
        None => crate::scene::load(args.scene.as_deref(), &args.set)?,
    };
    let mode = match args.mode {
        ModeArg::Greedy => Mode::Greedy,
        ModeArg::Learn => Mode::Learn,
    };
    let mut config =
        Config::named(&args.config).ok_or_else(|| anyhow!("unknown --config {}", args.config))?;
    config.episodes = args.episodes;
    if let Some(state) = &args.state {
        config.state = hil::learn::StateKind::parse(state).context("--state")?;
    }
    config.schedule = hil::learn::ScheduleKind::parse(&args.schedule)?;
    config.tau = args.tau.or(config.tau);
    // The scene sends the sensor word the running state reads: --config's (learning) or the
    // table's (greedy; its own scene has it, a --scene file may not).
    let scene = match (mode, &trained) {
        (Mode::Learn, _) => config.sensed(scene),
        (Mode::Greedy, Some(table)) => table.config.sensed(scene),
        (Mode::Greedy, None) => scene,
    };
    let warm = match (&args.init_table, mode) {
        (None, _) => None,
        (Some(_), Mode::Greedy) => bail!("--init-table: a warm start of a learning run (--mode learn)"),
        (Some(table), Mode::Learn) => {
            Some(WarmStart::read(table, args.init_visits.as_deref(), &config, scene.rings)?)
        }
    };
    let start = Oesophagus::new(&scene)?;
    let topology = match (mode, &trained) {
        (Mode::Learn, _) => config.controller.topology(),
        (Mode::Greedy, Some(table)) => table.controller.topology(),
        (Mode::Greedy, None) => controller::Topology::Central,
    };
    let mut defmt_temp = None;
    let via = match &args.process {
        Some(cmd) => Via::Process(cmd.split_whitespace().map(String::from).collect()),
        None => {
            let defmt_log = match (&args.defmt_log, args.log) {
                (Some(p), _) => Some(p.clone()),
                (None, true) => {
                    let p =
                        std::env::temp_dir().join(format!("peristalsis-defmt-{}.bin", std::process::id()));
                    defmt_temp = Some(p.clone());
                    Some(p)
                }
                (None, false) => None,
            };
            Via::Qemu {
                qemu: args.qemu.clone(),
                firmware: args
                    .firmware
                    .clone()
                    .unwrap_or_else(|| pil::default_firmware(mode, topology, &args.target)),
                target: args.target.clone(),
                plugin: if args.no_cost || args.fault_sweep || args.chain.is_some() {
                    None
                } else {
                    Some(args.plugin.clone().unwrap_or_else(pil::default_plugin))
                },
                defmt_log,
            }
        }
    };
    let timeout = args.timeout.unwrap_or(if args.fault_sweep { 0.15 } else { 20.0 });
    if !(timeout.is_finite() && timeout > 0.0 && timeout <= 3600.0) {
        bail!("--timeout must be a number of seconds in (0, 3600], got {timeout}");
    }
    if args.fault_sweep {
        return fault_sweep(&args, mode, config, start.scene().rings, via, Duration::from_secs_f64(timeout));
    }
    let options = Options {
        mode,
        episodes: args.episodes,
        table: args.table.clone().unwrap_or_else(pil::default_table),
        config,
        seed: args.seed,
        via: via.clone(),
        timeout: Duration::from_secs_f64(timeout),
        fault: args.fault,
        warm,
    };
    if let Some(segments) = args.chain {
        let boundary = args.chain_boundary.unwrap_or(controller::REACH);
        return chain(&start, &options, segments, boundary, args.json);
    }
    let result = pil::run(&start, &options);
    if let (Via::Qemu { firmware, defmt_log: Some(log), .. }, true) = (&via, args.log) {
        decode_defmt(firmware, log);
    }
    if let Some(p) = defmt_temp {
        let _ = std::fs::remove_file(p);
    }
    let report = result?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("PIL {:?} via {}", report.mode, report.controller);
        for e in &report.episodes {
            println!(
                "  episode {:>3} {:<6} final_dz {:.9} (SIL {:.9}), {} explored steps",
                e.episode, e.kind, e.final_dz, e.sil_final_dz, e.explored_steps
            );
        }
        println!("  identical_to_sil {}", report.identical_to_sil);
        if let Some(d) = &report.first_difference {
            println!("  first difference: episode {} step {}: {}", d.episode, d.step, d.what);
        }
        println!(
            "  round trip {:.1} us/step over {} steps, {:.2} s",
            report.round_trip_us_per_step, report.steps, report.wall_seconds
        );
        println!("  cost {}", serde_json::to_string(&report.cost)?);
    }
    if !report.identical_to_sil {
        bail!("the controller on target differs from SIL (see first_difference)");
    }
    Ok(())
}

/// `peristalsis pil --chain N`: the report; an error if the chain differs from SIL.
fn chain(start: &Oesophagus, options: &Options, segments: u32, boundary: u32, json: bool) -> Result<()> {
    let report = pil::chain::run_chain(start, options, segments, boundary)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "PIL chain of {} targets, {} boundary neurons from each neighbour a step",
            report.segments.len(),
            report.boundary_neurons
        );
        for s in &report.segments {
            println!(
                "  rings {:>4}..{:<4} (a tube of {} with the boundary) via {}",
                s.first_ring,
                s.first_ring + s.rings,
                s.tube_rings,
                s.controller
            );
        }
        for e in &report.episodes {
            println!("  episode {:>3} final_dz {:.9} (SIL {:.9})", e.episode, e.final_dz, e.sil_final_dz);
        }
        println!(
            "  identical_to_sil {}, {} steps, {:.2} s",
            report.identical_to_sil, report.steps, report.wall_seconds
        );
        if let Some(d) = &report.first_difference {
            println!("  first difference: episode {} step {}: {}", d.episode, d.step, d.what);
        }
    }
    if !report.identical_to_sil {
        bail!("the chain of targets differs from SIL (see first_difference)");
    }
    Ok(())
}

/// `peristalsis pil --fault-sweep`: the table, or the JSON report; an error on any violation.
fn fault_sweep(
    args: &PilArgs,
    mode: Mode,
    config: Config,
    rings: u32,
    via: Via,
    timeout: Duration,
) -> Result<()> {
    let options = pil::SweepOptions {
        mode,
        via,
        table: args.table.clone().unwrap_or_else(pil::default_table),
        config,
        seed: args.seed,
        rings,
        steps: usize::from(args.sweep_steps),
        timeout,
        only: args.sweep_only.as_deref().map(|way| match way {
            "requests" => pil::Direction::ToController,
            _ => pil::Direction::ToHost,
        }),
    };
    let report = pil::sweep(&options)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "fault sweep {:?} via {}: {} cases of one single-byte fault, {} frames a case, timeout {} ms",
            report.mode, report.controller, report.cases, report.frames_per_case, report.timeout_ms
        );
        println!(
            "  {:<17} {:<10} {:>6} {:>8} {:>11} {:>10} {:>15}",
            "direction", "fault", "cases", "resends", "mismatches", ">1 resend", "lock-step lost"
        );
        for r in &report.rows {
            println!(
                "  {:<17} {:<10} {:>6} {:>8} {:>11} {:>10} {:>15}",
                r.direction, r.fault, r.cases, r.resends, r.mismatches, r.over_one_resend, r.lock_step_lost
            );
        }
        let c = &report.negative_control;
        println!(
            "  negative control: a step applied twice changes a later reply at {} of {} steps, left out at {}",
            c.doubled_detected, c.positions, c.skipped_detected
        );
        println!("  {} violations, {:.1} s", report.violation_count, report.wall_seconds);
        for v in &report.violations {
            println!("  violation: {v}");
        }
    }
    if !report.passed() {
        bail!("fault sweep: {} violations of the bus contract", report.violation_count);
    }
    Ok(())
}

/// Shows the firmware's defmt log on stderr (defmt-print), or says why not.
fn decode_defmt(firmware: &std::path::Path, log: &std::path::Path) {
    let input = match std::fs::File::open(log) {
        Ok(f) => f,
        Err(e) => return eprintln!("defmt log {}: {e}", log.display()),
    };
    match std::process::Command::new("defmt-print").arg("-e").arg(firmware).stdin(input).output() {
        Ok(out) => {
            eprint!("{}", String::from_utf8_lossy(&out.stdout));
            eprint!("{}", String::from_utf8_lossy(&out.stderr));
        }
        Err(e) => eprintln!(
            "defmt-print not available ({e}): install it with `cargo install defmt-print`; raw log: {}",
            log.display()
        ),
    }
}
