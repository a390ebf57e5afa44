//! Several neurons firing at once (issue 21): `max_firing` in the loop, fixed windows around
//! every firing neuron, and central tables refused on such scenes.
//!
//! With one bolus: a bolus wide enough fires neighbouring neurons together under `"threshold"`;
//! with two boluses (`[[bolus]]` tables) `"peaks"` and `"threshold"` fire one neuron per bolus
//! at least, `max_firing >= 2`, and `"max"` still one.

use controller::{ActuatorWord, Window};
use hil::learn::{Config, Evaluation, Protocol, TrainError};
use hil::sil::choice::{Choice, ChoiceError};
use hil::{run_episode, FixedPolicy};
use plant::{Family, Oesophagus, Scene};

fn scene(sensing: &str) -> Scene {
    Scene::default()
        .with_override("bolus_diameter=3")
        .unwrap()
        .with_override(&format!("sensing={sensing}"))
        .unwrap()
}

/// A human-window episode of `scene` from its start fires at most `range` neurons at once, and
/// at least its start.
fn assert_max_firing(scene: &Scene, sensing: &str, range: std::ops::RangeInclusive<u32>) {
    assert_max_firing_from(Oesophagus::new(scene).unwrap(), scene, sensing, range);
}

/// [`assert_max_firing`] from `plant`.
fn assert_max_firing_from(
    mut plant: Oesophagus,
    scene: &Scene,
    sensing: &str,
    range: std::ops::RangeInclusive<u32>,
) {
    let mut policy = FixedPolicy::Window(Window::HUMAN).on(scene.rings);
    let summary = run_episode(&mut plant, &mut policy, |_| {}).unwrap();
    assert!(
        range.contains(&summary.max_firing),
        "{sensing}: max_firing {} not in {range:?}",
        summary.max_firing
    );
}

/// `max_firing` is 1 under `"max"`, at least 2 (neighbours) under `"threshold"`; the human
/// window around every firing ring contracts the union of the single-ring windows.
#[test]
fn threshold_sensing_fires_neighbours_together_and_max_one() {
    let mut neighbours = 0;
    for (sensing, at_least, at_most) in [("max", 1, 1), ("threshold", 2, u32::MAX), ("peaks", 1, u32::MAX)] {
        let scene = scene(sensing);
        assert_max_firing(&scene, sensing, at_least..=at_most);
        // The same episode again, checking each word: the union of single-ring windows, and
        // whether two neighbouring rings fired together.
        let mut plant = Oesophagus::new(&scene).unwrap();
        let mut sensor = plant.sense();
        for _ in 0..scene.steps {
            let rings: Vec<u32> = sensor.rings().collect();
            let mut union = ActuatorWord::RELAXED;
            for &ring in &rings {
                union = union.union(
                    &Window::HUMAN.actuate(controller::SensorWord::firing(ring).unwrap(), scene.rings),
                );
            }
            let word = Window::HUMAN.actuate(sensor, scene.rings);
            assert_eq!(word, union, "{sensing}: {rings:?}");
            if sensing == "threshold" && rings.windows(2).any(|p| p[1] == p[0] + 1) {
                neighbours += 1;
            }
            sensor = plant.step(word).unwrap().sensor;
        }
    }
    assert!(neighbours > 0, "\"threshold\" never fired two neighbouring neurons");
}

/// Two boluses on a 32-ring tube: `"peaks"` and `"threshold"` fire at least one neuron under
/// each at once (`max_firing >= 2`, and both rings' neighbourhoods seen firing at the start),
/// `"max"` fires one.
#[test]
fn two_boluses_fire_two_neurons_under_peaks_and_threshold() {
    let two = |sensing: &str| {
        Scene::from_toml_str(&format!(
            "rings = 32\nlength = 12.8\nsensing = \"{sensing}\"\n\
             [[bolus]]\ndiameter = 2.5\nmass = 12.0\nz0 = 3.4\n\
             [[bolus]]\ndiameter = 2.5\nmass = 12.0\nz0 = 9.8\n"
        ))
        .unwrap()
    };
    for (sensing, at_least, at_most) in [("max", 1, 1), ("peaks", 2, u32::MAX), ("threshold", 2, u32::MAX)] {
        let scene = two(sensing);
        let plant = Oesophagus::new(&scene).unwrap();
        // At the start each bolus presses on its own ring (3.4 and 9.8 are ring 8's and 24's centres).
        let first: Vec<u32> = plant.sense().rings().collect();
        if sensing != "max" {
            assert!(first.contains(&8) && first.contains(&24), "{sensing}: {first:?} at the start");
        }
        assert_max_firing_from(plant, &scene, sensing, at_least..=at_most);
    }
}

/// A central table on a `"threshold"` scene is refused before anything runs, in training and as
/// `--policy table:FILE` of a central table, with the message that central tables read one firing neuron and that the
/// local controller is the way.
#[test]
fn a_central_table_on_a_threshold_scene_is_refused() {
    let family = Family::fixed(scene("threshold"));
    let evaluation = Evaluation::new(&family, Protocol::default()).unwrap();
    let config = Config::default_config();
    let err = hil::learn::train(&family, &evaluation, &config, 1, |_| {}).err().unwrap();
    assert!(matches!(err, TrainError::SeveralFiring(_)), "{err}");
    let text = err.to_string();
    for words in
        ["a central table reads one firing neuron", "controller = \"local\"", "sensing = \"threshold\""]
    {
        assert!(text.contains(words), "{text}");
    }
    // A central table file (the shipped firmware table) as `--policy table:` (a local one runs:
    // hil/tests/local.rs).
    let shipped = concat!(env!("CARGO_MANIFEST_DIR"), "/firmware/table/q_table.json");
    let err = Choice::parse(&format!("table:{shipped}"), &scene("peaks")).err().unwrap();
    let ChoiceError::SeveralFiring { cause, .. } = &err else { panic!("{err}") };
    assert!(cause.to_string().contains("local controller"), "{cause}");
    assert!(Choice::parse("human", &scene("peaks")).is_ok());
}
