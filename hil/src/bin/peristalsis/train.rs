//! `peristalsis train` and `peristalsis verify`.

use crate::learner_args::LearnerArgs;
use crate::scene::SceneArgs;
use anyhow::{bail, Context, Result};
use clap::Args;
use hil::progress::{bar, Style};
use plant::Oesophagus;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct TrainArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// Directory to write into (created if missing).
    #[arg(long, default_value = "results", value_name = "DIR")]
    pub out: PathBuf,
    /// Run a seed study: this many seeds, from --seed on, in parallel.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub seeds: Option<u32>,
    /// Threads for --seeds (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub threads: Option<u64>,
    /// Print the summary as JSON (no progress bar).
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct VerifyArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// A `train` results directory (q_table.json, q_table.rs, summary.json); without it, verify trains.
    #[arg(long, value_name = "DIR")]
    pub results: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn train(args: TrainArgs) -> Result<()> {
    let scene = args.scene.load()?;
    let config = args.learner.config()?;
    config.validate(scene.rings)?;
    let start = Oesophagus::new(&scene)?;
    // --out is created and locked before any training: a bad or busy directory fails at once.
    let mut results = hil::output::Results::open(&args.out)?;
    match args.seeds {
        None => {
            let bar = bar(u64::from(config.episodes), Style::Episodes, !args.json);
            bar.set_message(format!("train {} seed {}", config.name, args.learner.seed));
            let run = hil::learner::train(&start, &config, args.learner.seed, |done| {
                if done % 16 == 0 {
                    bar.set_position(u64::from(done));
                }
            })?;
            bar.finish_and_clear();
            let summary = hil::train::write_run(&mut results, std::path::Path::new(""), &run, scene.rings)?;
            results.commit()?;
            if args.json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
                return Ok(());
            }
            println!("config            {} (state {}, alpha {} -> {}, gamma {}, {} episodes, epsilon {} -> 0 over {:.0}%)",
                config.name, config.state, config.alpha, config.alpha_end, config.gamma, config.episodes, config.epsilon_start, 100.0 * config.decay);
            println!("seed              {}", run.seed);
            println!("machine_dz        {:.6}", summary.machine_dz);
            println!("human_dz          {:.6}", summary.human_dz);
            println!("ratio             {:.4}", summary.ratio);
            println!(
                "training          {:.2} s, {:.0} episodes/s (one core)",
                summary.train_seconds, summary.episodes_per_second
            );
            if summary.differs_from_human.is_empty() {
                println!("policy            {} in every visited state", controller::Window::HUMAN);
            } else {
                println!("policy            {} except:", controller::Window::HUMAN);
                for (state, window) in &summary.differs_from_human {
                    println!("                  {state:<16} {window}");
                }
            }
            println!("written           {}", args.out.display());
            Ok(())
        }
        Some(n) => {
            let seeds: Vec<u64> = (0..u64::from(n)).map(|i| args.learner.seed + i).collect();
            let threads = args
                .threads
                .map_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()), |t| t as usize);
            let bar = bar(u64::from(config.episodes) * u64::from(n), Style::Episodes, !args.json);
            bar.set_message(format!("{} seeds of {}", n, config.name));
            let clock = Instant::now();
            let runs = hil::study::run_seeds(&start, &config, &seeds, threads, &|done| {
                if done % 64 == 0 {
                    bar.set_position(done);
                }
            })?;
            bar.finish_and_clear();
            let study = hil::study::Study::of(&runs, clock.elapsed().as_secs_f64(), threads);
            hil::train::write_study(&mut results, &runs, scene.rings, &study)?;
            results.commit()?;
            if args.json {
                println!("{}", serde_json::to_string_pretty(&study)?);
            } else {
                print!("{}", study.markdown());
                println!("written into {}", args.out.display());
            }
            Ok(())
        }
    }
}

pub fn verify(args: VerifyArgs) -> Result<()> {
    let scene = args.scene.load()?;
    let start = Oesophagus::new(&scene)?;
    let (config, seed, exported) = match &args.results {
        Some(dir) => {
            let json_path = dir.join("q_table.json");
            let table = hil::export::TableFile::read(&json_path)?;
            let rs_path = dir.join("q_table.rs");
            let source =
                std::fs::read_to_string(&rs_path).with_context(|| format!("{}", rs_path.display()))?;
            let rs_bits = hil::export::parse_rust_bits(&source)?;
            if rs_bits != table.bits {
                bail!("{} and {} hold different bits", rs_path.display(), json_path.display());
            }
            let (space, fixed, float) =
                table.load(scene.rings).map_err(|e| anyhow::anyhow!("{}: {e}", json_path.display()))?;
            (table.config.clone(), table.seed, Some((space, fixed, float)))
        }
        None => (args.learner.config()?, args.learner.seed, None),
    };
    let bar = bar(u64::from(config.episodes), Style::Episodes, !args.json);
    bar.set_message(format!("lockstep {} seed {seed}", config.name));
    let run = hil::learner::train(&start, &config, seed, |done| {
        if done % 16 == 0 {
            bar.set_position(u64::from(done));
        }
    })?;
    bar.finish_and_clear();
    let reproduced = exported.as_ref().map(|(_, fixed, _)| **fixed == *run.fixed);
    let (space, fixed, float) = match &exported {
        Some((space, fixed, float)) => (*space, fixed.as_ref(), float.as_ref()),
        None => (run.space, run.fixed.as_ref(), run.float.as_ref()),
    };
    let check = hil::verify::check_tables(space, fixed, float);
    if args.json {
        let report = serde_json::json!({
            "config": config,
            "seed": seed,
            "results": args.results,
            "retrained_table_identical": reproduced,
            "table_check": check,
            "lockstep": run.lockstep,
        });
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "verify {} seed {seed} ({} episodes){}",
            config.name,
            config.episodes,
            args.results
                .as_ref()
                .map(|d| format!(", exported table from {}", d.display()))
                .unwrap_or_default()
        );
        if let Some(same) = reproduced {
            println!(
                "retraining with the same config and seed gives {} table",
                if same { "the identical" } else { "a DIFFERENT" }
            );
        }
        print!("{}", hil::verify::report(&check, &run.lockstep));
    }
    Ok(())
}
