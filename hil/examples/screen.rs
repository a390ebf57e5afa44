//! The screening study that chose the default learner's settings: trains a
//! configuration for seeds 1..=N and scores the SHIPPED tables on 64 episodes
//! drawn from the VALIDATION seed (never the test seed, which only reports).
//! The shipped table is the final one, or with `evaluations` the best snapshot
//! on 16 episodes of a selection seed of its own (`VALIDATION_SEED ^ 0xFEED`,
//! the learning curve's), so that nothing the screen scores on chose it.
//!
//! usage: cargo run --release -p hil --example screen -- [FAMILY.toml|-] [SEEDS] [KEY=VALUE ...]
//! keys: those of `train`'s overrides (`peristalsis train --help`): episodes, alpha, alpha_end,
//! gamma, decay, epsilon_start, state (e.g. shared:2,8,32 or side:2,8,32), hold, update,
//! evaluations, schedule, tau. `-` is the paper scene with random starts (the default `train`). The scenes get the
//! sensor the state reads (`sensor = "side"` for `side:..`).
use anyhow::{bail, Context, Result};
use hil::learn::{eval, Config, Evaluation, Overrides, Protocol};
use plant::{Family, Scene};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let family = match args.first().map(String::as_str) {
        Some("-") | None => Family::random_start(Scene::default()),
        Some(path) => Family::from_file(std::path::Path::new(path))?,
    };
    let seeds: u64 = args.get(1).map_or(Ok(10), |s| s.parse()).context("SEEDS: a whole number")?;
    // The same settings as `train`'s flags and a sweep's [learner] (bare words allowed: state=side:32).
    let config =
        Overrides::from_assignments(args.get(2..).unwrap_or_default())?.apply(Config::default_config());
    config.validate(family.base().rings)?;
    // The screening set takes the test set's slot in the evaluation, so a run's
    // `test` score below is a score on validation-seed episodes.
    let screen = config.episode_set(&family, eval::VALIDATION_SEED, 64)?;
    // The learning curve's and the snapshots' set: as many episodes as `train`'s validation set.
    let curve = config.episode_set(&family, eval::VALIDATION_SEED ^ 0xFEED, 16)?;
    let evaluation =
        Evaluation { protocol: Protocol { test: 64, validation: 16 }, validation: curve, test: screen };
    let list: Vec<u64> = (1..=seeds).collect();
    let runs = hil::learn::study::run_seeds(&family, &evaluation, &config, &list, 2, &|_| {})?;
    let mut ratios = Vec::new();
    let (mut above, mut everywhere) = (0, 0);
    for run in &runs {
        let s = run.test.shipped;
        println!(
            "seed {:2} ratio {:.4} worst {:6.2} propelled {:.3} (table of episode {})",
            run.seed, s.ratio, s.worst_dz, s.propelled_share, run.kept_episode
        );
        ratios.push(s.ratio);
        above += usize::from(s.ratio >= 1.0);
        everywhere += usize::from(s.propelled_share >= 1.0);
    }
    ratios.sort_by(f64::total_cmp);
    let Some(&min) = ratios.first() else { bail!("no seeds") };
    let median = (ratios[ratios.len() / 2] + ratios[(ratios.len() - 1) / 2]) / 2.0;
    let n = runs.len();
    println!(
        "SUMMARY {} median {median:.4} min {min:.4} >=1: {above}/{n} propelled-all: {everywhere}/{n}",
        args.get(2..).unwrap_or_default().join(" ")
    );
    Ok(())
}
