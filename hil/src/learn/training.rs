//! One training run: the learner of the configuration's controller (the central [`Pair`] or the
//! [`LocalPair`]) trained in the loop on the family's scenes, with its lockstep, checkpoints,
//! kept table and test scores.

use super::{
    driver, eval, human_dz, one_firing, rollout, Central, Checkpoint, Config, ConfigError, ControllerKind,
    EntryVisits, EpisodePlants, Evaluation, LocalPair, Pair, Run, SceneDraws, Tables, TestReport, TrainError,
    CHECKPOINTS,
};
use controller::QTable;
use plant::{BlowUp, Family, Oesophagus};

/// The training run of [`train_from`] and [`train_on`], on the episode plants `plants`.
pub(super) fn train_with<E: EpisodePlants>(
    family: &Family,
    evaluation: &Evaluation,
    config: &Config,
    seed: u64,
    (init, visits): (Option<&Tables>, Option<&EntryVisits>),
    progress: impl FnMut(u32),
    plants: E,
) -> Result<Run, TrainError> {
    // The one place the scenes get the sensor the state reads (training, and so the provenance).
    let family = &config.sensing(family)?;
    if config.controller.is_central() {
        one_firing(family.base())?;
    }
    let sensor = family.base().sensor;
    let sets = [&evaluation.validation, &evaluation.test];
    if sets.iter().flat_map(|set| set.starts.first()).any(|start| start.scene().sensor != sensor) {
        return Err(TrainError::Sensor { state: config.state.clone() });
    }
    let base = Oesophagus::new(family.base())?;
    let rings = base.scene().rings;
    let space = config.validate(rings)?;
    if let Some(t) = init.filter(|t| t.kind() != config.controller) {
        return Err(TrainError::InitKind { table: t.kind(), config: config.controller });
    }
    let run = Training { family, evaluation, config, seed, base: &base };
    let prior = config.prior_visits;
    match config.controller {
        ControllerKind::Central => {
            let pair = match init.and_then(Tables::central) {
                Some(c) => Pair::warm(space, seed, config.episode(0), &c.fixed, &c.float, prior),
                None => Pair::warm(space, seed, config.episode(0), &QTable::new(), &QTable::new(), prior),
            };
            let pair = pair.ok_or(TrainError::SpaceTooLarge { rows: space.count() })?;
            let pair = match visits {
                Some(visits) => pair.with_visits(visits),
                None => pair,
            };
            run.train(pair, progress, plants)
        }
        ControllerKind::Local => {
            let nodes = config.nodes(rings)?;
            let init = init.and_then(Tables::local).map(|l| (&*l.fixed, &*l.float));
            let pair = LocalPair::new(nodes, seed, config.episode(0), init, prior)
                .ok_or(ConfigError::LocalHold { hold: config.hold })?;
            run.train(pair, progress, plants)
        }
    }
}

/// A learner that trains in the loop: the central [`Pair`] or the [`LocalPair`].
trait Trainee: driver::Learner<Error = BlowUp> {
    /// Its tables now.
    fn tables(&self) -> Tables;
    /// Visits per row, given the loop's count by each step's row.
    fn visits(&self, counted: &[u64]) -> Vec<u64>;
    /// The update count of every (row, window) entry (the central learner's; `None` for others).
    fn entry_visits(&self) -> Option<Box<EntryVisits>> {
        None
    }
}

impl Trainee for Pair {
    fn tables(&self) -> Tables {
        Tables::Central(Central {
            space: self.space(),
            fixed: Box::new(*self.fixed()),
            float: Box::new(*self.float()),
        })
    }
    fn visits(&self, counted: &[u64]) -> Vec<u64> {
        counted.to_vec()
    }
    fn entry_visits(&self) -> Option<Box<EntryVisits>> {
        Some(Box::new(*Pair::visits(self)))
    }
}

impl Trainee for LocalPair {
    fn tables(&self) -> Tables {
        Tables::Local(LocalPair::tables(self))
    }
    /// A local step has no one row: the node learner counts its rows' updates.
    fn visits(&self, _counted: &[u64]) -> Vec<u64> {
        LocalPair::visits(self)
    }
}

/// What one training run reads.
struct Training<'a> {
    family: &'a Family,
    evaluation: &'a Evaluation,
    config: &'a Config,
    seed: u64,
    /// The family's base scene at its start.
    base: &'a Oesophagus,
}

impl Training<'_> {
    /// Trains `pair` on the episode plants `plants`, then evaluates.
    fn train<E: EpisodePlants, T: Trainee>(
        &self,
        mut pair: T,
        mut progress: impl FnMut(u32),
        mut plants: E,
    ) -> Result<Run, TrainError> {
        let Training { family, evaluation, config, seed, base: start } = *self;
        let human = human_dz(start)?;
        let validation = &evaluation.validation;
        let validation_human = validation.human_mean();
        let mut scenes = SceneDraws::new(family, seed);
        let steps = start.scene().steps;
        let mut curve = Vec::with_capacity(config.episodes as usize);
        let mut lockstep = Vec::new();
        let mut checkpoints = Vec::new();
        let mut visits = vec![0u64; pair.tables().rows()];
        let every = (config.episodes / CHECKPOINTS).max(1);
        let evaluate_every = config.episodes.checked_div(config.evaluations).map(|e| e.max(1));
        let mut kept: Option<(f64, u32, Tables)> = None;
        let clock = std::time::Instant::now();
        for episode in 0..config.episodes {
            let plant = plants.start(scenes.as_mut().map(SceneDraws::next), start)?;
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
                let tables = pair.tables();
                lockstep.push(tables.lockstep(done, &pair.visits(&visits)));
                let mean_dz = validation.score_of(&tables)?.mean_dz;
                checkpoints.push(Checkpoint { episode: done, ratio: mean_dz / validation_human, mean_dz });
            }
            if evaluate_every.is_some_and(|e| done % e == 0) && done < config.episodes {
                let tables = pair.tables();
                let dz = validation.score_of(&tables)?.mean_dz;
                if kept.as_ref().is_none_or(|(best, ..)| dz > *best) {
                    kept = Some((dz, done, tables));
                }
            }
            progress(done);
        }
        let seconds = clock.elapsed().as_secs_f64();
        // The last episode's plant goes before the evaluations (a LAMMPS plant holds a process).
        drop(plants);
        let (last, rollout) = match config.rollouts {
            0 => (pair.tables(), None),
            n => {
                let (t, r) = rollout::improve(
                    &pair.tables(),
                    family,
                    seed,
                    (n, config.rollout_rows),
                    &pair.visits(&visits),
                )?;
                (t, Some(r))
            }
        };
        let final_dz = last.greedy_dz(start)?;
        let final_validation = if kept.is_some() { validation.score_of(&last)?.mean_dz } else { 0.0 };
        let (kept_episode, tables) = match kept {
            Some((dz, episode, tables)) if dz > final_validation => (episode, tables),
            _ => (config.episodes, last.clone()),
        };
        let machine_dz = tables.greedy_dz(start)?;
        let mut selection = if let (0, Some(r)) = (config.evaluations, &rollout) {
            format!("the final table (no snapshot chosen): the learner's after {}", r.line())
        } else if config.evaluations == 0 {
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
        if let (1.., Some(r)) = (config.evaluations, &rollout) {
            selection += &format!("; the final table is the learner's after {}", r.line());
        }
        let shipped = evaluation.test.score_of(&tables)?;
        let final_table =
            if kept_episode == config.episodes { shipped } else { evaluation.test.score_of(&last)? };
        Ok(Run {
            config: config.clone(),
            seed,
            curve,
            tables,
            lockstep,
            checkpoints,
            visits: pair.visits(&visits),
            entry_visits: pair.entry_visits(),
            family: family.clone(),
            machine_dz,
            final_dz,
            kept_episode,
            human_dz: human,
            selection,
            rollout,
            test: TestReport { shipped, final_table },
            validation_episodes: validation.starts.len(),
            seconds,
            steps,
        })
    }
}
