//! Cost of the plant: one control step and one 400-step episode of the
//! default (paper) scene under the human window, and of the terms a scene
//! can leave out (contact, damping, contraction).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use hil::{run_episode, FixedPolicy};
use plant::{Oesophagus, Scene};

fn episode(c: &mut Criterion, name: &str, scene: &Scene, policy: &str) {
    let policy: FixedPolicy = policy.parse().unwrap();
    let start = Oesophagus::new(scene).unwrap();
    c.bench_function(name, |b| {
        b.iter(|| {
            let mut plant = start.clone();
            black_box(run_episode(&mut plant, &mut policy.on(scene.rings), |_| {}).unwrap().final_dz)
        })
    });
}

fn benches(c: &mut Criterion) {
    let scene = Scene::default();
    let start = Oesophagus::new(&scene).unwrap();
    let word = controller::Window::HUMAN.actuate(start.sense(), scene.rings);
    c.bench_function("control_step/default_human", |b| {
        let mut plant = start.clone();
        b.iter(|| {
            // Restart before the bolus leaves its first ring, so every
            // sample is a step with the bolus in contact and two rings on.
            if plant.steps_done() == 40 {
                plant = start.clone();
            }
            black_box(plant.step(word).unwrap())
        })
    });
    episode(c, "episode/default_human", &scene, "human");
    episode(c, "episode/default_no_contraction", &scene, "none");
    episode(c, "episode/undamped_human", &scene.with_override("gamma_n=0").unwrap(), "human");
    episode(c, "episode/no_contact", &scene.with_override("k_n=0").unwrap(), "rings:8,9");
}

criterion_group!(plant_benches, benches);
criterion_main!(plant_benches);
