//! The seed study: one configuration trained from several seeds in parallel,
//! judged on the test set by the mean ratio to the human window.

use crate::learn::eval::{recorded_greedy, recorded_human, Waves};
use crate::learn::{train, Config, EpisodeSet, Evaluation, Run, TrainError};
use crate::motility::EpisodeRecord;
use crate::motility::{Motility, MotilityMeans};
use plant::{Family, Oesophagus};
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicU32, Ordering};

/// Trains `config` once per seed, on a pool of `threads` threads (each run on
/// one core). `progress` gets the total number of episodes done so far. The
/// runs are independent, so the result (in seed order) does not depend on
/// `threads`.
pub fn run_seeds(
    family: &Family,
    evaluation: &Evaluation,
    config: &Config,
    seeds: &[u64],
    threads: usize,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<Run>, StudyError> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads.clamp(1, seeds.len().max(1))).build()?;
    let done = AtomicU32::new(0);
    let runs: Vec<Result<Run, TrainError>> = pool.install(|| {
        seeds
            .par_iter()
            .with_max_len(1)
            .map(|&seed| {
                train(family, evaluation, config, seed, |_| {
                    let total = done.fetch_add(1, Ordering::Relaxed) + 1;
                    progress(u64::from(total));
                })
            })
            .collect()
    });
    // The first failure in seed order, whichever thread met it first.
    Ok(runs.into_iter().collect::<Result<_, _>>()?)
}

/// Why a seed study stopped.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// One seed's training failed.
    #[error(transparent)]
    Train(#[from] TrainError),
    /// The training threads could not be started.
    #[error("cannot start the training threads: {0}")]
    Threads(#[from] rayon::ThreadPoolBuildError),
}

/// One seed's outcome.
#[derive(Clone, Debug, Serialize)]
pub struct SeedRow {
    /// The seed.
    pub seed: u64,
    /// Mean greedy dz of the shipped table on the test set.
    pub machine_dz: f64,
    /// Its ratio to the human window's mean on the same episodes.
    pub ratio: f64,
    /// The smallest dz of the shipped table on the test set.
    pub worst_dz: f64,
    /// Share of test episodes the shipped table propels (dz >= 4.7).
    pub propelled_share: f64,
    /// The final table's test ratio (differs from `ratio` when a snapshot was kept).
    pub final_ratio: f64,
    /// The last validation checkpoint's ratio over the best one's (1: the final table is the best seen).
    pub final_over_best_validation: f64,
    /// Episodes done when the kept table was taken.
    pub kept_episode: u32,
    /// Seconds of training.
    pub seconds: f64,
    /// The greedy window per state name.
    pub policy: std::collections::BTreeMap<String, String>,
    /// Its test ratio over the study's ceiling ([`Study::with_ceiling`]), if searched.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub share_of_ceiling: Option<f64>,
}

/// Bootstrap resamples of the seeds for the IQM's interval.
const BOOTSTRAP_RESAMPLES: usize = 2000;

/// The study's statistics.
#[derive(Clone, Debug, Serialize)]
pub struct Study {
    /// The configuration.
    pub config: Config,
    /// Mean dz of the human window on the test set.
    pub human_dz: f64,
    /// Share of test episodes the human window propels.
    pub human_propelled_share: f64,
    /// Test episodes.
    pub test_episodes: usize,
    /// One row per seed.
    pub seeds: Vec<SeedRow>,
    /// Interquartile mean of the ratios over the seeds ([`super::stats::iqm`]).
    pub iqm: f64,
    /// Its 95% percentile bootstrap interval over the seeds, [lo, hi] ([`super::stats::iqm_interval`]).
    pub iqm_interval: [f64; 2],
    /// Median ratio.
    pub median: f64,
    /// Smallest ratio.
    pub min: f64,
    /// Largest ratio.
    pub max: f64,
    /// Interquartile range of the ratios.
    pub iqr: f64,
    /// Seeds with ratio >= 0.95.
    pub at_least_95: usize,
    /// Seeds with ratio >= 1.
    pub at_least_100: usize,
    /// Seeds whose shipped table propels the bolus from every test episode.
    pub propelled_everywhere: usize,
    /// Episodes per second per core (mean over seeds).
    pub episodes_per_second: f64,
    /// Wall time of the whole study.
    pub wall_seconds: f64,
    /// Threads used.
    pub threads: usize,
    /// The mean wave metrics of the seeds' shipped tables and of the human window, one episode
    /// each from the test set's first start ([`Study::with_waves`]); left out if not measured.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motility: Option<StudyWaves>,
    /// The IQM over every (seed, test episode) pair of the per-episode ratios (an episode's dz
    /// over the human window's mean dz on the test set), as rliable pools runs
    /// ([`Study::with_episodes`]; NaN if not measured).
    pub iqm_pairs: f64,
    /// Its 95% stratified-bootstrap interval (seeds, then episodes within each seed;
    /// [`super::stats::iqm_pooled_interval`], seeded).
    pub iqm_pairs_interval: [f64; 2],
    /// The state space's ceiling on the test set, near the seed table best on validation
    /// ([`study_ceiling`]), or why it was skipped; left out if not asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ceiling: Option<super::optimum::Ceiling>,
    /// The seed whose table the ceiling's climb started from.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ceiling_start_seed: Option<u64>,
}

/// Each run's per-episode ratios on `test`: its shipped table's greedy dz from every start over
/// the human window's mean dz there (their mean is the run's test ratio).
pub fn episode_ratios(runs: &[Run], test: &EpisodeSet) -> Result<Vec<Vec<f64>>, TrainError> {
    let human = test.human_mean();
    runs.par_iter()
        .map(|run| test.starts.iter().map(|s| Ok(run.tables.greedy_dz(s)? / human)).collect())
        .collect()
}

/// The study's ceiling (issue 24), searched once: [`super::optimum::near_table`] from the
/// central seed table with the best validation ratio (the first among equals) on
/// `evaluation`'s sets, and that seed; `None` for local tables. `flags` names the table in the
/// skipped command (`{seed}` stands for the seed).
pub fn study_ceiling(
    runs: &[Run],
    evaluation: &Evaluation,
    flags: &str,
) -> Result<Option<(u64, super::optimum::Ceiling)>, TrainError> {
    let mut best: Option<(&Run, f64)> = None;
    for run in runs {
        let super::Tables::Central(c) = &run.tables else { return Ok(None) };
        let ratio = evaluation.validation.score(c.space, &c.fixed)?.ratio;
        if best.is_none_or(|(_, b)| ratio > b) {
            best = Some((run, ratio));
        }
    }
    let Some((run, _)) = best else { return Ok(None) };
    let super::Tables::Central(c) = &run.tables else { return Ok(None) };
    let flags = flags.replace("{seed}", &run.seed.to_string());
    Ok(Some((run.seed, super::optimum::near_table(c.space, &c.fixed, evaluation, &flags)?)))
}

/// A seed study's wave metrics per policy.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyWaves {
    /// The shipped tables, greedy: the mean over seeds.
    pub learned: MotilityMeans,
    /// The human window (one episode: the same for every seed).
    pub human: MotilityMeans,
}

/// Each run's shipped table (greedy) and the human window, one recorded episode each from the
/// first test start: every seed's map (`seed-N/map.svg`), the study's map of the human window
/// (`map_human.svg`), and their wave metrics (every seed's `summary.json`, [`Study::with_waves`]).
pub struct SeedMaps {
    /// Per run, in run order: a map's file name, its episode and its title (`files::Map`).
    pub learned: Vec<(&'static str, EpisodeRecord, String)>,
    pub human: (&'static str, EpisodeRecord, String),
    pub waves: Vec<Waves>,
}

/// [`SeedMaps`] of `runs` from `start`.
pub fn seed_maps(runs: &[Run], start: &Oesophagus) -> Result<SeedMaps, TrainError> {
    let human_record = recorded_human(start)?;
    let human = Motility::of(&human_record);
    let mut learned = Vec::with_capacity(runs.len());
    let mut waves = Vec::with_capacity(runs.len());
    for run in runs {
        let record = recorded_greedy(&run.tables, start)?;
        waves.push(Waves { learned: Motility::of(&record), human: human.clone() });
        learned.push((
            "map.svg",
            record,
            format!("the shipped table ({} seed {})", run.config.name, run.seed),
        ));
    }
    let human = ("map_human.svg", human_record, format!("human {}", controller::Window::HUMAN));
    Ok(SeedMaps { learned, human, waves })
}

/// The `q`-quantile of sorted `x` (linear interpolation).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    let (a, b) = (sorted.get(lo).copied().unwrap_or(f64::NAN), sorted.get(hi).copied().unwrap_or(f64::NAN));
    a + (b - a) * (pos - lo as f64)
}

impl Study {
    /// The statistics of `runs` (all of one configuration).
    pub fn of(runs: &[Run], wall_seconds: f64, threads: usize) -> Study {
        let mut ratios: Vec<f64> = runs.iter().map(Run::ratio).collect();
        ratios.sort_by(f64::total_cmp);
        let episodes: f64 = runs.iter().map(|r| f64::from(r.config.episodes)).sum();
        let seconds: f64 = runs.iter().map(|r| r.seconds).sum();
        Study {
            config: runs.first().map(|r| r.config.clone()).unwrap_or_else(Config::default_config),
            human_dz: runs.first().map(|r| r.test.shipped.human_mean_dz).unwrap_or(f64::NAN),
            human_propelled_share: runs
                .first()
                .map(|r| r.test.shipped.human_propelled_share)
                .unwrap_or(f64::NAN),
            test_episodes: runs.first().map(|r| r.test.shipped.episodes).unwrap_or(0),
            seeds: runs
                .iter()
                .map(|r| SeedRow {
                    seed: r.seed,
                    machine_dz: r.test.shipped.mean_dz,
                    ratio: r.ratio(),
                    worst_dz: r.test.shipped.worst_dz,
                    propelled_share: r.test.shipped.propelled_share,
                    final_ratio: r.test.final_table.ratio,
                    final_over_best_validation: {
                        let best = r.checkpoints.iter().map(|c| c.mean_dz).fold(f64::MIN, f64::max);
                        r.checkpoints.last().map_or(f64::NAN, |c| c.mean_dz / best)
                    },
                    kept_episode: r.kept_episode,
                    seconds: r.seconds,
                    policy: r.tables.window_policy(),
                    share_of_ceiling: None,
                })
                .collect(),
            iqm: super::stats::iqm(&ratios).unwrap_or(f64::NAN),
            iqm_interval: super::stats::iqm_interval(&ratios, BOOTSTRAP_RESAMPLES)
                .map_or([f64::NAN; 2], |(lo, hi)| [lo, hi]),
            median: quantile(&ratios, 0.5),
            min: ratios.first().copied().unwrap_or(f64::NAN),
            max: ratios.last().copied().unwrap_or(f64::NAN),
            iqr: quantile(&ratios, 0.75) - quantile(&ratios, 0.25),
            at_least_95: ratios.iter().filter(|&&r| r >= 0.95).count(),
            at_least_100: ratios.iter().filter(|&&r| r >= 1.0).count(),
            propelled_everywhere: runs.iter().filter(|r| r.test.shipped.propelled_share >= 1.0).count(),
            episodes_per_second: if seconds > 0.0 { episodes / seconds } else { f64::NAN },
            wall_seconds,
            threads,
            motility: None,
            iqm_pairs: f64::NAN,
            iqm_pairs_interval: [f64::NAN; 2],
            ceiling: None,
            ceiling_start_seed: None,
        }
    }

    /// The study with the IQM over (seed, episode) pairs of `ratios` (from [`episode_ratios`])
    /// and its stratified-bootstrap interval.
    pub fn with_episodes(mut self, ratios: &[Vec<f64>]) -> Study {
        self.iqm_pairs = super::stats::iqm_pooled(ratios).unwrap_or(f64::NAN);
        self.iqm_pairs_interval =
            super::stats::iqm_pooled_interval(ratios, BOOTSTRAP_RESAMPLES, super::stats::BOOTSTRAP_SEED)
                .map_or([f64::NAN; 2], |(lo, hi)| [lo, hi]);
        self
    }

    /// The study with its ceiling (from [`study_ceiling`]) and every seed's share of it.
    pub fn with_ceiling(mut self, ceiling: Option<(u64, super::optimum::Ceiling)>) -> Study {
        if let Some((seed, ceiling)) = ceiling {
            let top = ceiling.test_ratio();
            for s in &mut self.seeds {
                s.share_of_ceiling = top.map(|t| s.ratio / t);
            }
            (self.ceiling, self.ceiling_start_seed) = (Some(ceiling), Some(seed));
        }
        self
    }

    /// The study with the means of `waves` (from [`seed_maps`]; none: left as it was).
    pub fn with_waves(mut self, waves: &[Waves]) -> Study {
        if let Some(first) = waves.first() {
            self.motility = Some(StudyWaves {
                learned: MotilityMeans::of(waves.iter().map(|w| &w.learned)),
                human: MotilityMeans::of([&first.human]),
            });
        }
        self
    }

    /// The study as a Markdown table with its statistics.
    pub fn markdown(&self) -> String {
        let c = &self.config;
        let mut out = format!(
            "Seed study of `{}` (state {}, update {}, alpha {} -> {}, gamma {}, {} episodes, epsilon {} -> 0 over {:.0}%)\n\n\
             test set: {} episodes; human window: mean dz {:.4}, propelled from {:.1}%\n\n\
             | seed | test ratio | mean dz | worst dz | propelled | kept at episode | final table's ratio | validation final / best | policy |\n\
             |---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
            c.name, c.state, c.update, c.alpha, c.alpha_end, c.gamma, c.episodes, c.epsilon_start, c.decay * 100.0,
            self.test_episodes, self.human_dz, 100.0 * self.human_propelled_share
        );
        for s in &self.seeds {
            let policy: Vec<&str> = s.policy.values().map(String::as_str).collect();
            out += &format!(
                "| {} | {:.4} | {:.4} | {:.2} | {:.3} | {} | {:.4} | {:.4} | {} |\n",
                s.seed,
                s.ratio,
                s.machine_dz,
                s.worst_dz,
                s.propelled_share,
                s.kept_episode,
                s.final_ratio,
                s.final_over_best_validation,
                policy.join(" ")
            );
        }
        out += &format!(
            "\nIQM {:.4} (95% bootstrap interval over seeds {:.4} - {:.4}); median {:.4}, min {:.4}, max {:.4}, IQR {:.4}; {} of {} seeds >= 0.95, {} >= 1.00; \
             {} propel from every test episode\n\n\
             {:.0} episodes/s per core, {:.1} s wall on {} threads\n",
            self.iqm,
            self.iqm_interval[0],
            self.iqm_interval[1],
            self.median,
            self.min,
            self.max,
            self.iqr,
            self.at_least_95,
            self.seeds.len(),
            self.at_least_100,
            self.propelled_everywhere,
            self.episodes_per_second,
            self.wall_seconds,
            self.threads
        );
        if self.iqm_pairs.is_finite() {
            out += &format!(
                "\nIQM over the {} (seed, test episode) pairs {:.4} (95% stratified bootstrap over seeds and episodes {:.4} - {:.4}); performance profile: profile.svg\n",
                self.seeds.len() * self.test_episodes,
                self.iqm_pairs,
                self.iqm_pairs_interval[0],
                self.iqm_pairs_interval[1]
            );
        }
        if let Some(c) = &self.ceiling {
            let state = c.line(&self.config.state.to_string());
            let from = self.ceiling_start_seed.map_or(String::new(), |s| {
                format!(" (climbed from seed {s}'s table, the best on validation)")
            });
            out += &format!("\nceiling {state}{from}\n");
            let shares: Vec<String> = self
                .seeds
                .iter()
                .filter_map(|s| Some(format!("{} {:.3}", s.seed, s.share_of_ceiling?)))
                .collect();
            if !shares.is_empty() {
                out += &format!("share of the ceiling per seed: {}\n", shares.join(", "));
            }
        }
        if let Some(m) = &self.motility {
            out += &format!(
                "\nwave metrics on the first test start: learned {}; human {}\n",
                m.learned, m.human
            );
        }
        out
    }
}
