//! `peristalsis optimum`: the ceiling of a state space (hil::learn::optimum).

use crate::learner_args::LearnerArgs;
use crate::scene::SceneArgs;
use anyhow::{bail, Result};
use clap::Args;
use controller::Window;
use hil::learn::eval::{TEST_SEED, VALIDATION_SEED};
use hil::learn::optimum::{self, Optimum, Search, Start};
use hil::sil::progress::{bar, Style};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct OptimumArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// The state space (`--state`, `--config`); the rest of the learner's settings are not read.
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// Search from the scene's own start only instead of starts drawn over the tube.
    #[arg(long)]
    pub fixed_start: bool,
    /// A central q_table.json: its state space, its greedy policy as one start, and its test
    /// ratio beside the ceiling.
    #[arg(long, value_name = "FILE")]
    pub table: Option<PathBuf>,
    /// The search's objective is the validation set; the test set only reports the ceiling.
    #[command(flatten)]
    pub protocol: crate::learner_args::ProtocolArgs,
    /// Random starting policies besides the table's and the human window's.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(0..=1000))]
    pub random_starts: u32,
    /// Coordinate-ascent passes at most, per start.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub passes: u32,
    /// Print one JSON object (no progress bar).
    #[arg(long)]
    pub json: bool,
}

/// What follows `--table` in the `peristalsis optimum` command that searches `table` on the
/// scenes `scene` and `fixed_start` name (hil::learn::optimum::command).
pub fn flags(table: &Path, scene: &SceneArgs, fixed_start: bool) -> String {
    let quote = |s: &str| {
        if s.contains([' ', '\'', '"']) {
            format!("'{}'", s.replace('\'', "'\\''"))
        } else {
            s.into()
        }
    };
    let mut out = quote(&table.display().to_string());
    if let Some(file) = &scene.scene {
        out += &format!(" --scene {}", quote(&file.display().to_string()));
    }
    for set in &scene.set {
        out += &format!(" --set {}", quote(set));
    }
    if fixed_start {
        out += " --fixed-start";
    }
    out
}

pub fn optimum(args: OptimumArgs) -> Result<()> {
    let family = crate::scene::family(args.scene.scene.as_deref(), &args.scene.set, args.fixed_start)?;
    let rings = family.base().rings;
    let (config, table) = match &args.table {
        Some(path) => {
            let file = hil::table::TableFile::read(path)?;
            let tables =
                file.load_tables(rings).map_err(|e| anyhow::anyhow!("--table {}: {e}", path.display()))?;
            let Some(central) = tables.central() else {
                bail!("--table {}: a local table (the ceiling is of a central state space)", path.display());
            };
            (file.config.clone(), Some(central.clone()))
        }
        None => (args.learner.config()?, None),
    };
    let space = config.validate(rings)?;
    let protocol = args.protocol.protocol(64);
    let validation = config.episode_set(&family, VALIDATION_SEED, protocol.validation)?;
    let test = config.episode_set(&family, TEST_SEED, protocol.test)?;
    let mut starts = Vec::new();
    if let Some(t) = &table {
        starts.push(Start { name: "table".into(), windows: optimum::greedy_windows(space, &t.fixed) });
    }
    starts.push(Start { name: "human".into(), windows: vec![Window::HUMAN; space.count()] });
    let search = Search {
        random_starts: args.random_starts as usize,
        max_passes: args.passes as usize,
        seed: args.learner.seed,
        ..Search::default()
    };
    let bar = bar(starts.len() as u64 + u64::from(args.random_starts), Style::Sweep, !args.json);
    bar.set_message(format!("optimum of {} ({} rows)", config.state, space.count()));
    // Counts the starts that run: one when the search is exhaustive.
    let progress = |done: usize, runs: usize| {
        bar.set_length(runs as u64);
        bar.set_position(done as u64);
    };
    let found = optimum::optimum(space, &validation, &test, starts, search, progress)?;
    bar.finish_and_clear();
    let table_test = match &table {
        Some(t) => Some(test.score(space, &t.fixed)?),
        None => None,
    };
    if args.json {
        let report = serde_json::json!({
            "state": config.state.to_string(),
            "validation_episodes": validation.starts.len(),
            "validation_seed": VALIDATION_SEED,
            "test_episodes": test.starts.len(),
            "test_seed": TEST_SEED,
            "optimum": found,
            "table_test": table_test,
            "share_of_ceiling": table_test.map(|t| t.ratio / found.test.ratio),
        });
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_text(&config.state.to_string(), &found, table_test.as_ref(), &validation, &test);
    }
    Ok(())
}

fn print_text(
    state: &str,
    found: &Optimum,
    table: Option<&hil::learn::Score>,
    validation: &hil::learn::EpisodeSet,
    test: &hil::learn::EpisodeSet,
) {
    println!(
        "state {state}: {} rows, {} (validation {} episodes, seed {VALIDATION_SEED:#x}; test {} episodes, seed {TEST_SEED:#x})",
        found.rows.len(),
        if found.exhaustive { "every policy tried" } else { "coordinate ascent" },
        validation.starts.len(),
        test.starts.len()
    );
    println!(
        "  {:<10} {:>10} {:>10} {:>12}  policy (row order: {})",
        "start",
        "start val",
        "end val",
        "evaluations",
        found.rows.join(", ")
    );
    for c in &found.climbs {
        println!(
            "  {:<10} {:>10.4} {:>10.4} {:>12}  {}",
            c.start,
            c.start_validation_ratio,
            c.validation_ratio,
            c.evaluations,
            c.windows.join(" ")
        );
    }
    let t = &found.test;
    println!(
        "ceiling           {} (best on validation): test ratio {:.4}, worst dz {:.3}, propelled {:.1}%",
        found.windows.join(" "),
        t.ratio,
        t.worst_dz,
        100.0 * t.propelled_share
    );
    if let Some(s) = table {
        println!(
            "table             test ratio {:.4}: {:.3} of the ceiling (propelled {:.1}%)",
            s.ratio,
            s.ratio / t.ratio,
            100.0 * s.propelled_share
        );
    }
}
