//! What the controller costs on target: section sizes and stack from the
//! ELF and the firmware, instructions per step from QEMU's plugin log.

use super::elf::Elf;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What it costs on target.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Cost {
    /// Instructions per greedy step (QEMU plugin, window minus the empty window).
    pub greedy_instructions_mean: Option<f64>,
    /// Largest greedy step.
    pub greedy_instructions_max: Option<u64>,
    /// Instructions per learning step.
    pub learn_instructions_mean: Option<f64>,
    /// Largest learning step.
    pub learn_instructions_max: Option<u64>,
    /// Instructions of a self-scheduled episode's schedule (epsilon and alpha computed on
    /// target at its `Begin`), per episode.
    pub schedule_instructions_mean: Option<f64>,
    /// Largest of them.
    pub schedule_instructions_max: Option<u64>,
    /// The empty window (marker overhead) subtracted from each step.
    pub empty_window_instructions: Option<u64>,
    /// Instructions QEMU executed in all (boot, frames, semihosting, steps).
    pub total_instructions: Option<u64>,
    /// Flash: text + data of the ELF that ran.
    pub flash_bytes: Option<u64>,
    /// RAM: data + bss + the stack high-water mark.
    pub ram_bytes: Option<u64>,
    /// text (vector table, code, read-only data).
    pub text_bytes: Option<u64>,
    /// data (initialised RAM, copied from flash).
    pub data_bytes: Option<u64>,
    /// bss (zeroed RAM).
    pub bss_bytes: Option<u64>,
    /// Deepest stack use (stack painting).
    pub stack_bytes: Option<u64>,
}

/// What one instruction-count window measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measured {
    /// A greedy step.
    Greedy,
    /// A learning step.
    Learn,
    /// A self-scheduled episode's schedule (`Begin`).
    Schedule,
}

/// Why the instruction counts could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CostError {
    /// The plugin's log cannot be read.
    #[error("instruction counts {}: {cause}", log.display())]
    Read {
        /// The log.
        log: PathBuf,
        /// Why.
        cause: std::io::Error,
    },
    /// The log does not have one window per step (+1 empty window).
    #[error("instruction counts: {windows} windows for {steps} steps (+1 empty window) in {}", log.display())]
    Windows {
        /// Windows in the log.
        windows: usize,
        /// Steps sent.
        steps: usize,
        /// The log.
        log: PathBuf,
    },
}

impl Cost {
    /// The cost of a run: sizes from `elf` and the firmware's `stack_bytes`
    /// (QEMU runs only), instructions per step from `insn_log` (one window
    /// per step or schedule, the first an empty window), split by `kinds`.
    pub fn measure(
        elf: Option<&Elf>,
        stack_bytes: u32,
        insn_log: Option<&Path>,
        kinds: &[Measured],
    ) -> Result<Cost, CostError> {
        let mut cost = Cost::default();
        if let Some(e) = elf {
            cost.text_bytes = Some(e.text);
            cost.data_bytes = Some(e.data);
            cost.bss_bytes = Some(e.bss);
            cost.stack_bytes = Some(u64::from(stack_bytes));
            cost.flash_bytes = Some(e.text + e.data);
            cost.ram_bytes = Some(e.data + e.bss + u64::from(stack_bytes));
        }
        let Some(log) = insn_log else { return Ok(cost) };
        // The plugin writes one short line per control step: 256 MiB is millions of steps.
        let text = plant::capped::read_to_string(log, 256 << 20)
            .map_err(|cause| CostError::Read { log: log.to_path_buf(), cause: cause.into() })?;
        let mut windows = Vec::new();
        for line in text.lines() {
            let mut words = line.split_whitespace();
            match (words.next(), words.next()) {
                (Some("insncount:"), Some("window")) => {
                    if let Some(c) = words.nth(1).and_then(|c| c.parse::<u64>().ok()) {
                        windows.push(c);
                    }
                }
                (Some("insncount:"), Some("total")) => {
                    cost.total_instructions = words.next().and_then(|t| t.parse().ok())
                }
                _ => {}
            }
        }
        if windows.len() != kinds.len() + 1 {
            return Err(CostError::Windows {
                windows: windows.len(),
                steps: kinds.len(),
                log: log.to_path_buf(),
            });
        }
        let Some(&empty) = windows.first() else { return Ok(cost) };
        cost.empty_window_instructions = Some(empty);
        let stats = |kind: Measured| {
            let v: Vec<u64> = windows
                .get(1..)
                .unwrap_or_default()
                .iter()
                .zip(kinds)
                .filter(|(_, &k)| k == kind)
                .map(|(&w, _)| w.saturating_sub(empty))
                .collect();
            if v.is_empty() {
                (None, None)
            } else {
                (Some(v.iter().sum::<u64>() as f64 / v.len() as f64), v.iter().max().copied())
            }
        };
        (cost.greedy_instructions_mean, cost.greedy_instructions_max) = stats(Measured::Greedy);
        (cost.learn_instructions_mean, cost.learn_instructions_max) = stats(Measured::Learn);
        (cost.schedule_instructions_mean, cost.schedule_instructions_max) = stats(Measured::Schedule);
        Ok(cost)
    }
}
