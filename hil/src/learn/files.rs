//! What `peristalsis train` writes: one run's files, or a seed study's.

use crate::learn::eval::Waves;
use crate::learn::study::Study;
use crate::learn::Run;
use crate::motility::Motility;
use crate::output::{json, OutputError, Results};
use crate::table::TableFile;
use crate::viz::plots::{bin_size, binned, curve_rows, draw_learning, Band, GreedyCurves};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// `summary.json` of one training run.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// The shipped and the final table on the test set (mean ratio to the
    /// human window, worst episode, propelled share).
    pub test: crate::learn::TestReport,
    /// The test set: episodes and the seed they are drawn from.
    pub test_set: SetInfo,
    /// The validation set (learning curve; snapshot choice if any).
    pub validation_set: SetInfo,
    /// How the shipped table was chosen (never with the test set).
    pub selection: String,
    /// Greedy final dz of the shipped (fixed-point) table from the base
    /// scene (the paper's start unless the scene says otherwise).
    pub machine_dz: f64,
    /// Greedy final dz of the human window [1 1 0 0 0] from the base scene.
    pub human_dz: f64,
    /// machine_dz / human_dz (one episode: the test set's ratio is the figure to trust).
    pub ratio: f64,
    /// Greedy final dz of the table at the end of training from the base
    /// scene (the shipped one may be an earlier snapshot, see `settings.evaluations`).
    pub final_dz: f64,
    /// final_dz / human_dz.
    pub final_ratio: f64,
    /// Episodes done when the kept table was taken.
    pub kept_episode: u32,
    /// The scenes trained on and the build (as in q_table.json).
    pub provenance: crate::table::Provenance,
    /// The configuration's name.
    pub config: String,
    /// The configuration in full.
    pub settings: crate::learn::Config,
    /// The exploration seed.
    pub seed: u64,
    /// The greedy window per state name.
    pub policy: BTreeMap<String, String>,
    /// States whose greedy window is not the human one (visited states only), by row label ("dwell 8-31").
    pub differs_from_human: BTreeMap<String, String>,
    /// Visits per state over training.
    pub visits: BTreeMap<String, u64>,
    /// Greedy ratio at checkpoints over training.
    pub checkpoints: Vec<crate::learn::Checkpoint>,
    /// Fixed vs f64 lockstep learner at the end of training.
    pub lockstep: Option<crate::learn::Lockstep>,
    /// Seconds of training.
    pub train_seconds: f64,
    /// Training episodes per second (one core).
    pub episodes_per_second: f64,
    /// Files written.
    pub files: Vec<String>,
    /// The wave metrics of the shipped table and the human window on the test set's first start
    /// (the maps'); left out where no maps are drawn (a sweep's runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motility: Option<Waves>,
    /// The state space's ceiling near the shipped table (`train`, one central run: `status`
    /// `found` with its figures, or `skipped` past [`crate::learn::optimum::NEAR_TABLE_MAX_ROWS`]
    /// searched rows, with the command that searches it); left out elsewhere and in older files.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ceiling: Option<crate::learn::optimum::Ceiling>,
    /// The rollout pass after the last episode (setting `rollouts`); left out without one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rollout: Option<crate::learn::rollout::Rollout>,
}

/// An evaluation set: how many episodes, drawn from which seed.
#[derive(Clone, Debug, Serialize)]
pub struct SetInfo {
    /// Episodes (1 for a fixed scene).
    pub episodes: usize,
    /// The seed of its draws (unused by training and by the other set).
    pub seed: String,
}

fn write(
    results: &mut Results,
    dir: &Path,
    name: &str,
    text: &str,
    files: &mut Vec<String>,
) -> Result<(), OutputError> {
    let path = results.write(&dir.join(name), text.as_bytes())?;
    files.push(path.display().to_string());
    Ok(())
}

/// Stages `rows` as the CSV file `dir/name` in `results`.
fn write_csv<R: serde::Serialize>(
    results: &mut Results,
    dir: &Path,
    name: &str,
    rows: impl IntoIterator<Item = R>,
    files: &mut Vec<String>,
) -> Result<(), OutputError> {
    let text = crate::output::csv(&results.dir().join(dir).join(name), rows)?;
    write(results, dir, name, &text, files)
}

/// A map file of `train`: its name, the episode, the policy that ran it.
pub type Map = (&'static str, crate::motility::EpisodeRecord, String);

/// `map.svg` (the shipped table, greedy) and `map_human.svg` (the human window): one episode of
/// each from `start` (a test start).
pub fn episode_maps(run: &Run, start: &plant::Oesophagus) -> Result<[Map; 2], crate::learn::TrainError> {
    let shipped = crate::learn::eval::recorded_greedy(&run.tables, start)?;
    let human = crate::learn::eval::recorded_human(start)?;
    Ok([
        ("map.svg", shipped, format!("the shipped table ({} seed {})", run.config.name, run.seed)),
        ("map_human.svg", human, format!("human {}", controller::Window::HUMAN)),
    ])
}

/// The wave metrics of `maps`' two episodes (from [`episode_maps`]).
pub fn waves(maps: &[Map; 2]) -> Waves {
    Waves { learned: Motility::of(&maps[0].1), human: Motility::of(&maps[1].1) }
}

/// Stages `maps` into `dir` with the run's other files; listed in no other file, so those stay
/// as they were without them.
pub fn write_maps(results: &mut Results, dir: &Path, maps: &[Map]) -> Result<(), OutputError> {
    for (name, record, policy) in maps {
        // Named in errors by its place in the stage, as the other files are.
        let svg = crate::viz::map::map_svg(&results.staging().join(dir).join(name), record, policy)?;
        results.write(&dir.join(name), svg.as_bytes())?;
    }
    Ok(())
}

/// Stages a run's learning curve, table and summary (with `motility`, if measured) in
/// `results`, under `dir` (relative to it; empty: at its top).
pub fn write_run(
    results: &mut Results,
    dir: &Path,
    run: &Run,
    rings: u32,
    motility: Option<&Waves>,
    ceiling: Option<&crate::learn::optimum::Ceiling>,
) -> Result<Summary, OutputError> {
    let mut files = Vec::new();
    write_csv(results, dir, "learning_curve.csv", curve_rows(&run.curve), &mut files)?;
    let bin = bin_size(run.curve.len(), 200);
    let svg = results.stage(&dir.join("learning_curve.svg"))?;
    let greedy = GreedyCurves::of(std::slice::from_ref(run));
    let title = format!(
        "{} seed {}: shipped table {:.3} of human on validation (plotted), {:.3} on test",
        run.config.name,
        run.seed,
        greedy.shipped_ratio(),
        run.ratio()
    );
    draw_learning(&svg, &title, &greedy, bin, &binned(&run.curve, bin), None)?;
    files.push(results.dir().join(dir).join("learning_curve.svg").display().to_string());
    let table = TableFile::new(&run.config, run.seed, &run.family, rings, &run.tables);
    write(results, dir, "q_table.json", &json(&dir.join("q_table.json"), &table)?, &mut files)?;
    write(results, dir, "q_table.rs", &table.rust_source(), &mut files)?;
    write(results, dir, "q_policy.rs", &table.policy_source_for(&run.tables), &mut files)?;
    let policy = run.tables.policy_map();
    let names = run.tables.state_names();
    let visits: BTreeMap<String, u64> = names.iter().cloned().zip(run.visits.iter().copied()).collect();
    let human = run.tables.human_policy();
    // Keyed by the row's label with its dwell range ("dwell 8-31"), for people to read.
    let labels: BTreeMap<String, String> = names.iter().cloned().zip(run.tables.state_labels()).collect();
    let differs_from_human = names
        .iter()
        .zip(&human)
        .filter_map(|(s, h)| {
            let w = policy.get(s)?;
            (w != h && s.as_str() != "none" && visits.get(s).copied().unwrap_or(0) > 0)
                .then(|| (labels.get(s).unwrap_or(s).clone(), w.clone()))
        })
        .collect();
    let set = |episodes, seed| SetInfo { episodes, seed: format!("{seed:#x}") };
    let mut summary = Summary {
        test: run.test,
        test_set: set(run.test.shipped.episodes, crate::learn::eval::TEST_SEED),
        validation_set: set(run.validation_episodes, crate::learn::eval::VALIDATION_SEED),
        selection: run.selection.clone(),
        provenance: crate::table::Provenance::of(&run.family),
        machine_dz: run.machine_dz,
        human_dz: run.human_dz,
        ratio: run.machine_dz / run.human_dz,
        final_dz: run.final_dz,
        final_ratio: run.final_dz / run.human_dz,
        kept_episode: run.kept_episode,
        config: run.config.name.clone(),
        settings: run.config.clone(),
        seed: run.seed,
        policy,
        differs_from_human,
        visits,
        checkpoints: run.checkpoints.clone(),
        lockstep: run.lockstep.last().copied(),
        train_seconds: run.seconds,
        episodes_per_second: f64::from(run.config.episodes) / run.seconds.max(1e-12),
        files,
        motility: motility.cloned(),
        ceiling: ceiling.cloned(),
        rollout: run.rollout.clone(),
    };
    summary.files.push(results.dir().join(dir).join("summary.json").display().to_string());
    write(results, dir, "summary.json", &json(&dir.join("summary.json"), &summary)?, &mut Vec::new())?;
    Ok(summary)
}

/// The `q_table.json` of every `seed-N/` run of a seed study in `dir` ([`write_study`]), by seed.
pub fn seed_tables(dir: &Path) -> std::io::Result<Vec<(u64, std::path::PathBuf)>> {
    let mut found: Vec<(u64, std::path::PathBuf)> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter_map(|p| {
            let seed = p.file_name()?.to_str()?.strip_prefix("seed-")?.parse().ok()?;
            Some((seed, p.join("q_table.json")))
        })
        .filter(|(_, p)| p.exists())
        .collect();
    found.sort();
    Ok(found)
}

/// Stratified resamples of the performance profile's band.
const PROFILE_RESAMPLES: usize = 1000;

/// Stages the seed study in `results`: `seed_study.json`, `seed_study.md`,
/// the curve band (`learning_curve_seeds.csv`, `.svg`), the performance profile of
/// `ratios` (each run's per-episode test ratios, [`crate::learn::study::episode_ratios`]; none:
/// not drawn) as `profile.svg`, and each seed's run under `seed-N/` (with its `waves`, one per
/// run in order, if given).
pub fn write_study(
    results: &mut Results,
    runs: &[Run],
    rings: u32,
    study: &Study,
    (waves, ratios): (&[Waves], &[Vec<f64>]),
) -> Result<Vec<String>, OutputError> {
    let dir = Path::new("");
    let mut files = Vec::new();
    for (i, run) in runs.iter().enumerate() {
        write_run(results, Path::new(&format!("seed-{}", run.seed)), run, rings, waves.get(i), None)?;
    }
    let curves: Vec<&[f64]> = runs.iter().map(|r| r.curve.as_slice()).collect();
    let episodes = curves.iter().map(|c| c.len()).min().unwrap_or(0);
    let bin = bin_size(episodes, 200);
    let band = Band::of(&curves, bin);
    write_csv(results, dir, "learning_curve_seeds.csv", band.rows(), &mut files)?;
    let svg = results.stage(Path::new("learning_curve_seeds.svg"))?;
    let greedy = GreedyCurves::of(runs);
    // The plotted curve is on the validation set; the study's figure is on the test set.
    let title = format!(
        "{}, {} seeds: shipped tables median {:.3} of human on validation (plotted), {:.3} on test",
        study.config.name,
        runs.len(),
        greedy.shipped_ratio(),
        study.median
    );
    draw_learning(&svg, &title, &greedy, bin, &band.median, Some(&band))?;
    write_csv(results, dir, "greedy_curve_seeds.csv", greedy.rows(), &mut files)?;
    files.push(results.dir().join("learning_curve_seeds.svg").display().to_string());
    let json_path = results.dir().join("seed_study.json");
    let json_error = |cause| OutputError::Json { path: json_path.clone(), cause };
    let mut value = serde_json::to_value(study).map_err(json_error)?;
    value["ratios"] = runs.iter().map(Run::ratio).collect::<Vec<_>>().into();
    value["checkpoints"] = runs
        .iter()
        .map(|r| r.checkpoints.iter().map(|c| [f64::from(c.episode), c.ratio]).collect::<Vec<_>>())
        .collect::<Vec<_>>()
        .into();
    if !ratios.is_empty() {
        value["episode_ratios"] = ratios.to_vec().into();
        let ceiling = study.ceiling.as_ref().and_then(crate::learn::optimum::Ceiling::test_ratio);
        let profile = crate::viz::profile::Profile::of(ratios, ceiling, PROFILE_RESAMPLES);
        let title = format!(
            "{}, {} seeds x {} test episodes: IQM {:.3} [{:.3}, {:.3}]",
            study.config.name,
            runs.len(),
            study.test_episodes,
            study.iqm_pairs,
            study.iqm_pairs_interval[0],
            study.iqm_pairs_interval[1]
        );
        let svg = profile.svg(&results.staging().join("profile.svg"), &title)?;
        write(results, dir, "profile.svg", &svg, &mut files)?;
    }
    write(results, dir, "seed_study.json", &json(&json_path, &value)?, &mut files)?;
    write(results, dir, "seed_study.md", &study.markdown(), &mut files)?;
    Ok(files)
}
