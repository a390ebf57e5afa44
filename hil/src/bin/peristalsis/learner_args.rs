//! Which learner configuration, by name, with overrides.

use anyhow::{Context, Result};
use clap::Args;

/// Which learner configuration, with optional overrides.
#[derive(Args, Clone)]
pub struct LearnerArgs {
    /// Named learner configuration (the first is the default).
    #[arg(long, default_value = hil::learn::CONFIG_NAMES[0], value_parser = clap::builder::PossibleValuesParser::new(hil::learn::CONFIG_NAMES))]
    pub config: String,
    /// Learner settings from a file instead of --config: TOML (name, state, alpha, alpha_end,
    /// gamma, episodes, epsilon_start, decay, hold, update, evaluations, schedule, tau; the ones left out come
    /// from the configuration `name`) or a `train` summary.json (its `settings`). Flags apply on top.
    #[arg(long, value_name = "FILE", conflicts_with = "config")]
    pub config_file: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub overrides: hil::learn::Overrides,
    /// Exploration seed (a seed fully determines a run).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

impl LearnerArgs {
    /// The configuration: the named one with the overrides applied.
    pub fn config(&self) -> Result<hil::learn::Config> {
        let c = match &self.config_file {
            Some(path) => hil::learn::Config::from_file(path)?,
            None => hil::learn::Config::named(&self.config).context("unknown --config")?,
        };
        Ok(self.overrides.apply(c))
    }
}
