//! `peristalsis train` and `peristalsis verify`.

use crate::learner_args::LearnerArgs;
use crate::scene::SceneArgs;
use anyhow::{bail, Result};
use clap::Args;
use hil::learn::{Protocol, Run, Score};
use hil::sil::progress::{bar, Style};
use hil::table::WarmStart;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct TrainArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// Train from the scene's own start only (the paper's setting) instead of starts drawn over the tube.
    #[arg(long)]
    pub fixed_start: bool,
    #[command(flatten)]
    pub protocol: crate::learner_args::ProtocolArgs,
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
    /// Run even above the work budget (episodes x seeds x steps x substeps x particles).
    #[arg(long)]
    pub force: bool,
    /// The plant of the training episodes (the greedy evaluations run on the native plant).
    #[command(flatten)]
    pub plant: crate::simulate::PlantArgs,
    /// Warm start: both learners start from this q_table.json (its state encoding and rings
    /// must be the config's and the scene's) instead of zeros. One seed only.
    #[arg(long, value_name = "FILE", conflicts_with = "seeds")]
    pub init_table: Option<PathBuf>,
    /// With --init-table: the update counts its run ended with (a `visits.json` of `train
    /// --write-visits`), so the visits rate goes on where that run left it, as if it went on.
    #[arg(long, value_name = "FILE", requires = "init_table")]
    pub init_visits: Option<PathBuf>,
    /// Also write `visits.json`: every (row, window) entry's update count at the end (what
    /// --init-visits reads). Central tables, one seed.
    #[arg(long, conflicts_with = "seeds")]
    pub write_visits: bool,
}

#[derive(Args)]
pub struct VerifyArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// Without --results: train from the scene's own start only.
    #[arg(long)]
    pub fixed_start: bool,
    /// A `train` results directory (q_table.json, q_table.rs, summary.json); without it, verify
    /// trains. Retrains on the table's own scenes (its provenance); --set on top is applied.
    #[arg(long, value_name = "DIR")]
    pub results: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

fn score_line(name: &str, s: &Score) -> String {
    format!(
        "{name:<17} ratio {:.4} (mean dz {:.4} / human {:.4}), worst {:.3}, propelled {:.1}% (human {:.1}%)",
        s.ratio,
        s.mean_dz,
        s.human_mean_dz,
        s.worst_dz,
        100.0 * s.propelled_share,
        100.0 * s.human_propelled_share
    )
}

fn print_test(run: &Run) {
    println!(
        "test set          {} episodes (seed {:#x})",
        run.test.shipped.episodes,
        hil::learn::eval::TEST_SEED
    );
    println!("{}", score_line("  shipped table", &run.test.shipped));
    if run.kept_episode != run.config.episodes {
        println!("{}", score_line("  final table", &run.test.final_table));
    }
    println!("shipped           {}", run.selection);
}

pub fn train(args: TrainArgs) -> Result<()> {
    let family = crate::scene::family(args.scene.scene.as_deref(), &args.scene.set, args.fixed_start)?;
    let config = args.learner.config()?;
    let scene = family.base().clone();
    config.validate(scene.rings).map_err(|e| match &args.learner.config_file {
        Some(path) => anyhow::anyhow!("--config-file {}: {e}", path.display()),
        None => e.into(),
    })?;
    let warm = match &args.init_table {
        Some(path) => Some(WarmStart::read(path, args.init_visits.as_deref(), &config, scene.rings)?),
        None => None,
    };
    if args.write_visits && !config.controller.is_central() {
        bail!("--write-visits: the central learner's counts only");
    }
    let (init, init_visits) = match warm {
        Some(WarmStart { tables, visits }) => (Some(tables), visits),
        None => (None, None),
    };
    let protocol = args.protocol.protocol(Protocol::default().validation as u32);
    let evaluation = config.evaluation(&family, protocol)?;
    let runs = f64::from(config.episodes) * f64::from(args.seeds.unwrap_or(1));
    if let Some(seconds) = hil::sil::budget::check("train", &scene, runs, args.force)? {
        eprintln!("train: about {seconds:.0} s of plant on one core");
    }
    let lammps = args.plant.kind == crate::simulate::PlantKind::Lammps;
    if lammps && args.seeds.is_some() {
        bail!("--plant lammps trains one seed (run seeds as separate jobs, e.g. a Slurm array)");
    }
    if lammps && args.plant.coupling.is_some() && !family.is_fixed() {
        bail!("--plant lammps --coupling FILE starts every episode from the deck's own start: add --fixed-start");
    }
    // Under MPI every rank trains the same controller; only rank 0 writes and prints.
    let rank = if lammps { plant::lammps::launcher_rank() } else { 0 };
    // --out is created and locked before any training: a bad or busy directory fails at once.
    let mut results = if rank == 0 { Some(hil::output::Results::open(&args.out)?) } else { None };
    match args.seeds {
        None => {
            let bar = bar(u64::from(config.episodes), Style::Episodes, !args.json && rank == 0);
            bar.set_message(format!("train {} seed {}", config.name, args.learner.seed));
            let progress = |done| {
                if done % 16 == 0 {
                    bar.set_position(u64::from(done));
                }
            };
            let init = init.as_ref();
            if lammps && init_visits.is_some() {
                bail!("--init-visits trains on the native plant");
            }
            let run = if let (Some(tables), Some(visits)) = (init, &init_visits) {
                hil::learn::train_continued(
                    &family,
                    &evaluation,
                    &config,
                    args.learner.seed,
                    (tables, visits),
                    progress,
                )?
            } else if lammps {
                let run = hil::learn::train_on(
                    &family,
                    &evaluation,
                    &config,
                    args.learner.seed,
                    init,
                    progress,
                    |start| {
                        let (plant, dir) = hil::lammps::open_plant(&start, args.plant.coupling.as_deref())
                            .map_err(Box::new)?;
                        let _ = std::fs::remove_dir_all(&dir);
                        Ok(plant)
                    },
                );
                plant::lammps::finalize_mpi();
                run?
            } else {
                hil::learn::train_from(&family, &evaluation, &config, args.learner.seed, init, progress)?
            };
            bar.finish_and_clear();
            let Some(mut results) = results.take() else { return Ok(()) };
            // The maps' two episodes (the first test start) give the summary its wave metrics.
            let maps =
                evaluation.test.starts.first().map(|start| hil::learn::files::episode_maps(&run, start));
            let maps = maps.transpose()?;
            let waves = maps.as_ref().map(hil::learn::files::waves);
            let here = std::path::Path::new("");
            // The ceiling near the shipped table (issue 24; a central table, a small space).
            let ceiling = match &run.tables {
                hil::learn::Tables::Central(c) => {
                    let flags =
                        crate::optimum::flags(&args.out.join("q_table.json"), &args.scene, args.fixed_start);
                    Some(hil::learn::optimum::near_table(c.space, &c.fixed, &evaluation, &flags)?)
                }
                hil::learn::Tables::Local(_) => None,
            };
            let ceiling = ceiling.as_ref();
            let summary =
                hil::learn::files::write_run(&mut results, here, &run, scene.rings, waves.as_ref(), ceiling)?;
            if let Some(maps) = &maps {
                hil::learn::files::write_maps(&mut results, here, maps)?;
            }
            if args.write_visits {
                let visits = hil::table::VisitsFile::of(&run)?;
                results.write(std::path::Path::new("visits.json"), &serde_json::to_vec_pretty(&visits)?)?;
            }
            results.commit()?;
            if args.json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
                return Ok(());
            }
            println!("config            {} (state {}, update {}, alpha {} -> {}, gamma {}, {} episodes, epsilon {} -> 0 over {:.0}%)",
                config.name, config.state, config.update, config.alpha, config.alpha_end, config.gamma, config.episodes, config.epsilon_start, 100.0 * config.decay);
            println!("scenes            {}", describe(&family));
            println!("seed              {}", run.seed);
            print_test(&run);
            if let Some(c) = &summary.ceiling {
                println!("ceiling           {}", c.line(&run.config.state.to_string()));
            }
            // Each bolus's start (the shorthand's bolus_z0 without [[bolus]] tables).
            let starts: Vec<String> = scene.boluses().iter().map(|b| b.z0.to_string()).collect();
            println!(
                "base scene start  z0 = {}: machine_dz {:.6}, human_dz {:.6}, ratio {:.4}",
                starts.join(", "),
                summary.machine_dz,
                summary.human_dz,
                summary.ratio
            );
            println!(
                "training          {:.2} s, {:.0} episodes/s (one core)",
                summary.train_seconds, summary.episodes_per_second
            );
            if let Some(waves) = &summary.motility {
                println!("waves, learned    {}", waves.learned);
                println!("waves, human      {}", waves.human);
            }
            let human = match run.tables {
                hil::learn::Tables::Central(_) => controller::Window::HUMAN.to_string(),
                hil::learn::Tables::Local(_) => {
                    format!("the human rule ({} around every neuron)", controller::Window::HUMAN)
                }
            };
            if summary.differs_from_human.is_empty() {
                println!("policy            {human} in every visited state");
            } else {
                println!("policy            {human} except:");
                let width = summary.differs_from_human.keys().map(String::len).max().unwrap_or(0).max(16);
                for (state, window) in &summary.differs_from_human {
                    println!("                  {state:<width$} {window}");
                }
            }
            println!("written           {}", args.out.display());
            Ok(())
        }
        Some(n) => {
            let Some(mut results) = results.take() else { return Ok(()) };
            let seeds: Vec<u64> = (0..u64::from(n)).map(|i| args.learner.seed + i).collect();
            let threads = args
                .threads
                .map_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()), |t| t as usize);
            let bar = bar(u64::from(config.episodes) * u64::from(n), Style::Episodes, !args.json);
            bar.set_message(format!("{} seeds of {}", n, config.name));
            let clock = Instant::now();
            let runs =
                hil::learn::study::run_seeds(&family, &evaluation, &config, &seeds, threads, &|done| {
                    if done % 64 == 0 {
                        bar.set_position(done);
                    }
                })?;
            bar.finish_and_clear();
            let study = hil::learn::study::Study::of(&runs, clock.elapsed().as_secs_f64(), threads);
            // The wave metrics of every seed's table and the human window on the first test start.
            let maps = evaluation.test.starts.first().map(|start| hil::learn::study::seed_maps(&runs, start));
            let maps = maps.transpose()?;
            let waves = maps.as_ref().map(|m| m.waves.clone()).unwrap_or_default();
            let ratios = hil::learn::study::episode_ratios(&runs, &evaluation.test)?;
            // One ceiling for the study's space and sets (issue 24), when the space is small.
            let flags = crate::optimum::flags(
                &args.out.join("seed-{seed}/q_table.json"),
                &args.scene,
                args.fixed_start,
            );
            let ceiling = hil::learn::study::study_ceiling(&runs, &evaluation, &flags)?;
            let study = study.with_waves(&waves).with_episodes(&ratios).with_ceiling(ceiling);
            hil::learn::files::write_study(&mut results, &runs, scene.rings, &study, (&waves, &ratios))?;
            if let Some(maps) = maps {
                for (run, map) in runs.iter().zip(maps.learned) {
                    let dir = std::path::PathBuf::from(format!("seed-{}", run.seed));
                    hil::learn::files::write_maps(&mut results, &dir, &[map])?;
                }
                hil::learn::files::write_maps(&mut results, std::path::Path::new(""), &[maps.human])?;
            }
            if !args.json {
                println!("scenes: {}", describe(&family));
            }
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

/// The scenes of a family in one line.
fn describe(family: &plant::Family) -> String {
    if family.ranges().is_empty() {
        return format!("one scene (bolus_z0 = {})", family.base().bolus_z0);
    }
    let ranges = family.ranges().iter().map(|r| format!("{} in [{}, {}]", r.key, r.lo, r.hi));
    let faults =
        family.fault_draws().iter().map(|d| format!("{} on a ring in {:?}", d.at(d.ring[0]).kind(), d.ring));
    format!("drawn per episode: {}", ranges.chain(faults).collect::<Vec<_>>().join(", "))
}

pub fn verify(args: VerifyArgs) -> Result<()> {
    let mut shipped_mismatches = Vec::new();
    let (config, seed, family, exported) = match &args.results {
        Some(dir) => {
            let json_path = dir.join("q_table.json");
            let shipped = hil::table::check_shipped(dir)?;
            shipped_mismatches = shipped.mismatches;
            let table = shipped.table;
            let family = match &table.provenance {
                Some(p) if args.scene.scene.is_none() => {
                    let trained = p
                        .family()
                        .map_err(|e| anyhow::anyhow!("{}: provenance: {e}", json_path.display()))?;
                    let base = crate::scene::for_table(None, &args.scene.set, Some(p))?;
                    let ranges: Vec<(&str, f64, f64)> = trained
                        .ranges()
                        .iter()
                        .filter(|r| {
                            !args.scene.set.iter().any(|a| a.split('=').next().map(str::trim) == Some(r.key))
                        })
                        .map(|r| (r.key, r.lo, r.hi))
                        .collect();
                    plant::Family::new(base, &ranges)?.with_faults(trained.fault_draws().to_vec())?
                }
                _ => crate::scene::family(args.scene.scene.as_deref(), &args.scene.set, true)?,
            };
            let tables = table
                .load_tables(family.base().rings)
                .map_err(|e| anyhow::anyhow!("{}: {e}", json_path.display()))?;
            (table.config.clone(), table.seed, family, Some(tables))
        }
        None => (
            args.learner.config()?,
            args.learner.seed,
            crate::scene::family(args.scene.scene.as_deref(), &args.scene.set, args.fixed_start)?,
            None,
        ),
    };
    let evaluation = config.evaluation(&family, Protocol::default())?;
    let bar = bar(u64::from(config.episodes), Style::Episodes, !args.json);
    bar.set_message(format!("lockstep {} seed {seed}", config.name));
    let run = hil::learn::train(&family, &evaluation, &config, seed, |done| {
        if done % 16 == 0 {
            bar.set_position(u64::from(done));
        }
    })?;
    bar.finish_and_clear();
    let reproduced = exported.as_ref().map(|tables| tables.same_fixed(&run.tables));
    let tables = exported.as_ref().unwrap_or(&run.tables);
    let check = hil::learn::verify::check_tables(tables);
    let names = tables.state_names();
    let visited_disagreeing: Vec<String> = check
        .disagreeing
        .iter()
        .filter(|s| {
            names.iter().position(|n| n == *s).is_some_and(|i| run.visits.get(i).is_some_and(|&v| v > 0))
        })
        .cloned()
        .collect();
    let mut failures = shipped_mismatches;
    if reproduced == Some(false) {
        failures
            .push("retraining with the table's config, seed and scenes gives a different table".to_string());
    }
    if !visited_disagreeing.is_empty() {
        failures.push(format!(
            "fixed and f64 greedy windows disagree in visited states: {}",
            visited_disagreeing.join(", ")
        ));
    }
    if args.json {
        let report = serde_json::json!({
            "config": config,
            "seed": seed,
            "results": args.results,
            "retrained_table_identical": reproduced,
            "table_check": check,
            "visited_disagreeing": visited_disagreeing,
            "lockstep": run.lockstep,
            "passed": failures.is_empty(),
            "failures": failures,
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
        print!("{}", hil::learn::verify::report(&check, &run.lockstep));
        println!("{}", if failures.is_empty() { "PASSED" } else { "FAILED" });
    }
    if !failures.is_empty() {
        bail!("verify failed: {}", failures.join("; "));
    }
    Ok(())
}
