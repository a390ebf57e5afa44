//! Scores trained tables on a scene's held-out test set bolus by bolus: the study of issue 22
//! (docs/learning.md) runs tables trained on one tube on another (100 rings, three boluses).
//!
//! usage: cargo run --release -p hil --example per_bolus -- [--validation] [--failures] SCENE.toml DIR...
//! `--validation` draws the starts from the validation seed instead (for screens: the test seed
//! only reports); `--failures` lists each start where some bolus moved less than 4.7, with every
//! bolus's start position and dz. Each DIR holds a `q_table.json` or `seed-*/q_table.json` (a `train --seeds N` output). The
//! test set is the scene with random starts drawn from the test seed (64 episodes, every bolus
//! in its own cell), with the sensor each table's state reads; the baseline on the same episodes
//! is the human window around every firing neuron. Per table: the ratio of mean dz (the mean over
//! the boluses) to the human rule's, the share of (start, bolus) pairs moved at least 4.7, the
//! share of starts where every bolus is, and the worst bolus's dz.

use anyhow::{Context, Result};
use controller::Window;
use hil::learn::{eval, NodeGreedy, Tables};
use hil::table::TableFile;
use hil::{run_episode, BusController, FixedPolicy};
use plant::{BlowUp, Family, Oesophagus, Scene};
use std::path::{Path, PathBuf};

/// Each bolus's dz over one episode of `controller` from `start`.
fn bolus_dz<C: BusController<Error = BlowUp>>(start: &Oesophagus, controller: &mut C) -> Result<Vec<f64>> {
    let mut plant = start.clone();
    let z0: Vec<f64> = (0..plant.bolus_count()).map(|i| plant.bolus_z_of(i)).collect();
    run_episode(&mut plant, controller, |_| {})?;
    Ok(z0.iter().enumerate().map(|(i, z)| plant.bolus_z_of(i) - z).collect())
}

fn tables_in(dir: &Path) -> Result<Vec<PathBuf>> {
    let direct = dir.join("q_table.json");
    if direct.exists() {
        return Ok(vec![direct]);
    }
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| dir.display().to_string())?
        .filter_map(|e| e.ok().map(|e| e.path().join("q_table.json")))
        .filter(|p| p.exists())
        .collect();
    found.sort_by_key(|p| {
        let seed = p.parent().and_then(|d| d.file_name()).and_then(|n| n.to_str()).unwrap_or_default();
        seed.trim_start_matches("seed-").parse::<u64>().unwrap_or(u64::MAX)
    });
    Ok(found)
}

fn main() -> Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut flag = |name: &str| {
        let found = args.iter().any(|a| a == name);
        args.retain(|a| a != name);
        found
    };
    let (validation, failures) = (flag("--validation"), flag("--failures"));
    let seed = if validation { eval::VALIDATION_SEED } else { eval::TEST_SEED };
    let scene_path = args.first().context("usage: per_bolus SCENE.toml DIR...")?;
    let scene = Scene::from_file(Path::new(scene_path))?;
    let mut ratios = Vec::new();
    for dir in args.get(1..).unwrap_or_default() {
        for path in tables_in(Path::new(dir))? {
            let file = TableFile::read(&path)?;
            let tables = file.load_tables(scene.rings)?;
            let set = file.config.episode_set(&Family::random_start(scene.clone()), seed, 64)?;
            let (mut dz, mut human) = (Vec::new(), Vec::new());
            for start in &set.starts {
                human.push(bolus_dz(start, &mut FixedPolicy::Window(Window::HUMAN).on(scene.rings))?);
                dz.push(match &tables {
                    Tables::Local(l) => {
                        bolus_dz(start, &mut NodeGreedy::new(l.space, &l.fixed, scene.rings)?)?
                    }
                    Tables::Central(c) => {
                        bolus_dz(start, &mut hil::learn::Greedy::new(c.space, &c.fixed).context("table")?)?
                    }
                });
            }
            if failures {
                for (k, (start, d)) in set.starts.iter().zip(&dz).enumerate() {
                    if d.iter().any(|&d| d < eval::PROPELLED_DZ) {
                        let z: Vec<String> =
                            (0..start.bolus_count()).map(|i| format!("{:.2}", start.bolus_z_of(i))).collect();
                        let d: Vec<String> = d.iter().map(|d| format!("{d:.2}")).collect();
                        println!("  start {k}: bolus z {} dz {}", z.join(" "), d.join(" "));
                    }
                }
            }
            // Every (start, bolus) pair is one entry of the score, as one episode is in `train`'s.
            let flat = |x: &[Vec<f64>]| x.iter().flatten().copied().collect::<Vec<f64>>();
            let score = eval::Score::of(&flat(&dz), &flat(&human));
            let every = |x: &[Vec<f64>]| {
                x.iter().filter(|b| b.iter().all(|&d| d >= eval::PROPELLED_DZ)).count() as f64
                    / x.len().max(1) as f64
            };
            ratios.push(score.ratio);
            println!(
                "{} ratio {:.4} propelled {:.3} (human {:.3}) every-bolus starts {:.3} (human {:.3}) worst {:.2} mean dz {:.3} human {:.3}",
                path.display(),
                score.ratio,
                score.propelled_share,
                score.human_propelled_share,
                every(&dz),
                every(&human),
                score.worst_dz,
                score.mean_dz,
                score.human_mean_dz
            );
        }
    }
    ratios.sort_by(f64::total_cmp);
    if let (Some(lo), false) = (ratios.first(), ratios.is_empty()) {
        let median = (ratios[ratios.len() / 2] + ratios[(ratios.len() - 1) / 2]) / 2.0;
        println!("SUMMARY {} tables median {median:.4} min {lo:.4}", ratios.len());
    }
    Ok(())
}
