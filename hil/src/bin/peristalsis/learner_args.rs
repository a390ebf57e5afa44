//! Which learner configuration, by name, with overrides.

use anyhow::{Context, Result};
use clap::Args;

/// Which learner configuration, with optional overrides.
#[derive(Args, Clone)]
pub struct LearnerArgs {
    /// Named learner configuration (the first is the default).
    #[arg(long, default_value = hil::learner::CONFIG_NAMES[0], value_parser = clap::builder::PossibleValuesParser::new(hil::learner::CONFIG_NAMES))]
    pub config: String,
    /// Learner settings from a file instead of --config: TOML (name, state, alpha, alpha_end,
    /// gamma, episodes, epsilon_start, decay, hold, update, evaluations, schedule, tau; the ones left out come
    /// from the configuration `name`) or a `train` summary.json (its `settings`). Flags apply on top.
    #[arg(long, value_name = "FILE", conflicts_with = "config")]
    pub config_file: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub overrides: OverrideFlags,
    /// Exploration seed (a seed fully determines a run).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// The overrides of a configuration's settings, the same flags for `train` and `sweep`.
#[derive(Args, Clone, Default)]
pub struct OverrideFlags {
    /// Override: training episodes.
    #[arg(long)]
    pub episodes: Option<u32>,
    /// Override: learning rate (at the first episode; also the last unless --alpha-end).
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Override: learning rate at the last episode.
    #[arg(long)]
    pub alpha_end: Option<f64>,
    /// Override: discount.
    #[arg(long)]
    pub gamma: Option<f64>,
    /// Override: share of the episodes over which epsilon falls to 0.
    #[arg(long)]
    pub decay: Option<f64>,
    /// Override: epsilon at episode 0.
    #[arg(long)]
    pub epsilon_start: Option<f64>,
    /// Override: state encoding, paper | dwell:E1,E2.. | shared[:E1,E2..] | side[:E1,E2..] (dwell edges in steps; side: rows by the side word, behind / ahead).
    #[arg(long)]
    pub state: Option<String>,
    /// Override: exploration hold, 0 = per step, 1 = hold a random window while the same ring
    /// fires, N > 1 = hold it for N decisions.
    #[arg(long)]
    pub hold: Option<u16>,
    /// Override: greedy evaluations during training, the best one kept (0 = keep the final table).
    #[arg(long)]
    pub evaluations: Option<u32>,
    /// Override: where epsilon and alpha are computed: host (f64, the default's) | on_target (the
    /// controller's f32 schedule, as a self-scheduled device runs it) | on_target_exp (epsilon
    /// epsilon_start * exp(-episode / tau)).
    #[arg(long)]
    pub schedule: Option<String>,
    /// Override: the decay constant of --schedule on_target_exp, in episodes.
    #[arg(long)]
    pub tau: Option<f64>,
}

impl OverrideFlags {
    /// As the library takes them (the state encoding parsed).
    pub fn overrides(&self) -> Result<hil::learner::Overrides> {
        Ok(hil::learner::Overrides {
            episodes: self.episodes,
            alpha: self.alpha,
            alpha_end: self.alpha_end,
            gamma: self.gamma,
            decay: self.decay,
            epsilon_start: self.epsilon_start,
            state: self.state.as_deref().map(hil::learner::StateKind::parse).transpose()?,
            hold: self.hold,
            evaluations: self.evaluations,
            schedule: self.schedule.as_deref().map(hil::learner::ScheduleKind::parse).transpose()?,
            tau: self.tau,
        })
    }
}

impl LearnerArgs {
    /// The configuration: the named one with the overrides applied.
    pub fn config(&self) -> Result<hil::learner::Config> {
        let c = match &self.config_file {
            Some(path) => hil::learner::Config::from_file(path)?,
            None => hil::learner::Config::named(&self.config).context("unknown --config")?,
        };
        Ok(self.overrides.overrides()?.apply(c))
    }
}
