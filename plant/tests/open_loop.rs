//! The open-loop plant (no bus): stepping with a ring set is the bus step,
//! bit for bit, and a longer tube is the same physics.

use controller::{ActuatorWord, Window};
use plant::{Oesophagus, PlantError, RingSet, Scene};

/// The human window's episode through the bus and through ring sets: the
/// same bolus position and membrane state, bit for bit, at every step.
#[test]
fn ring_sets_step_as_bus_words() {
    let scene = Scene { steps: 200, ..Scene::default() };
    let mut bus = Oesophagus::new(&scene).unwrap();
    let mut open = Oesophagus::open_loop(&scene).unwrap();
    let mut sensor = bus.sense();
    for _ in 0..scene.steps {
        let word = Window::HUMAN.actuate(sensor, scene.rings);
        let outcome = bus.step(word).unwrap();
        let dz = open.step_rings(&RingSet::from_word(word, scene.rings)).unwrap();
        assert_eq!(outcome.dz.to_bits(), dz.to_bits(), "step {}", bus.steps_done());
        assert_eq!(open.contracting(), &RingSet::from_word(word, scene.rings));
        sensor = outcome.sensor;
    }
    assert_eq!(bus.membrane_positions(), open.membrane_positions());
    assert_eq!(bus.membrane_velocities(), open.membrane_velocities());
    assert!(bus.bolus_position().z - scene.bolus_z0 > 1.0, "the bolus moved");
}

/// The rings behind a front that starts at ring 10 and advances every 30
/// steps, repeated every 20 rings.
fn wave(rings: u32, step: u32) -> RingSet {
    let mut set = RingSet::new(rings);
    let front = 10 + step / 30;
    for block in (0..rings).step_by(20) {
        for behind in [1, 2] {
            set.insert(block + (front + 20 - behind) % 20);
        }
    }
    set
}

/// A tube of 80 rings, the same ring spacing, driven by a wave that repeats
/// every 20 rings: the bolus sees what it sees in the paper's 20-ring tube
/// (the membrane particles do not interact), so its path is the same up to
/// the round-off of the periodic image. The same wave as a wide bus word
/// (rings 32 and on in its second word, 64 and on in its third) is the same
/// physics bit for bit.
#[test]
fn a_longer_tube_runs_open_loop_and_is_the_same_physics() {
    let short = Scene { steps: 300, ..Scene::default() };
    let long = Scene { rings: 80, length: 32.0, ..short.clone() };
    let mut a = Oesophagus::open_loop(&short).unwrap();
    let mut b = Oesophagus::open_loop(&long).unwrap();
    let mut bus = Oesophagus::new(&long).unwrap();
    for t in 0..short.steps {
        a.step_rings(&wave(short.rings, t)).unwrap();
        b.step_rings(&wave(long.rings, t)).unwrap();
        let word = wave(long.rings, t).iter().fold(ActuatorWord::RELAXED, ActuatorWord::with);
        bus.step(word).unwrap();
        let (za, zb) = (a.bolus_position().z, b.bolus_position().z);
        assert!((za - zb).abs() < 1e-9, "step {t}: {za} vs {zb}");
        assert_eq!(bus.bolus_position().z.to_bits(), zb.to_bits(), "step {t}: the bus word");
    }
    let past = Scene { rings: controller::MAX_RINGS + 1, length: 410.0, ..short.clone() };
    assert!(matches!(Oesophagus::new(&past), Err(PlantError::Scene(_))), "the bus refuses 1025 rings");
    assert!(a.bolus_position().z - short.bolus_z0 > 0.5, "the wave moved the bolus");
    // The contact loop visits only rings near the bolus: the same few in both tubes.
    let (visited_a, _) = a.contact_rings();
    let (visited_b, _) = b.contact_rings();
    assert_eq!(visited_a, visited_b);
    assert!((1..=10).contains(&visited_b), "{visited_b} rings visited");
}

#[test]
fn a_ring_set_of_another_tube_is_an_error() {
    let mut plant = Oesophagus::open_loop(&Scene::default()).unwrap();
    let err = plant.step_rings(&RingSet::new(21)).unwrap_err();
    assert!(err.to_string().contains("21 rings given, the tube has 20"), "{err}");
    // A bus word after open-loop steps holds exactly its own rings.
    plant.step_rings(&wave(20, 0)).unwrap();
    plant.step(ActuatorWord::RELAXED).unwrap();
    assert!(plant.contracting().is_empty());
}
