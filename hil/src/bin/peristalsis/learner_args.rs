//! Which learner configuration, by name, with overrides. The override flags are written from
//! the settings' one declaration (`hil::learn::config::SETTINGS`): one `--key` per setting,
//! read by the same reader as a TOML table, so a flag takes what the file takes.

use anyhow::{Context, Result};
use clap::{Arg, ArgMatches, Args, Command, FromArgMatches};
use hil::learn::config::SETTINGS;
use hil::learn::{config_names, Config, ConfigError, Overrides};

/// Which learner configuration, with optional overrides.
#[derive(Args, Clone)]
pub struct LearnerArgs {
    /// Named learner configuration (the first is the default).
    #[arg(long, default_value = config_names()[0], value_parser = clap::builder::PossibleValuesParser::new(config_names()))]
    pub config: String,
    /// Learner settings from a file instead of --config: TOML (`name` and the settings below, by
    /// their keys with underscores; the ones left out come from the configuration `name`) or a
    /// `train` summary.json (its `settings`). Flags apply on top.
    #[arg(long, value_name = "FILE", conflicts_with = "config")]
    pub config_file: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub overrides: OverrideFlags,
    /// Exploration seed (a seed fully determines a run).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

impl LearnerArgs {
    /// The configuration: the named one with the overrides applied.
    pub fn config(&self) -> Result<Config> {
        let c = match &self.config_file {
            Some(path) => Config::from_file(path)?,
            None => Config::named(&self.config).context("unknown --config")?,
        };
        Ok(self.overrides.0.apply(c))
    }
}

/// One flag per declared learner setting (`--alpha-end` for `alpha_end`), as [`Overrides`].
#[derive(Clone, Debug, Default)]
pub struct OverrideFlags(pub Overrides);

impl FromArgMatches for OverrideFlags {
    fn from_arg_matches(matches: &ArgMatches) -> Result<Self, clap::Error> {
        let given: Vec<String> = SETTINGS
            .iter()
            .filter_map(|s| matches.get_one::<String>(s.key).map(|v| format!("{}={v}", s.key)))
            .collect();
        Overrides::from_assignments(&given).map(OverrideFlags).map_err(|e| {
            let message = match e {
                ConfigError::Setting { key, cause, takes } => {
                    let takes = takes.map_or(String::new(), |t| format!(" ({t})"));
                    format!("--{}: {cause}{takes}", key.replace('_', "-"))
                }
                other => other.to_string(),
            };
            clap::Error::raw(clap::error::ErrorKind::ValueValidation, message)
        })
    }

    fn update_from_arg_matches(&mut self, matches: &ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(matches)?;
        Ok(())
    }
}

impl Args for OverrideFlags {
    fn augment_args(command: Command) -> Command {
        SETTINGS.iter().fold(command, |command, s| {
            command.arg(
                Arg::new(s.key)
                    .long(s.key.replace('_', "-"))
                    .value_name(s.key.to_uppercase())
                    .help(format!("Override: {}", s.expected())),
            )
        })
    }

    fn augment_args_for_update(command: Command) -> Command {
        Self::augment_args(command)
    }
}

/// The evaluation sets' sizes, shared by `train` and `optimum` (seeds: `hil::learn::eval`).
#[derive(Args, Clone, Copy)]
pub struct ProtocolArgs {
    /// Test episodes (seed 0xa54ff53a; drawn from a seed nothing else uses; reported, never used
    /// to choose).
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=10000))]
    pub test_episodes: u32,
    /// Validation episodes (seed 0x7e575e7): train's learning curve and snapshot choice
    /// (--evaluations), optimum's search objective. Default: 16 for train, 64 for optimum.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=10000))]
    pub validation_episodes: Option<u32>,
}

impl ProtocolArgs {
    /// The protocol, `validation` episodes unless --validation-episodes says otherwise.
    pub fn protocol(&self, validation: u32) -> hil::learn::Protocol {
        hil::learn::Protocol {
            test: self.test_episodes as usize,
            validation: self.validation_episodes.unwrap_or(validation) as usize,
        }
    }
}
