//! `peristalsis`: run, train and check the self-learning oesophagus.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use hil::picture::{draw_tube, Snapshot};
use hil::policy::POLICY_SYNTAX;
use hil::trajectory::XyzWriter;
use hil::{run_episode, FixedPolicy};
use plant::{Oesophagus, Scene};
use std::io::BufWriter;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "peristalsis",
    version,
    about = "A self-learning in-silico oesophagus (discrete multiphysics + Q-learning)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the scene (the built-in paper scene unless --scene/--set change it) as TOML.
    Scene(SceneArgs),
    /// Run one episode under a fixed policy and print a summary.
    Simulate(SimulateArgs),
    /// Export the scene and a fixed policy to LAMMPS (data file, input deck, coupling driver);
    /// with --run, run LAMMPS and the plant on it and compare the bolus trajectories.
    Lammps(LammpsArgs),
    /// Train the Q-learning controller in the loop (fixed-point learner, f64 reference in
    /// lockstep) and write the learning curve, the table (JSON and Rust) and a summary;
    /// with --seeds N, run a seed study on all cores.
    Train(TrainArgs),
    /// Show that the fixed-point controller reproduces the f64 learner's policy: the exported
    /// table against the f64 table, and the two learners in lockstep over training.
    Verify(VerifyArgs),
    /// Run the controller as a process speaking the bus frames on stdin/stdout (docs/firmware.md),
    /// for any plant to drive, e.g. a LAMMPS Python script.
    Controller(hil::pil_cli::ControllerArgs),
    /// Processor-in-the-loop: the plant here, the controller as Cortex-M firmware in QEMU; checks it
    /// against SIL bit for bit and measures its cost (instructions per step, flash, RAM).
    Pil(hil::pil_cli::PilArgs),
    /// Write the numerics report (Markdown, SVG plots, CSV): error against run time for the
    /// integrators and the number formats, the step check, stiff and extreme scenes.
    Report(hil::report::ReportArgs),
}

/// Which learner configuration, with optional overrides.
#[derive(Args, Clone)]
struct LearnerArgs {
    /// Named learner configuration (the first is the default).
    #[arg(long, default_value = hil::learner::CONFIG_NAMES[0], value_parser = clap::builder::PossibleValuesParser::new(hil::learner::CONFIG_NAMES))]
    config: String,
    /// Override: training episodes.
    #[arg(long)]
    episodes: Option<u32>,
    /// Override: learning rate (at the first episode; also the last unless --alpha-end).
    #[arg(long)]
    alpha: Option<f64>,
    /// Override: learning rate at the last episode.
    #[arg(long)]
    alpha_end: Option<f64>,
    /// Override: discount.
    #[arg(long)]
    gamma: Option<f64>,
    /// Override: share of the episodes over which epsilon falls to 0.
    #[arg(long)]
    decay: Option<f64>,
    /// Override: epsilon at episode 0.
    #[arg(long)]
    epsilon_start: Option<f64>,
    /// Override: state encoding, paper | dwell:E1,E2.. | shared[:E1,E2..] (dwell edges in steps).
    #[arg(long)]
    state: Option<String>,
    /// Override: exploration hold, 0 = per step, 1 = hold a random window while the same ring
    /// fires, N > 1 = hold it for N decisions.
    #[arg(long)]
    hold: Option<u16>,
    /// Override: greedy evaluations during training, the best one kept (0 = keep the final table).
    #[arg(long)]
    evaluations: Option<u32>,
    /// Exploration seed (a seed fully determines a run).
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

impl LearnerArgs {
    fn config(&self) -> Result<hil::learner::Config> {
        let mut c = hil::learner::Config::named(&self.config).context("unknown --config")?;
        // A different number of episodes keeps the name; any other override makes it custom.
        let custom = self.alpha.is_some()
            || self.alpha_end.is_some()
            || self.gamma.is_some()
            || self.decay.is_some()
            || self.epsilon_start.is_some()
            || self.state.is_some()
            || self.hold.is_some()
            || self.evaluations.is_some();
        if let Some(e) = self.episodes {
            c.episodes = e;
        }
        if let Some(a) = self.alpha {
            c.alpha = a;
            c.alpha_end = self.alpha_end.unwrap_or(a);
        }
        if let Some(a) = self.alpha_end {
            c.alpha_end = a;
        }
        if let Some(g) = self.gamma {
            c.gamma = g;
        }
        if let Some(d) = self.decay {
            c.decay = d;
        }
        if let Some(e) = self.epsilon_start {
            c.epsilon_start = e;
        }
        if let Some(h) = self.hold {
            c.hold = h;
        }
        if let Some(n) = self.evaluations {
            c.evaluations = n;
        }
        if let Some(s) = &self.state {
            c.state = hil::learner::StateKind::parse(s).map_err(anyhow::Error::msg)?;
        }
        if custom {
            c.name = format!("{}+custom", c.name);
        }
        Ok(c)
    }
}

#[derive(Args)]
struct TrainArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    learner: LearnerArgs,
    /// Directory to write into (created if missing).
    #[arg(long, default_value = "results", value_name = "DIR")]
    out: PathBuf,
    /// Run a seed study: this many seeds, from --seed on, in parallel.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1000))]
    seeds: Option<u32>,
    /// Threads for --seeds (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Print the summary as JSON (no progress bar).
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct VerifyArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    learner: LearnerArgs,
    /// A `train` results directory (q_table.json, q_table.rs, summary.json); without it, verify trains.
    #[arg(long, value_name = "DIR")]
    results: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct LammpsArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Directory to write into (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// The fixed policy; `rings:LIST` needs no coupling, a window is driven step by step from Python.
    #[arg(long, default_value = "human", value_name = "POLICY", help = format!("The fixed policy: {POLICY_SYNTAX}"))]
    policy: String,
    /// Also run LAMMPS (Debian's `lammps`, see scripts/install-lammps.sh) and compare with the plant.
    #[arg(long)]
    run: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Where the scene comes from: the built-in paper scene, a file, overrides.
#[derive(Args)]
struct SceneArgs {
    /// Scene file (TOML); keys it leaves out keep the built-in default.
    #[arg(long, value_name = "FILE")]
    scene: Option<PathBuf>,
    /// Override one scene key, e.g. --set k_s=200 (repeatable; applied in order).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

impl SceneArgs {
    fn load(&self) -> Result<Scene> {
        let mut scene = match &self.scene {
            Some(path) => Scene::from_file(path)?,
            None => Scene::default(),
        };
        for assignment in &self.set {
            scene = scene.with_override(assignment)?;
        }
        Ok(scene)
    }
}

#[derive(Args)]
struct SimulateArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// The policy: a fixed one or a trained table (greedy).
    #[arg(long, default_value = "human", value_name = "POLICY", help = format!("The policy: {POLICY_SYNTAX} | table:FILE (a q_table.json from `train`, greedy)"))]
    policy: String,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Write the trajectory, one frame per control step, as extended XYZ (OVITO opens it).
    #[arg(long, value_name = "FILE")]
    dump: Option<PathBuf>,
    /// Draw the tube and bolus at a few moments as SVG.
    #[arg(long, value_name = "FILE.svg")]
    picture: Option<PathBuf>,
    /// Moments in the picture (evenly spaced from start to end).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=20))]
    snapshots: u32,
    /// Run the episode this many times from the same start and report the mean time (for timing).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    repeat: u32,
}

fn main() {
    if let Err(e) = run(Cli::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Scene(args) => {
            print!("{}", args.load()?.to_toml());
            Ok(())
        }
        Command::Simulate(args) => simulate(args),
        Command::Lammps(args) => lammps(args),
        Command::Train(args) => train(args),
        Command::Verify(args) => verify(args),
        Command::Controller(args) => hil::pil_cli::controller(args),
        Command::Pil(args) => hil::pil_cli::pil(args),
        Command::Report(args) => hil::report::cli(&args),
    }
}

/// What `simulate` runs: a fixed policy or a trained table acting greedily.
enum SimPolicy {
    Fixed(FixedPolicy, u32),
    Table(String, controller::StateSpace, Box<hil::learner::FixedTable>),
}

enum SimController {
    Fixed(hil::policy::FixedController),
    Table(hil::learner::Greedy<controller::DefaultFixed>),
}

impl hil::BusController for SimController {
    fn act(&mut self, sensor: controller::SensorWord, reward: f64) -> controller::ActuatorWord {
        match self {
            SimController::Fixed(c) => c.act(sensor, reward),
            SimController::Table(c) => c.act(sensor, reward),
        }
    }
}

impl SimPolicy {
    fn parse(text: &str, scene: &Scene) -> Result<SimPolicy> {
        match text.strip_prefix("table:") {
            Some(file) => {
                let path = std::path::Path::new(file);
                let table =
                    hil::export::TableFile::read(path).map_err(|e| anyhow::anyhow!("--policy table:{e}"))?;
                let (space, fixed, _) = table.load(scene.rings).map_err(|e| {
                    anyhow::anyhow!("--policy table:{}: does not fit the scene: {e}", path.display())
                })?;
                Ok(SimPolicy::Table(text.to_string(), space, fixed))
            }
            None => Ok(SimPolicy::Fixed(fixed_policy(text, scene)?, scene.rings)),
        }
    }

    fn controller(&self) -> SimController {
        match self {
            SimPolicy::Fixed(p, rings) => SimController::Fixed(p.on(*rings)),
            SimPolicy::Table(_, space, table) => match hil::learner::Greedy::new(*space, table) {
                Some(g) => SimController::Table(g),
                None => SimController::Fixed(
                    FixedPolicy::Rings(controller::ActuatorWord::RELAXED).on(space.rings()),
                ),
            },
        }
    }
}

impl std::fmt::Display for SimPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimPolicy::Fixed(p, _) => write!(f, "{p}"),
            SimPolicy::Table(text, _, _) => f.write_str(text),
        }
    }
}

/// Parses a fixed policy and checks its absolute rings exist in the scene.
fn fixed_policy(text: &str, scene: &Scene) -> Result<FixedPolicy> {
    let policy: FixedPolicy = text.parse().map_err(anyhow::Error::msg)?;
    if let FixedPolicy::Rings(word) = policy {
        if let Some(ring) = (scene.rings..controller::MAX_RINGS).find(|&k| word.contracts(k)) {
            bail!(
                "--policy {policy}: ring {ring} does not exist; the scene has rings 0..{}",
                scene.rings - 1
            );
        }
    }
    Ok(policy)
}

fn lammps(args: LammpsArgs) -> Result<()> {
    use plant::lammps::{export, run, Actuation};
    let scene = args.scene.load()?;
    let policy = fixed_policy(&args.policy, &scene)?;
    let actuation = match policy {
        FixedPolicy::Rings(word) => Actuation::Fixed(word),
        FixedPolicy::Window(window) => Actuation::Window(window),
    };
    let start = Oesophagus::new(&scene)?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("--out {}", args.out.display()))?;
    let files = export(&start, &actuation, &args.out)?;
    let mut report = serde_json::json!({
        "policy": policy.to_string(),
        "dir": files.dir,
        "input": files.input,
        "driver": files.driver,
        "trajectory": files.trajectory,
    });
    if args.run {
        let lmp = run(&files)?;
        let clock = Instant::now();
        let mut plant = start.clone();
        let mut trajectory = vec![plant.bolus_position().z];
        run_episode(&mut plant, &mut policy.on(scene.rings), |p, _| {
            if p.steps_done() > 0 {
                trajectory.push(p.bolus_position().z);
            }
        })?;
        let plant_seconds = clock.elapsed().as_secs_f64();
        let dz = |t: &[f64]| t.last().copied().unwrap_or(0.0) - t.first().copied().unwrap_or(0.0);
        let (plant_dz, lammps_dz) = (dz(&trajectory), dz(&lmp.trajectory));
        let max_diff = trajectory.iter().zip(&lmp.trajectory).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        report["plant_final_dz"] = plant_dz.into();
        report["lammps_final_dz"] = lammps_dz.into();
        report["relative_difference"] =
            ((plant_dz - lammps_dz).abs() / plant_dz.abs().max(f64::MIN_POSITIVE)).into();
        report["max_z_difference"] = max_diff.into();
        report["plant_seconds"] = plant_seconds.into();
        report["lammps_wall_seconds"] = lmp.wall_seconds.into();
        report["lammps_loop_seconds"] = lmp.loop_seconds.into();
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!("LAMMPS export of policy {policy} in {}", files.dir.display());
    println!("  input deck   {}", files.input.display());
    match &files.driver {
        Some(d) => println!("  driver       {} (run: /usr/bin/python3 {})", d.display(), d.display()),
        None => println!("  run with     cd {} && lmp -in in.lammps", files.dir.display()),
    }
    if args.run {
        println!("  final_dz     plant {:.12}  LAMMPS {:.12}  (relative difference {:.2e}, largest |z| difference {:.2e})",
            report["plant_final_dz"], report["lammps_final_dz"], report["relative_difference"].as_f64().unwrap_or(f64::NAN),
            report["max_z_difference"].as_f64().unwrap_or(f64::NAN));
        println!(
            "  time         plant {:.2} ms, LAMMPS {:.1} ms loop / {:.0} ms process",
            report["plant_seconds"].as_f64().unwrap_or(0.0) * 1e3,
            report["lammps_loop_seconds"].as_f64().unwrap_or(f64::NAN) * 1e3,
            report["lammps_wall_seconds"].as_f64().unwrap_or(0.0) * 1e3
        );
    }
    Ok(())
}

fn simulate(args: SimulateArgs) -> Result<()> {
    let scene = args.scene.load()?;
    let policy = SimPolicy::parse(&args.policy, &scene)?;
    let setup = Instant::now();
    let start = Oesophagus::new(&scene)?;
    let setup_seconds = setup.elapsed().as_secs_f64();
    let (residual_membrane, residual_bolus) = start.residual_forces();
    // The plant's own scene: with unsafe_step = "substep" it runs more substeps than asked.
    let scene = start.scene().clone();

    // Only what was asked for is watched: no frames are copied otherwise.
    let mut dump = match &args.dump {
        Some(path) => Some(XyzWriter::new(BufWriter::new(
            std::fs::File::create(path).with_context(|| format!("--dump {}", path.display()))?,
        ))),
        None => None,
    };
    let moments: Vec<u64> = match args.picture {
        Some(_) => {
            let last = u64::from(scene.steps);
            let k = u64::from(args.snapshots);
            (0..k).map(|i| if k == 1 { last } else { i * last / (k - 1) }).collect()
        }
        None => Vec::new(),
    };
    let mut snapshots = Vec::new();
    let mut dump_error = None;

    let clock = Instant::now();
    let mut plant = start.clone();
    let mut summary = run_episode(&mut plant, &mut policy.controller(), |p, word| {
        if let Some(writer) = dump.as_mut() {
            if let Err(e) = writer.write_frame(p, word) {
                dump_error.get_or_insert(e);
            }
        }
        if moments.contains(&p.steps_done()) {
            snapshots.push(Snapshot::of(p, word));
        }
    })?;
    for _ in 1..args.repeat {
        plant = start.clone();
        summary = run_episode(&mut plant, &mut policy.controller(), |_, _| {})?;
    }
    let wall_seconds = clock.elapsed().as_secs_f64();
    if let Some(e) = dump_error {
        bail!("--dump: {e}");
    }
    if let Some(writer) = dump {
        writer.finish().context("--dump")?;
    }
    if let Some(path) = &args.picture {
        draw_tube(path, &snapshots, &plant).map_err(anyhow::Error::msg)?;
    }

    let episode_seconds = wall_seconds / f64::from(args.repeat);
    if args.json {
        let report = serde_json::json!({
            "policy": policy.to_string(),
            "final_dz": summary.final_dz,
            "steps": summary.steps,
            "steps_without_firing": summary.steps_without_firing,
            "mean_reward": summary.mean_reward,
            "final_bolus_z": plant.bolus_position().z,
            "wall_seconds": wall_seconds,
            "episode_seconds": episode_seconds,
            "repeat": args.repeat,
            "setup_seconds": setup_seconds,
            "start_residual_force": { "membrane_max": residual_membrane, "bolus": residual_bolus },
            "step_check": start.step_check().to_string(),
            "scene": scene,
        });
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("policy            {policy}");
        println!(
            "final_dz          {:.9}  (bolus z {:.6} -> {:.6})",
            summary.final_dz,
            scene.bolus_z0,
            plant.bolus_position().z
        );
        println!("steps             {} x dt {} ({} substeps)", summary.steps, scene.dt, scene.substeps);
        println!("no neuron fired   {} steps", summary.steps_without_firing);
        println!("start residual    {residual_membrane:.2e} (membrane, max) {residual_bolus:.2e} (bolus)");
        println!("step check        {}", start.step_check());
        println!(
            "wall time         {:.3} ms per episode ({} run(s)), setup {:.3} ms",
            episode_seconds * 1e3,
            args.repeat,
            setup_seconds * 1e3
        );
        if let Some(path) = &args.dump {
            println!("trajectory        {}", path.display());
        }
        if let Some(path) = &args.picture {
            println!("picture           {}", path.display());
        }
    }
    Ok(())
}

fn progress_bar(total: u64, hidden: bool) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if hidden || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(total);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} episodes, {per_sec}, eta {eta}")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

fn train(args: TrainArgs) -> Result<()> {
    let scene = args.scene.load()?;
    let config = args.learner.config()?;
    config.validate(scene.rings).map_err(anyhow::Error::msg)?;
    let start = Oesophagus::new(&scene)?;
    match args.seeds {
        None => {
            let bar = progress_bar(u64::from(config.episodes), args.json);
            bar.set_message(format!("train {} seed {}", config.name, args.learner.seed));
            let run = hil::learner::train(&start, &config, args.learner.seed, |done| {
                if done % 16 == 0 {
                    bar.set_position(u64::from(done));
                }
            })
            .map_err(anyhow::Error::msg)?;
            bar.finish_and_clear();
            let summary = hil::train::write_run(&args.out, &run, scene.rings).map_err(anyhow::Error::msg)?;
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
            let threads =
                args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let bar = progress_bar(u64::from(config.episodes) * u64::from(n), args.json);
            bar.set_message(format!("{} seeds of {}", n, config.name));
            let clock = Instant::now();
            let runs = hil::study::run_seeds(&start, &config, &seeds, threads, &|done| {
                if done % 64 == 0 {
                    bar.set_position(done);
                }
            })
            .map_err(anyhow::Error::msg)?;
            bar.finish_and_clear();
            let study = hil::study::Study::of(&runs, clock.elapsed().as_secs_f64(), threads);
            hil::train::write_study(&args.out, &runs, scene.rings, &study).map_err(anyhow::Error::msg)?;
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

fn verify(args: VerifyArgs) -> Result<()> {
    let scene = args.scene.load()?;
    let start = Oesophagus::new(&scene)?;
    let (config, seed, exported) = match &args.results {
        Some(dir) => {
            let json_path = dir.join("q_table.json");
            let table = hil::export::TableFile::read(&json_path).map_err(anyhow::Error::msg)?;
            let rs_path = dir.join("q_table.rs");
            let source =
                std::fs::read_to_string(&rs_path).with_context(|| format!("{}", rs_path.display()))?;
            let rs_bits = hil::export::parse_rust_bits(&source).map_err(anyhow::Error::msg)?;
            if rs_bits != table.bits {
                bail!("{} and {} hold different bits", rs_path.display(), json_path.display());
            }
            let (space, fixed, float) =
                table.load(scene.rings).map_err(|e| anyhow::anyhow!("{}: {e}", json_path.display()))?;
            (table.config.clone(), table.seed, Some((space, fixed, float)))
        }
        None => (args.learner.config()?, args.learner.seed, None),
    };
    let bar = progress_bar(u64::from(config.episodes), args.json);
    bar.set_message(format!("lockstep {} seed {seed}", config.name));
    let run = hil::learner::train(&start, &config, seed, |done| {
        if done % 16 == 0 {
            bar.set_position(u64::from(done));
        }
    })
    .map_err(anyhow::Error::msg)?;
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
