//! Why scenes under `unsafe_step = "substep"` are stopped by the guards
//! (issue 25 item 8): the scene fuzz's scenes (same draws as `fuzz_scenes`)
//! under "substep"; each one the guards stop is run again with 4 and 16
//! times the substeps the step check chose (capped at the scene maximum).
//! If the finer steps stop it too, at about the same time and for the same
//! cause, the physics leaves the model (the step is not the cause); if the
//! 16 times finer step runs it to the end, it is run at more steps ([`SCAN`])
//! to tell a step check too weak for it from a chaotic run.
//!
//! `nice cargo run --release -p hil --example substep_stops -- [SCENES] [SEED] [MAX_WORK]`
//! (defaults 2000, 1, 5e7 particle substeps per run; the finer runs may take 16 times that).

use controller::rand_core::SeedableRng as _;
use hil::fuzz::{random_overrides, run_scene_with_substeps, Outcome};
use std::collections::BTreeMap;

/// The shares of the chosen substeps (numerator, denominator) a scene that runs to the end with 16
/// times them is run with again: the step check is too weak for it if it stops at the coarser two
/// and runs to the end at every finer one; otherwise its run is on the edge of a guard (chaotic:
/// whether it stops does not follow the step).
const SCAN: [(u32, u32); 10] =
    [(1, 2), (3, 4), (2, 1), (3, 1), (4, 1), (6, 1), (8, 1), (12, 1), (24, 1), (32, 1)];

fn main() {
    let arg = |i: usize, default: f64| -> f64 {
        std::env::args().nth(i).map_or(default, |text| {
            text.parse().unwrap_or_else(|_| {
                eprintln!("argument {i} `{text}`: expected a number (SCENES SEED MAX_WORK)");
                std::process::exit(2)
            })
        })
    };
    let (scenes, seed, max_work) = (arg(1, 2000.0) as u64, arg(2, 1.0) as u64, arg(3, 5e7));
    let mut rng = rand_pcg::Pcg32::seed_from_u64(seed);
    let clock = std::time::Instant::now();
    // class -> (scenes, an example)
    let mut classes: BTreeMap<String, (u64, String)> = BTreeMap::new();
    let mut stopped = 0;
    // The scenes a 16 times finer step runs to the end: the step check is too weak for them.
    let mut too_weak: Vec<String> = Vec::new();
    for done in 0..scenes {
        let overrides = random_overrides(&mut rng);
        let Some((Outcome::Stopped(cause), chosen, step)) =
            run_scene_with_substeps(&overrides, None, max_work)
        else {
            continue;
        };
        stopped += 1;
        let finer: Vec<String> = [4, 16]
            .into_iter()
            .map(|k| {
                let substeps = chosen.saturating_mul(k).min(plant::MAX_SUBSTEPS);
                match run_scene_with_substeps(&overrides, Some(substeps), max_work * 16.0) {
                    Some((Outcome::Stopped(c), _, s)) if c == cause => {
                        let early = s.abs_diff(step) as f64 <= 0.1 * step.max(1) as f64 + 1.0;
                        if early {
                            "same stop".to_string()
                        } else {
                            "same cause, later stop".to_string()
                        }
                    }
                    Some((Outcome::Stopped(c), _, _)) => format!("stopped: {c}"),
                    Some((Outcome::Completed { .. }, _, _)) => "ran to the end".into(),
                    Some((other, _, _)) => other.to_string(),
                    None => "not run (work cap)".into(),
                }
            })
            .collect();
        let class = format!("{cause}: x4 {} / x16 {}", finer[0], finer[1]);
        if finer[1] == "ran to the end" {
            // More multiples: a step check too weak runs to the end at every one past the
            // threshold; a run on the edge of a guard (chaotic) runs at some and stops at others.
            let scan: Vec<(bool, String)> = SCAN
                .into_iter()
                .map(|(num, den)| {
                    let substeps = (chosen.saturating_mul(num).div_ceil(den)).clamp(1, plant::MAX_SUBSTEPS);
                    let (end, mark) =
                        match run_scene_with_substeps(&overrides, Some(substeps), max_work * 32.0) {
                            Some((Outcome::Completed { .. }, _, _)) => (true, "end".to_string()),
                            Some((Outcome::Stopped(c), _, _)) => (false, c),
                            Some((other, _, _)) => (false, other.to_string()),
                            None => (false, "not run".into()),
                        };
                    (end, format!("{substeps} {mark}"))
                })
                .collect();
            let weak = scan.iter().enumerate().all(|(i, (end, _))| *end == (SCAN[i].1 == 1));
            let marks: Vec<&str> = scan.iter().map(|(_, m)| m.as_str()).collect();
            too_weak.push(format!(
                "{} {cause} at step {step} with {chosen} substeps; with {}: `{}`",
                if weak { "step check too weak:" } else { "chaotic:" },
                marks.join(", "),
                overrides.join(" ")
            ));
        }
        let entry = classes.entry(class).or_insert((0, overrides.join(" ")));
        entry.0 += 1;
        if done % 200 == 199 {
            eprintln!("{} scenes, {stopped} stopped, {:.0} s", done + 1, clock.elapsed().as_secs_f64());
        }
    }
    println!(
        "{scenes} fuzz scenes (seed {seed}) under unsafe_step = \"substep\": {stopped} stopped by the guards; \
         each run again with 4 and 16 times the chosen substeps ({:.0} s)\n",
        clock.elapsed().as_secs_f64()
    );
    println!("| cause: finer x4 / x16 | scenes | example |\n|---|---:|---|");
    for (class, (n, example)) in &classes {
        println!("| {class} | {n} | `{example}` |");
    }
    too_weak.sort();
    println!(
        "\n{} scenes run to the end with 16 times the substeps; each run again with {} times the substeps \
         (too weak: stops at the coarser two, runs to the end at every finer one; chaotic: else):",
        too_weak.len(),
        SCAN.map(|(num, den)| if den == 1 { num.to_string() } else { format!("{num}/{den}") }).join(", ")
    );
    for scene in &too_weak {
        println!("- {scene}");
    }
}
