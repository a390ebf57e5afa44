//! The learner settings that are words, not numbers: the state encoding, the update rule and
//! where the schedules are computed, each with its short spelling (flags, TOML, summaries).

use super::ConfigError;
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

/// The short spellings of a state encoding.
pub const STATE_SPELLINGS: &str = "paper | dwell:E1,E2.. | shared[:E1,E2..] | side[:E1,E2..]";

impl StateKind {
    /// The controller's state space on a tube of `rings` rings.
    pub fn space(&self, rings: u32) -> Option<controller::StateSpace> {
        use controller::StateSpace;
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

impl std::str::FromStr for StateKind {
    type Err = ConfigError;
    fn from_str(text: &str) -> Result<Self, ConfigError> {
        StateKind::parse(text)
    }
}

/// Which update a decision gets.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    Serialize,
    Deserialize,
    strum::Display,
    strum::EnumString,
    strum::VariantNames,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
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

/// Which controller learns: the paper's central table, or a node in every ring.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    Serialize,
    Deserialize,
    strum::Display,
    strum::EnumString,
    strum::VariantNames,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum ControllerKind {
    /// One table reads the firing neuron and answers with a window around it.
    #[default]
    Central,
    /// A node in every ring, all on one table (`controller::NodeLearner`): each sees the neurons
    /// within two rings and decides its own muscle.
    Local,
}

impl ControllerKind {
    /// Whether this is the central controller (left out of files, so older results read unchanged).
    pub fn is_central(&self) -> bool {
        *self == ControllerKind::Central
    }

    /// What `Setup` calls it on the wire.
    pub fn topology(self) -> controller::Topology {
        match self {
            ControllerKind::Central => controller::Topology::Central,
            ControllerKind::Local => controller::Topology::Local,
        }
    }

    /// Short spelling: `central`, `local`.
    pub fn parse(text: &str) -> Result<ControllerKind, ConfigError> {
        spelled("controller", text)
    }
}

/// Which rows a rollout pass (setting `rollouts`) searches.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    Serialize,
    Deserialize,
    strum::Display,
    strum::EnumString,
    strum::VariantNames,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum RolloutRows {
    /// The visited rows past the first dwell bucket: the rows a stall reaches, whose windows the
    /// learner values on different sets of starts.
    #[default]
    Stall,
    /// Every visited row but "none" (a local node's rows have two actions, so every one is cheap).
    Visited,
}

impl RolloutRows {
    /// Whether this is the default (left out of files).
    pub(super) fn is_stall(&self) -> bool {
        *self == RolloutRows::Stall
    }

    /// Short spelling: `stall`, `visited`.
    pub fn parse(text: &str) -> Result<RolloutRows, ConfigError> {
        spelled("rollout_rows", text)
    }
}

/// Where each episode's epsilon and alpha are computed.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    Serialize,
    Deserialize,
    strum::Display,
    strum::EnumString,
    strum::VariantNames,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum ScheduleKind {
    /// By the host in f64 ([`super::Config::epsilon`], [`super::Config::alpha_at`]), sent as bits
    /// per episode: the schedule every result so far was trained with.
    #[default]
    Host,
    /// By the controller's [`controller::Schedule`] in f32, as the target computes it (linear decay
    /// of `epsilon_start` over `decay` of the episodes, alpha linear): SIL and target bit-identical.
    OnTarget,
    /// The same, epsilon `epsilon_start * exp(-episode / tau)` (`micromath`'s `exp`).
    OnTargetExp,
}

impl ScheduleKind {
    /// Whether this is the host's schedule (left out of files, so older results read unchanged).
    pub(super) fn is_host(&self) -> bool {
        *self == ScheduleKind::Host
    }
}

/// A word setting spelled in snake_case or with hyphens (`on-target`), or an error that names
/// the word and every spelling.
fn spelled<T: std::str::FromStr + strum::VariantNames>(
    key: &'static str,
    text: &str,
) -> Result<T, ConfigError> {
    text.replace('-', "_").parse().map_err(|_| ConfigError::Spelling {
        key,
        word: text.into(),
        spellings: T::VARIANTS.join(" | "),
    })
}

impl Update {
    /// Short spelling: `one_step`, `segment`, `segment_sarsa`, `segment_sarsa_visits`.
    pub fn parse(text: &str) -> Result<Update, ConfigError> {
        spelled("update", text)
    }
}

impl ScheduleKind {
    /// Short spelling: `host`, `on_target`, `on_target_exp`.
    pub fn parse(text: &str) -> Result<ScheduleKind, ConfigError> {
        spelled("schedule", text)
    }
}
