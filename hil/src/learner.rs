//! Learner configurations and one training run in the loop.
//!
//! The fixed-point (I8F24) controller is the learner that trains: it decides
//! every window (epsilon-greedy) and its table is what gets exported. An f64
//! controller follows it in lockstep on the very same transitions (the
//! reference learner of `verify`). Both only see sensor words and rewards.

use crate::harness::{run_episode, BusController};
use crate::policy::FixedPolicy;
use controller::rand_core::SeedableRng;
use controller::{
    ActuatorWord, Controller, DefaultFixed, Epsilon, Exploration, Params, QTable, QValue, SensorWord,
    StateSpace, Window, MAX_STATES,
};
use plant::Oesophagus;
use rand_pcg::Pcg32;
use serde::{Deserialize, Serialize};

/// The fixed-point table that trains (and runs on target).
pub type FixedTable = QTable<DefaultFixed, MAX_STATES>;
/// The f64 reference table.
pub type FloatTable = QTable<f64, MAX_STATES>;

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
}

impl StateKind {
    /// The controller's state space on a tube of `rings` rings.
    pub fn space(&self, rings: u32) -> Option<StateSpace> {
        match self {
            StateKind::Paper => StateSpace::paper(rings),
            StateKind::Dwell { edges } => StateSpace::dwell(rings, edges),
            StateKind::Shared { edges } => StateSpace::shared(rings, edges),
        }
    }

    /// Short spelling: `paper`, `dwell:2,8`, `shared:2,8`, `shared:`.
    pub fn parse(text: &str) -> Result<StateKind, String> {
        let edges = |list: &str| -> Result<Vec<u16>, String> {
            list.split(',')
                .filter(|s| !s.trim().is_empty())
                .map(|s| {
                    s.trim()
                        .parse::<u16>()
                        .map_err(|_| format!("state `{text}`: `{s}` is not a dwell edge (steps)"))
                })
                .collect()
        };
        if text == "paper" {
            Ok(StateKind::Paper)
        } else if let Some(list) = text.strip_prefix("dwell:") {
            Ok(StateKind::Dwell { edges: edges(list)? })
        } else if let Some(list) = text.strip_prefix("shared") {
            Ok(StateKind::Shared { edges: edges(list.trim_start_matches(':'))? })
        } else {
            Err(format!("state `{text}`: expected paper | dwell:E1,E2.. | shared[:E1,E2..]"))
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
        }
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
    /// Temporally extended exploration: 0 = per step; 1 = hold a random
    /// window while the same ring fires; n > 1 = hold it for n decisions.
    #[serde(default)]
    pub hold: u16,
    /// Greedy evaluation episodes spread evenly over training. The table
    /// kept is the one whose greedy episode earned the most reward (the
    /// final table is always a candidate); 0 keeps the final table. Only the
    /// reward is used to choose, never the plant's state.
    #[serde(default)]
    pub evaluations: u32,
}

/// The configurations by name; the first is the default.
pub const CONFIG_NAMES: &[&str] = &[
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
        };
        let shared = |edges: &[u16]| StateKind::Shared { edges: edges.to_vec() };
        Some(match name {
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
            // The default: how long the same ring has fired (1, 2-7, 8+ steps), one row
            // per bucket shared by all rings, alpha 0.1 -> 0.01, gamma 0.99, a random
            // window held while its ring fires, 10000 episodes, the best of 100 greedy
            // evaluations kept. It learns to beat the human window (docs/learning.md).
            "invariant-dwell-hold" => base(shared(&[2, 8]), 0.1, 0.01, 0.99, 10000, 0.8, 1, 100),
            // Ring-invariant x dwell (3 buckets shared by all rings).
            "invariant-dwell" => base(shared(&[2, 8]), 0.1, 0.01, 0.99, 5000, 0.8, 0, 0),
            _ => return None,
        })
    }

    /// The default configuration (the one that works best).
    pub fn default_config() -> Config {
        // CONFIG_NAMES[0] is always a known name.
        Config::named(CONFIG_NAMES[0]).unwrap_or_else(|| unreachable!())
    }

    /// Checks ranges; `rings` is the scene's.
    pub fn validate(&self, rings: u32) -> Result<StateSpace, String> {
        let space = self.state.space(rings).ok_or_else(|| {
            format!("state {}: not a valid state space on {rings} rings (edges strictly increasing, >= 2, at most 7)", self.state)
        })?;
        let unit = |x: f64| x.is_finite() && (0.0..=1.0).contains(&x);
        if !unit(self.alpha) || !unit(self.alpha_end) || self.alpha <= 0.0 {
            return Err(format!("alpha {} .. {}: must be in (0, 1]", self.alpha, self.alpha_end));
        }
        if !unit(self.gamma) || !unit(self.epsilon_start) || !unit(self.decay) {
            return Err("gamma, epsilon_start and decay must be in [0, 1]".into());
        }
        if self.episodes == 0 {
            return Err("episodes must be at least 1".into());
        }
        Ok(space)
    }

    /// The exploration rule.
    pub fn exploration(&self) -> Exploration {
        match self.hold {
            0 => Exploration::PerStep,
            1 => Exploration::HoldWhileRingFires,
            n => Exploration::HoldFor(n),
        }
    }

    /// Epsilon in `episode` (0-based).
    pub fn epsilon(&self, episode: u32) -> Epsilon {
        let end = self.decay * f64::from(self.episodes);
        let e = f64::from(episode);
        if e >= end {
            Epsilon::ZERO
        } else {
            Epsilon::from_f64(self.epsilon_start * (1.0 - e / end))
        }
    }

    /// Learning rate in `episode` (0-based).
    pub fn alpha_at(&self, episode: u32) -> f64 {
        let span = f64::from(self.episodes.saturating_sub(1).max(1));
        let t = (f64::from(episode) / span).min(1.0);
        self.alpha + (self.alpha_end - self.alpha) * t
    }
}

/// A fixed table on the controller side of the bus, acting greedily.
pub struct Greedy<V: QValue> {
    controller: Box<Controller<V, MAX_STATES>>,
}

impl<V: QValue> Greedy<V> {
    /// A greedy controller over `space` with `table`.
    pub fn new(space: StateSpace, table: &QTable<V, MAX_STATES>) -> Option<Greedy<V>> {
        Controller::new(space, *table).map(|c| Greedy { controller: Box::new(c) })
    }
}

impl<V: QValue> BusController for Greedy<V> {
    fn act(&mut self, sensor: SensorWord, _reward: f64) -> ActuatorWord {
        self.controller.greedy_step(sensor).actuator
    }
}

/// Final dz of one greedy episode of `table` from `start`.
pub fn greedy_dz<V: QValue>(
    start: &Oesophagus,
    space: StateSpace,
    table: &QTable<V, MAX_STATES>,
) -> Result<f64, String> {
    let mut plant = start.clone();
    let mut greedy = Greedy::new(space, table).ok_or("the state space does not fit the table")?;
    run_episode(&mut plant, &mut greedy, |_, _| {}).map(|s| s.final_dz).map_err(|e| e.to_string())
}

/// Final dz of the human window from `start`.
pub fn human_dz(start: &Oesophagus) -> Result<f64, String> {
    let mut plant = start.clone();
    let rings = plant.scene().rings;
    run_episode(&mut plant, &mut FixedPolicy::Window(Window::HUMAN).on(rings), |_, _| {})
        .map(|s| s.final_dz)
        .map_err(|e| e.to_string())
}

/// Fixed vs float learner at one moment of training.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Lockstep {
    /// Episodes done.
    pub episode: u32,
    /// Largest |Q_fixed - Q_float| over the space's rows.
    pub max_q_difference: f64,
    /// Share of the space's rows whose greedy windows agree.
    pub greedy_agreement: f64,
    /// Rows visited so far.
    pub visited_states: usize,
    /// Share of visited rows whose greedy windows agree.
    pub visited_agreement: f64,
}

/// A greedy evaluation during training.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Checkpoint {
    /// Episodes done.
    pub episode: u32,
    /// Greedy final dz of the fixed table over the human one.
    pub ratio: f64,
}

/// What one training run produced.
#[derive(Clone, Debug)]
pub struct Run {
    /// The configuration trained.
    pub config: Config,
    /// The seed of the exploration RNG.
    pub seed: u64,
    /// The state space.
    pub space: StateSpace,
    /// Mean reward per step of each training episode (the learning curve).
    pub curve: Vec<f64>,
    /// The trained fixed-point table.
    pub fixed: Box<FixedTable>,
    /// The f64 table trained in lockstep on the same transitions.
    pub float: Box<FloatTable>,
    /// Fixed vs float over training.
    pub lockstep: Vec<Lockstep>,
    /// Greedy ratio over training.
    pub checkpoints: Vec<Checkpoint>,
    /// Visits per row.
    pub visits: Vec<u64>,
    /// Greedy final dz of the kept fixed table.
    pub machine_dz: f64,
    /// Greedy final dz of the table at the end of training.
    pub final_dz: f64,
    /// Episodes done when the kept table was taken.
    pub kept_episode: u32,
    /// Greedy final dz of the human window.
    pub human_dz: f64,
    /// Wall time of the training episodes (without the final evaluation).
    pub seconds: f64,
    /// Control steps per episode.
    pub steps: u32,
}

/// Steps per episode of `run` as f64 (at least 1), to turn dz into mean reward.
pub fn steps_of(run: &Run) -> f64 {
    f64::from(run.steps.max(1))
}

impl Run {
    /// machine_dz / human_dz.
    pub fn ratio(&self) -> f64 {
        self.machine_dz / self.human_dz
    }
}

/// How many lockstep/greedy checkpoints a run records.
pub const CHECKPOINTS: u32 = 20;

/// Trains `config` with `seed` from `start`. `progress` is called after
/// every episode with the number done.
pub fn train(
    start: &Oesophagus,
    config: &Config,
    seed: u64,
    mut progress: impl FnMut(u32),
) -> Result<Run, String> {
    let rings = start.scene().rings;
    let space = config.validate(rings)?;
    let human = human_dz(start)?;
    let mut rng = Pcg32::seed_from_u64(seed);
    let mut fixed = Box::new(
        Controller::<DefaultFixed, MAX_STATES>::new(space, QTable::new()).ok_or("state space too large")?,
    );
    let mut float =
        Box::new(Controller::<f64, MAX_STATES>::new(space, QTable::new()).ok_or("state space too large")?);
    let steps = start.scene().steps;
    let mut curve = Vec::with_capacity(config.episodes as usize);
    let mut lockstep = Vec::new();
    let mut checkpoints = Vec::new();
    let mut visits = vec![0u64; space.count()];
    let every = (config.episodes / CHECKPOINTS).max(1);
    let evaluate_every = config.episodes.checked_div(config.evaluations).map(|e| e.max(1));
    let mut kept: Option<(f64, u32, Box<FixedTable>, Box<FloatTable>)> = None;
    let exploration = config.exploration();
    let clock = std::time::Instant::now();
    for episode in 0..config.episodes {
        let alpha = config.alpha_at(episode);
        let pf = Params::<DefaultFixed>::from_f64(alpha, config.gamma);
        let pd = Params::<f64>::from_f64(alpha, config.gamma);
        let epsilon = config.epsilon(episode);
        let mut plant = start.clone();
        let mut sensor = plant.sense();
        let mut reward = 0.0;
        let mut total = 0.0;
        for _ in 0..steps {
            let step = fixed.learn_step_with(
                sensor,
                DefaultFixed::from_f64(reward),
                &pf,
                epsilon,
                exploration,
                &mut rng,
            );
            float.follow_step(sensor, reward, &pd, step.window);
            if let Some(v) = visits.get_mut(step.state) {
                *v += 1;
            }
            let outcome = plant.step(step.actuator).map_err(|e| e.to_string())?;
            sensor = outcome.sensor;
            reward = outcome.dz;
            total += reward;
        }
        fixed.end_episode(sensor, DefaultFixed::from_f64(reward), &pf);
        float.end_episode(sensor, reward, &pd);
        curve.push(total / f64::from(steps.max(1)));
        let done = episode + 1;
        if done % every == 0 || done == config.episodes {
            lockstep.push(compare(done, space, fixed.table(), float.table(), &visits));
            let ratio = greedy_dz(start, space, fixed.table())? / human;
            checkpoints.push(Checkpoint { episode: done, ratio });
        }
        if evaluate_every.is_some_and(|e| done % e == 0) && done < config.episodes {
            let dz = greedy_dz(start, space, fixed.table())?;
            if kept.as_ref().is_none_or(|(best, ..)| dz > *best) {
                kept = Some((dz, done, Box::new(*fixed.table()), Box::new(*float.table())));
            }
        }
        progress(done);
    }
    let seconds = clock.elapsed().as_secs_f64();
    let final_dz = greedy_dz(start, space, fixed.table())?;
    let (machine_dz, kept_episode, kept_fixed, kept_float) = match kept {
        Some((dz, episode, f, d)) if dz > final_dz => (dz, episode, f, d),
        _ => (final_dz, config.episodes, Box::new(*fixed.table()), Box::new(*float.table())),
    };
    Ok(Run {
        config: config.clone(),
        seed,
        space,
        curve,
        fixed: kept_fixed,
        float: kept_float,
        lockstep,
        checkpoints,
        visits,
        machine_dz,
        final_dz,
        kept_episode,
        human_dz: human,
        seconds,
        steps,
    })
}

/// Largest Q difference and greedy agreement of two tables over `space`.
pub fn compare(
    episode: u32,
    space: StateSpace,
    fixed: &FixedTable,
    float: &FloatTable,
    visits: &[u64],
) -> Lockstep {
    let mut max_q_difference = 0.0f64;
    let (mut agree, mut visited, mut visited_agree) = (0usize, 0usize, 0usize);
    for s in 0..space.count() {
        for a in 0..Window::COUNT {
            if let Some(w) = Window::from_index(a) {
                let d = (fixed.value_f64(s, w).unwrap_or(0.0) - float.value_f64(s, w).unwrap_or(0.0)).abs();
                max_q_difference = max_q_difference.max(d);
            }
        }
        let same = fixed.greedy(s) == float.greedy(s);
        agree += usize::from(same);
        if visits.get(s).copied().unwrap_or(0) > 0 {
            visited += 1;
            visited_agree += usize::from(same);
        }
    }
    let share = |n: usize, d: usize| if d == 0 { 1.0 } else { n as f64 / d as f64 };
    Lockstep {
        episode,
        max_q_difference,
        greedy_agreement: share(agree, space.count()),
        visited_states: visited,
        visited_agreement: share(visited_agree, visited),
    }
}
