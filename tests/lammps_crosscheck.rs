//! The plant against LAMMPS (pair gran/hertz/history + fix spring/self + fix addforce), step by
//! step over full episodes. Needs `lmp` and python3-lammps: scripts/install-lammps.sh. A machine
//! without them FAILS these tests; they never pass silently.
//!
//! Run: cargo test --release -p peristalsis-tests --test lammps_crosscheck -- --nocapture

use controller::{ActuatorWord, Window};
use peristalsis_tests::{crosscheck, crosscheck_on, lammps_or_skip, mpirun_or_skip, Case};
use plant::lammps::{Actuation, Options};
use plant::Scene;

/// final_dz of the two implementations, relative.
const FINAL_DZ_REL: f64 = 1e-6;
/// Largest |z_lammps - z_plant| at any control step (measured: below 3e-13).
const MAX_STEP_ABS: f64 = 1e-9;
/// A bolus held at a symmetric rest point (nothing contracting, or only its own ring): an
/// unstable equilibrium, so what moves it is round-off (the two codes sum the same forces in a
/// different order, ~1e-16) growing exponentially; final_dz is noise of order 1e-8 in both
/// codes and a relative comparison is meaningless. Both must stay at rest and agree to this.
const AT_REST_ABS: f64 = 1e-6;

fn rings(list: &[u32]) -> Actuation {
    Actuation::Fixed(list.iter().fold(ActuatorWord::RELAXED, |w, &k| w.with(k)))
}

fn window(text: &str) -> Actuation {
    Actuation::Window(Window::parse(text).unwrap())
}

fn assert_agrees(name: &str, case: &Case) {
    let a = case.agreement;
    assert!(
        a.final_dz_rel <= FINAL_DZ_REL,
        "{name}: final_dz plant {} vs LAMMPS {}: rel {:e} > {FINAL_DZ_REL:e}",
        a.final_dz_plant,
        a.final_dz_lammps,
        a.final_dz_rel
    );
    assert!(
        a.max_step_abs <= MAX_STEP_ABS,
        "{name}: largest per-step |z diff| {:e} > {MAX_STEP_ABS:e}",
        a.max_step_abs
    );
}

fn check(name: &str, scene: &Scene, actuation: Actuation) -> Case {
    let case = crosscheck(name, scene, actuation, Options::default());
    assert_agrees(name, &case);
    case
}

#[test]
fn fixed_rings_8_9_behind_the_bolus() {
    if !lammps_or_skip() {
        return;
    }
    let case = check("fixed rings 8,9", &Scene::default(), rings(&[8, 9]));
    assert!(case.agreement.final_dz_plant > 0.1, "the bolus should move forward");
}

#[test]
fn fixed_central_ring_10_holds_the_bolus() {
    if !lammps_or_skip() {
        return;
    }
    let case = check("fixed rings 8,9,10", &Scene::default(), rings(&[8, 9, 10]));
    assert!(case.agreement.final_dz_plant > 0.1);
    // Ring 10 alone squeezes the bolus symmetrically: it stays put (see AT_REST_ABS).
    assert_at_rest(crosscheck(
        "fixed ring 10 (symmetric)",
        &Scene::default(),
        rings(&[10]),
        Options::default(),
    ));
}

fn assert_at_rest(case: Case) {
    let a = case.agreement;
    assert!(
        a.max_step_abs <= AT_REST_ABS,
        "largest per-step |z diff| {:e} > {AT_REST_ABS:e}",
        a.max_step_abs
    );
    assert!(a.final_dz_plant.abs() < AT_REST_ABS && a.final_dz_lammps.abs() < AT_REST_ABS, "{a:?}");
}

#[test]
fn fixed_rings_ahead_push_backwards() {
    if !lammps_or_skip() {
        return;
    }
    let case = check("fixed rings 11,12", &Scene::default(), rings(&[11, 12]));
    assert!(case.agreement.final_dz_plant < 0.0);
}

#[test]
fn nothing_contracting_stays_at_rest() {
    if !lammps_or_skip() {
        return;
    }
    assert_at_rest(crosscheck("fixed: nothing contracts", &Scene::default(), rings(&[]), Options::default()));
}

#[test]
fn window_human_11000_coupled() {
    if !lammps_or_skip() {
        return;
    }
    let case = check("window 11000 (human)", &Scene::default(), window("11000"));
    assert!(case.agreement.final_dz_plant > 1.0);
}

#[test]
fn window_11100_coupled() {
    if !lammps_or_skip() {
        return;
    }
    check("window 11100", &Scene::default(), window("11100"));
}

/// A sick tube: a silent neuron (the driver's pinned reading), a ring at
/// half force and a paralysed one (the deck's `share` variable, and the
/// driver's share when it switches the word), under the human window; and
/// the weak rings held fixed (the deck alone).
#[test]
fn faults_silent_neuron_and_weak_muscles() {
    if !lammps_or_skip() {
        return;
    }
    let faults = "faults=[{ ring = 11, neuron = \"silent\" }, { ring = 9, muscle = 0.5 }, { ring = 12, muscle = 0.0 }]";
    let scene = Scene::default().with_override(faults).unwrap();
    let case = check("faults, window 11000 (human)", &scene, window("11000"));
    assert!(case.agreement.final_dz_plant > 1.0, "the human window still propels");
    let weak = check("faults, fixed rings 8,9", &scene, rings(&[8, 9]));
    let strong = check("fixed rings 8,9 (healthy)", &Scene::default(), rings(&[8, 9]));
    assert!(
        weak.agreement.final_dz_plant < strong.agreement.final_dz_plant,
        "ring 9 at half force pushes less: {} vs {}",
        weak.agreement.final_dz_plant,
        strong.agreement.final_dz_plant
    );
}

#[test]
fn substeps_4() {
    if !lammps_or_skip() {
        return;
    }
    let scene = Scene::default().with_override("substeps=4").unwrap();
    check("fixed rings 8,9, substeps 4", &scene, rings(&[8, 9]));
    check("window 11000, substeps 4", &scene, window("11000"));
}

/// The driver keeps the forces of the last step (`run N pre no`) while the word is unchanged,
/// as the plant does. Recomputing them every period (`pre yes`) re-evaluates the contact damping
/// at v(t) instead of the half-step velocity: a different integrator, visibly so. This pins down
/// why the exact convention matters (and that the option does what it says).
#[test]
fn window_setup_every_step_is_a_different_convention() {
    if !lammps_or_skip() {
        return;
    }
    let options = Options { setup_every_step: true };
    let case = crosscheck("window 11000, pre yes always", &Scene::default(), window("11000"), options);
    assert!(
        case.agreement.final_dz_rel > 10.0 * FINAL_DZ_REL && case.agreement.max_step_abs > 1e3 * MAX_STEP_ABS,
        "{:?}",
        case.agreement
    );
}

/// Three rigid boluses of two sizes on the paper's tube, pushed by rings
/// behind each: every bolus's centre agrees per step (relative to its travel).
fn three_boluses() -> Scene {
    Scene::from_toml_str(
        "rings = 32\nlength = 12.8\nsteps = 120\n\
         [[bolus]]\ndiameter = 2.5\nmass = 12.0\nz0 = 2.2\n\
         [[bolus]]\ndiameter = 2.0\nmass = 8.0\nz0 = 6.6\n\
         [[bolus]]\ndiameter = 2.5\nmass = 12.0\nz0 = 10.6\n",
    )
    .unwrap()
}

/// The soft bolus of plant/scenes/two-boluses.toml alone: three beads on harmonic bonds.
fn soft_bolus() -> Scene {
    Scene::from_toml_str(
        "rings = 32\nlength = 12.8\nsteps = 120\nunsafe_step = \"substep\"\n\
         [[bolus]]\ndiameter = 2.0\nmass = 9.0\nz0 = 6.4\nbeads = 3\nbond_k = 100.0\n",
    )
    .unwrap()
}

/// Per-step agreement relative to the travel, for the bodies' scenes.
const MAX_STEP_REL: f64 = 1e-9;

fn check_bodies(name: &str, scene: &Scene, actuation: Actuation) -> Case {
    let case = check(name, scene, actuation);
    assert!(case.agreement.max_step_rel <= MAX_STEP_REL, "{name}: {:?}", case.agreement);
    assert_eq!(case.lammps.boluses.len(), scene.boluses().len(), "{name}: a trajectory per bolus");
    case
}

/// A fixed word's deck under `mpirun -np 2 lmp`, against the plant like np 1.
fn check_bodies_np2(name: &str, scene: &Scene, actuation: Actuation) {
    if !mpirun_or_skip() {
        return;
    }
    let name = format!("{name}, np 2");
    let case = crosscheck_on(&name, scene, actuation, Options::default(), 2);
    assert_agrees(&name, &case);
    assert!(case.agreement.max_step_rel <= MAX_STEP_REL, "{name}: {:?}", case.agreement);
}

#[test]
fn three_rigid_boluses() {
    if !lammps_or_skip() {
        return;
    }
    let case = check_bodies("3 boluses, rings 3,4,14,15,25", &three_boluses(), rings(&[3, 4, 14, 15, 25]));
    assert!(case.plant.boluses.iter().all(|z| z[z.len() - 1] - z[0] > 0.1), "every bolus moves forward");
    check_bodies_np2("3 boluses, rings 3,4,14,15,25", &three_boluses(), rings(&[3, 4, 14, 15, 25]));
    check_bodies("3 boluses, window 11000", &three_boluses(), window("11000"));
}

#[test]
fn three_bead_bonded_bolus() {
    if !lammps_or_skip() {
        return;
    }
    let case = check_bodies("3-bead bolus, rings 11,12,13", &soft_bolus(), rings(&[11, 12, 13]));
    assert!(case.agreement.final_dz_plant > 0.1, "the soft bolus moves forward: {:?}", case.agreement);
    check_bodies_np2("3-bead bolus, rings 11,12,13", &soft_bolus(), rings(&[11, 12, 13]));
    check_bodies("3-bead bolus, window 11000", &soft_bolus(), window("11000"));
}

/// Two rigid boluses of unequal sizes, 0.1 apart: rings behind the first
/// push it into the second, which only the bead-bead Hertz law (R_eff and
/// m_eff of unequal spheres) moves forward (alone, it drifts back).
#[test]
fn unequal_boluses_collide() {
    if !lammps_or_skip() {
        return;
    }
    let scene = Scene::from_toml_str(
        "rings = 32\nlength = 12.8\nsteps = 200\n\
         [[bolus]]\ndiameter = 2.5\nmass = 12.0\nz0 = 3.4\n\
         [[bolus]]\ndiameter = 2.0\nmass = 8.0\nz0 = 5.75\n",
    )
    .unwrap();
    let case = check_bodies("2 unequal boluses collide", &scene, rings(&[5, 6]));
    let pushed = &case.plant.boluses[1];
    assert!(pushed[pushed.len() - 1] - pushed[0] > 0.3, "the second bolus is pushed: {pushed:?}");
}
