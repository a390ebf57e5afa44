//! Shared helpers for the cross-crate tests.

use plant::lammps::{self, Actuation};
use plant::{Oesophagus, Scene};
use std::path::PathBuf;

pub use lammps::{Agreement, PlantRun};

/// Runs the plant for `scene.steps` control steps under `actuation`, from `start`.
pub fn plant_episode(start: &Oesophagus, actuation: &Actuation) -> PlantRun {
    PlantRun::of(start, actuation).expect("the cross-check scenes are stable")
}

/// [`Agreement::of_boluses`] of two runs of the same scene.
pub fn compare_boluses(plant: &[Vec<f64>], lammps: &[Vec<f64>]) -> Agreement {
    Agreement::of_boluses(plant, lammps).expect("the same scene")
}

/// [`Agreement::of`] of two runs of the same scene.
pub fn compare(plant: &[f64], lammps: &[f64]) -> Agreement {
    Agreement::of(plant, lammps).expect("the same scene")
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
