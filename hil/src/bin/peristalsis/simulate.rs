//! `peristalsis simulate` and `peristalsis lammps`: their flags and printing
//! (the episode, its report and the cross-check are `hil::simulate` and `hil::lammps`).

use crate::scene::SceneArgs;
use anyhow::{bail, Result};
use clap::Args;
use hil::lammps::CrossCheck;
use hil::sil::choice::Choice;
use hil::sil::policy::POLICY_SYNTAX;
use hil::simulate::Watch;
use hil::FixedPolicy;
use plant::Oesophagus;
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
    /// Also run LAMMPS (Debian's `lammps`, see scripts/install-lammps.sh) and compare with the
    /// plant: every bolus at every control step; exits 1 past --tolerance.
    #[arg(long)]
    pub run: bool,
    /// With --run: the largest per-step |z| difference allowed (reduced length). Round-off grows
    /// fast from an unstable rest (a bolus held by its own ring); such a run needs about 1e-6.
    #[arg(long, default_value_t = hil::lammps::DEFAULT_TOLERANCE, value_name = "DZ")]
    pub tolerance: f64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn lammps(args: LammpsArgs) -> Result<()> {
    use plant::lammps::Actuation;
    let scene = args.scene.load()?;
    let policy = hil::sil::choice::fixed_policy(&args.policy, &scene)?;
    let actuation = match policy {
        FixedPolicy::Rings(word) => Actuation::Fixed(word),
        FixedPolicy::Window(window) => Actuation::Window(window),
    };
    let start = Oesophagus::new(&scene)?;
    let files = hil::lammps::export_committed(&start, &actuation, &args.out)?;
    let check =
        if args.run { Some(CrossCheck::run(&start, &actuation, &files, args.tolerance)?) } else { None };
    if args.json {
        let mut report = serde_json::json!({
            "policy": policy.to_string(),
            "dir": files.dir,
            "input": files.input,
            "driver": files.driver,
            "trajectory": files.trajectory,
        });
        if let Some(check) = &check {
            report["crosscheck"] = serde_json::to_value(check)?;
            report["agrees"] = check.agrees().into();
        }
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("LAMMPS export of policy {policy} in {}", files.dir.display());
        println!("  input deck   {}", files.input.display());
        match &files.driver {
            Some(d) => println!("  driver       {} (run: /usr/bin/python3 {})", d.display(), d.display()),
            None => println!("  run with     cd {} && lmp -in in.lammps", files.dir.display()),
        }
        if let Some(check) = &check {
            let a = check.agreement;
            println!(
                "  final_dz     plant {:.12}  LAMMPS {:.12}  (relative difference {:.2e})",
                a.final_dz_plant, a.final_dz_lammps, a.final_dz_rel
            );
            println!(
                "  per step     largest |z| difference {:.2e} ({:.2e} of the travel), tolerance {:.1e}: {}",
                a.max_step_abs,
                a.max_step_rel,
                check.tolerance,
                if check.agrees() { "agree" } else { "DISAGREE" }
            );
            println!(
                "  time         plant {:.2} ms, LAMMPS {:.1} ms loop / {:.0} ms process",
                check.plant_seconds * 1e3,
                check.lammps_loop_seconds.unwrap_or(f64::NAN) * 1e3,
                check.lammps_wall_seconds * 1e3
            );
        }
    }
    match check {
        Some(check) if !check.agrees() => bail!(
            "the plant and LAMMPS disagree: largest per-step |z| difference {:.3e} > --tolerance {:.1e}",
            check.agreement.max_step_abs,
            check.tolerance
        ),
        _ => Ok(()),
    }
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
    // The plant's own scene: with unsafe_step = "substep" it runs more substeps than asked.
    let scene = start.scene().clone();
    if let Some(seconds) = hil::sil::budget::check("simulate", &scene, f64::from(args.repeat), args.force)? {
        eprintln!("simulate: about {seconds:.0} s of plant on one core");
    }

    let watch = Watch {
        dump: args.dump.clone(),
        vtk: args.vtk.clone(),
        animate: args.animate.clone(),
        every: args.dump_every,
        picture: args.picture.clone(),
        snapshots: args.snapshots,
        map: args.map.clone(),
        repeat: args.repeat,
    };
    if args.plant.kind == PlantKind::Lammps {
        let report = hil::simulate::run_lammps(&policy, &start, args.plant.coupling.as_deref(), &watch)?;
        if report.rank == 0 {
            print_report(&report, args.json)?;
        }
        return Ok(());
    }
    let report = hil::simulate::run(&policy, &start, setup_seconds, &watch)?;
    print_report(&report, args.json)
}

/// `report` as JSON or as its text.
fn print_report(report: &(impl serde::Serialize + std::fmt::Display), json: bool) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(report)?);
    } else {
        println!("{report}");
    }
    Ok(())
}
