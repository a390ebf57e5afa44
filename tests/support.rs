//! Shared helpers for the cross-crate tests.

use controller::ActuatorWord;
use plant::lammps::{self, Actuation};
use plant::{Oesophagus, Scene};
use std::path::PathBuf;
use std::time::Instant;

/// One plant episode: the bolus's z at the start and after every control step.
pub struct PlantRun {
    /// The (first) bolus's z.
    pub trajectory: Vec<f64>,
    /// Every bolus's centre z (the mean of its beads'), bolus by bolus.
    pub boluses: Vec<Vec<f64>>,
    /// Wall time of the stepping alone (not the start-up relaxation).
    pub seconds: f64,
}

/// Runs the plant for `scene.steps` control steps under `actuation`, from `start`.
pub fn plant_episode(start: &Oesophagus, actuation: &Actuation) -> PlantRun {
    let mut plant = start.clone();
    let rings = plant.scene().rings;
    let steps = plant.scene().steps as usize;
    let mut trajectory = Vec::with_capacity(steps + 1);
    trajectory.push(plant.bolus_position().z);
    let count = plant.bolus_count();
    let mut boluses: Vec<Vec<f64>> = (0..count).map(|i| vec![plant.bolus_z_of(i)]).collect();
    let started = Instant::now();
    let mut sensor = plant.sense();
    for _ in 0..steps {
        let word: ActuatorWord = match actuation {
            Actuation::Fixed(word) => *word,
            Actuation::Window(window) => window.actuate(sensor, rings),
        };
        sensor = plant.step(word).expect("the cross-check scenes are stable").sensor;
        trajectory.push(plant.bolus_position().z);
        for (i, z) in boluses.iter_mut().enumerate() {
            z.push(plant.bolus_z_of(i));
        }
    }
    PlantRun { trajectory, boluses, seconds: started.elapsed().as_secs_f64() }
}

/// How two bolus trajectories agree.
#[derive(Clone, Copy, Debug)]
pub struct Agreement {
    pub final_dz_plant: f64,
    pub final_dz_lammps: f64,
    /// |final_dz_lammps - final_dz_plant| / |final_dz_plant|.
    pub final_dz_rel: f64,
    /// Largest |z_lammps - z_plant| over the control steps.
    pub max_step_abs: f64,
    /// `max_step_abs` over the bolus's largest travel from its start (the
    /// per-step difference relative to how far the bolus went).
    pub max_step_rel: f64,
}

/// [`compare`] for every bolus: the final dz are the means over the
/// boluses (as the plant's `final_dz`); the relative measures are the worst
/// bolus's difference over the largest bolus's distance and travel (a bolus
/// that barely moves is not divided by its own near-zero distance).
pub fn compare_boluses(plant: &[Vec<f64>], lammps: &[Vec<f64>]) -> Agreement {
    assert_eq!(plant.len(), lammps.len(), "bolus counts differ");
    let each: Vec<Agreement> = plant.iter().zip(lammps).map(|(p, l)| compare(p, l)).collect();
    let mean = |f: fn(&Agreement) -> f64| each.iter().map(f).sum::<f64>() / each.len() as f64;
    let worst = |f: fn(&Agreement) -> f64| each.iter().map(f).fold(0.0, f64::max);
    let travel =
        plant.iter().map(|z| z.iter().map(|v| (v - z[0]).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
    Agreement {
        final_dz_plant: mean(|a| a.final_dz_plant),
        final_dz_lammps: mean(|a| a.final_dz_lammps),
        final_dz_rel: worst(|a| (a.final_dz_lammps - a.final_dz_plant).abs())
            / worst(|a| a.final_dz_plant.abs()),
        max_step_abs: worst(|a| a.max_step_abs),
        max_step_rel: worst(|a| a.max_step_abs) / travel,
    }
}

pub fn compare(plant: &[f64], lammps: &[f64]) -> Agreement {
    assert_eq!(plant.len(), lammps.len(), "trajectory lengths differ");
    let final_dz_plant = plant[plant.len() - 1] - plant[0];
    let final_dz_lammps = lammps[lammps.len() - 1] - lammps[0];
    let final_dz_rel = (final_dz_lammps - final_dz_plant).abs() / final_dz_plant.abs();
    let max_step_abs = plant.iter().zip(lammps).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let travel = plant.iter().map(|z| (z - plant[0]).abs()).fold(0.0, f64::max);
    let max_step_rel = max_step_abs / travel;
    Agreement { final_dz_plant, final_dz_lammps, final_dz_rel, max_step_abs, max_step_rel }
}

/// Set (to 1) where the external tools must be present: CI sets it, so a
/// missing LAMMPS or QEMU fails there instead of skipping.
pub const REQUIRE_TOOLS: &str = "PERISTALSIS_REQUIRE_TOOLS";

/// Whether LAMMPS is here. Without it the test says what is missing and is
/// skipped, unless `PERISTALSIS_REQUIRE_TOOLS=1` (CI), where it fails.
pub fn lammps_or_skip() -> bool {
    if lammps::lmp_available() {
        return true;
    }
    let required = std::env::var(REQUIRE_TOOLS).is_ok_and(|v| v == "1");
    assert!(!required, "`lmp` not found or not runnable ({REQUIRE_TOOLS}=1). {}", lammps::INSTALL_HINT);
    eprintln!("SKIPPED: `lmp` not found or not runnable. {}", lammps::INSTALL_HINT);
    false
}

fn require_lammps() {
    assert!(lammps::lmp_available(), "`lmp` not found or not runnable. {}", lammps::INSTALL_HINT);
}

/// A fresh scratch directory for one case under the system temp dir.
pub fn scratch_dir(case: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("peristalsis-lammps-{}-{case}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// One case: the plant and LAMMPS on the same scene and actuation.
pub struct Case {
    pub agreement: Agreement,
    pub plant: PlantRun,
    pub lammps: lammps::Run,
}

pub fn crosscheck(name: &str, scene: &Scene, actuation: Actuation, options: lammps::Options) -> Case {
    crosscheck_on(name, scene, actuation, options, 1)
}

/// Whether `mpirun` runs; without it the caller skips its `-np 2` case
/// (saying so), unless `PERISTALSIS_REQUIRE_TOOLS=1`, where it fails.
pub fn mpirun_or_skip() -> bool {
    let found =
        std::process::Command::new("mpirun").arg("--version").output().is_ok_and(|o| o.status.success());
    let required = std::env::var(REQUIRE_TOOLS).is_ok_and(|v| v == "1");
    assert!(found || !required, "`mpirun` not found ({REQUIRE_TOOLS}=1). {}", lammps::INSTALL_HINT);
    if !found {
        eprintln!("SKIPPED (np 2): `mpirun` not found. {}", lammps::INSTALL_HINT);
    }
    found
}

/// [`crosscheck`] with LAMMPS on `ranks` MPI ranks (a fixed word's deck).
pub fn crosscheck_on(
    name: &str,
    scene: &Scene,
    actuation: Actuation,
    options: lammps::Options,
    ranks: u32,
) -> Case {
    require_lammps();
    let start = Oesophagus::new(scene).expect("plant start");
    let plant = plant_episode(&start, &actuation);
    let dir = scratch_dir(name);
    let export = lammps::export_with(&start, &actuation, &dir, &options).expect("export");
    let run = lammps::run_on(&export, ranks).unwrap_or_else(|e| panic!("{name}: {e}"));
    let agreement = compare_boluses(&plant.boluses, &run.boluses);
    println!(
        "{name:<28} final_dz plant {:+.12} lammps {:+.12}  rel {:.2e}  max|dz_step| {:.2e} ({:.2e} rel)  \
         | LAMMPS wall {:.3} s (loop {:.3} s)  plant {:.4} s",
        agreement.final_dz_plant,
        agreement.final_dz_lammps,
        agreement.final_dz_rel,
        agreement.max_step_abs,
        agreement.max_step_rel,
        run.wall_seconds,
        run.loop_seconds.unwrap_or(f64::NAN),
        plant.seconds,
    );
    let _ = std::fs::remove_dir_all(&dir);
    Case { agreement, plant, lammps: run }
}
