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
pub mod optimum;
pub mod pair;
pub mod rollout;
pub mod stats;
pub mod study;
pub mod tables;
mod training;
pub mod verify;

pub use config::{
    config_names, one_firing, Config, ConfigError, ConfigFileError, ControllerKind, EpisodePlan, Overrides,
    RolloutRows, ScheduleKind, SeveralFiring, StateKind, Update,
};
pub use eval::{EpisodeSet, Evaluation, Protocol, Score};
pub use pair::{LocalPair, Pair};
pub use tables::{Central, Local, NodeFixed, NodeFloat, NodeGreedy, Tables};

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
    /// An episode's LAMMPS plant could not be opened (its export, or the coupling file's deck).
    #[error(transparent)]
    LammpsPlant(#[from] Box<crate::lammps::LammpsRunError>),
    /// A local table on a tube it cannot run on.
    #[error("a local table runs on a tube of 5 to {} rings; the scene has {rings}", controller::MAX_RINGS)]
    LocalRings {
        /// The scene's rings.
        rings: u32,
    },
    /// A starting table of the other controller.
    #[error("the starting table is a {table} table; the configuration trains a {config} controller (controller = \"{config}\")")]
    InitKind {
        /// The starting table's controller.
        table: ControllerKind,
        /// The configuration's.
        config: ControllerKind,
    },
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
    /// Mean reward per step of each training episode (the learning curve).
    pub curve: Vec<f64>,
    /// The trained fixed-point table (the kept one) and the f64 table trained in lockstep on the
    /// same transitions, with their rows.
    pub tables: Tables,
    /// Fixed vs float over training.
    pub lockstep: Vec<Lockstep>,
    /// Greedy ratio over training.
    pub checkpoints: Vec<Checkpoint>,
    /// Visits per row.
    pub visits: Vec<u64>,
    /// The central learner's update count of every (row, window) entry at the end (the
    /// visits rate's counts; `None` for the local learner): what [`train_continued`] takes.
    pub entry_visits: Option<Box<EntryVisits>>,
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
    /// What the rollout pass did, if the configuration asks for one (`rollouts`).
    pub rollout: Option<rollout::Rollout>,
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

    /// The central tables, if the run trained the central controller.
    pub fn central(&self) -> Option<&Central> {
        self.tables.central()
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
    init: Option<&Tables>,
    progress: impl FnMut(u32),
) -> Result<Run, TrainError> {
    training::train_with(family, evaluation, config, seed, (init, None), progress, Restarted(None))
}

/// The update counts of a central table's entries, `[row][window]`, saturating at `u16::MAX`.
pub type EntryVisits = [[u16; controller::ACTIONS]; MAX_STATES];

/// [`train_from`] from `init` with its entries' update counts `visits` too (a central run's
/// [`Run::entry_visits`]): the visits rate goes on where that run left it, as if the run had
/// gone on (the exploration RNG and the schedules start afresh). The local learner ignores
/// `visits`.
pub fn train_continued(
    family: &Family,
    evaluation: &Evaluation,
    config: &Config,
    seed: u64,
    (init, visits): (&Tables, &EntryVisits),
    progress: impl FnMut(u32),
) -> Result<Run, TrainError> {
    training::train_with(
        family,
        evaluation,
        config,
        seed,
        (Some(init), Some(visits)),
        progress,
        Restarted(None),
    )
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
    init: Option<&Tables>,
    progress: impl FnMut(u32),
    episode_plant: impl FnMut(Oesophagus) -> Result<P, TrainError>,
) -> Result<Run, TrainError> {
    let plants = Mapped { make: episode_plant, plant: None };
    training::train_with(family, evaluation, config, seed, (init, None), progress, plants)
}

/// Where the training episodes' plants come from.
pub(crate) trait EpisodePlants {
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
            // Back to the start in the plant's own buffers.
            match &mut self.0 {
                Some(plant) => plant.clone_from(base),
                None => self.0 = Some(base.clone()),
            }
            return Ok(self.0.get_or_insert_with(|| base.clone()));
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

/// The scenes of run `seed`'s training episodes, one per episode, drawn from
/// an RNG seeded with `seed ^ TRAIN_SCENE_SALT` (so they do not depend on
/// the exploration); `None` for a fixed family (every episode is its scene).
pub fn training_scenes(family: &Family, seed: u64) -> Option<impl Iterator<Item = plant::Scene> + '_> {
    let mut rng = Pcg32::seed_from_u64(seed ^ eval::TRAIN_SCENE_SALT);
    (!family.is_fixed()).then(move || std::iter::repeat_with(move || family.draw(&mut rng)))
}

/// The scenes of [`training_scenes`], each drawn into one scene in its buffers (a training run
/// allocates no scene per episode).
struct SceneDraws<'a> {
    family: &'a Family,
    rng: Pcg32,
    scene: Scene,
}

impl<'a> SceneDraws<'a> {
    /// The draws of run `seed` from `family`; `None` for a fixed family.
    fn new(family: &'a Family, seed: u64) -> Option<SceneDraws<'a>> {
        let rng = Pcg32::seed_from_u64(seed ^ eval::TRAIN_SCENE_SALT);
        (!family.is_fixed()).then(|| SceneDraws { family, rng, scene: family.base().clone() })
    }

    /// The next episode's scene.
    fn next(&mut self) -> &Scene {
        self.family.draw_into(&mut self.rng, &mut self.scene);
        &self.scene
    }
}

/// Largest Q difference and greedy agreement of two tables over `space`.
pub fn compare(
    episode: u32,
    space: StateSpace,
    fixed: &FixedTable,
    float: &FloatTable,
    visits: &[u64],
) -> Lockstep {
    let rows = (0..space.count()).map(|s| {
        let d = (0..Window::COUNT).filter_map(Window::from_index).fold(0.0f64, |d, w| {
            d.max((fixed.value_f64(s, w).unwrap_or(0.0) - float.value_f64(s, w).unwrap_or(0.0)).abs())
        });
        (d, fixed.greedy(s) == float.greedy(s))
    });
    Lockstep::of(episode, rows, visits)
}

impl Lockstep {
    /// The lockstep of rows given as (largest |Q_fixed - Q_float|, greedy actions agree), in row
    /// order, with `visits` per row.
    pub fn of(episode: u32, rows: impl Iterator<Item = (f64, bool)>, visits: &[u64]) -> Lockstep {
        let mut max_q_difference = 0.0f64;
        let (mut count, mut agree, mut visited, mut visited_agree) = (0usize, 0usize, 0usize, 0usize);
        for (s, (d, same)) in rows.enumerate() {
            max_q_difference = max_q_difference.max(d);
            count += 1;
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
            greedy_agreement: share(agree, count),
            visited_states: visited,
            visited_agreement: share(visited_agree, visited),
        }
    }
}
