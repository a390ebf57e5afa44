//! Cost of the controller on the host: one greedy step and one learning
//! step, for the fixed-point learner that runs on target (I8F24) and the f64
//! reference, in the default state space (dwell buckets shared by all rings)
//! and the paper's (firing ring). The sensor words are a recorded-looking
//! walk: the firing ring advances every 17 steps, as under the human window.
//! The local controller (a node in every ring) is timed on 20, 100 and 1024
//! rings with one walking neuron, and on 100 rings with three (one per bolus):
//! its step should cost in the firing neurons, not in the ring count.

use controller::rand_core::SeedableRng;
use controller::{
    Bootstrap, Controller, Epsilon, Exploration, NodeLearner, NodePolicy, NodeSpace, Params, QTable, QValue,
    Rate, SensorWord, Side, StateSpace, I8F24, MAX_NODE_ROWS, MAX_STATES,
};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use rand_pcg::Pcg32;

fn sensors() -> Vec<SensorWord> {
    (0..400u32).map(|t| SensorWord::firing((10 + t / 17) % 20).unwrap_or(SensorWord::NONE)).collect()
}

fn bench_space<V: QValue>(c: &mut Criterion, name: &str, space: StateSpace) {
    let sensors = sensors();
    let params = Params::<V>::from_f64(0.1, 0.99);
    let mut rng = Pcg32::seed_from_u64(1);
    // A table with something in it: one exploring episode first.
    let mut learner = Box::new(Controller::<V, MAX_STATES>::new(space, QTable::new()).unwrap());
    for (t, &s) in sensors.iter().enumerate() {
        learner.learn_step_with(
            s,
            V::from_f64(1e-3 * (t % 7) as f64 - 2e-3),
            &params,
            Epsilon::ONE,
            Exploration::PerStep,
            &mut rng,
        );
    }
    let mut greedy = learner.clone();
    let mut i = 0usize;
    c.bench_function(&format!("controller/greedy_step/{name}"), |b| {
        b.iter(|| {
            i = (i + 1) % sensors.len();
            black_box(greedy.greedy_step(black_box(sensors[i])))
        })
    });
    let epsilon = Epsilon::from_f64(0.1);
    let mut j = 0usize;
    c.bench_function(&format!("controller/learn_step/{name}"), |b| {
        b.iter(|| {
            j = (j + 1) % sensors.len();
            let reward = V::from_f64(2e-2);
            black_box(learner.learn_step_with(
                black_box(sensors[j]),
                reward,
                &params,
                epsilon,
                Exploration::HoldWhileRingFires,
                &mut rng,
            ))
        })
    });
}

/// Words of `neurons` walking neurons spread over a tube of `rings` rings, each advancing every
/// 17 steps, on alternating sides.
fn node_sensors(rings: u32, neurons: u32) -> Vec<SensorWord> {
    (0..400u32)
        .map(|t| {
            let mut word = SensorWord::NONE;
            for k in 0..neurons {
                let side = if (t / 5 + k) % 2 == 0 { Side::Behind } else { Side::Ahead };
                let _ = word.set((k * rings / neurons + t / 17) % rings, side);
            }
            word
        })
        .collect()
}

fn bench_nodes(c: &mut Criterion, rings: u32, neurons: u32) {
    let space = NodeSpace::new(StateSpace::shared_side(rings, &[32]).unwrap()).unwrap();
    let sensors = node_sensors(rings, neurons);
    let exploration = Exploration::Segments(Bootstrap::Sarsa, Rate::Visits);
    let mut learner =
        Box::new(NodeLearner::<I8F24, MAX_NODE_ROWS, 1024>::new(space, QTable::new(), exploration).unwrap());
    let params = Params::<I8F24>::from_f64(0.1, 0.99);
    let mut rng = Pcg32::seed_from_u64(1);
    for s in &sensors {
        learner.learn_step(s, I8F24::from_f64(1e-3), &params, Epsilon::ONE, &mut rng);
    }
    let mut greedy = Box::new(NodePolicy::<MAX_NODE_ROWS, 1024>::from_table(space, learner.table()).unwrap());
    let name = format!("{rings}_rings_{neurons}_firing");
    let mut i = 0usize;
    c.bench_function(&format!("controller/node_greedy_step/{name}"), |b| {
        b.iter(|| {
            i = (i + 1) % sensors.len();
            black_box(*greedy.step(black_box(&sensors[i])))
        })
    });
    let mut j = 0usize;
    let epsilon = Epsilon::from_f64(0.1);
    c.bench_function(&format!("controller/node_learn_step/{name}"), |b| {
        b.iter(|| {
            j = (j + 1) % sensors.len();
            black_box(*learner.learn_step(
                black_box(&sensors[j]),
                I8F24::from_f64(2e-2),
                &params,
                epsilon,
                &mut rng,
            ))
        })
    });
}

fn benches(c: &mut Criterion) {
    for (rings, neurons) in [(20, 1), (100, 1), (1024, 1), (100, 3)] {
        bench_nodes(c, rings, neurons);
    }
    let dwell = StateSpace::shared(20, &[2, 8]).unwrap();
    let paper = StateSpace::paper(20).unwrap();
    bench_space::<I8F24>(c, "I8F24_default_state", dwell);
    bench_space::<f64>(c, "f64_default_state", dwell);
    bench_space::<I8F24>(c, "I8F24_paper_state", paper);
}

criterion_group!(controller_benches, benches);
criterion_main!(controller_benches);
