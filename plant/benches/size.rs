//! Cost of the plant against scene size: wall time per particle-step for
//! tubes of 20, 80 and 320 rings (the ring spacing of the paper's tube, so
//! the length grows with the rings) and 24, 48 and 96 particles per ring,
//! driven open loop (no bus, so past the 32 rings a bus word holds) by a
//! travelling contraction wave the bench computes.
//!
//!   cargo bench -p plant --bench size                  # the table (wall time)
//!   cargo bench -p plant --bench size -- --only 320,96 --steps 400 --reps 1
//!
//! `scripts/bench-size.sh` runs the second form (with `--no-count`: one
//! episode and nothing else) under callgrind for the instruction counts.
//! Wall time is the best of `--reps` episodes.

use plant::{Oesophagus, RingSet, Scene, UnsafeStep};
use std::time::Instant;

/// The paper's tube: 20 rings over a length of 8.
const PAPER_RINGS: u32 = 20;
const RING_SPACING: f64 = 0.4;
/// Control steps the wave takes to advance one ring: slow enough that the
/// bolus rides the wave (dz 5.8 over the 400 steps of the paper's tube; at
/// 17 steps a ring, about the human window's speed, the wave overtakes it).
const STEPS_PER_RING: u32 = 30;

/// The scene of a tube of `rings` rings and `per_ring` particles a ring:
/// the paper's, longer; the bolus at rest on the centre of ring 10, as in
/// the paper's tube. Substeps as the step check asks (a finer ring makes the
/// bolus's contact stiffer).
fn scene(rings: u32, per_ring: u32, steps: u32) -> Scene {
    Scene {
        rings,
        particles_per_ring: per_ring,
        length: f64::from(rings) * RING_SPACING,
        bolus_z0: 10.5 * RING_SPACING,
        steps,
        unsafe_step: UnsafeStep::Substep,
        ..Scene::default()
    }
}

/// The travelling wave at control step `step`: in every block of 20 rings,
/// the two rings behind the wave front, which starts at the bolus (ring 10)
/// and moves one ring every [`STEPS_PER_RING`] steps. Every block is the
/// paper's tube, so the work per particle is the same at every length.
fn wave(set: &mut RingSet, step: u32) {
    set.clear();
    let front = 10 + step / STEPS_PER_RING;
    for block in (0..set.rings()).step_by(PAPER_RINGS as usize) {
        for behind in [1, 2] {
            set.insert(block + (front + PAPER_RINGS - behind) % PAPER_RINGS);
        }
    }
}

/// One measured size.
struct Run {
    seconds: f64,
    substeps: u32,
    visited: f64,
    skipped: f64,
    /// Rings the membrane pass moved, per step (the others rest exactly).
    awake: f64,
    dz: f64,
}

/// Best-of-`reps` wall time of one open-loop episode from `start`, with the
/// contact rings the episode visited and skipped, per step (counted in a
/// separate run, left out when `count` is false: one episode, nothing else,
/// for callgrind).
fn measure(start: &Oesophagus, reps: u32, count: bool) -> Run {
    let steps = start.scene().steps;
    let rings = start.scene().rings;
    // The wave, computed once: the bench times the plant.
    let words: Vec<RingSet> = (0..steps)
        .map(|t| {
            let mut set = RingSet::new(rings);
            wave(&mut set, t);
            set
        })
        .collect();
    let mut best = f64::INFINITY;
    let mut dz = 0.0;
    for _ in 0..reps.max(1) {
        let mut plant = start.clone();
        let t0 = Instant::now();
        for set in &words {
            std::hint::black_box(plant.step_rings(set).expect("the open-loop episode runs"));
        }
        best = best.min(t0.elapsed().as_secs_f64());
        dz = plant.bolus_position().z - start.bolus_position().z;
    }
    // The contact rings, counted in a separate (untimed) run.
    let mut plant = start.clone();
    let (mut visited, mut skipped, mut awake) = (0, 0, 0);
    for set in words.iter().filter(|_| count) {
        awake += plant.awake_rings().iter().count();
        plant.step_rings(set).expect("the open-loop episode runs");
        let (v, s) = plant.contact_rings();
        visited += v;
        skipped += s;
    }
    let per_step = |c: usize| c as f64 / f64::from(steps.max(1));
    Run {
        seconds: best,
        substeps: start.step_check().substeps,
        visited: per_step(visited),
        skipped: per_step(skipped),
        awake: per_step(awake),
        dz,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1));
    let steps: u32 = value("--steps").map_or(400, |s| s.parse().expect("--steps: a whole number"));
    let reps: u32 = value("--reps").map_or(5, |s| s.parse().expect("--reps: a whole number"));
    let count = !args.iter().any(|a| a == "--no-count");
    let sizes: Vec<(u32, u32)> = match value("--only") {
        Some(only) => {
            let (r, p) = only.split_once(',').expect("--only RINGS,PARTICLES_PER_RING");
            vec![(r.parse().expect("--only: rings"), p.parse().expect("--only: particles per ring"))]
        }
        None => [20, 80, 320].iter().flat_map(|&r| [24, 48, 96].map(|p| (r, p))).collect(),
    };
    println!(
        "| rings | particles/ring | particles | substeps | contact rings visited / skipped per step | \
         rings awake per step | ms/episode | ns per particle-substep | final dz |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (rings, per_ring) in sizes {
        let start = match Oesophagus::open_loop(&scene(rings, per_ring, steps.max(1))) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("rings {rings}, {per_ring} a ring: {e}");
                std::process::exit(1);
            }
        };
        if steps == 0 {
            continue;
        }
        let run = measure(&start, reps, count);
        let particles = u64::from(rings) * u64::from(per_ring);
        let particle_steps = particles as f64 * f64::from(steps) * f64::from(run.substeps);
        println!(
            "| {rings} | {per_ring} | {particles} | {} | {:.2} / {:.2} | {:.1} | {:.3} | {:.2} | {:.6} |",
            run.substeps,
            run.visited,
            run.skipped,
            run.awake,
            run.seconds * 1e3,
            run.seconds * 1e9 / particle_steps,
            run.dz
        );
    }
}
