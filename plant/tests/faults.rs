//! A sick oesophagus: the scene's `faults` (silent and stuck neurons, weak
//! muscles), their validation and what each fault does to an episode.

use controller::{SensorWord, Window};
use plant::{Oesophagus, Scene, SceneError};

/// The sensor words of a human-window episode of `scene`.
fn words(scene: &Scene) -> Vec<SensorWord> {
    let mut plant = Oesophagus::new(scene).unwrap();
    let mut sensor = plant.sense();
    let mut words = vec![sensor];
    for _ in 0..scene.steps {
        sensor = plant.step(Window::HUMAN.actuate(sensor, scene.rings)).unwrap().sensor;
        words.push(sensor);
    }
    words
}

fn faulty(base: &Scene, faults: &str) -> Scene {
    base.with_override(&format!("faults=[{faults}]")).unwrap()
}

/// The ring that fires most often in a healthy episode of `scene`.
fn busiest_ring(scene: &Scene) -> u32 {
    let mut count = vec![0usize; scene.rings as usize];
    for word in words(scene) {
        for ring in word.rings() {
            count[ring as usize] += 1;
        }
    }
    (0..scene.rings).max_by_key(|&k| count[k as usize]).unwrap()
}

/// A silent neuron never sets its bit, under every sensing rule, though it
/// is the ring that fires most when healthy; the others still fire.
#[test]
fn a_silent_neuron_never_fires() {
    for sensing in ["max", "peaks", "threshold"] {
        let healthy = Scene::default().with_override(&format!("sensing={sensing}")).unwrap();
        let ring = busiest_ring(&healthy);
        let sick = words(&faulty(&healthy, &format!("{{ ring = {ring}, neuron = \"silent\" }}")));
        assert!(sick.iter().all(|w| !w.rings().any(|k| k == ring)), "{sensing}: ring {ring} fired");
        assert!(sick.iter().any(|w| w.count() > 0), "{sensing}: no neuron fired at all");
    }
}

/// A stuck neuron fires at every step; under `"max"` it is the one that
/// fires, so the human window contracts around it and not the bolus.
#[test]
fn a_stuck_neuron_always_fires() {
    for sensing in ["max", "peaks", "threshold"] {
        let scene = Scene::default().with_override(&format!("sensing={sensing}")).unwrap();
        let sick = words(&faulty(&scene, "{ ring = 2, neuron = \"stuck\" }"));
        assert!(sick.iter().all(|w| w.rings().any(|k| k == 2)), "{sensing}: ring 2 did not fire");
        if sensing == "max" {
            assert!(sick.iter().all(|w| w.ring() == Some(2) && w.count() == 1));
        }
    }
}

/// Weak muscles propel the bolus less far than healthy ones; paralysed
/// ones (share 0) everywhere leave it where the start's relaxation holds it.
#[test]
fn weak_muscles_propel_less() {
    let travel = |scene: &Scene| {
        let mut plant = Oesophagus::new(scene).unwrap();
        let z0 = plant.bolus_z_of(0);
        let mut sensor = plant.sense();
        for _ in 0..scene.steps {
            sensor = plant.step(Window::HUMAN.actuate(sensor, scene.rings)).unwrap().sensor;
        }
        plant.bolus_z_of(0) - z0
    };
    let healthy = Scene::default();
    let all = |share: f64| {
        let faults: Vec<String> =
            (0..healthy.rings).map(|k| format!("{{ ring = {k}, muscle = {share} }}")).collect();
        faulty(&healthy, &faults.join(", "))
    };
    let (strong, weak, none) = (travel(&healthy), travel(&all(0.5)), travel(&all(0.0)));
    assert!(strong > 1.0, "healthy: {strong}");
    assert!(weak < strong, "half force {weak} vs healthy {strong}");
    assert!(none.abs() < 0.05 * strong, "paralysed: {none}");
    // A muscle at share 1 is a healthy muscle, bit for bit.
    assert_eq!(travel(&all(1.0)).to_bits(), strong.to_bits());
}

/// Bad faults are refused naming the entry, the ring, the key and the range.
#[test]
fn bad_faults_name_the_entry_the_ring_and_the_range() {
    let scene = Scene::default();
    let refused = |faults: &str| scene.with_override(&format!("faults=[{faults}]")).unwrap_err().to_string();
    let beyond = refused("{ ring = 7, neuron = \"silent\" }, { ring = 25, muscle = 0.5 }");
    assert_eq!(
        beyond,
        "scene key `faults` entry 2 (ring 25): key `ring` = 25: must be 0 to 19 (the tube's rings)"
    );
    let share = refused("{ ring = 3, muscle = 1.5 }");
    assert!(share.contains("entry 1 (ring 3): key `muscle` = 1.5: must be 0 to 1"), "{share}");
    assert!(refused("{ ring = 3 }").contains("give exactly one of `neuron`, `muscle` and `k_s`"));
    assert!(refused("{ ring = 3, neuron = \"stuck\", muscle = 0.5 }").contains("gives two"));
    assert!(refused("{ ring = 3, muscle = 0.5, k_s = 2.0 }").contains("gives two"));
    assert!(refused("{ ring = 3, neuron = \"stuck\", muscle = 0.5, k_s = 2.0 }").contains("gives all three"));
    let both = refused("{ ring = 3, neuron = \"silent\" }, { ring = 3, neuron = \"stuck\" }");
    assert!(both.contains("entry 1 (ring 3): neuron silent here, stuck in entry 2"), "{both}");
    assert!(refused("{ ring = 3, neuron = \"deaf\" }").contains("silent"), "the allowed words are named");
    assert!(refused("{ ring = 3, k = 1 }").contains("unknown field `k`"));
    let not_tables = scene.with_override("faults=3").unwrap_err();
    assert!(matches!(not_tables, SceneError::BadValue { .. }), "{not_tables}");
    // NaN is not a share.
    assert!(refused("{ ring = 3, muscle = nan }").contains("must be 0 to 1"));
}

/// Faults read from a file and from `--set` alike, and a scene's TOML
/// carries them (a healthy scene's TOML has no `faults` key).
#[test]
fn faults_round_trip_through_toml() {
    let text = "faults = [{ ring = 7, neuron = \"silent\" }, { ring = 9, muscle = 0.5 }, { ring = 12, k_s = 3.0 }]\n";
    let from_file = Scene::from_toml_str(text).unwrap();
    let from_set = faulty(
        &Scene::default(),
        "{ ring = 7, neuron = \"silent\" }, { ring = 9, muscle = 0.5 }, { ring = 12, k_s = 3.0 }",
    );
    assert_eq!(from_file, from_set);
    assert_eq!(from_file.faults.len(), 3);
    assert_eq!(from_file.faults[2].kind(), "k_s 3");
    let back = Scene::from_toml_str(&from_file.to_toml()).unwrap();
    assert_eq!(back, from_file);
    assert!(!Scene::default().to_toml().contains("faults"));
}

/// A `k_s` factor outside 0.01 to 100 (0, negative, NaN, infinite, too
/// large or too small) or on a ring beyond the tube is refused, naming the
/// entry, the key and the range.
#[test]
fn bad_stiffness_faults_name_the_key_and_the_range() {
    let scene = Scene::default();
    let refused = |faults: &str| scene.with_override(&format!("faults=[{faults}]")).unwrap_err().to_string();
    for factor in ["0", "-3.0", "nan", "inf", "100.5", "1e3", "0.005"] {
        let err = refused(&format!("{{ ring = 12, k_s = {factor} }}"));
        assert!(err.starts_with("scene key `faults` entry 1 (ring 12): key `k_s` = "), "{factor}: {err}");
        assert!(err.contains("must be 0.01 to 100 (a factor of the scene's k_s)"), "{factor}: {err}");
    }
    let beyond = refused("{ ring = 12, k_s = 3.0 }, { ring = 20, k_s = 3.0 }");
    assert_eq!(
        beyond,
        "scene key `faults` entry 2 (ring 20): key `ring` = 20: must be 0 to 19 (the tube's rings)"
    );
    // The ends are allowed.
    for factor in ["0.01", "100", "1"] {
        assert!(scene.with_override(&format!("faults=[{{ ring = 0, k_s = {factor} }}]")).is_ok());
    }
}

/// A stiff ring changes the episode; a factor of 1 is the healthy tube bit
/// for bit (its tethers' k_s is k_s * 1.0).
#[test]
fn a_stiff_ring_changes_the_episode_and_a_factor_of_one_does_not() {
    let travel = |scene: &Scene| {
        let mut plant = Oesophagus::new(scene).unwrap();
        let mut sensor = plant.sense();
        for _ in 0..scene.steps {
            sensor = plant.step(Window::HUMAN.actuate(sensor, scene.rings)).unwrap().sensor;
        }
        (plant.bolus_z_of(0), plant.membrane_positions())
    };
    let healthy = Scene::default().with_override("steps=150").unwrap();
    let (z, x) = travel(&healthy);
    let (z1, x1) = travel(&faulty(&healthy, "{ ring = 12, k_s = 1.0 }"));
    assert_eq!(z1.to_bits(), z.to_bits());
    assert!(x1.iter().zip(&x).all(|(a, b)| a.map(f64::to_bits) == b.map(f64::to_bits)));
    let (z3, _) = travel(&faulty(&healthy, "{ ring = 12, k_s = 3.0 }"));
    assert!((z3 - z).abs() > 1e-6, "a stiff ring in the bolus's way: {z3} vs {z}");
    // The start is the static balance of each ring on its own tethers, converged, under both
    // integrators. The bolus is held there: a stiff ring 10 (the bolus's own) is symmetric about
    // it and leaves it balanced, a soft ring 11 beside it pushes it on.
    for integrator in ["verlet", "tether_exact"] {
        let residual = |faults: &str| {
            let scene = faulty(&healthy, faults).with_override(&format!("integrator={integrator}")).unwrap();
            Oesophagus::new(&scene).unwrap().residual_forces()
        };
        let (membrane, bolus) = residual("{ ring = 10, k_s = 3.0 }");
        assert!(membrane < 1e-9 && bolus < 1e-9, "{integrator}: residual {membrane:e} {bolus:e}");
        let (membrane, bolus) = residual("{ ring = 10, k_s = 3.0 }, { ring = 11, k_s = 0.2 }");
        assert!(membrane < 1e-9 && bolus > 1.0, "{integrator}: residual {membrane:e} {bolus:e}");
    }
}

/// The step check takes the stiffest ring: the paper's tube is stable at
/// one substep, and a ring at 100 times k_s (k_s 1e4) makes that step
/// unsafe, refused with an error naming the ring and its k_s; the same
/// scene with `unsafe_step = "substep"` runs at the finer step.
#[test]
fn a_stiff_fault_that_makes_the_step_unstable_is_refused() {
    let healthy = Scene::default();
    assert!(Oesophagus::new(&healthy).is_ok());
    let stiff = faulty(&healthy, "{ ring = 12, k_s = 100.0 }");
    let err = Oesophagus::new(&stiff).unwrap_err().to_string();
    assert!(err.starts_with("unsafe time step"), "{err}");
    assert!(err.contains("sqrt(k_s/m) = 1.0000e2"), "the stiffest ring's frequency: {err}");
    assert!(err.contains("omega_tether is the stiffest ring's, ring 12"), "{err}");
    // Two faults of one ring multiply: 10 x 10 is as stiff.
    let product = faulty(&healthy, "{ ring = 12, k_s = 10.0 }, { ring = 12, k_s = 10.0 }");
    assert!(Oesophagus::new(&product).unwrap_err().to_string().contains("sqrt(k_s/m) = 1.0000e2"));
    // A softer ring does not make the step unstable.
    assert!(Oesophagus::new(&faulty(&healthy, "{ ring = 12, k_s = 0.01 }")).is_ok());
    let substep = stiff.with_override("unsafe_step=substep").unwrap();
    let plant = Oesophagus::new(&substep).unwrap();
    assert!(plant.step_check().substeps >= 2 && plant.step_check().safe, "{}", plant.step_check());
    assert_eq!(plant.step_check().estimate.omega_tether, 100.0);
}

/// A family draws a `k_s` fault's ring per episode; its draws are checked
/// at the stiffest ring they can make (a draw too stiff for the step, on
/// its own or multiplied with a fixed fault, is refused at load).
#[test]
fn a_family_draws_stiff_rings_and_checks_the_stiffest() {
    use controller::rand_core::SeedableRng;
    let family = plant::Family::from_toml_str(
        "[family]\nbolus_z0 = [0.0, 8.0]\nfaults = [{ ring = [10, 14], k_s = 3.0 }]\n",
    )
    .unwrap();
    let mut rng = rand_pcg::Pcg32::seed_from_u64(7);
    let mut rings = std::collections::BTreeSet::new();
    let mut plant = Oesophagus::new(family.base()).unwrap();
    for _ in 0..40 {
        let scene = family.draw(&mut rng);
        assert_eq!(scene.faults.len(), 1);
        assert_eq!(scene.faults[0].k_s, Some(3.0));
        rings.insert(scene.faults[0].ring);
        plant.restart(&scene).unwrap();
    }
    assert_eq!(rings.into_iter().collect::<Vec<_>>(), vec![10, 11, 12, 13, 14]);
    // 10 x 10 only where the draw meets the fixed fault: still refused.
    let meets = "faults = [{ ring = 12, k_s = 10.0 }]\n[family]\nfaults = [{ ring = [0, 19], k_s = 10.0 }]\n";
    let err = plant::Family::from_toml_str(meets).unwrap_err().to_string();
    assert!(err.contains("stiffest, all on ring 12") && err.contains("above the safe step"), "{err}");
    let apart = "faults = [{ ring = 12, k_s = 10.0 }]\n[family]\nfaults = [{ ring = [0, 5], k_s = 10.0 }]\n";
    assert!(plant::Family::from_toml_str(apart).is_ok());
    // The factor is checked as a scene's is.
    let bad = "[family]\nfaults = [{ ring = [0, 19], k_s = 0.0 }]\n";
    let err = plant::Family::from_toml_str(bad).unwrap_err().to_string();
    assert!(err.contains("key `k_s` = 0: must be 0.01 to 100"), "{err}");
}
