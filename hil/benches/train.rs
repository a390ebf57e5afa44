//! Training throughput: episodes per second of the default `train` (the
//! default configuration on the default family, random starts over one
//! period, the static start of every episode set by restarting one plant as
//! `train` does, the learner pair in the loop),
//! and the share of that time the plant takes.
//!
//! Three benchmarks over the same 64 training episodes, spread over the
//! whole epsilon schedule:
//! - `train/episode`: what `train` does per episode (static start, episode,
//!   the fixed-point learner deciding and the f64 learner following);
//! - `train/plant_only`: the plant alone on the same episodes, replaying the
//!   actuator words the learner chose (the restart and the same steps);
//! - `train/plant_only_no_start`: the same from a copy of each episode's
//!   start, without setting the static start.
//!
//! Episodes per second = 1 / time per iteration; the plant's share =
//! plant_only / episode. Wall time on a shared machine is noisy:
//! `scripts/bench-train.sh` counts the instructions of each variant with
//! callgrind (`--once VARIANT`).

use controller::{ActuatorWord, SensorWord, StateSpace};
use criterion::{black_box, Criterion};
use hil::learn::{training_scenes, Config, EpisodePlan, Pair};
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

/// The measured episodes and what each variant needs.
struct Setup {
    scenes: Vec<Scene>,
    plans: Vec<EpisodePlan>,
    space: StateSpace,
    recorded: Vec<Recorded>,
}

fn setup() -> Setup {
    let config = Config::default_config();
    // The episodes `train` runs: `train_on` gives the scenes the configuration's sensor, then draws them.
    let family = config.sensing(&Family::random_start(Scene::default())).expect("the default's sensor");
    let space = config.validate(family.base().rings).unwrap();
    let scenes: Vec<Scene> = training_scenes(&family, SEED).unwrap().take(EPISODES as usize).collect();
    // Episode i runs with the schedule of episode i * episodes / EPISODES:
    // every phase of exploration is in the sample.
    let plans: Vec<_> = (0..EPISODES).map(|i| config.episode(i * config.episodes / EPISODES)).collect();
    // The learner's words, recorded once, for the plant-only replays.
    let mut pair = Pair::new(space, SEED, plans[0]).unwrap();
    let recorded = scenes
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
    Setup { scenes, plans, space, recorded }
}

/// The plant alone, stepping `words` from `plant`.
fn replay(plant: &mut Oesophagus, words: &[ActuatorWord]) -> SensorWord {
    let mut sensor = plant.sense();
    for &w in words {
        sensor = plant.step(w).unwrap().sensor;
    }
    sensor
}

/// One training episode `k` of `setup` with the learner `pair` in the loop,
/// on `plant` restarted for the episode's scene (what `train` does).
fn train_episode(setup: &Setup, pair: &mut Pair, plant: &mut Oesophagus, k: usize) -> f64 {
    pair.begin(setup.plans[k]);
    plant.restart(&setup.scenes[k]).unwrap();
    run_episode(plant, pair, |_| {}).unwrap().final_dz
}

/// The plant alone on recorded episode `r`: `plant` restarted for its scene, then its words.
fn replay_restarted(plant: &mut Oesophagus, r: &Recorded) -> SensorWord {
    plant.restart(&r.scene).unwrap();
    replay(plant, &r.words)
}

fn benches(c: &mut Criterion, setup: &Setup) {
    let mut group = c.benchmark_group("train");
    let mut pair = Pair::new(setup.space, SEED, setup.plans[0]).unwrap();
    let mut plant = setup.recorded[0].start.clone();
    let mut i = 0;
    group.bench_function("episode", |b| {
        b.iter(|| {
            i += 1;
            black_box(train_episode(setup, &mut pair, &mut plant, i % setup.scenes.len()))
        })
    });
    let mut i = 0;
    group.bench_function("plant_only", |b| {
        b.iter(|| {
            let r = &setup.recorded[i % setup.recorded.len()];
            i += 1;
            black_box(replay_restarted(&mut plant, r))
        })
    });
    let mut i = 0;
    group.bench_function("plant_only_no_start", |b| {
        b.iter(|| {
            let r = &setup.recorded[i % setup.recorded.len()];
            i += 1;
            let mut plant = r.start.clone();
            black_box(replay(&mut plant, &r.words))
        })
    });
    group.finish();
}

/// `--once VARIANT` (episode, plant_only, plant_only_no_start or setup):
/// the variant once over the measured episodes and nothing else, for
/// callgrind (`scripts/bench-train.sh`); otherwise the criterion benchmarks.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let setup = setup();
    if let Some(i) = args.iter().position(|a| a == "--once") {
        let variant = args.get(i + 1).map(String::as_str).unwrap_or("");
        let mut pair = Pair::new(setup.space, SEED, setup.plans[0]).unwrap();
        // One plant for the run, as `train` keeps (built once, as the base scene's start is).
        let mut plant = setup.recorded[0].start.clone();
        for (k, r) in setup.recorded.iter().enumerate() {
            match variant {
                "episode" => {
                    black_box(train_episode(&setup, &mut pair, &mut plant, k));
                }
                "plant_only" => {
                    black_box(replay_restarted(&mut plant, r));
                }
                "plant_only_no_start" => {
                    black_box(replay(&mut r.start.clone(), &r.words));
                }
                "setup" => {}
                _ => {
                    eprintln!("--once: episode, plant_only, plant_only_no_start or setup");
                    std::process::exit(2);
                }
            }
        }
        println!("{EPISODES}");
        return;
    }
    let mut c = Criterion::default().configure_from_args();
    benches(&mut c, &setup);
    c.final_summary();
}
