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

/// Overrides of a configuration's settings, one type for every place they are given: `train`'s
/// and `sweep`'s flags, a sweep's `[learner]` table, `screen`'s KEY=VALUE. Read from TOML with
/// [`Overrides::from_table`] (the state, update and schedule in their short spellings, e.g.
/// `state = "side:32"`); unset fields keep the configuration's.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, clap::Args)]
#[serde(deny_unknown_fields)]
pub struct Overrides {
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
    #[arg(long, value_parser = StateKind::parse)]
    #[serde(default, deserialize_with = "spelled")]
    pub state: Option<StateKind>,
    /// Override: exploration hold, 0 = per step, 1 = hold a random window while the same ring
    /// fires, N > 1 = hold it for N decisions.
    #[arg(long)]
    pub hold: Option<u16>,
    /// Override: the update rule, one_step | segment | segment_sarsa | segment_sarsa_visits.
    #[arg(long, value_parser = Update::parse)]
    #[serde(default, deserialize_with = "spelled")]
    pub update: Option<Update>,
    /// Override: greedy evaluations during training, the best one kept (0 = keep the final table).
    #[arg(long)]
    pub evaluations: Option<u32>,
    /// Override: where epsilon and alpha are computed: host (f64, the default's) | on_target (the
    /// controller's f32 schedule, as a self-scheduled device runs it) | on_target_exp (epsilon
    /// epsilon_start * exp(-episode / tau)).
    #[arg(long, value_parser = ScheduleKind::parse)]
    #[serde(default, deserialize_with = "spelled")]
    pub schedule: Option<ScheduleKind>,
    /// Override: the decay constant of --schedule on_target_exp, in episodes.
    #[arg(long)]
    pub tau: Option<f64>,
}

/// A setting given in its short spelling ([`StateKind::parse`], [`Update::parse`],
/// [`ScheduleKind::parse`]); a bad one fails with the parser's message (the field and what it takes).
fn spelled<'de, D, T>(deserializer: D) -> Result<Option<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: std::str::FromStr<Err = ConfigError>,
{
    Option::<String>::deserialize(deserializer)?
        .map(|text| text.parse().map_err(serde::de::Error::custom))
        .transpose()
}

impl std::str::FromStr for StateKind {
    type Err = ConfigError;
    fn from_str(text: &str) -> Result<Self, ConfigError> {
        StateKind::parse(text)
    }
}

impl std::str::FromStr for Update {
    type Err = ConfigError;
    fn from_str(text: &str) -> Result<Self, ConfigError> {
        Update::parse(text)
    }
}

impl std::str::FromStr for ScheduleKind {
    type Err = ConfigError;
    fn from_str(text: &str) -> Result<Self, ConfigError> {
        ScheduleKind::parse(text)
    }
}

/// The keys an [`Overrides`] table takes: every setting of a settings file but `name`.
pub fn override_keys() -> impl Iterator<Item = &'static str> {
    SETTINGS.iter().map(|s| s.0).filter(|k| *k != "name")
}

impl Overrides {
    /// `config` with these applied. A different number of episodes keeps the
    /// name; any other override makes it `NAME+custom`. Ranges are checked
    /// later, by [`Config::validate`].
    pub fn apply(&self, mut c: Config) -> Config {
        let custom = Overrides { episodes: None, ..self.clone() } != Overrides::default();
        c.episodes = self.episodes.unwrap_or(c.episodes);
        if let Some(a) = self.alpha {
            (c.alpha, c.alpha_end) = (a, a);
        }
        c.alpha_end = self.alpha_end.unwrap_or(c.alpha_end);
        c.gamma = self.gamma.unwrap_or(c.gamma);
        c.decay = self.decay.unwrap_or(c.decay);
        c.epsilon_start = self.epsilon_start.unwrap_or(c.epsilon_start);
        c.hold = self.hold.unwrap_or(c.hold);
        c.update = self.update.unwrap_or(c.update);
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

    /// These overrides, with `under`'s wherever these leave a field unset (the command line
    /// over a file).
    pub fn over(self, under: Overrides) -> Overrides {
        Overrides {
            episodes: self.episodes.or(under.episodes),
            alpha: self.alpha.or(under.alpha),
            alpha_end: self.alpha_end.or(under.alpha_end),
            gamma: self.gamma.or(under.gamma),
            decay: self.decay.or(under.decay),
            epsilon_start: self.epsilon_start.or(under.epsilon_start),
            state: self.state.or(under.state),
            hold: self.hold.or(under.hold),
            update: self.update.or(under.update),
            evaluations: self.evaluations.or(under.evaluations),
            schedule: self.schedule.or(under.schedule),
            tau: self.tau.or(under.tau),
        }
    }

    /// Reads overrides from a TOML table (the keys of [`override_keys`]), one key at a time, so
    /// a bad value is reported by its key with what the key takes.
    pub fn from_table(table: &toml::Table) -> Result<Overrides, ConfigError> {
        table.iter().try_fold(Overrides::default(), |read, (key, value)| {
            let one = toml::Table::from_iter([(key.clone(), value.clone())]);
            let given = toml::Value::Table(one).try_into::<Overrides>().map_err(|e| {
                let Some((_, expected)) = SETTINGS.iter().find(|(k, _)| k == key && *k != "name") else {
                    let keys = override_keys().collect::<Vec<_>>().join(", ");
                    return ConfigError::UnknownSetting { key: key.clone(), keys };
                };
                // A spelling's own error already lists what the key takes.
                let spelled = matches!(key.as_str(), "state" | "update" | "schedule") && value.is_str();
                let expected = if key == "state" { STATE_SPELLINGS } else { expected };
                let why = e.message().trim().to_string();
                ConfigError::Setting {
                    key: key.clone(),
                    why: if spelled { why } else { format!("{why} ({expected})") },
                }
            })?;
            Ok(given.over(read))
        })
    }

    /// Reads `key=value` assignments (`screen`'s arguments, as a scene's `--set`): each value
    /// one TOML value, or a bare word (`state=side:32`) where it is none.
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

/// The short spellings of a state encoding (an override's `state`).
const STATE_SPELLINGS: &str = "paper | dwell:E1,E2.. | shared[:E1,E2..] | side[:E1,E2..]";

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
    /// base scene, so in every scene drawn from it; the ranges kept. A family that already has it
    /// is returned as it is. Training applies it itself ([`crate::learn::train_on`]), and so do
    /// [`Config::evaluation`] and [`Config::episode_set`]: callers pass the scenes as they are.
    pub fn sensing(&self, family: &plant::Family) -> Result<plant::Family, plant::SceneError> {
        let base = self.sensed(family.base().clone());
        if base == *family.base() {
            return Ok(family.clone());
        }
        let ranges: Vec<(&str, f64, f64)> = family.ranges().iter().map(|r| (r.key, r.lo, r.hi)).collect();
        Ok(if family.is_fixed() { plant::Family::fixed(base) } else { plant::Family::new(base, &ranges)? })
    }

    /// `scene` with the sensor this configuration's state reads (a state of the one-bit word leaves
    /// the scene's own): the one scene of `simulate` or `pil` on a table of this configuration.
    pub fn sensed(&self, scene: plant::Scene) -> plant::Scene {
        match self.state.sensor() {
            sensor if sensor.is_firing() => scene,
            sensor => plant::Scene { sensor, ..scene },
        }
    }

    /// The validation and test sets this configuration is judged on: [`Evaluation::new`] on `family`
    /// with the sensor the configuration's state reads, as [`crate::learn::train`] gives its scenes.
    pub fn evaluation(
        &self,
        family: &plant::Family,
        protocol: crate::learn::Protocol,
    ) -> Result<crate::learn::Evaluation, crate::learn::TrainError> {
        crate::learn::Evaluation::new(&self.sensing(family)?, protocol)
    }

    /// [`EpisodeSet::draw`](crate::learn::EpisodeSet::draw) on `family` with this configuration's
    /// sensor: a set of other seeds or size than [`Config::evaluation`]'s.
    pub fn episode_set(
        &self,
        family: &plant::Family,
        seed: u64,
        count: usize,
    ) -> Result<crate::learn::EpisodeSet, crate::learn::TrainError> {
        crate::learn::EpisodeSet::draw(&self.sensing(family)?, seed, count)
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
    /// An override of no known setting.
    #[error("unknown setting `{key}`; the settings are {keys}")]
    UnknownSetting {
        /// The key given.
        key: String,
        /// The keys there are.
        keys: String,
    },
    /// An override of the wrong type or spelling.
    #[error("{key}: {why}")]
    Setting {
        /// The key.
        key: String,
        /// The parser's message, with what the key takes.
        why: String,
    },
    /// An override that is no `key=value`.
    #[error("`{0}`: expected KEY=VALUE, one value on one line")]
    Assignment(String),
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
    fn overrides_read_from_toml_name_the_bad_key_and_what_it_takes() {
        let table: toml::Table =
            "episodes = 30\nalpha = 1\nstate = \"side:32\"\nupdate = \"segment\"\nschedule = \"on_target\""
                .parse()
                .unwrap();
        let read = Overrides::from_table(&table).unwrap();
        assert_eq!(
            read,
            Overrides {
                episodes: Some(30),
                alpha: Some(1.0),
                state: Some(StateKind::SharedSide { edges: vec![32] }),
                update: Some(Update::Segment),
                schedule: Some(ScheduleKind::OnTarget),
                ..Overrides::default()
            }
        );
        let bad = |text: &str| Overrides::from_table(&text.parse().unwrap()).unwrap_err().to_string();
        let unknown = bad("episods = 3");
        assert!(unknown.contains("`episods`") && unknown.contains("episodes, epsilon_start"), "{unknown}");
        assert!(!unknown.contains("name"), "`name` is a settings file's, no override: {unknown}");
        let typed = bad("episodes = \"x\"");
        assert!(typed.starts_with("episodes: ") && typed.contains("1 ..= 4294967295"), "{typed}");
        let spelled = bad("state = \"ring\"");
        assert_eq!(
            spelled,
            "state: state `ring`: expected paper | dwell:E1,E2.. | shared[:E1,E2..] | side[:E1,E2..]"
        );
        assert!(bad("state = 3").contains("side[:E1,E2..]"));
        assert!(bad("update = \"sarsa\"").contains("segment_sarsa_visits"));
        assert!(bad("schedule = \"target\"").contains("on_target_exp"));
        // Every override key of a settings file is one serde reads (a bad type, not unknown).
        for key in override_keys() {
            let e = bad(&format!("{key} = [[]]"));
            assert!(e.starts_with(&format!("{key}: ")), "{key}: {e}");
        }
    }

    #[test]
    fn assignments_read_as_the_table_bare_words_too_and_the_command_line_wins() {
        let read =
            Overrides::from_assignments(&["state=side:32", "alpha = 0.5", "update=\"segment\""]).unwrap();
        let table: toml::Table = "state = \"side:32\"\nalpha = 0.5\nupdate = \"segment\"".parse().unwrap();
        assert_eq!(read, Overrides::from_table(&table).unwrap());
        for bad in ["alpha", "episodes=1\nstate=paper"] {
            let e = Overrides::from_assignments(&[bad]).unwrap_err();
            assert_eq!(e, ConfigError::Assignment(bad.into()));
        }
        let file = Overrides { episodes: Some(5), gamma: Some(0.5), ..Overrides::default() };
        let cli = Overrides { episodes: Some(7), ..Overrides::default() };
        assert_eq!(cli.over(file), Overrides { episodes: Some(7), gamma: Some(0.5), ..Overrides::default() });
        // Episodes keep the name; anything else makes it custom, the update included.
        let base = Config::named("segment").unwrap();
        assert_eq!(
            Overrides { episodes: Some(7), ..Overrides::default() }.apply(base.clone()).name,
            "segment"
        );
        let sarsa = Overrides { update: Some(Update::SegmentSarsa), ..Overrides::default() }.apply(base);
        assert_eq!((sarsa.name.as_str(), sarsa.update), ("segment+custom", Update::SegmentSarsa));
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
        // One scene (simulate and pil on a table): the state's sensor; a one-bit state keeps the scene's.
        let side_scene = side.sensed(Scene::default());
        assert_eq!(side_scene, *sensed.base());
        assert_eq!(dwell.sensed(side_scene.clone()), side_scene);
    }

    /// Training gives the scenes the side sensor itself; evaluation sets drawn without it are
    /// refused, by name.
    #[test]
    fn training_senses_the_scenes_and_refuses_sets_without_the_sensor() {
        let family = Family::fixed(Scene::default());
        let protocol = crate::learn::Protocol { test: 1, validation: 1 };
        let mut side = Config::named("segment-sarsa-visits-side").unwrap();
        side.episodes = 2;
        let unsensed = crate::learn::Evaluation::new(&family, protocol).unwrap();
        let err = crate::learn::train(&family, &unsensed, &side, 1, |_| {}).err().unwrap().to_string();
        assert!(err.contains("sensor = \"side\"") && err.contains("Config::evaluation"), "{err}");
        let evaluation = side.evaluation(&family, protocol).unwrap();
        assert_eq!(evaluation.test.starts[0].scene().sensor, Sensor::Side);
        let run = crate::learn::train(&family, &evaluation, &side, 1, |_| {}).unwrap();
        assert_eq!(run.family.base().sensor, Sensor::Side, "the provenance has the sensor");
        let set = side.episode_set(&family, 5, 1).unwrap();
        assert_eq!(set.starts[0].scene().sensor, Sensor::Side);
    }
}
