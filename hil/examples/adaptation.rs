//! The adaptation curve of issue 23 (docs/learning.md, "A sick oesophagus"): each seed's
//! frozen table (a `train --seeds N` output on the healthy tube) trained on further on a faulty
//! family, as `train --init-table` does, for 100, 200, 500 and 1000 episodes (one run each, its
//! schedule spread over its own episodes), against the table trained on the faults from scratch
//! (`train --scene FAMILY --seeds N`) on the same episodes.
//!
//! usage: cargo run --release -p hil --example adaptation -- FAMILY.toml FROZEN_DIR FAULTY_DIR
//!        validation|test [carried] [KEY=VALUE ...]
//! KEY=VALUE: the learner settings of `train`'s flags on top of each frozen table's own
//! configuration (e.g. epsilon_start=0.1 prior_visits=1000). `carried`: each warm start also
//! carries the visit counts the frozen table's run ended with (`train_continued`; the frozen
//! run is retrained from its provenance, and must reproduce the file's table). `validation` scores on 64
//! episodes of the validation seed (the set settings are chosen on), `test` on 64 of the test
//! seed (reported, never used to choose). Each seed's run uses the frozen table's seed. Per
//! seed: the ratio after 0 (frozen), 100, 200, 500 and 1000 episodes and the fault-trained
//! table's; then the IQM over seeds of each column (95% bootstrap interval), the median share
//! of the fault-trained ratio recovered (same seed) and how many seeds recover at least 90%.

use anyhow::{bail, Context, Result};
use hil::learn::{
    eval, stats, Config, EntryVisits, EpisodeSet, Evaluation, Overrides, Protocol, Score, Tables,
};
use hil::table::TableFile;
use plant::Family;
use std::path::{Path, PathBuf};

/// The training lengths of the curve (0 = the frozen table).
const EPISODES: [u32; 5] = [0, 100, 200, 500, 1000];

fn seed_tables(dir: &Path) -> Result<Vec<(u64, PathBuf)>> {
    hil::learn::files::seed_tables(dir).with_context(|| dir.display().to_string())
}

/// One seed's curve: the scores after each of [`EPISODES`], and the fault-trained table's.
struct Curve {
    seed: u64,
    points: Vec<Score>,
    faulty: Score,
}

/// The update counts the run of `frozen` ended with: that run retrained from its provenance
/// (its config, seed and scenes), which must give the file's table.
fn frozen_visits(frozen: &TableFile, init: &Tables) -> Result<Box<EntryVisits>> {
    let family = frozen.provenance.as_ref().context("a frozen table with its provenance")?.family()?;
    let evaluation = frozen.config.evaluation(&family, Protocol { test: 1, validation: 1 })?;
    let run = hil::learn::train(&family, &evaluation, &frozen.config, frozen.seed, |_| {})?;
    if !run.tables.same_fixed(init) {
        bail!("retraining seed {} does not give its q_table.json", frozen.seed);
    }
    run.entry_visits.context("a central table")
}

/// The scores of `frozen` trained on for each of [`EPISODES`] on `family` (scored on `set`).
fn curve(
    family: &Family,
    set: &EpisodeSet,
    (config, carried): (&Config, bool),
    frozen: &TableFile,
    faulty: &TableFile,
) -> Result<Curve> {
    let rings = family.base().rings;
    let init: Tables = frozen.load_tables(rings)?;
    let visits = if carried { Some(frozen_visits(frozen, &init)?) } else { None };
    let protocol = Protocol { test: set.starts.len(), validation: 4 };
    // The set takes the test set's slot, so a run's `test` score is a score on `set`; the
    // learning curve's few episodes come from a seed of their own.
    let validation = config.episode_set(family, eval::VALIDATION_SEED ^ 0xADA97, 4)?;
    let evaluation = Evaluation { protocol, validation, test: set.clone() };
    let mut points = vec![set.score_of(&init)?];
    for &episodes in EPISODES.iter().skip(1) {
        let config = Config { episodes, ..config.clone() };
        let run = match &visits {
            Some(v) => {
                hil::learn::train_continued(family, &evaluation, &config, frozen.seed, (&init, v), |_| {})?
            }
            None => hil::learn::train_from(family, &evaluation, &config, frozen.seed, Some(&init), |_| {})?,
        };
        points.push(run.test.final_table);
    }
    let faulty = set.score_of(&faulty.load_tables(rings)?)?;
    Ok(Curve { seed: frozen.seed, points, faulty })
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage =
        "usage: adaptation FAMILY.toml FROZEN_DIR FAULTY_DIR validation|test [carried] [KEY=VALUE ...]";
    let [family, frozen, faulty, which] = args.get(..4).context(usage)? else { bail!(usage) };
    let family = Family::from_file(Path::new(family))?;
    let seed = match which.as_str() {
        "validation" => eval::VALIDATION_SEED,
        "test" => eval::TEST_SEED,
        _ => bail!(usage),
    };
    let carried = args.get(4).is_some_and(|a| a == "carried");
    let settings = args.get(4 + usize::from(carried)..).unwrap_or_default();
    let overrides = Overrides::from_assignments(settings)?;
    let frozen = seed_tables(Path::new(frozen))?;
    let faulty = seed_tables(Path::new(faulty))?;
    if frozen.is_empty() || frozen.iter().map(|f| f.0).ne(faulty.iter().map(|f| f.0)) {
        bail!("FROZEN_DIR and FAULTY_DIR must hold the same seed-N/q_table.json");
    }
    let mut jobs = Vec::new();
    for ((_, frozen), (_, faulty)) in frozen.iter().zip(&faulty) {
        let frozen = TableFile::read(frozen)?;
        let config = overrides.apply(frozen.config.clone());
        config.validate(family.base().rings)?;
        let set = config.episode_set(&family, seed, 64)?;
        jobs.push((frozen, TableFile::read(faulty)?, config, set));
    }
    // Two threads (the study's machine has two cores), each taking every second seed.
    let curves: Vec<Result<Curve>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..2)
            .map(|t| {
                let (jobs, family) = (&jobs, &family);
                scope.spawn(move || {
                    jobs.iter()
                        .skip(t)
                        .step_by(2)
                        .map(|(frozen, faulty, config, set)| {
                            curve(family, set, (config, carried), frozen, faulty)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().unwrap_or_default()).collect()
    });
    let mut curves = curves.into_iter().collect::<Result<Vec<_>>>()?;
    curves.sort_by_key(|c| c.seed);
    println!(
        "set: {which} seed {seed:#x}, 64 episodes; visit counts {}; settings on top of each frozen table's: {}",
        if carried { "carried" } else { "not carried" },
        settings.join(" ")
    );
    let header: Vec<String> = EPISODES.iter().map(|e| format!("{e}")).collect();
    println!("| seed | {} | fault-trained |", header.join(" | "));
    println!("|---|{}---|", "---|".repeat(EPISODES.len()));
    for c in &curves {
        let cells: Vec<String> =
            c.points.iter().map(|s| format!("{:.3} ({:.2})", s.ratio, s.propelled_share)).collect();
        println!(
            "| {} | {} | {:.3} ({:.2}) |",
            c.seed,
            cells.join(" | "),
            c.faulty.ratio,
            c.faulty.propelled_share
        );
    }
    let iqm = |ratios: &[f64]| {
        let (lo, hi) = stats::iqm_interval(ratios, 2000).unwrap_or((f64::NAN, f64::NAN));
        format!("{:.3} [{lo:.3}, {hi:.3}]", stats::iqm(ratios).unwrap_or(f64::NAN))
    };
    let column = |i: usize| curves.iter().map(|c| c.points[i].ratio).collect::<Vec<_>>();
    let faulty: Vec<f64> = curves.iter().map(|c| c.faulty.ratio).collect();
    let cells: Vec<String> = (0..EPISODES.len()).map(|i| iqm(&column(i))).collect();
    println!("| IQM | {} | {} |", cells.join(" | "), iqm(&faulty));
    let recovered: Vec<String> = (0..EPISODES.len())
        .map(|i| {
            let mut shares: Vec<f64> = curves.iter().map(|c| c.points[i].ratio / c.faulty.ratio).collect();
            shares.sort_by(f64::total_cmp);
            let at_90 = shares.iter().filter(|&&s| s >= 0.9).count();
            let median = (shares[shares.len() / 2] + shares[(shares.len() - 1) / 2]) / 2.0;
            format!("{median:.3}, {at_90}/{}", shares.len())
        })
        .collect();
    println!("| recovered (median, seeds >= 0.9) | {} | |", recovered.join(" | "));
    Ok(())
}
