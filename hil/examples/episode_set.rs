//! An evaluation set as JSON, for scoring other learners on the very episodes `train` scores
//! (issue 24's baselines, scripts/baselines/): every start's `bolus_z0` and the human window's
//! final dz from it, drawn exactly as `train` draws its sets (the configuration's sensor, the
//! family's draws, the set's seed).
//!
//! usage: cargo run --release -p hil --example episode_set -- test|validation COUNT [SCENE.toml]
//! Without SCENE the default scene with random starts (`train`'s default family). The family
//! may draw only `bolus_z0` (a start is then one override, as the Python env's
//! `reset(options={"bolus_z0": z})` takes it); any other draw is refused.

use anyhow::{bail, Context, Result};
use hil::learn::{eval, Config};
use plant::Family;
use std::path::Path;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: episode_set test|validation COUNT [SCENE.toml]";
    let seed = match args.first().map(String::as_str) {
        Some("test") => eval::TEST_SEED,
        Some("validation") => eval::VALIDATION_SEED,
        _ => bail!(usage),
    };
    let count: usize = args.get(1).context(usage)?.parse().context("COUNT")?;
    let family = match args.get(2) {
        Some(path) => Family::from_file(Path::new(path))?,
        None => {
            let base = plant::Scene::default();
            let length = base.length;
            Family::new(base, &[("bolus_z0", 0.0, length)])?
        }
    };
    if !family.fault_draws().is_empty() || family.ranges().iter().any(|r| r.key != "bolus_z0") {
        bail!("the family draws more than bolus_z0: a start would not be one override");
    }
    let config = Config::default_config();
    let set = config.episode_set(&family, seed, count)?;
    let episodes: Vec<serde_json::Value> = set
        .starts
        .iter()
        .zip(&set.human_dz)
        .map(|(start, human)| serde_json::json!({ "bolus_z0": start.scene().bolus_z0, "human_dz": human }))
        .collect();
    let out = serde_json::json!({
        "seed": seed,
        "scene": config.sensed(family.base().clone()),
        "episodes": episodes,
    });
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}
