//! Training throughput: episodes per second of the default `train` (the
//! default configuration on the default family, random starts over one
//! period, a fresh static start per episode, the learner pair in the loop),
//! and the share of that time the plant takes.
//!
//! Three benchmarks over the same 64 training episodes, spread over the
//! whole epsilon schedule:
//! - `train/episode`: what `train` does per episode (static start, episode,
//!   the fixed-point learner deciding and the f64 learner following);
//! - `train/plant_only`: the plant alone on the same episodes, replaying the
//!   actuator words the learner chose (static start and the same steps);
//! - `train/plant_only_no_start`: the same without building the static start.
//!
//! Episodes per second = 1 / time per iteration; the plant's share =
//! plant_only / episode.

use controller::ActuatorWord;
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use hil::learner::{training_scenes, Config, Pair};
use hil::run_episode;
use plant::{Family, Oesophagus, Scene};

/// Training episodes measured (one draw of the default family each).
const EPISODES: u32 = 64;
const SEED: u64 = 1;

/// One recorded training episode: its scene, its static start and the words the learner sent.
struct Recorded {
    scene: Scene,
    start: Oesophagus,
    words: Vec<ActuatorWord>,
}

fn benches(c: &mut Criterion) {
    let family = Family::random_start(Scene::default());
    let config = Config::default_config();
    let space = config.validate(family.base().rings).unwrap();
    let scenes: Vec<Scene> = training_scenes(&family, SEED).unwrap().take(EPISODES as usize).collect();
    // Episode i runs with the schedule of episode i * episodes / EPISODES:
    // every phase of exploration is in the sample.
    let plans: Vec<_> = (0..EPISODES).map(|i| config.episode(i * config.episodes / EPISODES)).collect();

    // The learner's words, recorded once, for the plant-only replays.
    let mut pair = Pair::new(space, SEED, plans[0]).unwrap();
    let recorded: Vec<Recorded> = scenes
        .iter()
        .zip(&plans)
        .map(|(scene, plan)| {
            pair.begin(*plan);
            let start = Oesophagus::new(scene).unwrap();
            let mut plant = start.clone();
            let mut words = Vec::new();
            run_episode(&mut plant, &mut pair, |m| {
                if m.step.is_some() {
                    words.push(m.actuator())
                }
            })
            .unwrap();
            Recorded { scene: scene.clone(), start, words }
        })
        .collect();

    let mut group = c.benchmark_group("train");
    let mut pair = Pair::new(space, SEED, plans[0]).unwrap();
    let mut i = 0;
    group.bench_function("episode", |b| {
        b.iter(|| {
            let k = i % scenes.len();
            i += 1;
            pair.begin(plans[k]);
            let mut plant = Oesophagus::new(&scenes[k]).unwrap();
            black_box(run_episode(&mut plant, &mut pair, |_| {}).unwrap().final_dz)
        })
    });
    let replay = |plant: &mut Oesophagus, words: &[ActuatorWord]| {
        let mut sensor = plant.sense();
        for &w in words {
            sensor = plant.step(w).unwrap().sensor;
        }
        sensor
    };
    let mut i = 0;
    group.bench_function("plant_only", |b| {
        b.iter(|| {
            let r = &recorded[i % recorded.len()];
            i += 1;
            let mut plant = Oesophagus::new(&r.scene).unwrap();
            black_box(replay(&mut plant, &r.words))
        })
    });
    let mut i = 0;
    group.bench_function("plant_only_no_start", |b| {
        b.iter(|| {
            let r = &recorded[i % recorded.len()];
            i += 1;
            let mut plant = r.start.clone();
            black_box(replay(&mut plant, &r.words))
        })
    });
    group.finish();
}

criterion_group!(train_benches, benches);
criterion_main!(train_benches);
