//! `peristalsis simulate` and `peristalsis lammps`: one episode under a
//! fixed policy or a trained table.

use crate::scene::SceneArgs;
use anyhow::{bail, Context, Result};
use clap::Args;
use hil::output::dump::{Dump, Failure, StopOnFailure, Stopped};
use hil::sil::choice::Choice;
use hil::sil::policy::POLICY_SYNTAX;
use hil::viz::picture::{animate_tube, draw_tube, Snapshot};
use hil::{run_episode, FixedPolicy};
use plant::lammps::{Coupling, LammpsPlant};
use plant::{Oesophagus, Plant};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// The policy: a fixed one or a trained table (greedy).
    #[arg(long, default_value = "human", value_name = "POLICY", help = format!("The policy: {POLICY_SYNTAX} | table:FILE (a q_table.json from `train`, greedy) | windows:FILE (a replay: one window per step and line, e.g. 11000)"))]
    pub policy: String,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write the trajectory, one frame per control step, as extended XYZ (OVITO and ASE open it).
    #[arg(long, value_name = "FILE")]
    pub dump: Option<PathBuf>,
    /// With --dump, --vtk or --animate: every Nth control step only (the start is always written).
    #[arg(long, default_value_t = 1, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub dump_every: u64,
    /// Write the episode for ParaView: DIR/episode.pvd, a time series of DIR/frame_NNNNNN.vtu
    /// (membrane as a surface mesh with ring, contracting, displacement; the bolus as a vertex).
    #[arg(long, value_name = "DIR")]
    pub vtk: Option<PathBuf>,
    /// Write the episode as an animated SVG (a browser plays it; one frame per --dump-every steps).
    #[arg(long, value_name = "FILE.svg")]
    pub animate: Option<PathBuf>,
    /// Run even above the work budget (steps x substeps x particles x repeat).
    #[arg(long)]
    pub force: bool,
    /// Draw the tube and bolus at a few moments as SVG.
    #[arg(long, value_name = "FILE.svg")]
    pub picture: Option<PathBuf>,
    /// Draw the episode as a spatiotemporal map: time across, ring down, colour the wall load,
    /// a red band where rings contract, each bolus's path as a line.
    #[arg(long, value_name = "FILE.svg")]
    pub map: Option<PathBuf>,
    /// Moments in the picture (evenly spaced from start to end).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=20))]
    pub snapshots: u32,
    /// Run the episode this many times from the same start and report the mean time (for timing).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub repeat: u32,
    #[command(flatten)]
    pub plant: PlantArgs,
}

/// Which plant the controller is coupled to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PlantKind {
    /// The built-in plant (this crate's Rust model).
    Native,
    /// LAMMPS in this process through its C library (loaded at run time); under `mpirun -np N`
    /// LAMMPS decomposes the domain and every rank runs the same controller.
    Lammps,
}

#[derive(Args, Clone)]
pub struct PlantArgs {
    /// The plant: native, or LAMMPS through its C library (Debian's liblammps0, see
    /// scripts/install-lammps.sh); `mpirun -np N peristalsis ...` runs LAMMPS on N ranks.
    #[arg(long = "plant", value_enum, default_value_t = PlantKind::Native)]
    pub kind: PlantKind,
    /// With --plant lammps: a coupling file (TOML, plant::lammps::Coupling) naming the deck and its
    /// ring, bolus and contraction groups; default: the scene's own export and its coupling.
    #[arg(long, value_name = "FILE.toml")]
    pub coupling: Option<PathBuf>,
}

impl PlantArgs {
    /// The LAMMPS plant of `start` (its export, in a scratch folder of this process), or of the
    /// coupling file; the folder to remove afterwards.
    pub fn open_lammps(&self, start: &Oesophagus) -> Result<(LammpsPlant, PathBuf)> {
        let dir = std::env::temp_dir().join(format!("peristalsis-lammps-{}", std::process::id()));
        let plant = match &self.coupling {
            Some(path) => {
                let coupling = Coupling::read(path).context("--coupling")?;
                let rings = start.scene().rings as usize;
                if coupling.ring.len() != rings {
                    bail!(
                        "--coupling {}: {} rings, but the scene (and the controller) has {rings}; set --set rings={}",
                        path.display(),
                        coupling.ring.len(),
                        coupling.ring.len()
                    );
                }
                std::fs::create_dir_all(&dir).with_context(|| format!("{}", dir.display()))?;
                LammpsPlant::open(&coupling, Some(&dir.join("log.lammps")))?
            }
            None => plant::lammps::open_export(start, &dir)?,
        };
        Ok((plant, dir))
    }
}

#[derive(Args)]
pub struct LammpsArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Directory to write into (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The fixed policy; `rings:LIST` needs no coupling, a window is driven step by step from Python.
    #[arg(long, default_value = "human", value_name = "POLICY", help = format!("The fixed policy: {POLICY_SYNTAX}"))]
    pub policy: String,
    /// Also run LAMMPS (Debian's `lammps`, see scripts/install-lammps.sh) and compare with the plant.
    #[arg(long)]
    pub run: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Exports the deck into `out` as a whole: into `out`'s stage, then
/// committed (`hil::output::Results`), so a kill or a full disk leaves the
/// previous deck, never a data file of one scene with the input of another.
fn export_committed(
    start: &Oesophagus,
    actuation: &plant::lammps::Actuation,
    out: &std::path::Path,
) -> Result<plant::lammps::Export> {
    let mut results = hil::output::Results::open(out).with_context(|| format!("--out {}", out.display()))?;
    let staged = plant::lammps::export(start, actuation, &results.staging())?;
    let stage = results.staging();
    let mut names: Vec<PathBuf> = std::fs::read_dir(&stage)
        .with_context(|| format!("--out {}", out.display()))?
        .map(|entry| entry.map(|e| PathBuf::from(e.file_name())))
        .collect::<std::io::Result<_>>()
        .with_context(|| format!("--out {}", out.display()))?;
    names.sort();
    for name in &names {
        results.adopt(name)?;
    }
    results.commit()?;
    let moved = |p: &std::path::Path| out.join(p.strip_prefix(&stage).unwrap_or(p));
    Ok(plant::lammps::Export {
        dir: out.to_path_buf(),
        input: moved(&staged.input),
        driver: staged.driver.as_deref().map(moved),
        trajectory: moved(&staged.trajectory),
        log: moved(&staged.log),
        steps: staged.steps,
    })
}

pub fn lammps(args: LammpsArgs) -> Result<()> {
    use plant::lammps::{run, Actuation};
    let scene = args.scene.load()?;
    let policy = hil::sil::choice::fixed_policy(&args.policy, &scene)?;
    let actuation = match policy {
        FixedPolicy::Rings(word) => Actuation::Fixed(word),
        FixedPolicy::Window(window) => Actuation::Window(window),
    };
    let start = Oesophagus::new(&scene)?;
    let files = export_committed(&start, &actuation, &args.out)?;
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
        let count = plant.bolus_count();
        let mut boluses: Vec<Vec<f64>> = (0..count).map(|i| vec![plant.bolus_z_of(i)]).collect();
        run_episode(&mut plant, &mut policy.on(scene.rings), |moment| {
            if moment.plant.steps_done() > 0 {
                trajectory.push(moment.plant.bolus_position().z);
                for (i, z) in boluses.iter_mut().enumerate() {
                    z.push(moment.plant.bolus_z_of(i));
                }
            }
        })?;
        let plant_seconds = clock.elapsed().as_secs_f64();
        let dz = |t: &[f64]| t.last().copied().unwrap_or(0.0) - t.first().copied().unwrap_or(0.0);
        let (plant_dz, lammps_dz) = (dz(&trajectory), dz(&lmp.trajectory));
        // Every bolus, every step (the first bolus's trajectory is `trajectory`).
        let max_diff = boluses
            .iter()
            .zip(&lmp.boluses)
            .flat_map(|(p, l)| p.iter().zip(l).map(|(a, b)| (a - b).abs()))
            .fold(0.0, f64::max);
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

pub fn simulate(args: SimulateArgs) -> Result<()> {
    // A trained table runs on its own scene unless --scene says otherwise; --set applies on top.
    let scene = match args.policy.strip_prefix("table:") {
        Some(file) => {
            let table = hil::table::TableFile::read(std::path::Path::new(file))
                .map_err(|e| anyhow::Error::new(e).context("--policy table"))?;
            let scene = crate::scene::for_table(
                args.scene.scene.as_deref(),
                &args.scene.set,
                table.provenance.as_ref(),
            )?;
            // The sensor word the table's state reads, on a --scene file too.
            table.config.sensed(scene)
        }
        None => args.scene.load()?,
    };
    let policy = Choice::parse(&args.policy, &scene)?;
    let setup = Instant::now();
    let start = Oesophagus::new(&scene)?;
    let setup_seconds = setup.elapsed().as_secs_f64();
    let (residual_membrane, residual_bolus) = start.residual_forces();
    // The plant's own scene: with unsafe_step = "substep" it runs more substeps than asked.
    let scene = start.scene().clone();
    if let Some(seconds) = hil::sil::budget::check("simulate", &scene, f64::from(args.repeat), args.force)? {
        eprintln!("simulate: about {seconds:.0} s of plant on one core");
    }

    if args.plant.kind == PlantKind::Lammps {
        return simulate_lammps(&args, &policy, &start);
    }

    // Only what was asked for is watched: no frames are copied otherwise.
    let mut dump = match &args.dump {
        Some(path) => Some(Dump::create(path, args.dump_every).context("--dump")?),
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
    let mut vtk = match &args.vtk {
        Some(dir) => Some(hil::viz::vtk::VtkSeries::create(dir).context("--vtk")?),
        None => None,
    };
    let mut frames = Vec::new();
    // The wave metrics are always measured (in memory of the tube's size); the map's record
    // (of the episode's length) only for --map.
    let mut meter = hil::motility::Meter::new(&start);
    let mut map = args.map.as_ref().map(|_| hil::motility::EpisodeRecord::new(&start));
    // A failed dump or VTK write stops the episode at the next control step.
    let failure = Failure::default();

    let clock = Instant::now();
    let mut plant = start.clone();
    let mut controller = StopOnFailure::new(policy.controller(), &failure);
    let mut summary = run_episode(&mut plant, &mut controller, |moment| {
        let (p, word) = (moment.plant, moment.actuator());
        if let Some(dump) = dump.as_mut().filter(|_| !failure.failed()) {
            failure.record(dump.frame(p, word));
        }
        meter.record(p, word);
        if let Some(map) = map.as_mut() {
            map.record(p, word);
        }
        if moments.contains(&p.steps_done()) {
            snapshots.push(Snapshot::of(p, word));
        }
        if p.steps_done() % args.dump_every == 0 {
            if let Some(series) = vtk.as_mut().filter(|_| !failure.failed()) {
                failure.record(series.write_frame(p, word));
            }
            if args.animate.is_some() {
                frames.push(Snapshot::of(p, word));
            }
        }
    })
    .map_err(|e| match e {
        Stopped::Controller(blow_up) => anyhow::Error::from(blow_up),
        output => anyhow::Error::from(output).context(if args.dump.is_some() { "--dump" } else { "--vtk" }),
    })?;
    for _ in 1..args.repeat {
        plant = start.clone();
        summary = run_episode(&mut plant, &mut policy.controller(), |_| {})?;
    }
    let wall_seconds = clock.elapsed().as_secs_f64();
    if let Some(dump) = dump {
        dump.finish().context("--dump")?;
    }
    if let Some(path) = &args.picture {
        draw_tube(path, &snapshots, &plant)?;
    }
    if let (Some(path), Some(map)) = (&args.map, &map) {
        hil::viz::map::draw_map(path, map, &policy.to_string()).context("--map")?;
    }
    let motility = meter.motility();
    let vtk_series = vtk.map(|series| series.finish().context("--vtk")).transpose()?;
    if let Some(path) = &args.animate {
        animate_tube(path, &frames, &plant).map_err(|e| anyhow::anyhow!("--animate: {e}"))?;
    }

    let episode_seconds = wall_seconds / f64::from(args.repeat);
    // Each bolus's axial distance (final_dz is their mean).
    let bolus_dz: Vec<f64> =
        (0..plant.bolus_count()).map(|i| plant.bolus_z_of(i) - start.bolus_z_of(i)).collect();
    if args.json {
        let mut report = serde_json::json!({
            "policy": policy.to_string(),
            "final_dz": summary.final_dz,
            "bolus_dz": bolus_dz,
            "steps": summary.steps,
            "steps_without_firing": summary.steps_without_firing,
            "max_firing": summary.max_firing,
            "mean_reward": summary.mean_reward,
            "final_bolus_z": plant.bolus_position().z,
            "wall_seconds": wall_seconds,
            "episode_seconds": episode_seconds,
            "repeat": args.repeat,
            "setup_seconds": setup_seconds,
            "start_residual_force": { "membrane_max": residual_membrane, "bolus": residual_bolus },
            "step_check": start.step_check().to_string(),
            "motility": motility,
            "scene": scene,
        });
        if let Some(units) = &scene.units {
            report["si"] = serde_json::json!({
                "final_dz_m": summary.final_dz * units.length,
                "bolus_dz_m": bolus_dz.iter().map(|dz| dz * units.length).collect::<Vec<_>>(),
                "episode_time_s": f64::from(summary.steps) * scene.dt * units.time,
                "motility": motility.in_si(units),
            });
        }
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("policy            {policy}");
        println!(
            "final_dz          {:.9}  (bolus z {:.6} -> {:.6})",
            summary.final_dz,
            start.bolus_position().z,
            plant.bolus_position().z
        );
        if bolus_dz.len() > 1 {
            let each: Vec<String> = bolus_dz.iter().map(|dz| format!("{dz:.9}")).collect();
            println!("bolus_dz          {} (final_dz is their mean)", each.join(" "));
        }
        println!("steps             {} x dt {} ({} substeps)", summary.steps, scene.dt, scene.substeps);
        println!("no neuron fired   {} steps", summary.steps_without_firing);
        if summary.max_firing > 1 {
            println!("most firing       {} at once", summary.max_firing);
        }
        println!("start residual    {residual_membrane:.2e} (membrane, max) {residual_bolus:.2e} (bolus)");
        println!("step check        {}", start.step_check());
        println!("motility          {motility}");
        if let Some(units) = &scene.units {
            let time = f64::from(summary.steps) * scene.dt * units.time;
            println!("in SI             final_dz {:.4} m over {time:.3} s", summary.final_dz * units.length);
            println!("motility (SI)     {} (m/s, s, Pa)", motility.in_si(units));
        }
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
        if let Some(path) = &args.map {
            println!("map               {}", path.display());
        }
        if let Some(path) = &vtk_series {
            println!("ParaView series   {}", path.display());
        }
        if let Some(path) = &args.animate {
            println!("animation         {} ({} frames)", path.display(), frames.len());
        }
    }
    Ok(())
}

/// `simulate --plant lammps`: one episode on LAMMPS; under MPI every rank runs it, rank 0 reports.
fn simulate_lammps(args: &SimulateArgs, policy: &Choice, start: &Oesophagus) -> Result<()> {
    if args.dump.is_some() || args.picture.is_some() || args.map.is_some() || args.repeat != 1 {
        bail!(
            "--dump, --picture, --map and --repeat need --plant native (LAMMPS writes its own dumps from the deck)"
        );
    }
    let setup = Instant::now();
    let (mut plant, dir) = args.plant.open_lammps(start)?;
    let setup_seconds = setup.elapsed().as_secs_f64();
    let z0: Vec<f64> = (0..plant.bolus_count()).map(|i| plant.bolus_z_of(i)).collect();
    let clock = Instant::now();
    let summary = run_episode(&mut plant, &mut policy.controller(), |_| {})?;
    let wall_seconds = clock.elapsed().as_secs_f64();
    let (timing, rank, ranks, version) = (plant.timing(), plant.rank(), plant.ranks(), plant.version());
    let final_bolus_z = plant.bolus_z();
    // Each bolus's axial distance (final_dz is their mean).
    let bolus_dz: Vec<f64> = z0.iter().enumerate().map(|(i, z)| plant.bolus_z_of(i) - z).collect();
    drop(plant);
    let _ = std::fs::remove_dir_all(&dir);
    plant::lammps::finalize_mpi();
    if rank != 0 {
        return Ok(());
    }
    let per_step = |s: f64| s / timing.steps.max(1) as f64;
    let outside = timing.step_seconds - timing.run_seconds;
    if args.json {
        let report = serde_json::json!({
            "policy": policy.to_string(),
            "plant": "lammps",
            "lammps_version": version,
            "ranks": ranks,
            "coupling": args.plant.coupling,
            "final_dz": summary.final_dz,
            "bolus_dz": bolus_dz,
            "steps": summary.steps,
            "steps_without_firing": summary.steps_without_firing,
            "max_firing": summary.max_firing,
            "mean_reward": summary.mean_reward,
            "final_bolus_z": final_bolus_z,
            "wall_seconds": wall_seconds,
            "setup_seconds": setup_seconds,
            "step_seconds": per_step(timing.step_seconds),
            "run_seconds_per_step": per_step(timing.run_seconds),
            "coupling_seconds_per_step": per_step(outside),
            "coupling_share": outside / timing.step_seconds.max(f64::MIN_POSITIVE),
        });
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("policy            {policy}");
        println!("plant             LAMMPS {version} in process, {ranks} rank(s)");
        println!("final_dz          {:.9}  (bolus z -> {:.6})", summary.final_dz, final_bolus_z);
        println!("steps             {}", summary.steps);
        println!("no neuron fired   {} steps", summary.steps_without_firing);
        if summary.max_firing > 1 {
            println!("most firing       {} at once", summary.max_firing);
        }
        println!(
            "time              {:.1} us per control step: {:.1} us in LAMMPS `run`, {:.1} us coupling ({:.1}%); set-up {:.1} ms",
            1e6 * per_step(timing.step_seconds),
            1e6 * per_step(timing.run_seconds),
            1e6 * per_step(outside),
            100.0 * outside / timing.step_seconds.max(f64::MIN_POSITIVE),
            1e3 * setup_seconds
        );
    }
    Ok(())
}
