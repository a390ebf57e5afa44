//! Learner configurations. Every setting is declared once, below (name, type, range, help);
//! `Config`, `Overrides`, the help table, the flags (in the binary), reading from TOML, JSON and
//! `key=value`, and the range checks derive from that list. The named configurations are data
//! (`named.toml`), read through the same path.

mod declare;
mod error;
mod file;
mod kinds;
mod named;
mod schedule;
mod sensing;
#[cfg(test)]
mod tests;

pub use declare::{Declared, Range, ValueError};
pub use error::{ConfigError, ConfigFileError};
pub use kinds::{ControllerKind, RolloutRows, ScheduleKind, StateKind, Update, STATE_SPELLINGS};
pub use named::config_names;
pub use schedule::EpisodePlan;
pub use sensing::{one_firing, SeveralFiring};

use controller::{Bootstrap, Exploration, NodeSpace, Rate, StateSpace};

/// The largest exploration hold: the bus's, stated once in the controller.
pub const MAX_HOLD: u16 = Exploration::MAX_HOLD;

declare::settings! {
    state: StateKind, Range::Spelled(STATE_SPELLINGS), optional = false,
        "state encoding (dwell edges in steps; side: rows by the side word, behind / ahead)";
    alpha: f64, Range::OpenUnit, optional = false,
        "learning rate at the first episode (a flag or override sets the last one too, unless alpha_end is given)";
    alpha_end: f64, Range::Unit, optional = false, "learning rate at the last episode";
    gamma: f64, Range::Unit, optional = false, "discount";
    episodes: u32, Range::Whole(1, u32::MAX as u64), optional = false, "training episodes";
    epsilon_start: f64, Range::Unit, optional = false, "exploration at episode 0";
    decay: f64, Range::Unit, optional = false, "share of the episodes over which epsilon falls to 0";
    #[serde(default)]
    hold: u16, Range::Whole(0, MAX_HOLD as u64), optional = true,
        "exploration hold of the one-step update: 0 = per step, 1 = hold a random window while the same ring fires, N > 1 = hold it for N decisions";
    #[serde(default)]
    update: Update, Range::Spelled("one_step | segment | segment_sarsa | segment_sarsa_visits"), optional = true,
        "the update rule (segment rules hold each decision for its segment)";
    #[serde(default)]
    evaluations: u32, Range::Whole(0, u32::MAX as u64), optional = true,
        "greedy evaluations on the validation set during training, the best one kept (0 = keep the final table)";
    #[serde(default, skip_serializing_if = "ScheduleKind::is_host")]
    schedule: ScheduleKind, Range::Spelled("host | on_target | on_target_exp"), optional = true,
        "where epsilon and alpha are computed (host: in f64; on_target: the controller's f32 schedule, as a self-scheduled device runs it; on_target_exp: epsilon epsilon_start * exp(-episode / tau))";
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tau: Option<f64>, Range::Positive, optional = true, "epsilon decay constant of on_target_exp, in episodes";
    #[serde(default, skip_serializing_if = "ControllerKind::is_central")]
    controller: ControllerKind, Range::Spelled("central | local"), optional = true,
        "central: one table answers the firing neuron with a window; local: a node in every ring on one shared table, each deciding its own muscle (shared states only, hold 0)";
    #[serde(default, skip_serializing_if = "is_none")]
    rollouts: u32, Range::Whole(0, MAX_ROLLOUTS as u64), optional = true,
        "starts of the rollout pass after the last episode: coordinate ascent on the greedy action of the rows of rollout_rows, each policy scored by greedy episodes from these starts (fresh draws of the training scenes, never the validation or test set), the best written into both tables (0 = none)";
    #[serde(default, skip_serializing_if = "RolloutRows::is_stall")]
    rollout_rows: RolloutRows, Range::Spelled("stall | visited"), optional = true,
        "the rows the rollout pass searches: stall (visited rows past the first dwell bucket) or visited (every visited row but none)";
    #[serde(default, skip_serializing_if = "is_zero")]
    prior_visits: u16, Range::Whole(0, u16::MAX as u64), optional = true,
        "updates counted at episode 0 for every table entry, as behind a warm start's (--init-table) values: under update = segment_sarsa_visits an entry's first update takes max(alpha, 100/(100 + prior_visits)) of the gap, not all of it (0 = none; --init-visits replaces them with a run's own counts)";
}

/// Whether a count is 0 (a setting left at its default is not written).
fn is_zero(n: &u16) -> bool {
    *n == 0
}

/// Whether no rollout pass is asked for (left out of files, as before the setting existed).
fn is_none(n: &u32) -> bool {
    *n == 0
}

/// The most starts a rollout pass takes: each pass scores up to 31 policies a row on every one.
pub const MAX_ROLLOUTS: u32 = 4096;

/// The README's table of learner settings (between `<!-- settings -->` and `<!-- /settings -->`),
/// as markdown rows: a test keeps the README equal to it.
pub fn settings_table() -> String {
    let mut table = String::from("| setting | flag | takes | what it is |\n|---|---|---|---|\n");
    table += "| `name` | `--config NAME` | a named configuration, or any name when every setting is given | the configuration the others change |\n";
    for s in SETTINGS {
        let file_default = if s.optional { " (may be left out)" } else { "" };
        // A spelling's `|` would end the cell.
        let takes = s.range.to_string().replace('|', "\\|");
        table += &format!(
            "| `{}` | `--{}` | {takes}{file_default} | {} |\n",
            s.key,
            s.key.replace('_', "-"),
            s.help
        );
    }
    table
}

/// The keys an [`Overrides`] table takes: every setting of a settings file but `name`.
pub fn override_keys() -> impl Iterator<Item = &'static str> {
    SETTINGS.iter().map(|s| s.key)
}

impl Overrides {
    /// `config` with these applied. A different number of episodes keeps the name; any other
    /// override makes it `NAME+custom`. `alpha` alone sets the last episode's rate too. Ranges
    /// are checked later, by [`Config::validate`].
    pub fn apply(&self, mut c: Config) -> Config {
        let custom = Overrides { episodes: None, ..self.clone() } != Overrides::default();
        if let Some(a) = self.alpha {
            c.alpha_end = a;
        }
        self.set(&mut c);
        if custom {
            c.name = format!("{}+custom", c.name);
        }
        c
    }

    /// Reads overrides from a TOML table (the keys of [`SETTINGS`]), one key at a time, so a
    /// bad value is reported by its key with what the key takes.
    pub fn from_table(table: &toml::Table) -> Result<Overrides, ConfigError> {
        let mut read = Overrides::default();
        for (key, value) in table {
            match read.read(key, value) {
                None => {
                    let keys = override_keys().collect::<Vec<_>>().join(", ");
                    return Err(ConfigError::UnknownSetting { key: key.clone(), keys });
                }
                Some(Err(cause)) => {
                    // A spelling's own message already lists the spellings.
                    let takes = SETTINGS
                        .iter()
                        .find(|s| s.key == key)
                        .map(|s| s.range)
                        .filter(|range| !(value.is_str() && matches!(range, Range::Spelled(_))));
                    return Err(ConfigError::Setting { key: key.clone(), cause, takes });
                }
                Some(Ok(())) => {}
            }
        }
        Ok(read)
    }

    /// Reads `key=value` assignments (flags, `screen`'s arguments, as a scene's `--set`): each
    /// value one TOML value, or a bare word (`state=side:32`) where it is none.
    pub fn from_assignments<S: AsRef<str>>(assignments: &[S]) -> Result<Overrides, ConfigError> {
        let mut table = toml::Table::new();
        for assignment in assignments {
            let text = assignment.as_ref();
            let (key, value) = text
                .split_once('=')
                .map(|(k, v)| (k.trim(), v.trim()))
                .filter(|(_, v)| !v.contains(['\n', '\r']))
                .ok_or_else(|| ConfigError::Assignment(text.into()))?;
            let value = format!("value = {value}")
                .parse::<toml::Table>()
                .ok()
                .and_then(|mut t| t.remove("value"))
                .unwrap_or_else(|| toml::Value::String(value.into()));
            table.insert(key.into(), value);
        }
        Overrides::from_table(&table)
    }
}

impl Config {
    /// The default configuration (the first of [`config_names`]).
    pub fn default_config() -> Config {
        named::default_config()
    }

    /// The named configuration (docs/learning.md has the seed study of each).
    pub fn named(name: &str) -> Option<Config> {
        named::named(name)
    }

    /// Checks every setting against its declared range and the rules between settings;
    /// `rings` is the scene's. Gives the state space.
    pub fn validate(&self, rings: u32) -> Result<StateSpace, ConfigError> {
        let space = self
            .state
            .space(rings)
            .ok_or_else(|| ConfigError::StateSpace { state: self.state.clone(), rings })?;
        if let Some((key, value, range)) = self.out_of_range() {
            return Err(ConfigError::Range { key, value, range });
        }
        self.schedule()?;
        Ok(space)
    }

    /// The node space of a local controller on a tube of `rings` rings ([`Config::validate`]
    /// first): the shared state's rows seen from a node, with hold 0.
    pub fn nodes(&self, rings: u32) -> Result<NodeSpace, ConfigError> {
        let space = self.validate(rings)?;
        let nodes = NodeSpace::new(space)
            .ok_or_else(|| ConfigError::LocalState { state: self.state.clone(), rings })?;
        if self.update == Update::OneStep && self.hold != 0 {
            return Err(ConfigError::LocalHold { hold: self.hold });
        }
        Ok(nodes)
    }

    /// The exploration and update rule, as the controller takes it.
    pub fn exploration(&self) -> Exploration {
        match self.update {
            Update::OneStep => Exploration::from_hold(self.hold),
            Update::Segment => Exploration::Segments(Bootstrap::Max, Rate::Schedule),
            Update::SegmentSarsa => Exploration::Segments(Bootstrap::Sarsa, Rate::Schedule),
            Update::SegmentSarsaVisits => Exploration::Segments(Bootstrap::Sarsa, Rate::Visits),
        }
    }
}
