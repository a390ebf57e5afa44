//! Learner configurations: state encoding, Bellman parameters and the
//! per-episode schedules (alpha and epsilon), written once.

use controller::{
    Bootstrap, Decay, DefaultFixed, Epsilon, Exploration, Params, QValue, Rate, Schedule, ScheduleError,
    StateSpace,
};
use serde::{Deserialize, Serialize};

/// How sensor words become table rows.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StateKind {
    /// The paper's: the firing ring, plus "none".
    Paper,
    /// Firing ring x dwell bucket (how long the same ring has fired), plus "none".
    Dwell {
        /// Dwell bucket edges in steps (strictly increasing, each >= 2).
        edges: Vec<u16>,
    },
    /// Ring-invariant: one row per dwell bucket shared by all rings, plus "none".
    Shared {
        /// Dwell bucket edges in steps (empty: one row for any ring).
        edges: Vec<u16>,
    },
    /// Ring-invariant dwell buckets, each split by the side the sensor word
    /// reports (behind / ahead of the firing ring's centre), plus "none".
    /// Needs the scene's side sensor (`sensor = "side"`).
    SharedSide {
        /// Dwell bucket edges in steps (empty: one row per side).
        edges: Vec<u16>,
    },
}

impl StateKind {
    /// The controller's state space on a tube of `rings` rings.
    pub fn space(&self, rings: u32) -> Option<StateSpace> {
        match self {
            StateKind::Paper => StateSpace::paper(rings),
            StateKind::Dwell { edges } => StateSpace::dwell(rings, edges),
            StateKind::Shared { edges } => StateSpace::shared(rings, edges),
            StateKind::SharedSide { edges } => StateSpace::shared_side(rings, edges),
        }
    }

    /// The sensor the state space reads: the side sensor for [`StateKind::SharedSide`]
    /// (the ahead rows are never reached with the paper's one-bit word).
    pub fn sensor(&self) -> plant::Sensor {
        match self {
            StateKind::SharedSide { .. } => plant::Sensor::Side,
            _ => plant::Sensor::Firing,
        }
    }

    /// Short spelling: `paper`, `dwell:2,8`, `shared:2,8`, `shared:`, `side:2,8,32`.
    pub fn parse(text: &str) -> Result<StateKind, ConfigError> {
        let edges = |list: &str| -> Result<Vec<u16>, ConfigError> {
            list.split(',')
                .filter(|s| !s.trim().is_empty())
                .map(|s| {
                    s.trim()
                        .parse::<u16>()
                        .map_err(|_| ConfigError::DwellEdge { text: text.into(), item: s.into() })
                })
                .collect()
        };
        if text == "paper" {
            Ok(StateKind::Paper)
        } else if let Some(list) = text.strip_prefix("dwell:") {
            Ok(StateKind::Dwell { edges: edges(list)? })
        } else if let Some(list) = text.strip_prefix("shared") {
            Ok(StateKind::Shared { edges: edges(list.trim_start_matches(':'))? })
        } else if let Some(list) = text.strip_prefix("side") {
            Ok(StateKind::SharedSide { edges: edges(list.trim_start_matches(':'))? })
        } else {
            Err(ConfigError::StateSyntax(text.into()))
        }
    }
}

impl std::fmt::Display for StateKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let list = |e: &[u16]| e.iter().map(u16::to_string).collect::<Vec<_>>().join(",");
        match self {
            StateKind::Paper => write!(f, "paper"),
            StateKind::Dwell { edges } => write!(f, "dwell:{}", list(edges)),
            StateKind::Shared { edges } if edges.is_empty() => write!(f, "shared"),
            StateKind::Shared { edges } => write!(f, "shared:{}", list(edges)),
            StateKind::SharedSide { edges } if edges.is_empty() => write!(f, "side"),
            StateKind::SharedSide { edges } => write!(f, "side:{}", list(edges)),
        }
    }
}

/// Which update a decision gets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Update {
    /// The paper's: one decision and one Bellman update every step (exploration per `hold`).
    #[default]
    OneStep,
    /// Segment Q-learning: a decision held while the table row stays the same, its
    /// discounted reward summed over the segment, one update toward the next row's best value.
    Segment,
    /// Segment SARSA: the same, bootstrapping from the window chosen in the next row.
    SegmentSarsa,
    /// Segment SARSA with a learning rate per (row, window): max(alpha, 100/(100 + n)) after n
    /// updates of that entry, the episode's alpha only as the floor (`controller::Rate::Visits`).
    SegmentSarsaVisits,
}

impl Update {
    /// Short spelling: `one_step`, `segment`, `segment_sarsa`.
    pub fn parse(text: &str) -> Result<Update, ConfigError> {
        match text.replace('-', "_").as_str() {
            "one_step" => Ok(Update::OneStep),
            "segment" => Ok(Update::Segment),
            "segment_sarsa" => Ok(Update::SegmentSarsa),
            "segment_sarsa_visits" => Ok(Update::SegmentSarsaVisits),
            _ => Err(ConfigError::UpdateSyntax(text.into())),
        }
    }
}

impl std::fmt::Display for Update {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Update::OneStep => "one_step",
            Update::Segment => "segment",
            Update::SegmentSarsa => "segment_sarsa",
            Update::SegmentSarsaVisits => "segment_sarsa_visits",
        })
    }
}

/// Where each episode's epsilon and alpha are computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScheduleKind {
    /// By the host in f64 ([`Config::epsilon`], [`Config::alpha_at`]), sent as bits per episode:
    /// the schedule every result so far was trained with.
    #[default]
    Host,
    /// By the controller's [`Schedule`] in f32, as the target computes it (linear decay of
    /// `epsilon_start` over `decay` of the episodes, alpha linear): SIL and target bit-identical.
    OnTarget,
    /// The same, epsilon `epsilon_start * exp(-episode / tau)` (`micromath`'s `exp`).
    OnTargetExp,
}

impl ScheduleKind {
    /// Short spelling: `host`, `on_target`, `on_target_exp`.
    pub fn parse(text: &str) -> Result<ScheduleKind, ConfigError> {
        match text.replace('-', "_").as_str() {
            "host" => Ok(ScheduleKind::Host),
            "on_target" => Ok(ScheduleKind::OnTarget),
            "on_target_exp" => Ok(ScheduleKind::OnTargetExp),
            _ => Err(ConfigError::ScheduleSyntax(text.into())),
        }
    }

    fn is_host(&self) -> bool {
        *self == ScheduleKind::Host
    }
}

impl std::fmt::Display for ScheduleKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ScheduleKind::Host => "host",
            ScheduleKind::OnTarget => "on_target",
            ScheduleKind::OnTargetExp => "on_target_exp",
        })
    }
}

/// A named learner configuration: state, Bellman parameters and schedules.
///
/// Exploration: epsilon falls linearly from `epsilon_start` at episode 0 to
/// 0 at `decay * episodes`, and stays 0 (greedy, still learning) after.
/// Learning rate: linear from `alpha` at episode 0 to `alpha_end` at the
/// last episode (constant when they are equal).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Config {
    /// The configuration's name (`paper`, `shared`, ...; `custom` after overrides).
    pub name: String,
    /// State encoding.
    pub state: StateKind,
    /// Learning rate at the first episode.
    pub alpha: f64,
    /// Learning rate at the last episode.
    pub alpha_end: f64,
    /// Discount.
    pub gamma: f64,
    /// Training episodes.
    pub episodes: u32,
    /// Exploration at episode 0.
    pub epsilon_start: f64,
    /// Share of the episodes over which epsilon decays to 0.
    pub decay: f64,
    /// Temporally extended exploration of the one-step update: 0 = per step;
    /// 1 = hold a random window while the same ring fires; n > 1 = hold it
    /// for n decisions. The segment updates hold every decision for its segment.
    #[serde(default)]
    pub hold: u16,
    /// The update rule (configurations written before it existed are one-step).
    #[serde(default)]
    pub update: Update,
    /// Greedy evaluations on the validation set spread evenly over training.
    /// The table kept is the one whose greedy episodes moved the bolus
    /// furthest on average (the final table is always a candidate); 0 ships
    /// the final table. The test set is never used to choose.
    #[serde(default)]
    pub evaluations: u32,
    /// Where epsilon and alpha are scheduled (left out of files and summaries when `host`, so
    /// results written before it existed read, and are written, unchanged).
    #[serde(default, skip_serializing_if = "ScheduleKind::is_host")]
    pub schedule: ScheduleKind,
    /// Decay constant of `on_target_exp`, in episodes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tau: Option<f64>,
}

/// Overrides of a configuration's settings: `train`'s flags, a sweep's `[learner]` table.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// Training episodes.
    pub episodes: Option<u32>,
    /// Learning rate at the first episode (also the last unless `alpha_end`).
    pub alpha: Option<f64>,
    /// Learning rate at the last episode.
    pub alpha_end: Option<f64>,
    /// Discount.
    pub gamma: Option<f64>,
    /// Share of the episodes over which epsilon falls to 0.
    pub decay: Option<f64>,
    /// Epsilon at episode 0.
    pub epsilon_start: Option<f64>,
    /// State encoding.
    pub state: Option<StateKind>,
    /// Exploration hold.
    pub hold: Option<u16>,
    /// Greedy evaluations during training.
    pub evaluations: Option<u32>,
    /// Where epsilon and alpha are scheduled.
    pub schedule: Option<ScheduleKind>,
    /// Decay constant of `on_target_exp`, in episodes.
    pub tau: Option<f64>,
}

impl Overrides {
    /// `config` with these applied. A different number of episodes keeps the
    /// name; any other override makes it `NAME+custom`. Ranges are checked
    /// later, by [`Config::validate`].
    pub fn apply(&self, mut c: Config) -> Config {
        let custom = self.alpha.is_some()
            || self.alpha_end.is_some()
            || self.gamma.is_some()
            || self.decay.is_some()
            || self.epsilon_start.is_some()
            || self.state.is_some()
            || self.hold.is_some()
            || self.evaluations.is_some()
            || self.schedule.is_some()
            || self.tau.is_some();
        c.episodes = self.episodes.unwrap_or(c.episodes);
        if let Some(a) = self.alpha {
            (c.alpha, c.alpha_end) = (a, a);
        }
        c.alpha_end = self.alpha_end.unwrap_or(c.alpha_end);
        c.gamma = self.gamma.unwrap_or(c.gamma);
        c.decay = self.decay.unwrap_or(c.decay);
        c.epsilon_start = self.epsilon_start.unwrap_or(c.epsilon_start);
        c.hold = self.hold.unwrap_or(c.hold);
        c.evaluations = self.evaluations.unwrap_or(c.evaluations);
        c.schedule = self.schedule.unwrap_or(c.schedule);
        c.tau = self.tau.or(c.tau);
        if let Some(state) = &self.state {
            c.state = state.clone();
        }
        if custom {
            c.name = format!("{}+custom", c.name);
        }
        c
    }
}

/// The configurations by name; the first is the default.
pub const CONFIG_NAMES: &[&str] = &[
    "segment-sarsa-visits-side-08",
    "segment-sarsa-visits-side",
    "segment-sarsa-visits",
    "segment-sarsa",
    "segment",
    "invariant-dwell-hold",
    "invariant",
    "invariant-final",
    "paper",
    "paper-slow",
    "dwell",
    "invariant-step",
    "invariant-dwell",
];

impl Config {
    /// The named configuration (docs/learning.md has the seed study of each).
    pub fn named(name: &str) -> Option<Config> {
        let base = |state, alpha: f64, alpha_end: f64, gamma, episodes, decay, hold, evaluations| Config {
            update: Update::OneStep,
            name: name.to_string(),
            state,
            alpha,
            alpha_end,
            gamma,
            episodes,
            epsilon_start: 1.0,
            decay,
            hold,
            evaluations,
            schedule: ScheduleKind::Host,
            tau: None,
        };
        let shared = |edges: &[u16]| StateKind::Shared { edges: edges.to_vec() };
        let segment =
            |update| Config { update, ..base(shared(&[2, 8, 32]), 0.1, 0.001, 0.99, 10000, 0.6, 0, 0) };
        Some(match name {
            // Issue 9's first default (docs/learning.md): segment SARSA as below, with a learning
            // rate per (row, window) of max(0.005, 100/(100 + n)) after n updates, and epsilon
            // 1 -> 0 over 90% of 10000 episodes (screened on the validation seed against 60%, 80%,
            // 100% and 16000 episodes: docs/learning.md); the final table shipped.
            "segment-sarsa-visits" => Config {
                update: Update::SegmentSarsaVisits,
                ..base(shared(&[2, 8, 32]), 0.005, 0.005, 0.99, 10000, 0.9, 0, 0)
            },
            // The default: `segment-sarsa-visits-side` below with epsilon 1 -> 0 over 80% of the
            // episodes (screened on the validation seed against 90%, 15000 episodes and side:24: the
            // only one whose every seed propelled from every screening start; docs/learning.md).
            "segment-sarsa-visits-side-08" => Config {
                update: Update::SegmentSarsaVisits,
                ..base(StateKind::SharedSide { edges: vec![32] }, 0.005, 0.005, 0.99, 10000, 0.8, 0, 0)
            },
            // The default before it: the same learner on rows shared by all rings that see which
            // side of the firing ring's centre the bolus is on (the sensor word's side bit: the scenes get
            // `sensor = "side"`) and a stall (dwell 32+): behind / ahead x dwell 1-31 / 32+, plus
            // "none" (5 rows, as the default). The side replaces the dwell edges 2 and 8, which
            // only guessed it (screened on the validation seed: docs/learning.md).
            "segment-sarsa-visits-side" => Config {
                update: Update::SegmentSarsaVisits,
                ..base(StateKind::SharedSide { edges: vec![32] }, 0.005, 0.005, 0.99, 10000, 0.9, 0, 0)
            },
            // The first segment rule of issue 9's research: one row per dwell bucket
            // (1, 2-7, 8-31, 32+ steps of the same ring firing, shared by all rings; the 32+ row
            // sees a stall), segment SARSA, gamma 0.99, alpha 0.1 -> 0.001, epsilon 1 -> 0 over
            // 60% of 10000 episodes, the final table shipped.
            "segment-sarsa" => segment(Update::SegmentSarsa),
            // The same with segment Q-learning (bootstrap from the next row's best value).
            "segment" => segment(Update::Segment),
            // Ring-invariant state (one row for whichever ring fires, plus "none"),
            // alpha 0.1 -> 0.01, gamma 0.99, a random window held while its ring fires,
            // and the best of 100 greedy evaluations kept: learns the human window.
            "invariant" => base(shared(&[]), 0.1, 0.01, 0.99, 3000, 0.8, 1, 100),
            // The same without keeping the best evaluation: the final table.
            "invariant-final" => base(shared(&[]), 0.1, 0.01, 0.99, 3000, 0.8, 1, 0),
            // The paper's formulation: firing-ring state, alpha 0.8, gamma 0.9,
            // epsilon 1 -> 0 linearly (over 80% of the episodes; the paper gives no schedule).
            "paper" => base(StateKind::Paper, 0.8, 0.8, 0.9, 5000, 0.8, 0, 0),
            // Paper state with the best schedule of MODEL.md's trials, and alpha decaying.
            "paper-slow" => base(StateKind::Paper, 0.1, 0.01, 0.99, 20000, 0.9, 0, 0),
            // Ring x dwell (3 buckets), the trial of MODEL.md.
            "dwell" => base(StateKind::Dwell { edges: vec![2, 8] }, 0.8, 0.8, 0.9, 5000, 0.8, 0, 0),
            // Ring-invariant, textbook per-step exploration.
            "invariant-step" => base(shared(&[]), 0.1, 0.01, 0.99, 5000, 0.8, 0, 0),
            // The default before issue 9: how long the same ring has fired (1, 2-7, 8+ steps),
            // one row per bucket shared by all rings, alpha 0.1 -> 0.01, gamma 0.99, a random
            // window held while its ring fires, 10000 episodes, the best of 100 greedy
            // evaluations kept.
            "invariant-dwell-hold" => base(shared(&[2, 8]), 0.1, 0.01, 0.99, 10000, 0.8, 1, 100),
            // Ring-invariant x dwell (3 buckets shared by all rings).
            "invariant-dwell" => base(shared(&[2, 8]), 0.1, 0.01, 0.99, 5000, 0.8, 0, 0),
            _ => return None,
        })
    }

    /// `family` with the sensor this configuration's state reads ([`StateKind::sensor`]) in its
    /// base scene, so in every scene drawn from it (training, validation, test, provenance); the
    /// ranges kept. A family that already has it is returned as it is.
    pub fn sensing(&self, family: &plant::Family) -> Result<plant::Family, plant::SceneError> {
        let sensor = self.state.sensor();
        if sensor.is_firing() || family.base().sensor == sensor {
            return Ok(family.clone());
        }
        let base = plant::Scene { sensor, ..family.base().clone() };
        let ranges: Vec<(&str, f64, f64)> = family.ranges().iter().map(|r| (r.key, r.lo, r.hi)).collect();
        Ok(if family.is_fixed() { plant::Family::fixed(base) } else { plant::Family::new(base, &ranges)? })
    }

    /// The default configuration (the one that works best).
    pub fn default_config() -> Config {
        // CONFIG_NAMES[0] is always a known name.
        Config::named(CONFIG_NAMES[0]).unwrap_or_else(|| unreachable!())
    }

    /// Checks ranges; `rings` is the scene's.
    pub fn validate(&self, rings: u32) -> Result<StateSpace, ConfigError> {
        let space = self
            .state
            .space(rings)
            .ok_or_else(|| ConfigError::StateSpace { state: self.state.clone(), rings })?;
        let unit = |x: f64| x.is_finite() && (0.0..=1.0).contains(&x);
        if !unit(self.alpha) || !unit(self.alpha_end) || self.alpha <= 0.0 {
            return Err(ConfigError::Alpha { alpha: self.alpha, alpha_end: self.alpha_end });
        }
        for (field, value) in
            [("gamma", self.gamma), ("epsilon_start", self.epsilon_start), ("decay", self.decay)]
        {
            if !unit(value) {
                return Err(ConfigError::Unit { field, value });
            }
        }
        if self.episodes == 0 {
            return Err(ConfigError::NoEpisodes);
        }
        if self.update == Update::OneStep && matches!(self.exploration(), Exploration::Segments(..)) {
            return Err(ConfigError::Hold(self.hold));
        }
        self.schedule()?;
        Ok(space)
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

    /// The controller's schedule of this configuration (`None` for the host's own,
    /// [`ScheduleKind::Host`]): the one a self-scheduled target runs.
    pub fn schedule(&self) -> Result<Option<Schedule>, ConfigError> {
        let start = Epsilon::from_f64(self.epsilon_start);
        let decay = match self.schedule {
            ScheduleKind::Host => return Ok(None),
            ScheduleKind::OnTarget => Decay::Linear { start, share: self.decay as f32 },
            ScheduleKind::OnTargetExp => match self.tau {
                Some(tau) => Decay::Exponential { start, tau: tau as f32 },
                None => return Err(ConfigError::Tau(None)),
            },
        };
        let fixed = <DefaultFixed as QValue>::from_f64;
        Schedule::new(
            self.episodes,
            decay,
            fixed(self.alpha),
            fixed(self.alpha_end),
            fixed(self.gamma),
            self.exploration(),
        )
        .map(Some)
        .map_err(|e| match e {
            ScheduleError::Tau => ConfigError::Tau(self.tau),
            other => ConfigError::Schedule(other),
        })
    }

    /// Epsilon in `episode` (0-based) of the host's f64 schedule ([`ScheduleKind::Host`]).
    pub fn epsilon(&self, episode: u32) -> Epsilon {
        let end = self.decay * f64::from(self.episodes);
        let e = f64::from(episode);
        if e >= end {
            Epsilon::ZERO
        } else {
            Epsilon::from_f64(self.epsilon_start * (1.0 - e / end))
        }
    }

    /// Learning rate in `episode` (0-based) of the host's f64 schedule.
    pub fn alpha_at(&self, episode: u32) -> f64 {
        let span = f64::from(self.episodes.saturating_sub(1).max(1));
        let t = (f64::from(episode) / span).min(1.0);
        self.alpha + (self.alpha_end - self.alpha) * t
    }

    /// The settings of training episode `episode` (0-based): the one place
    /// the schedules are read, by training, the SIL twin of `pil` and the
    /// formats report alike.
    pub fn episode(&self, episode: u32) -> EpisodePlan {
        // A configuration that fails here fails `validate` first, before any episode runs.
        if let Ok(Some(schedule)) = self.schedule() {
            return EpisodePlan {
                // I8F24 to f64 is exact, so `params()` gives these bits back.
                alpha: schedule.alpha(episode).to_f64(),
                gamma: self.gamma,
                epsilon: schedule.epsilon(episode),
                exploration: schedule.exploration(),
            };
        }
        EpisodePlan {
            alpha: self.alpha_at(episode),
            gamma: self.gamma,
            epsilon: self.epsilon(episode),
            exploration: self.exploration(),
        }
    }
}

/// A learner settings file that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ConfigFileError {
    /// The file system refused.
    #[error("--config-file {}: {cause}", path.display())]
    Read {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        cause: std::io::Error,
    },
    /// Not TOML, or not JSON for a `.json` file.
    #[error("--config-file {}: {why}", path.display())]
    Syntax {
        /// The file.
        path: std::path::PathBuf,
        /// The parser's message.
        why: String,
    },
    /// A key that is no learner setting.
    #[error("--config-file {}: unknown setting `{key}`; the settings are {}", path.display(), setting_keys())]
    UnknownKey {
        /// The file.
        path: std::path::PathBuf,
        /// The key.
        key: String,
    },
    /// A setting of the wrong type or spelling.
    #[error("--config-file {}: `{key}`: {why} ({expected})", path.display())]
    Value {
        /// The file.
        path: std::path::PathBuf,
        /// The key.
        key: String,
        /// The parser's message.
        why: String,
        /// What the key takes.
        expected: &'static str,
    },
    /// `name` names no configuration and the file does not give every setting.
    #[error("--config-file {}: `name` = {name:?} is no named configuration ({}), so every setting must be given", path.display(), CONFIG_NAMES.join(" | "))]
    UnknownBase {
        /// The file.
        path: std::path::PathBuf,
        /// The name given.
        name: String,
    },
}

/// The keys of a learner settings file, with what each takes.
pub const SETTINGS: &[(&str, &str)] = &[
    ("name", "a named configuration to start from, or any name when every setting is given"),
    ("state", "{ kind = \"paper\" } | { kind = \"dwell\" | \"shared\", edges = [2, 8, ..] }"),
    ("alpha", "learning rate at the first episode, in (0, 1]"),
    ("alpha_end", "learning rate at the last episode, in [0, 1]"),
    ("gamma", "discount, in [0, 1]"),
    ("episodes", "training episodes, 1 ..= 4294967295"),
    ("epsilon_start", "exploration at episode 0, in [0, 1]"),
    ("decay", "share of the episodes over which epsilon falls to 0, in [0, 1]"),
    ("hold", "exploration hold, 0 ..= 65533"),
    ("update", "one_step | segment | segment_sarsa | segment_sarsa_visits"),
    ("evaluations", "greedy evaluations, the best kept, 0 ..= 4294967295"),
    ("schedule", "host | on_target | on_target_exp (where epsilon and alpha are computed)"),
    ("tau", "epsilon decay constant of on_target_exp, in episodes, > 0"),
];

fn setting_keys() -> String {
    SETTINGS.iter().map(|s| s.0).collect::<Vec<_>>().join(", ")
}

impl Config {
    /// Reads learner settings from a TOML file (the keys of [`SETTINGS`]; the
    /// ones left out come from the configuration `name`, by default the
    /// default one) or from a `summary.json` of `train` (its `settings`
    /// object; any other `.json` is read as the settings themselves). The
    /// ranges are checked by [`Config::validate`].
    pub fn from_file(path: &std::path::Path) -> Result<Config, ConfigFileError> {
        let text = std::fs::read_to_string(path)
            .map_err(|cause| ConfigFileError::Read { path: path.to_path_buf(), cause })?;
        let syntax = |why: String| ConfigFileError::Syntax { path: path.to_path_buf(), why };
        let given: serde_json::Value = if path.extension().is_some_and(|e| e == "json") {
            let mut value: serde_json::Value =
                serde_json::from_str(&text).map_err(|e| syntax(e.to_string()))?;
            match value.get_mut("settings") {
                Some(settings) => settings.take(),
                None => value,
            }
        } else {
            let value: toml::Table = toml::from_str(&text).map_err(|e| syntax(e.to_string()))?;
            serde_json::to_value(value).map_err(|e| syntax(e.to_string()))?
        };
        let serde_json::Value::Object(given) = given else {
            return Err(syntax("expected a table of settings".into()));
        };
        if let Some(key) = given.keys().find(|k| !SETTINGS.iter().any(|s| s.0 == k.as_str())) {
            return Err(ConfigFileError::UnknownKey { path: path.to_path_buf(), key: key.clone() });
        }
        // The last five have defaults (configurations written before they existed).
        let every = SETTINGS.iter().all(|(k, _)| {
            given.contains_key(*k) || matches!(*k, "hold" | "update" | "evaluations" | "schedule" | "tau")
        });
        let name = given.get("name").and_then(serde_json::Value::as_str).map(str::to_string);
        let base = match name.as_deref().map(Config::named) {
            None => Config::default_config(),
            Some(Some(base)) => base,
            Some(None) if every => Config::default_config(),
            Some(None) => {
                return Err(ConfigFileError::UnknownBase {
                    path: path.to_path_buf(),
                    name: name.unwrap_or_default(),
                })
            }
        };
        let mut merged = serde_json::to_value(&base).map_err(|e| syntax(e.to_string()))?;
        // One key at a time, so a bad value is reported by its key.
        for (key, value) in &given {
            let mut trial = merged.clone();
            trial[key] = value.clone();
            if let Err(e) = serde_json::from_value::<Config>(trial.clone()) {
                let expected = SETTINGS.iter().find(|(k, _)| k == key).map_or("", |s| s.1);
                return Err(ConfigFileError::Value {
                    path: path.to_path_buf(),
                    key: key.clone(),
                    why: e.to_string(),
                    expected,
                });
            }
            merged = trial;
        }
        let mut config: Config = serde_json::from_value(merged).map_err(|e| syntax(e.to_string()))?;
        // As with the flags: a named configuration with other settings than its own (episodes
        // aside) is marked custom.
        let differs = Config { name: base.name.clone(), episodes: base.episodes, ..config.clone() } != base;
        if Config::named(&config.name).is_some() && differs {
            config.name = format!("{}+custom", config.name);
        }
        Ok(config)
    }
}

/// What one training episode runs with (see [`Config::episode`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodePlan {
    /// Learning rate.
    pub alpha: f64,
    /// Discount.
    pub gamma: f64,
    /// Exploration probability.
    pub epsilon: Epsilon,
    /// Exploration rule.
    pub exploration: Exploration,
}

impl EpisodePlan {
    /// The Bellman parameters in the number format `V`.
    pub fn params<V: QValue>(&self) -> Params<V> {
        Params::from_f64(self.alpha, self.gamma)
    }
}

/// A learner configuration that cannot run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A dwell edge that is not a whole number of steps.
    #[error("state `{text}`: `{item}` is not a dwell edge (steps)")]
    DwellEdge {
        /// The whole state spelling.
        text: String,
        /// The edge that does not parse.
        item: String,
    },
    /// An update spelling of no known kind.
    #[error("update `{0}`: expected one_step | segment | segment_sarsa | segment_sarsa_visits")]
    UpdateSyntax(String),
    /// A hold code the bus reserves for the segment updates.
    #[error("hold {0}: must be below 65534 (the codes above are the segment updates; use --update)")]
    Hold(u16),
    /// A state spelling of no known kind.
    #[error("state `{0}`: expected paper | dwell:E1,E2.. | shared[:E1,E2..] | side[:E1,E2..]")]
    StateSyntax(String),
    /// A state encoding the scene's tube cannot have.
    #[error("state {state}: not a valid state space on {rings} rings (edges strictly increasing, >= 2, at most 7)")]
    StateSpace {
        /// The encoding.
        state: StateKind,
        /// The scene's rings.
        rings: u32,
    },
    /// A learning rate outside (0, 1].
    #[error("alpha {alpha} .. {alpha_end}: must be in (0, 1]")]
    Alpha {
        /// At the first episode.
        alpha: f64,
        /// At the last episode.
        alpha_end: f64,
    },
    /// A share or probability outside [0, 1].
    #[error("{field} {value}: must be in [0, 1]")]
    Unit {
        /// `gamma`, `epsilon_start` or `decay`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// No training episodes.
    #[error("episodes must be at least 1")]
    NoEpisodes,
    /// A schedule spelling of no known kind.
    #[error("schedule `{0}`: expected host | on_target | on_target_exp")]
    ScheduleSyntax(String),
    /// `on_target_exp` without a usable decay constant.
    #[error("tau {}: schedule on_target_exp needs tau, finite and > 0 (episodes)", .0.map_or("missing".to_string(), |t| t.to_string()))]
    Tau(Option<f64>),
    /// Settings the controller's schedule refuses.
    #[error("schedule: {0}")]
    Schedule(ScheduleError),
}

#[cfg(test)]
mod tests {
    use super::*;
    use plant::{Family, Scene, Sensor};

    #[test]
    fn side_state_spells_round_trip_and_reads_the_side_sensor() {
        let side = StateKind::parse("side:32").unwrap();
        assert_eq!(side, StateKind::SharedSide { edges: vec![32] });
        assert_eq!(
            (side.to_string(), StateKind::parse("side").unwrap().to_string()),
            ("side:32".into(), "side".into())
        );
        assert_eq!(side.space(20).map(|s| (s.count(), s.has_side())), Some((5, true)));
        assert_eq!(side.space(2), None);
        assert_eq!(
            (side.sensor(), StateKind::parse("shared:2,8").unwrap().sensor()),
            (Sensor::Side, Sensor::Firing)
        );
        assert!(StateKind::parse("side:3,3").unwrap().space(20).is_none());
    }

    #[test]
    fn sensing_gives_the_scenes_the_state_s_sensor_and_keeps_the_ranges() {
        let family = Family::random_start(Scene::default());
        let side = Config::named("segment-sarsa-visits-side").unwrap();
        let sensed = side.sensing(&family).unwrap();
        assert_eq!(sensed.base().sensor, Sensor::Side);
        assert_eq!(sensed.ranges(), family.ranges());
        assert_eq!(Scene { sensor: Sensor::Firing, ..sensed.base().clone() }, *family.base());
        assert_eq!(side.sensing(&sensed).unwrap(), sensed, "idempotent");
        let dwell = Config::named("segment-sarsa-visits").unwrap();
        assert_eq!(dwell.sensing(&family).unwrap(), family, "a dwell space is untouched");
        let fixed = side.sensing(&Family::fixed(Scene::default())).unwrap();
        assert!(fixed.is_fixed() && fixed.base().sensor == Sensor::Side);
        assert_eq!(side.validate(20).unwrap().count(), 5);
    }

    /// Training a side state space on scenes that send the one-bit word is refused, by name.
    #[test]
    fn training_refuses_a_side_state_without_the_side_sensor() {
        let family = Family::fixed(Scene::default());
        let protocol = crate::learner::Protocol { test: 1, validation: 1 };
        let evaluation = crate::learner::Evaluation::new(&family, protocol).unwrap();
        let side = Config::named("segment-sarsa-visits-side").unwrap();
        let err = crate::learner::train(&family, &evaluation, &side, 1, |_| {}).err().unwrap().to_string();
        assert!(err.contains("sensor = \"side\""), "{err}");
    }
}
