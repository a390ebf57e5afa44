//! The node space's rows, the conversion from central policies, and the
//! learner's rule, on sensor words alone (the closed-loop equivalence is in
//! hil/tests/local.rs).

use super::*;
use crate::bus::{ActuatorWord, SensorWord};
use crate::state::StateSpace;
use crate::table::QTable;
use crate::window::Window;
use crate::Controller;
#[cfg(feature = "learning")]
use crate::{QValue, I8F24};
extern crate std;
use std::string::ToString;
use std::vec::Vec;

/// A deterministic stream of words: one neuron firing (now and then none,
/// a jump or a side change), or with `several`, up to three at once.
fn words(rings: u32, n: usize, several: bool, seed: u32) -> Vec<SensorWord> {
    let (mut x, mut ring) = (seed, 0u32);
    let mut out = Vec::new();
    for _ in 0..n {
        x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
        if (x >> 16).is_multiple_of(7) {
            ring = (x >> 8) % (rings + 1); // rings: none
        }
        let side = if x & 0x40 == 0 { Side::Behind } else { Side::Ahead };
        let mut word = SensorWord::firing_side(ring, side, rings).unwrap_or(SensorWord::NONE);
        if several && (x >> 4).is_multiple_of(3) {
            for k in 1..=(x >> 20) % 3 + 1 {
                let _ = word.set((ring + k * (1 + (x >> 12) % 3)) % rings, side);
            }
        }
        out.push(word);
    }
    out
}

fn spaces(rings: u32) -> Vec<StateSpace> {
    let mut out = Vec::new();
    for edges in [&[][..], &[2], &[32], &[2, 8, 32]] {
        out.extend(StateSpace::shared(rings, edges));
        out.extend(StateSpace::shared_side(rings, edges));
    }
    out
}

#[test]
fn rows_decode_and_name_every_node_state() {
    let central = StateSpace::shared_side(20, &[32]).unwrap();
    let space = NodeSpace::new(central).unwrap();
    assert_eq!((space.count(), space.none_index()), (125, 124));
    for row in 0..space.count() {
        match space.decode(row).unwrap() {
            NodeState::Near { pattern, bucket, side } => {
                let side = side.unwrap();
                assert_eq!(space.row(u32::from(pattern), usize::from(bucket), side), Some(row));
            }
            NodeState::None => assert_eq!(row, 124),
        }
    }
    assert_eq!(space.decode(125), None);
    assert_eq!(space.decode(124).unwrap().to_string(), "none");
    let named = space.decode(space.row(0b01010, 1, Side::Ahead).unwrap()).unwrap();
    assert_eq!(named.to_string(), "reach 01010 dwell 1 ahead");
    assert_eq!(named.nearest(), -1, "behind first at equal distance");
    assert_eq!(space.row(0, 0, Side::Behind), Some(124));
    assert_eq!(space.row(32, 0, Side::Behind), None);
    assert_eq!(space.row(1, 2, Side::Behind), None);
    let plain = NodeSpace::new(StateSpace::shared(20, &[2, 8]).unwrap()).unwrap();
    assert_eq!(plain.count(), 31 * 3 + 1);
    assert_eq!(
        plain.decode(plain.row(0b10000, 2, Side::Ahead).unwrap()).unwrap().to_string(),
        "reach 00001 dwell 2"
    );
    // Rows per ring, or a tube shorter than a window: no nodes.
    assert!(NodeSpace::new(StateSpace::paper(20).unwrap()).is_none());
    assert!(NodeSpace::new(StateSpace::shared(4, &[]).unwrap()).is_none());
    assert_eq!(space.on(1000).map(|s| s.count()), Some(125));
    assert!(space.on(4).is_none());
    let widest = NodeSpace::new(StateSpace::shared_side(20, &[2, 3, 4, 5, 6, 7, 8]).unwrap()).unwrap();
    assert_eq!(widest.count(), MAX_NODE_ROWS);
}

/// With one neuron firing, the converted node policy's word is the central
/// window's, for every window in every row of every shared space, on the
/// paper's tube, a short one and a long one.
#[test]
fn converted_policies_act_as_the_central_window_on_one_firing_neuron() {
    for rings in [5, 20, 100] {
        for central in spaces(rings) {
            let space = NodeSpace::new(central).unwrap();
            let stream = words(rings, 600, false, rings * 31 + central.count() as u32);
            for row in 0..central.count() {
                for w in 0..Window::COUNT {
                    // Row `row` takes window w; the others keep the human window.
                    let mut windows = [Window::HUMAN; 17];
                    windows[row] = Window::from_index(w).unwrap();
                    let mut values = [[0.0f64; 32]; 17];
                    for (r, win) in windows.iter().enumerate() {
                        values[r][win.index()] = 1.0;
                    }
                    let mut c = Controller::<f64, 17>::new(central, QTable::from_values(values)).unwrap();
                    let mut local = NodePolicy::<MAX_NODE_ROWS, 128>::from_central(space, &windows).unwrap();
                    for (k, word) in stream.iter().enumerate() {
                        let want = c.greedy_step(*word).actuator;
                        assert_eq!(*local.step(word), want, "{central:?} row {row} window {w} step {k}");
                    }
                }
            }
        }
    }
}

/// Several neurons firing: every node in reach answers its own row, the
/// rest relax; a converted human window is the union of the human window
/// around every firing neuron, as the central one places it.
#[test]
fn several_firing_neurons_each_get_their_nodes() {
    let central = StateSpace::shared_side(40, &[32]).unwrap();
    let space = NodeSpace::new(central).unwrap();
    let mut human = NodePolicy::<MAX_NODE_ROWS, 1024>::from_central(space, &[Window::HUMAN; 5]).unwrap();
    let word = SensorWord::firing(10).unwrap().and(30, Side::Behind).unwrap().and(0, Side::Ahead).unwrap();
    let got = *human.step(&word);
    let want = [8, 9, 28, 29, 38, 39].iter().fold(ActuatorWord::RELAXED, |w, &r| w.with(r));
    assert_eq!(got, want, "{:?}", got.rings().collect::<Vec<_>>());
    // Neurons close together: node 11 sees 10 (nearest, behind) and 12; the human
    // rows contract the union of both windows.
    for stream in [words(40, 500, true, 5), words(40, 500, true, 6)] {
        for word in stream {
            assert_eq!(*human.step(&word), Window::HUMAN.actuate(word, 40), "{word:?}");
        }
    }
    // A word of a longer tube reads as none.
    assert!(human.step(&SensorWord::firing(45).unwrap()).is_relaxed());
    // The same table on another tube.
    let mut long = human.on(1000).unwrap();
    let word = SensorWord::firing(999).unwrap();
    assert_eq!(*long.step(&word), Window::HUMAN.actuate(word, 1000));
    let small = NodePolicy::<MAX_NODE_ROWS, 64>::from_central(space, &[Window::HUMAN; 5]).unwrap();
    assert!(small.on(64).is_some() && small.on(65).is_none(), "past R = 64");
    assert!(NodePolicy::<MAX_NODE_ROWS, 39>::from_central(space, &[Window::HUMAN; 5]).is_none());
}

#[cfg(feature = "learning")]
/// The fixed-point and the f64 learner, one deciding, one following, stay in
/// step on streams with several neurons firing, and every greedy choice in
/// a visited row agrees.
#[test]
fn fixed_and_f64_node_learners_stay_in_step() {
    use crate::settings::{Bootstrap, Epsilon, Exploration, Params, Rate};
    use crate::test_rng::Lcg;
    let central = StateSpace::shared_side(30, &[8]).unwrap();
    let space = NodeSpace::new(central).unwrap();
    for exploration in [
        Exploration::PerStep,
        Exploration::Segments(Bootstrap::Sarsa, Rate::Visits),
        Exploration::Segments(Bootstrap::Max, Rate::Schedule),
    ] {
        let mut fixed =
            NodeLearner::<I8F24, MAX_NODE_ROWS, 32>::new(space, QTable::new(), exploration).unwrap();
        let mut float =
            NodeLearner::<f64, MAX_NODE_ROWS, 32>::new(space, QTable::new(), exploration).unwrap();
        let (pf, pd) = (Params::<I8F24>::from_f64(0.1, 0.9), Params::<f64>::from_f64(0.1, 0.9));
        let mut rng = Lcg(3);
        let mut visited = [false; MAX_NODE_ROWS];
        for episode in 0..20u32 {
            let stream = words(30, 200, true, episode);
            let mut last = SensorWord::NONE;
            for (k, word) in stream.iter().enumerate() {
                let r = ((k % 7) as f64 - 2.0) * 1e-3;
                let act = *fixed.learn_step(word, I8F24::from_f64(r), &pf, Epsilon::from_f64(0.3), &mut rng);
                let shadow = *float.follow_step(word, r, &pd, &act);
                assert_eq!(act, shadow, "{exploration:?}: the follower takes the same muscles");
                last = *word;
            }
            fixed.end_episode(&last, I8F24::from_f64(1e-3), &pf);
            float.end_episode(&last, 1e-3, &pd);
        }
        let mut learnt = 0;
        for (row, seen) in visited.iter_mut().enumerate().take(space.count()) {
            let (f, d) = (fixed.table().row(row).unwrap(), float.table().row(row).unwrap());
            *seen = f.iter().any(|q| q.to_num::<f64>() != 0.0);
            for (a, b) in f.iter().zip(d) {
                assert!((a.to_num::<f64>() - b).abs() < 1e-4, "{exploration:?} row {row}: {a} vs {b}");
            }
            learnt += usize::from(*seen);
        }
        assert!(learnt > 20, "{exploration:?}: only {learnt} rows learnt");
        assert_eq!(
            fixed.table().row(space.none_index()).unwrap(),
            &[I8F24::ZERO; 2],
            "no node decides in none"
        );
        assert!(NodeLearner::<f64, MAX_NODE_ROWS, 32>::new(
            space,
            QTable::new(),
            Exploration::HoldWhileRingFires
        )
        .is_none());
    }
}

#[cfg(feature = "learning")]
/// The one-step rule on one node by hand: ring 10 fires twice, then none.
/// Node 9 (offset +1) decides twice; its first decision is updated from the
/// second row's best value, the second from "none" (0).
#[test]
fn one_step_node_updates_by_hand() {
    use crate::settings::{Epsilon, Exploration, Params};
    let space = NodeSpace::new(StateSpace::shared(20, &[2]).unwrap()).unwrap();
    let mut l =
        NodeLearner::<f64, MAX_NODE_ROWS, 32>::new(space, QTable::new(), Exploration::PerStep).unwrap();
    let p = Params::from_f64(0.5, 0.9);
    let ring = SensorWord::firing(10).unwrap();
    let mut rng = crate::test_rng::Greedy;
    l.learn_step(&ring, 0.0, &p, Epsilon::ZERO, &mut rng);
    l.learn_step(&ring, 0.2, &p, Epsilon::ZERO, &mut rng);
    l.learn_step(&SensorWord::NONE, 0.4, &p, Epsilon::ZERO, &mut rng);
    // Ring 10 is offset +1 of node 9: pattern bit 3.
    let r0 = space.row(0b01000, 0, Side::Behind).unwrap();
    let r1 = space.row(0b01000, 1, Side::Behind).unwrap();
    // Every node relaxes (ties); dwell 1 -> bucket 0, dwell 2 -> bucket 1.
    assert_eq!(l.table().value(r0, Muscle::Relax), Some(0.5 * 0.2));
    assert_eq!(l.table().value(r1, Muscle::Relax), Some(0.5 * 0.4));
}

/// Ring wrap at both ends of the tube, against the modulo it replaces.
#[test]
fn rings_wrap_round_the_tube() {
    for rings in [5u32, 6, 31, 32, 33, 1024] {
        for ring in 0..rings {
            for offset in -2i32..=2 {
                let want = ((ring as i64 + offset as i64).rem_euclid(rings as i64)) as u32;
                assert_eq!(
                    reach::wrap(ring, offset, rings),
                    want,
                    "{rings} rings, ring {ring}, offset {offset}"
                );
            }
        }
    }
}
