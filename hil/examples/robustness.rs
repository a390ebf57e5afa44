//! The robustness study of issue 23 (docs/learning.md, "A sick oesophagus"):
//! tables scored on held-out test sets of a faulty family, one set per
//! fault kind, against the human window on the same episodes.
//!
//! usage: cargo run --release -p hil --example robustness -- [--validation] FAMILY.toml NAME=DIR...
//! FAMILY.toml draws faults per episode (plant/scenes/faulty.toml: one silent
//! neuron and one ring at half force). The test sets are drawn from the test
//! seed (64 episodes each, the sensor each table's state reads), from the
//! family with its fault draws as they are ("both" of two kinds, else "all") and with each kind of draw
//! alone ("silent", "weak", "stiff": the kinds it draws), with the `sensing`
//! each table was trained with;
//! nothing trained or chose anything on them. Each DIR
//! holds `seed-*/q_table.json` (a `train --seeds N` output). Per name and
//! set: the IQM over seeds of the test ratio with its 95% bootstrap interval,
//! how many seeds propel from every test start, the propelled share's range
//! and the worst episode; the human window's share beside it. `--validation`
//! draws the sets from the validation seed instead, for screening settings
//! before the test sets are scored.

use anyhow::{Context, Result};
use hil::learn::{eval, stats};
use hil::table::TableFile;
use plant::{Family, FaultDraw, Scene};
use std::path::{Path, PathBuf};

fn seed_tables(dir: &Path) -> Result<Vec<PathBuf>> {
    let found = hil::learn::files::seed_tables(dir).with_context(|| dir.display().to_string())?;
    Ok(found.into_iter().map(|(_, p)| p).collect())
}

/// `family` with the `sensing` the table was trained with (its provenance's scene): a table
/// trained with `--set sensing=threshold` reads the episodes as it learned to.
fn sensed_as_trained(family: &Family, file: &TableFile) -> Result<Family> {
    let Some(trained) = file.provenance.as_ref().map(|p| p.scene.sensing) else {
        return Ok(family.clone());
    };
    if trained == family.base().sensing {
        return Ok(family.clone());
    }
    let base = Scene { sensing: trained, ..family.base().clone() };
    let ranges: Vec<(&str, f64, f64)> = family.ranges().iter().map(|r| (r.key, r.lo, r.hi)).collect();
    Ok(Family::new(base, &ranges)?.with_faults(family.fault_draws().to_vec())?)
}

/// Which fault draws a set keeps.
type Keep = fn(&FaultDraw) -> bool;

fn main() -> Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: robustness [--validation] FAMILY.toml NAME=DIR...";
    let seed = match args.first().map(String::as_str) {
        Some("--validation") => {
            args.remove(0);
            eval::VALIDATION_SEED
        }
        _ => eval::TEST_SEED,
    };
    let family = Family::from_file(Path::new(args.first().context(usage)?))?;
    let draws = family.fault_draws().to_vec();
    let only = |keep: fn(&FaultDraw) -> bool| -> Result<Family> {
        Ok(family.clone().with_faults(draws.iter().filter(|d| keep(d)).cloned().collect())?)
    };
    // One set per fault kind the family draws, then the family as it is.
    let kinds: [(&str, Keep); 3] = [
        ("silent", |d| d.neuron.is_some()),
        ("weak", |d| d.muscle.is_some()),
        ("stiff", |d| d.k_s.is_some()),
    ];
    let mut sets = Vec::new();
    for (name, keep) in kinds {
        if draws.iter().any(keep) {
            sets.push((name, only(keep)?));
        }
    }
    // "both" for two kinds (faulty.toml's silent and weak, as docs/learning.md names it).
    match sets.len() {
        1 => {} // the one kind's set is the family
        2 => sets.push(("both", family.clone())),
        _ => sets.push(("all", family.clone())),
    }
    println!("| tables | test set | IQM ratio [95% CI] | seeds propelling from every start | propelled share (min-max) | worst dz | human propelled |");
    println!("|---|---|---|---|---|---|---|");
    for named in args.get(1..).unwrap_or_default() {
        let (name, dir) = named.split_once('=').context(usage)?;
        let paths = seed_tables(Path::new(dir))?;
        let files: Vec<TableFile> = paths.iter().map(|p| TableFile::read(p)).collect::<Result<_, _>>()?;
        for (kind, set_family) in &sets {
            let (mut ratios, mut shares, mut every, mut worst, mut human) =
                (vec![], vec![], 0, f64::INFINITY, 0.0);
            for file in &files {
                let tables = file.load_tables(set_family.base().rings)?;
                let set = file.config.episode_set(&sensed_as_trained(set_family, file)?, seed, 64)?;
                let score = set.score_of(&tables)?;
                ratios.push(score.ratio);
                shares.push(score.propelled_share);
                every += usize::from(score.propelled_share == 1.0);
                worst = worst.min(score.worst_dz);
                human = score.human_propelled_share;
            }
            let iqm = stats::iqm(&ratios).unwrap_or(f64::NAN);
            let (lo, hi) = stats::iqm_interval(&ratios, 2000).unwrap_or((f64::NAN, f64::NAN));
            let (smin, smax) =
                shares.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &s| (a.min(s), b.max(s)));
            println!(
                "| {name} ({} seeds) | {kind} | {iqm:.3} [{lo:.3}, {hi:.3}] | {every}/{} | {smin:.3}-{smax:.3} | {worst:.2} | {human:.3} |",
                files.len(),
                files.len()
            );
        }
    }
    Ok(())
}
