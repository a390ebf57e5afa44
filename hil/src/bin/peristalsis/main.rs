//! `peristalsis`: run, train and check the self-learning oesophagus.
//!
//! The command line lives here, in the binary; the `hil` library it calls
//! knows nothing of clap.

/// The commands' output to stdout: `println!` and `print!` as the standard
/// ones, except that a failed write (`> /dev/full`: ENOSPC) ends the run with
/// one line and exit 2 instead of a panic. Defined before the modules, so
/// they shadow the standard macros in all of them. Result files are written
/// atomically apart from stdout, so ending here leaves none half-written; a
/// closed pipe ends the run by SIGPIPE first (`quiet_on_closed_pipe`).
macro_rules! println {
    () => {
        $crate::write_stdout(format_args!(""), true)
    };
    ($($arg:tt)*) => {
        $crate::write_stdout(format_args!($($arg)*), true)
    };
}

/// See [`println!`].
macro_rules! print {
    ($($arg:tt)*) => {
        $crate::write_stdout(format_args!($($arg)*), false)
    };
}

mod learner_args;
mod optimum;
mod pil;
mod report;
mod scene;
mod simulate;
mod sweep;
mod train;

use anyhow::Result;
use clap::{Parser, Subcommand};
use scene::SceneArgs;
use simulate::{LammpsArgs, SimulateArgs};
use train::{TrainArgs, VerifyArgs};

#[derive(Parser)]
#[command(
    name = "peristalsis",
    version,
    about = "A self-learning in-silico oesophagus (discrete multiphysics + Q-learning)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the scene (the built-in paper scene unless --scene/--set change it) as TOML.
    Scene(SceneArgs),
    /// Run one episode under a fixed policy and print a summary.
    Simulate(SimulateArgs),
    /// Export the scene and a fixed policy to LAMMPS (data file, input deck, coupling driver);
    /// with --run, run LAMMPS and the plant on it and compare the bolus trajectories.
    Lammps(LammpsArgs),
    /// Train the Q-learning controller in the loop (fixed-point learner, f64 reference in
    /// lockstep) and write the learning curve, the table (JSON and Rust) and a summary;
    /// with --seeds N, run a seed study on all cores. A central table's summary holds the state
    /// space's ceiling near it (a climb on the validation set, scored on the test set; a study:
    /// once, from the seed best on validation) when the space has at most 8 searched rows;
    /// past that it is skipped and the summary names the `peristalsis optimum` command.
    Train(TrainArgs),
    /// Show that the fixed-point controller reproduces the f64 learner's policy: the exported
    /// table against the f64 table, and the two learners in lockstep over training.
    Verify(VerifyArgs),
    /// Run the controller as a process speaking the bus frames on stdin/stdout (docs/firmware.md),
    /// for any plant to drive, e.g. a LAMMPS Python script.
    Controller(pil::ControllerArgs),
    /// Processor-in-the-loop: the plant here, the controller as Cortex-M firmware in QEMU; checks it
    /// against SIL bit for bit and measures its cost (instructions per step, flash, RAM).
    Pil(pil::PilArgs),
    /// Write the numerics report (Markdown, SVG plots, CSV): error against run time for the
    /// integrators and the number formats, the step check, stiff and extreme scenes.
    Report(report::ReportArgs),
    /// Train every cell of a grid of scenes x seeds (resumable; --shard I/N for a Slurm array
    /// task); `sweep merge DIR` gathers the cells into one CSV and a plot.
    Sweep(sweep::SweepArgs),
    /// The ceiling of a state space: the best greedy policy it can express (a window a row),
    /// searched on the validation set, scored on the test set, beside a table's (--table).
    Optimum(optimum::OptimumArgs),
}

fn main() {
    quiet_on_closed_pipe();
    if let Err(e) = run(Cli::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
    // What is still buffered (a last line without its newline) is written now, not dropped at exit.
    if let Err(e) = std::io::Write::flush(&mut std::io::stdout()) {
        stdout_failed(&e);
    }
}

/// Writes the output of [`println!`] / [`print!`]; a failed write ends the run.
fn write_stdout(args: std::fmt::Arguments, newline: bool) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let written = out.write_fmt(args).and_then(|()| if newline { out.write_all(b"\n") } else { Ok(()) });
    if let Err(e) = written {
        stdout_failed(&e);
    }
}

/// One line on stderr and exit 2, as any other error of a command.
fn stdout_failed(e: &std::io::Error) -> ! {
    eprintln!("error: writing to standard output: {e}");
    std::process::exit(2);
}

/// `peristalsis simulate | head`: when the reader closes the pipe, end as
/// any Unix filter does (killed by SIGPIPE, nothing printed) instead of a
/// panic in `println!`. Rust ignores SIGPIPE by default; this restores it.
fn quiet_on_closed_pipe() {
    #[cfg(unix)]
    // SAFETY: called first in main, before any thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Scene(args) => {
            print!("{}", args.load()?.to_toml());
            Ok(())
        }
        Command::Simulate(args) => simulate::simulate(args),
        Command::Lammps(args) => simulate::lammps(args),
        Command::Train(args) => train::train(args),
        Command::Verify(args) => train::verify(args),
        Command::Controller(args) => pil::controller(args),
        Command::Pil(args) => pil::pil(args),
        Command::Report(args) => report::cli(&args),
        Command::Sweep(args) => sweep::sweep(args),
        Command::Optimum(args) => optimum::optimum(args),
    }
}
