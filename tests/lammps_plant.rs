//! The in-process LAMMPS plant (plant::lammps::LammpsPlant, LAMMPS's C library loaded at run
//! time) against the native plant, over full episodes through the same `Plant` trait: a fixed
//! pattern, and window policies coupled word by word (the closed loop).

use controller::{ActuatorWord, Window};
use peristalsis_tests::{compare, scratch_dir, REQUIRE_TOOLS};
use plant::lammps;
use plant::{Oesophagus, Plant, Scene};
use std::sync::Mutex;

/// One LAMMPS instance at a time in this process (MPI starts once, decks load from their folder).
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Whether LAMMPS's library loads; without it the test says so and is skipped, unless
/// `PERISTALSIS_REQUIRE_TOOLS=1` (CI), where it fails.
fn library_or_skip() -> bool {
    if lammps::library_available() {
        return true;
    }
    let required = std::env::var(REQUIRE_TOOLS).is_ok_and(|v| v == "1");
    assert!(!required, "liblammps cannot be loaded ({REQUIRE_TOOLS}=1). {}", lammps::INSTALL_HINT);
    eprintln!("SKIPPED: liblammps cannot be loaded. {}", lammps::INSTALL_HINT);
    false
}

/// What decides each word: a fixed pattern or a window around the firing ring.
#[derive(Clone, Copy)]
enum Policy {
    Fixed(ActuatorWord),
    Window(Window),
}

/// The bolus's z at the start and after every control step, on any plant.
fn episode(plant: &mut impl Plant, policy: Policy) -> Vec<f64> {
    let rings = plant.rings();
    let mut z = vec![plant.bolus_z()];
    let mut sensor = plant.sense();
    for _ in 0..plant.steps() {
        let word = match policy {
            Policy::Fixed(word) => word,
            Policy::Window(window) => window.actuate(sensor, rings),
        };
        sensor = plant.step(&word).expect("the scene is stable").sensor;
        z.push(plant.bolus_z());
    }
    z
}

fn check(name: &str, scene: &Scene, policy: Policy) {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let start = Oesophagus::new(scene).expect("plant start");
    let native = episode(&mut start.clone(), policy);
    let dir = scratch_dir(&format!("plant-{name}"));
    let mut lmp = lammps::open_export(&start, &dir).unwrap_or_else(|e| panic!("{name}: {e}"));
    let coupled = episode(&mut lmp, policy);
    let timing = lmp.timing();
    drop(lmp);
    let a = compare(&native, &coupled);
    println!(
        "{name:<24} final_dz native {:+.12} lammps {:+.12}  rel {:.2e}  max|z diff| {:.2e}  \
         | {:.1} us/step ({:.1} us in run)",
        a.final_dz_plant,
        a.final_dz_lammps,
        a.final_dz_rel,
        a.max_step_abs,
        1e6 * timing.step_seconds / timing.steps as f64,
        1e6 * timing.run_seconds / timing.steps as f64,
    );
    assert!(a.final_dz_rel <= 1e-9, "{name}: final_dz differs by {:.2e} relative", a.final_dz_rel);
    assert!(a.max_step_abs <= 1e-9, "{name}: bolus z differs by {:.2e} at some step", a.max_step_abs);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn lammps_plant_matches_the_native_plant() {
    if !library_or_skip() {
        return;
    }
    let scene = Scene::default();
    check("rings 8,9 held", &scene, Policy::Fixed(ActuatorWord::from_bits(0b11 << 8)));
    check("window 11000 (human)", &scene, Policy::Window(Window::HUMAN));
    check("window 11100", &scene, Policy::Window(Window::parse("11100").unwrap()));
    let sub4 = scene.with_override("substeps=4").unwrap();
    check("window 11000, substeps 4", &sub4, Policy::Window(Window::HUMAN));
}
