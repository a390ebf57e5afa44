//! The in-process LAMMPS plant (plant::lammps::LammpsPlant, LAMMPS's C library loaded at run
//! time) against the native plant, over full episodes through the same `Plant` trait: a fixed
//! pattern, and window policies coupled word by word (the closed loop).

use controller::{ActuatorWord, Window};
use peristalsis_tests::{compare, compare_boluses, scratch_dir, REQUIRE_TOOLS};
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
    episode_of_every_bolus(plant, policy).0
}

/// The plant's z (the mean over the boluses) and every bolus's, per step; and the steps' dz.
fn episode_of_every_bolus(plant: &mut impl Plant, policy: Policy) -> (Vec<f64>, Vec<Vec<f64>>, Vec<f64>) {
    let rings = plant.rings();
    let mut z = vec![plant.bolus_z()];
    let mut each: Vec<Vec<f64>> = (0..plant.bolus_count()).map(|i| vec![plant.bolus_z_of(i)]).collect();
    let mut dz = Vec::new();
    let mut sensor = plant.sense();
    for _ in 0..plant.steps() {
        let word = match policy {
            Policy::Fixed(word) => word,
            Policy::Window(window) => window.actuate(sensor, rings),
        };
        let outcome = plant.step(&word).expect("the scene is stable");
        sensor = outcome.sensor;
        dz.push(outcome.dz);
        z.push(plant.bolus_z());
        for (i, z) in each.iter_mut().enumerate() {
            z.push(plant.bolus_z_of(i));
        }
    }
    (z, each, dz)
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

/// A hand-written coupling that names each ring by groups (as any deck may) runs the same episode
/// as the export's rings by atom IDs.
#[test]
fn a_coupling_by_ring_groups_equals_one_by_atom_ids() {
    if !library_or_skip() {
        return;
    }
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let start = Oesophagus::new(&Scene::default().with_override("steps=120").unwrap()).unwrap();
    let dir = scratch_dir("plant-ring-groups");
    let mut by_ids = lammps::open_export(&start, &dir).unwrap();
    let ids = episode(&mut by_ids, Policy::Window(Window::HUMAN));
    drop(by_ids);
    let mut coupling = lammps::Coupling::read(&dir.join("coupling.toml")).unwrap();
    for (k, ring) in coupling.ring.iter_mut().enumerate() {
        coupling.commands.push(format!("group ring_{k} id {}", ring.ids));
        *ring = lammps::RingGroups {
            sense: format!("ring_{k}"),
            contract: format!("ring_{k}"),
            ids: String::new(),
        };
    }
    let mut by_groups = lammps::LammpsPlant::open(&coupling, Some(&dir.join("log-groups.lammps"))).unwrap();
    let groups = episode(&mut by_groups, Policy::Window(Window::HUMAN));
    drop(by_groups);
    assert_eq!(ids.len(), 121);
    assert_eq!(ids, groups, "the same sums in the same order: bit for bit");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A tube past LAMMPS's 32 groups: the export couples each ring by its atom IDs, not a group.
#[test]
fn lammps_plant_runs_a_tube_past_32_rings() {
    if !library_or_skip() {
        return;
    }
    let scene = Scene::default().with_override("rings=40").unwrap().with_override("length=16").unwrap();
    let scene = scene.with_override("steps=150").unwrap();
    check("40 rings, window 11000", &scene, Policy::Window(Window::HUMAN));
}

/// Three rigid boluses, and one bolus of three bonded beads, on the 20-ring tube.
fn bodies_scene(tables: &str) -> Scene {
    Scene::from_toml_str(&format!("steps = 150\n{tables}")).unwrap()
}

const THREE: &str = "[[bolus]]\ndiameter = 2.0\nmass = 8.0\nz0 = 1.4\n\
                     [[bolus]]\ndiameter = 2.5\nmass = 12.0\nz0 = 4.2\n\
                     [[bolus]]\ndiameter = 2.0\nmass = 8.0\nz0 = 6.8\n";
const SOFT: &str =
    "unsafe_step = \"substep\"\n[[bolus]]\ndiameter = 2.0\nmass = 9.0\nz0 = 4.2\nbeads = 3\nbond_k = 100.0\n";

#[test]
fn lammps_plant_runs_every_bolus_and_bead() {
    if !library_or_skip() {
        return;
    }
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    for (name, tables) in [("3 boluses", THREE), ("3-bead bolus", SOFT)] {
        let scene = bodies_scene(tables);
        let start = Oesophagus::new(&scene).expect("plant start");
        let policy = Policy::Window(Window::HUMAN);
        let (native_z, native, native_dz) = episode_of_every_bolus(&mut start.clone(), policy);
        let dir = scratch_dir(&format!("plant-bodies-{}", name.replace(' ', "_")));
        let mut lmp = lammps::open_export(&start, &dir).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(lmp.bolus_count(), scene.boluses().len(), "{name}");
        let (lammps_z, coupled, lammps_dz) = episode_of_every_bolus(&mut lmp, policy);
        drop(lmp);
        let a = compare_boluses(&native, &coupled);
        let mean = compare(&native_z, &lammps_z);
        let step_dz = native_dz.iter().zip(&lammps_dz).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        println!(
            "{name:<14} human: final_dz native {:+.12} lammps {:+.12}  rel {:.2e}  max|z diff| {:.2e} \
             ({:.2e} of the travel)  max|dz diff| {step_dz:.2e}",
            a.final_dz_plant, a.final_dz_lammps, a.final_dz_rel, a.max_step_abs, a.max_step_rel
        );
        assert!(a.max_step_rel <= 1e-9, "{name}: {a:?}");
        assert!(a.max_step_abs <= 1e-9 && mean.max_step_abs <= 1e-9, "{name}: {a:?} {mean:?}");
        assert!(step_dz <= 1e-9, "{name}: a step's dz differs by {step_dz:e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
