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
    assert!(refused("{ ring = 3 }").contains("give exactly one of `neuron` and `muscle`"));
    assert!(refused("{ ring = 3, neuron = \"stuck\", muscle = 0.5 }").contains("gives both"));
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
    let text = "faults = [{ ring = 7, neuron = \"silent\" }, { ring = 9, muscle = 0.5 }]\n";
    let from_file = Scene::from_toml_str(text).unwrap();
    let from_set = faulty(&Scene::default(), "{ ring = 7, neuron = \"silent\" }, { ring = 9, muscle = 0.5 }");
    assert_eq!(from_file, from_set);
    assert_eq!(from_file.faults.len(), 2);
    let back = Scene::from_toml_str(&from_file.to_toml()).unwrap();
    assert_eq!(back, from_file);
    assert!(!Scene::default().to_toml().contains("faults"));
}
