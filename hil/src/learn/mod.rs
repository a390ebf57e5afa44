//! Learner configurations and one training run in the loop.
//!
//! The fixed-point (I8F24) controller is the learner that trains: it decides
//! every window (epsilon-greedy) and its table is what gets exported. An f64
//! controller follows it in lockstep on the very same transitions (the
//! reference learner of `verify`); the two are one [`Pair`] on the bus. Both
//! only see sensor words and rewards.

pub mod config;
pub mod driver;
pub mod eval;
pub mod files;
pub mod pair;
pub mod study;
pub mod verify;

pub use config::{
    config_names, one_firing, Config, ConfigError, ConfigFileError, EpisodePlan, Overrides, ScheduleKind,
    SeveralFiring, StateKind, Update,
};
pub use eval::{EpisodeSet, Evaluation, Protocol, Score};
pub use pair::Pair;

use crate::sil::policy::FixedPolicy;
use crate::sil::{run_episode, BusController};
use controller::rand_core::SeedableRng;
use controller::{
    Controller, DefaultFixed, QTable, QValue, SensorWord, StateSpace, Step, Window, MAX_STATES,
};
use plant::{BlowUp, Family, Oesophagus, Plant, PlantError, Scene};
use rand_pcg::Pcg32;
use serde::Serialize;

/// The fixed-point table that trains (and runs on target).
pub type FixedTable = QTable<DefaultFixed, MAX_STATES>;
/// The f64 reference table.
pub type FloatTable = QTable<f64, MAX_STATES>;

/// Why a training run or a greedy episode could not run.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The configuration does not fit the scene or is out of range.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The state space has more rows than a table holds.
    #[error("the state space ({rows} rows) does not fit the table ({MAX_STATES} rows)")]
    SpaceTooLarge {
        /// Rows of the state space.
        rows: usize,
    },
    /// The evaluation sets were drawn with another sensor than the one the state reads.
    #[error(
        "state {state}: the evaluation sets were drawn without the sensor it reads (sensor = \"side\" for a side state); draw them with Config::evaluation"
    )]
    Sensor {
        /// The state encoding.
        state: StateKind,
    },
    /// The scenes cannot take the configuration's sensor.
    #[error(transparent)]
    Scene(#[from] plant::SceneError),
    /// The scenes fire several neurons at once; a central table reads one.
    #[error(transparent)]
    SeveralFiring(#[from] SeveralFiring),
    /// The plant blew up.
    #[error(transparent)]
    BlowUp(#[from] BlowUp),
    /// A scene of the family has no valid start.
    #[error(transparent)]
    Plant(#[from] PlantError),
    /// The LAMMPS plant could not be set up.
    #[error(transparent)]
    Lammps(#[from] plant::lammps::LammpsError),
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
    type Error = BlowUp;

    fn step(&mut self, sensor: &SensorWord, _reward: f64) -> Result<Step, BlowUp> {
        Ok(self.controller.greedy_step(*sensor))
    }

    fn end(&mut self, _sensor: SensorWord, _reward: f64) -> Result<(), BlowUp> {
        self.controller.reset();
        Ok(())
    }
}

/// Final dz of one greedy episode of `table` from `start`.
pub fn greedy_dz<V: QValue>(
    start: &Oesophagus,
    space: StateSpace,
    table: &QTable<V, MAX_STATES>,
) -> Result<f64, TrainError> {
    let mut plant = start.clone();
    let mut greedy = Greedy::new(space, table).ok_or(TrainError::SpaceTooLarge { rows: space.count() })?;
    Ok(run_episode(&mut plant, &mut greedy, |_| {})?.final_dz)
}

/// Final dz of the human window from `start`.
pub fn human_dz(start: &Oesophagus) -> Result<f64, BlowUp> {
    let mut plant = start.clone();
    let rings = plant.scene().rings;
    Ok(run_episode(&mut plant, &mut FixedPolicy::Window(Window::HUMAN).on(rings), |_| {})?.final_dz)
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

/// A greedy evaluation on the validation set during training.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Checkpoint {
    /// Episodes done.
    pub episode: u32,
    /// Mean greedy dz of the fixed table over the human window's, on the validation set.
    pub ratio: f64,
    /// Mean greedy dz of the fixed table on the validation set.
    pub mean_dz: f64,
}

/// The shipped and the final table on the test set.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TestReport {
    /// The table shipped (exported).
    pub shipped: Score,
    /// The table at the end of training (the shipped one unless a snapshot was chosen).
    pub final_table: Score,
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
    /// The scenes trained on (a fixed family: one scene).
    pub family: Family,
    /// Greedy final dz of the kept fixed table from the family's base scene.
    pub machine_dz: f64,
    /// Greedy final dz of the table at the end of training, same scene.
    pub final_dz: f64,
    /// Episodes done when the kept table was taken.
    pub kept_episode: u32,
    /// Greedy final dz of the human window, same scene.
    pub human_dz: f64,
    /// How the shipped table was chosen (never with the test set).
    pub selection: String,
    /// The shipped and the final table on the test set.
    pub test: TestReport,
    /// Episodes of the validation set.
    pub validation_episodes: usize,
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
    /// The shipped table's mean ratio to the human window on the test set.
    pub fn ratio(&self) -> f64 {
        self.test.shipped.ratio
    }
}

/// How many lockstep/greedy checkpoints a run records.
pub const CHECKPOINTS: u32 = 20;

/// Trains `config` with `seed` on scenes drawn from `family` (one per
/// episode, from an RNG seeded by `seed ^ TRAIN_SCENE_SALT`, so the draws do
/// not depend on the exploration), evaluated on `evaluation`'s sets.
/// `progress` is called after every episode with the number done.
pub fn train(
    family: &Family,
    evaluation: &Evaluation,
    config: &Config,
    seed: u64,
    progress: impl FnMut(u32),
) -> Result<Run, TrainError> {
    train_from(family, evaluation, config, seed, None, progress)
}

/// [`train`] with the learners starting from `init` (fixed-point and f64 tables over the
/// config's space, e.g. a `q_table.json`) instead of zeros, when given. One native plant runs
/// every training episode, restarted for each episode's scene ([`Oesophagus::restart`]: the
/// plant `Oesophagus::new` builds, without building it).
pub fn train_from(
    family: &Family,
    evaluation: &Evaluation,
    config: &Config,
    seed: u64,
    init: Option<(&FixedTable, &FloatTable)>,
    progress: impl FnMut(u32),
) -> Result<Run, TrainError> {
    train_with(family, evaluation, config, seed, init, progress, Restarted(None))
}

/// [`train_from`] with the training episodes run on the plant `episode_plant` makes from each
/// episode's native start (e.g. LAMMPS on the start's export; `Ok` runs the native start itself,
/// built anew each episode, which [`train_from`] avoids). The greedy evaluations (validation,
/// test, the base scene) run on the native plant.
pub fn train_on<P: Plant>(
    family: &Family,
    evaluation: &Evaluation,
    config: &Config,
    seed: u64,
    init: Option<(&FixedTable, &FloatTable)>,
    progress: impl FnMut(u32),
    episode_plant: impl FnMut(Oesophagus) -> Result<P, TrainError>,
) -> Result<Run, TrainError> {
    let plants = Mapped { make: episode_plant, plant: None };
    train_with(family, evaluation, config, seed, init, progress, plants)
}

/// Where the training episodes' plants come from.
trait EpisodePlants {
    type Plant: Plant;

    /// The plant of the next episode, at the start of `scene` (`None`: a
    /// fixed family's episode, whose start is `base`).
    fn start(&mut self, scene: Option<&Scene>, base: &Oesophagus) -> Result<&mut Self::Plant, TrainError>;
}

/// One native plant for the whole run, restarted for every episode.
struct Restarted(Option<Oesophagus>);

impl EpisodePlants for Restarted {
    type Plant = Oesophagus;

    fn start(&mut self, scene: Option<&Scene>, base: &Oesophagus) -> Result<&mut Oesophagus, TrainError> {
        let Some(scene) = scene else {
            return Ok(self.0.insert(base.clone()));
        };
        let plant = match self.0.take() {
            Some(mut plant) => {
                plant.restart(scene)?;
                plant
            }
            None => Oesophagus::new(scene)?,
        };
        Ok(self.0.insert(plant))
    }
}

/// The plant `make` maps each episode's native start into.
struct Mapped<F, P> {
    make: F,
    plant: Option<P>,
}

impl<P: Plant, F: FnMut(Oesophagus) -> Result<P, TrainError>> EpisodePlants for Mapped<F, P> {
    type Plant = P;

    fn start(&mut self, scene: Option<&Scene>, base: &Oesophagus) -> Result<&mut P, TrainError> {
        let start = match scene {
            Some(scene) => Oesophagus::new(scene)?,
            None => base.clone(),
        };
        // The previous episode's plant goes first (a LAMMPS plant holds a process).
        self.plant = None;
        Ok(self.plant.insert((self.make)(start)?))
    }
}

/// The training run of [`train_from`] and [`train_on`], on the episode plants `plants`.
fn train_with<E: EpisodePlants>(
    family: &Family,
    evaluation: &Evaluation,
    config: &Config,
    seed: u64,
    init: Option<(&FixedTable, &FloatTable)>,
    mut progress: impl FnMut(u32),
    mut plants: E,
) -> Result<Run, TrainError> {
    // The one place the scenes get the sensor the state reads (training, and so the provenance).
    let family = &config.sensing(family)?;
    one_firing(family.base())?;
    let sensor = family.base().sensor;
    let sets = [&evaluation.validation, &evaluation.test];
    if sets.iter().flat_map(|set| set.starts.first()).any(|start| start.scene().sensor != sensor) {
        return Err(TrainError::Sensor { state: config.state.clone() });
    }
    let base = Oesophagus::new(family.base())?;
    let start = &base;
    let rings = start.scene().rings;
    let space = config.validate(rings)?;
    let human = human_dz(start)?;
    let validation = &evaluation.validation;
    let validation_human = validation.human_mean();
    let mut scenes = training_scenes(family, seed);
    let pair = match init {
        Some((fixed, float)) => Pair::warm(space, seed, config.episode(0), fixed, float),
        None => Pair::new(space, seed, config.episode(0)),
    };
    let mut pair = pair.ok_or(TrainError::SpaceTooLarge { rows: space.count() })?;
    let steps = start.scene().steps;
    let mut curve = Vec::with_capacity(config.episodes as usize);
    let mut lockstep = Vec::new();
    let mut checkpoints = Vec::new();
    let mut visits = vec![0u64; space.count()];
    let every = (config.episodes / CHECKPOINTS).max(1);
    let evaluate_every = config.episodes.checked_div(config.evaluations).map(|e| e.max(1));
    let mut kept: Option<(f64, u32, Box<FixedTable>, Box<FloatTable>)> = None;
    let clock = std::time::Instant::now();
    for episode in 0..config.episodes {
        let scene = scenes.as_mut().map(|draws| draws.next().unwrap_or_else(|| family.base().clone()));
        let plant = plants.start(scene.as_ref(), start)?;
        let mut total = 0.0;
        driver::run_planned(config, episode, true, plant, &mut pair, |moment| {
            if let Some(step) = moment.step {
                if let Some(v) = visits.get_mut(step.state) {
                    *v += 1;
                }
                total += moment.reward;
            }
        })?;
        curve.push(total / f64::from(steps.max(1)));
        let done = episode + 1;
        if done % every == 0 || done == config.episodes {
            lockstep.push(compare(done, space, pair.fixed(), pair.float(), &visits));
            let mean_dz = validation.score(space, pair.fixed())?.mean_dz;
            checkpoints.push(Checkpoint { episode: done, ratio: mean_dz / validation_human, mean_dz });
        }
        if evaluate_every.is_some_and(|e| done % e == 0) && done < config.episodes {
            let dz = validation.score(space, pair.fixed())?.mean_dz;
            if kept.as_ref().is_none_or(|(best, ..)| dz > *best) {
                kept = Some((dz, done, Box::new(*pair.fixed()), Box::new(*pair.float())));
            }
        }
        progress(done);
    }
    let seconds = clock.elapsed().as_secs_f64();
    // The last episode's plant goes before the evaluations (a LAMMPS plant holds a process).
    drop(plants);
    let final_dz = greedy_dz(start, space, pair.fixed())?;
    let final_validation = if kept.is_some() { validation.score(space, pair.fixed())?.mean_dz } else { 0.0 };
    let (kept_episode, kept_fixed, kept_float) = match kept {
        Some((dz, episode, f, d)) if dz > final_validation => (episode, f, d),
        _ => (config.episodes, Box::new(*pair.fixed()), Box::new(*pair.float())),
    };
    let machine_dz = greedy_dz(start, space, &kept_fixed)?;
    let selection = if config.evaluations == 0 {
        "the final table (no snapshot chosen)".to_string()
    } else {
        format!(
            "the best of {} greedy evaluations on the validation set ({} episodes, seed {:#x}) and the \
             final table, by mean dz: episode {kept_episode}",
            config.evaluations,
            validation.starts.len(),
            eval::VALIDATION_SEED
        )
    };
    let shipped = evaluation.test.score(space, &kept_fixed)?;
    let final_table =
        if kept_episode == config.episodes { shipped } else { evaluation.test.score(space, pair.fixed())? };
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
        family: family.clone(),
        machine_dz,
        final_dz,
        kept_episode,
        human_dz: human,
        selection,
        test: TestReport { shipped, final_table },
        validation_episodes: validation.starts.len(),
        seconds,
        steps,
    })
}

/// The scenes of run `seed`'s training episodes, one per episode, drawn from
/// an RNG seeded with `seed ^ TRAIN_SCENE_SALT` (so they do not depend on
/// the exploration); `None` for a fixed family (every episode is its scene).
pub fn training_scenes(family: &Family, seed: u64) -> Option<impl Iterator<Item = plant::Scene> + '_> {
    let mut rng = Pcg32::seed_from_u64(seed ^ eval::TRAIN_SCENE_SALT);
    (!family.is_fixed()).then(move || std::iter::repeat_with(move || family.draw(&mut rng)))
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
