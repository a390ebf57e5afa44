//! The learner: cache exactness, exploration, determinism, fixed vs float.
#![cfg(feature = "learning")]

use controller::rand_core::{RngCore, SeedableRng};
use controller::{
    Controller, Epsilon, Exploration, Params, QTable, QValue, SensorWord, StateSpace, Window, I4F12, I8F24,
};
use proptest::prelude::*;
use rand_pcg::Pcg32;

fn ring(k: u32) -> SensorWord {
    SensorWord::firing(k).unwrap()
}

/// The lowest index of the largest value: what the greedy cache must equal.
fn argmax<V: QValue>(row: &[V; 32]) -> usize {
    (0..32).fold(0, |best, a| if row[a] > row[best] { a } else { best })
}

fn assert_cache_exact<V: QValue, const S: usize>(t: &QTable<V, S>) {
    for s in 0..S {
        let row = t.row(s).unwrap();
        assert_eq!(t.greedy(s).unwrap().index(), argmax(row), "row {s}");
        assert!(t.max_value(s).unwrap() == row[argmax(row)]);
    }
}

/// One random update: state, action, reward (from a small set, so ties and
/// saturation both happen), next state, and (alpha, gamma) choice.
fn update_strategy() -> impl Strategy<Value = (usize, usize, usize, usize, usize)> {
    (0..4usize, 0..32usize, 0..7usize, 0..4usize, 0..3usize)
}

const REWARDS: [f64; 7] = [-1000.0, -0.5, 0.0, 0.0, 0.25, 1.0, 1000.0];
const PARAMS: [(f64, f64); 3] = [(1.0, 0.0), (0.5, 0.9), (0.8, 0.99)];

fn run_updates<V: QValue>(updates: &[(usize, usize, usize, usize, usize)]) {
    let mut t = QTable::<V, 4>::new();
    for &(s, a, r, next, p) in updates {
        let (alpha, gamma) = PARAMS[p];
        let params = Params::<V>::from_f64(alpha, gamma);
        t.update(s, Window::from_index(a).unwrap(), V::from_f64(REWARDS[r]), next, &params).unwrap();
        assert_cache_exact(&t);
    }
}

proptest! {
    // No regression file: integration tests have no lib.rs to put it beside.
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn greedy_cache_equals_full_argmax(updates in proptest::collection::vec(update_strategy(), 1..400)) {
        run_updates::<I8F24>(&updates);
        run_updates::<I4F12>(&updates);
        run_updates::<f64>(&updates);
        run_updates::<f32>(&updates);
    }
}

/// A stand-in plant for tests: the firing ring drifts forward, sometimes
/// stays, sometimes no ring fires; the reward is random in -0.05 .. 0.05.
struct Walk {
    rng: Pcg32,
    ring: u32,
}

impl Walk {
    fn new(seed: u64) -> Walk {
        Walk { rng: Pcg32::seed_from_u64(seed), ring: 10 }
    }
    fn next(&mut self) -> (SensorWord, f64) {
        let x = self.rng.next_u32();
        self.ring = (self.ring + u32::from(x.is_multiple_of(3))) % 20;
        let sensor = if x.is_multiple_of(17) { SensorWord::NONE } else { ring(self.ring) };
        let reward = (f64::from(x >> 8) / f64::from(1u32 << 24) - 0.5) * 0.1;
        (sensor, reward)
    }
}

fn actions(seed: u64, epsilon: Epsilon, steps: usize) -> Vec<Window> {
    let space = StateSpace::paper(20).unwrap();
    let mut ctl = Controller::<I8F24, 21>::new(space, QTable::new()).unwrap();
    let params = Params::from_f64(0.8, 0.9);
    let mut rng = Pcg32::seed_from_u64(seed);
    let mut walk = Walk::new(99);
    (0..steps)
        .map(|_| {
            let (sensor, reward) = walk.next();
            ctl.learn_step(sensor, I8F24::from_f64(reward), &params, epsilon, &mut rng).window
        })
        .collect()
}

#[test]
fn same_seed_same_actions_different_seed_different() {
    let eps = Epsilon::from_f64(0.5);
    let a = actions(1, eps, 2000);
    assert_eq!(a, actions(1, eps, 2000));
    let b = actions(2, eps, 2000);
    let differing = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    assert!(differing > 200, "only {differing} of 2000 actions differ");
}

#[test]
fn epsilon_zero_is_always_greedy() {
    let space = StateSpace::paper(20).unwrap();
    let mut ctl = Controller::<I8F24, 21>::new(space, QTable::new()).unwrap();
    let params = Params::from_f64(0.8, 0.9);
    let mut rng = Pcg32::seed_from_u64(7);
    let mut walk = Walk::new(3);
    // Learn something first, so greedy windows are not all index 0.
    for _ in 0..3000 {
        let (sensor, reward) = walk.next();
        ctl.learn_step(sensor, I8F24::from_f64(reward), &params, Epsilon::ONE, &mut rng);
    }
    let mut non_zero = 0;
    for _ in 0..3000 {
        let (sensor, reward) = walk.next();
        let step = ctl.learn_step(sensor, I8F24::from_f64(reward), &params, Epsilon::ZERO, &mut rng);
        assert!(!step.explored);
        assert_eq!(Some(step.window), ctl.table().greedy(step.state));
        non_zero += usize::from(step.window.index() != 0);
    }
    assert!(non_zero > 100, "greedy windows should vary after learning");
}

#[test]
fn epsilon_one_is_uniform_over_the_32_windows() {
    let space = StateSpace::paper(20).unwrap();
    let mut ctl = Controller::<f64, 21>::new(space, QTable::new()).unwrap();
    let params = Params::from_f64(0.8, 0.9);
    let mut rng = Pcg32::seed_from_u64(11);
    let draws = 32_000;
    let mut counts = [0u32; 32];
    for _ in 0..draws {
        let step = ctl.learn_step(ring(4), 0.01, &params, Epsilon::ONE, &mut rng);
        assert!(step.explored);
        counts[step.window.index()] += 1;
    }
    let expected = f64::from(draws) / 32.0;
    let chi2: f64 = counts.iter().map(|&c| (f64::from(c) - expected).powi(2) / expected).sum();
    // 31 degrees of freedom: mean 31, P(chi2 > 70) ~ 1e-4.
    assert!(chi2 < 70.0, "chi-square {chi2}, counts {counts:?}");
}

#[test]
fn reward_updates_the_previous_decision() {
    let space = StateSpace::paper(20).unwrap();
    let mut ctl = Controller::<f64, 21>::new(space, QTable::new()).unwrap();
    let params = Params::from_f64(0.5, 0.9);
    let mut rng = Pcg32::seed_from_u64(0);
    let first = ctl.learn_step(ring(3), 123.0, &params, Epsilon::ZERO, &mut rng);
    assert_eq!(ctl.table(), &QTable::new(), "first reward of an episode is ignored");
    let second = ctl.follow_step(ring(4), 0.02, &params, Window::HUMAN);
    assert_eq!((second.window, second.state), (Window::HUMAN, 4));
    assert_eq!(ctl.table().value(3, first.window), Some(0.5 * 0.02));
    ctl.end_episode(ring(5), -0.04, &params);
    assert_eq!(ctl.table().value(4, Window::HUMAN), Some(0.5 * -0.04));
    // After the episode ends the next reward is again ignored.
    let before = *ctl.table();
    ctl.learn_step(ring(6), 1.0, &params, Epsilon::ZERO, &mut rng);
    assert_eq!(ctl.table(), &before);
    // A greedy step is remembered and credited by the next learning step.
    let g = ctl.greedy_step(ring(7));
    ctl.follow_step(ring(8), 0.1, &params, Window::HUMAN);
    assert_eq!(ctl.table().value(7, g.window), Some(0.5 * 0.1));
}

/// Runs a fixed-point learner (acting) and an f64 learner (shadow) on the
/// same transitions; returns the largest |Q_fixed - Q_f64| over the table.
fn lockstep<V: QValue>(alpha: f64, gamma: f64, steps: usize) -> f64 {
    let space = StateSpace::paper(20).unwrap();
    let mut fixed = Controller::<V, 21>::new(space, QTable::new()).unwrap();
    let mut float = Controller::<f64, 21>::new(space, QTable::new()).unwrap();
    let (pf, pd) = (Params::<V>::from_f64(alpha, gamma), Params::<f64>::from_f64(alpha, gamma));
    let mut rng = Pcg32::seed_from_u64(5);
    let mut walk = Walk::new(8);
    for step in 0..steps {
        let (sensor, reward) = walk.next();
        let eps = Epsilon::linear(step as u32, steps as u32);
        let acted = fixed.learn_step(sensor, V::from_f64(reward), &pf, eps, &mut rng);
        let shadow = float.follow_step(sensor, reward, &pd, acted.window);
        assert_eq!((shadow.state, shadow.actuator), (acted.state, acted.actuator));
    }
    let mut worst = 0.0f64;
    for s in 0..21 {
        for a in 0..32 {
            let w = Window::from_index(a).unwrap();
            let d = fixed.table().value_f64(s, w).unwrap() - float.table().value_f64(s, w).unwrap();
            worst = worst.max(d.abs());
        }
    }
    worst
}

/// The stated bound: each fixed update errs by at most ~3 LSB (rounding of
/// two products, of the reward, of alpha and gamma), and an error shrinks
/// by the factor 1 - alpha (1 - gamma) per update of its entry, so
/// |Q_fixed - Q_f64| <= 3 LSB / (alpha (1 - gamma)).
fn bound(lsb: f64, alpha: f64, gamma: f64) -> f64 {
    3.0 * lsb / (alpha * (1.0 - gamma))
}

#[test]
fn fixed_learner_tracks_the_f64_learner() {
    let lsb32 = I8F24::DELTA.to_num::<f64>();
    let lsb16 = I4F12::DELTA.to_num::<f64>();
    for (alpha, gamma) in [(0.8, 0.9), (0.1, 0.99)] {
        let d32 = lockstep::<I8F24>(alpha, gamma, 40_000);
        assert!(d32 <= bound(lsb32, alpha, gamma), "I8F24 alpha {alpha} gamma {gamma}: {d32:e}");
        let d16 = lockstep::<I4F12>(alpha, gamma, 40_000);
        assert!(d16 <= bound(lsb16, alpha, gamma), "I4F12 alpha {alpha} gamma {gamma}: {d16:e}");
        let df = lockstep::<f32>(alpha, gamma, 40_000);
        assert!(df <= 1e-5, "f32 alpha {alpha} gamma {gamma}: {df:e}");
        println!("alpha {alpha} gamma {gamma}: I8F24 {d32:.2e} (bound {:.2e}), I4F12 {d16:.2e} (bound {:.2e}), f32 {df:.2e}",
            bound(lsb32, alpha, gamma), bound(lsb16, alpha, gamma));
    }
}

#[test]
fn held_exploration_repeats_a_random_window_while_the_ring_fires() {
    let space = StateSpace::paper(20).unwrap();
    let params = Params::from_f64(0.5, 0.9);
    let stream = [3, 3, 3, 3, 4, 4, 4, 99, 5, 5, 5, 5, 5, 5, 6];
    let run = |exploration, epsilon| {
        let mut ctl = Controller::<I8F24, 21>::new(space, QTable::new()).unwrap();
        let mut rng = Pcg32::seed_from_u64(21);
        let steps: Vec<_> = stream
            .iter()
            .map(|&k| {
                let sensor = if k < 20 { ring(k) } else { SensorWord::NONE };
                ctl.learn_step_with(sensor, I8F24::from_f64(0.01), &params, epsilon, exploration, &mut rng)
            })
            .collect();
        (steps, rng.next_u32())
    };
    let (held, after_held) = run(Exploration::HoldWhileRingFires, Epsilon::ONE);
    let (per_step, after_per_step) = run(Exploration::PerStep, Epsilon::ONE);
    assert_eq!(after_held, after_per_step, "one draw per decision either way");
    assert!(held.iter().all(|s| s.explored));
    // Runs of one ring: one window each; a new ring (or none) draws again.
    for run in [0..4, 4..7, 8..14] {
        assert!(held[run.clone()].iter().all(|s| s.window == held[run.start].window), "{run:?}");
        assert_eq!(
            held[run.start].window, per_step[run.start].window,
            "the held window is the draw of the run's first step"
        );
    }
    assert_eq!(held[14].window, per_step[14].window);
    let distinct = |r: std::ops::Range<usize>| {
        per_step[r].iter().map(|s| s.window).collect::<std::collections::HashSet<_>>().len()
    };
    assert!(distinct(8..14) > 1, "per-step exploration draws anew each step");
    // Never exploring, both are greedy.
    let (a, _) = run(Exploration::HoldWhileRingFires, Epsilon::ZERO);
    let (b, _) = run(Exploration::PerStep, Epsilon::ZERO);
    assert_eq!(a, b);
    assert!(a.iter().all(|s| !s.explored));
    // A greedy step (no learning) ends a held window.
    let mut ctl = Controller::<f64, 21>::new(space, QTable::new()).unwrap();
    let mut rng = Pcg32::seed_from_u64(1);
    ctl.learn_step_with(
        ring(2),
        0.0,
        &Params::from_f64(0.5, 0.9),
        Epsilon::ONE,
        Exploration::HoldWhileRingFires,
        &mut rng,
    );
    assert!(!ctl.greedy_step(ring(2)).explored);
    let next = ctl.learn_step_with(
        ring(2),
        0.0,
        &Params::from_f64(0.5, 0.9),
        Epsilon::ZERO,
        Exploration::HoldWhileRingFires,
        &mut rng,
    );
    assert!(!next.explored);
}

#[test]
fn hold_for_n_repeats_a_random_window_for_n_decisions() {
    let space = StateSpace::paper(20).unwrap();
    let params = Params::from_f64(0.5, 0.9);
    let run = |exploration, epsilon| {
        let mut ctl = Controller::<I8F24, 21>::new(space, QTable::new()).unwrap();
        let mut rng = Pcg32::seed_from_u64(4);
        (0..12u32)
            .map(|t| {
                ctl.learn_step_with(
                    ring(3 + t / 5),
                    I8F24::from_f64(0.01),
                    &params,
                    epsilon,
                    exploration,
                    &mut rng,
                )
            })
            .collect::<Vec<_>>()
    };
    let held = run(Exploration::HoldFor(4), Epsilon::ONE);
    let per_step = run(Exploration::PerStep, Epsilon::ONE);
    for block in [0..4, 4..8, 8..12] {
        assert!(
            held[block.clone()].iter().all(|s| s.window == per_step[block.start].window && s.explored),
            "{block:?}"
        );
    }
    assert!((1..4).any(|t| per_step[t].window != per_step[0].window), "per step draws anew");
    assert_eq!(run(Exploration::HoldFor(1), Epsilon::ONE), per_step);
    assert_eq!(run(Exploration::HoldFor(4), Epsilon::ZERO), run(Exploration::PerStep, Epsilon::ZERO));
}

/// The segment rules, fixed learner acting and f64 learner following on the same
/// transitions: the tables stay within a few LSB, so the greedy windows agree
/// wherever the values are apart.
#[test]
fn segment_rules_fixed_and_f64_agree_in_lockstep() {
    use controller::{Bootstrap, Rate};
    let rules = [
        (Bootstrap::Sarsa, Rate::Schedule),
        (Bootstrap::Max, Rate::Schedule),
        (Bootstrap::Sarsa, Rate::Visits),
    ];
    for (bootstrap, rate) in rules {
        let exploration = Exploration::Segments(bootstrap, rate);
        let space = StateSpace::shared(20, &[2, 8, 32]).unwrap();
        let mut fixed = Controller::<I8F24, 5>::new(space, QTable::new()).unwrap();
        let mut float = Controller::<f64, 5>::new(space, QTable::new()).unwrap();
        let mut rng = Pcg32::seed_from_u64(11);
        let mut world = Pcg32::seed_from_u64(12);
        // Under Rate::Visits alpha is only the floor.
        let alpha = if rate == Rate::Visits { 0.005 } else { 0.1 };
        let (pf, pd) = (Params::<I8F24>::from_f64(alpha, 0.99), Params::<f64>::from_f64(alpha, 0.99));
        let mut updates_seen = false;
        for episode in 0..200 {
            let epsilon = Epsilon::linear(episode, 150);
            let (mut at, mut dz) = (world.next_u32() % 20, 0.0f64);
            for _ in 0..100 {
                let sensor = if at == 20 { SensorWord::NONE } else { ring(at) };
                let step =
                    fixed.learn_step_with(sensor, I8F24::from_f64(dz), &pf, epsilon, exploration, &mut rng);
                let follow = float.follow_step_with(sensor, dz, &pd, step.window, exploration);
                assert_eq!(
                    (step.state, step.window),
                    (follow.state, follow.window),
                    "rows and windows in step"
                );
                // The toy plant: the human window moves on, others sometimes stall.
                dz = if step.window == Window::HUMAN {
                    0.02
                } else {
                    f64::from(world.next_u32() % 5) * 0.004 - 0.004
                };
                if world.next_u32() % 8 < if step.window == Window::HUMAN { 3 } else { 1 } {
                    at = (at + 1) % 21;
                }
            }
            let sensor = if at == 20 { SensorWord::NONE } else { ring(at) };
            fixed.end_episode(sensor, I8F24::from_f64(dz), &pf);
            float.end_episode(sensor, dz, &pd);
        }
        for s in 0..space.count() {
            for a in 0..32 {
                let w = Window::from_index(a).unwrap();
                let (q, d) = (fixed.table().value_f64(s, w).unwrap(), float.table().value_f64(s, w).unwrap());
                updates_seen |= d != 0.0;
                assert!((q - d).abs() < 1e-5, "{bootstrap:?} row {s} window {w}: fixed {q} f64 {d}");
            }
        }
        assert!(updates_seen, "{bootstrap:?}: the rule learnt something");
        assert_eq!(fixed.table().greedy(1), float.table().greedy(1), "{bootstrap:?}: dwell 2-7 row");
    }
}

/// `Rate::Visits` by hand: an entry's first update takes the target whole
/// (rate 100/100), its second moves halfway at 100/101 of the gap, and the
/// episode's alpha is only a floor.
#[test]
fn visit_rate_by_hand() {
    use controller::{Bootstrap, Rate};
    let exploration = Exploration::Segments(Bootstrap::Sarsa, Rate::Visits);
    let space = StateSpace::shared(20, &[]).unwrap();
    let mut c = Controller::<f64, 2>::new(space, QTable::new()).unwrap();
    let params = Params::<f64>::from_f64(0.005, 0.5);
    let mut rng = Pcg32::seed_from_u64(1);
    // One segment on ring 3 (greedy, epsilon 0: window 00000 as all values tie at 0), reward 1,
    // then the episode ends on no ring (max over a zero row): target = 1.
    for target_round in 0..2 {
        c.learn_step_with(ring(3), 0.0, &params, Epsilon::ZERO, exploration, &mut rng);
        c.end_episode(SensorWord::NONE, 1.0, &params);
        let w = c.table().greedy(0).unwrap();
        let q = c.table().value_f64(0, w).unwrap();
        // Round 0: rate 100/100 takes the target whole; round 1: already at it.
        assert!((q - 1.0).abs() < 1e-12, "round {target_round}: {q}");
    }
    // A third update toward 0 (reward 0) moves by 100/102 of the gap.
    c.learn_step_with(ring(3), 0.0, &params, Epsilon::ZERO, exploration, &mut rng);
    let w = c.table().greedy(0).unwrap();
    c.end_episode(SensorWord::NONE, 0.0, &params);
    let q = c.table().value_f64(0, w).unwrap();
    assert!((q - (1.0 - 100.0 / 102.0)).abs() < 1e-12, "{q}");
}

/// A prior visit count is the count an entry's first update is taken at: with 100 prior
/// visits the first update of a warm table moves 100/200 of the gap (not all of it, as
/// `visit_rate_by_hand`'s fresh entry does), the second 100/201; 0 is a fresh controller.
#[test]
fn prior_visits_set_the_first_update_rate() {
    use controller::{Bootstrap, Rate};
    let exploration = Exploration::Segments(Bootstrap::Sarsa, Rate::Visits);
    let space = StateSpace::shared(20, &[]).unwrap();
    let params = Params::<f64>::from_f64(0.005, 0.5);
    let mut rng = Pcg32::seed_from_u64(1);
    // One segment on ring 3 (greedy, epsilon 0, window 00000: every value ties at 0), then
    // the episode ends on no ring with reward `r`: the target is r.
    let episode = |c: &mut Controller<f64, 2>, r: f64, rng: &mut Pcg32| {
        c.learn_step_with(ring(3), 0.0, &params, Epsilon::ZERO, exploration, rng);
        c.end_episode(SensorWord::NONE, r, &params);
        let w = c.table().greedy(0).unwrap();
        c.table().value_f64(0, w).unwrap()
    };
    let mut warm = Controller::<f64, 2>::new(space, QTable::new()).unwrap().with_prior_visits(100);
    let q = episode(&mut warm, 1.0, &mut rng);
    assert!((q - 0.5).abs() < 1e-12, "first update at 100/200: {q}");
    let q2 = episode(&mut warm, 1.0, &mut rng);
    assert!((q2 - (0.5 + 0.5 * 100.0 / 201.0)).abs() < 1e-12, "second at 100/201: {q2}");
    let mut fresh = Controller::<f64, 2>::new(space, QTable::new()).unwrap().with_prior_visits(0);
    assert!((episode(&mut fresh, 1.0, &mut rng) - 1.0).abs() < 1e-12, "0: the whole target");
    // Past the rate's floor (C/(C+n) < alpha) the episode's alpha is the rate.
    let mut old = Controller::<f64, 2>::new(space, QTable::new()).unwrap().with_prior_visits(u16::MAX);
    assert!((episode(&mut old, 1.0, &mut rng) - 0.005).abs() < 1e-12, "the floor alpha");
}
