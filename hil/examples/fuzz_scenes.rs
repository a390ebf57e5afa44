//! The long scene fuzz (issue 10): at least 10,000 random scenes, each under
//! every `unsafe_step` mode, checked step by step against the oracle of
//! `hil::fuzz`. Prints the counts per mode and outcome (Markdown) and every
//! violation; exits 1 if there is one.
//!
//! `nice cargo run --release -p hil --example fuzz_scenes -- [SCENES] [SEED] [MAX_WORK]`
//! (defaults 10000, 1, 5e7 particle substeps per run).

fn main() {
    let arg = |i: usize, default: f64| -> f64 {
        match std::env::args().nth(i) {
            Some(text) => text.parse().unwrap_or_else(|_| {
                eprintln!("argument {i} `{text}`: expected a number (SCENES SEED MAX_WORK)");
                std::process::exit(2)
            }),
            None => default,
        }
    };
    let (scenes, seed, max_work) = (arg(1, 10_000.0) as u64, arg(2, 1.0) as u64, arg(3, 5e7));
    let clock = std::time::Instant::now();
    let tally = hil::fuzz::fuzz(scenes, seed, max_work, |done| {
        if done % 1000 == 0 {
            eprintln!("{done} scenes, {:.0} s", clock.elapsed().as_secs_f64());
        }
    });
    println!(
        "{scenes} random scenes (seed {seed}), each under every unsafe_step mode, work cap {max_work:e} particle substeps per run, {:.0} s\n",
        clock.elapsed().as_secs_f64()
    );
    print!("{}", tally.markdown());
    for &mode in hil::fuzz::MODES {
        println!("\n{mode}: {} scenes ran (to the end or stopped by the guards)", tally.ran(mode));
    }
    println!("\nviolations (exit 0 with a non-physical result): {}", tally.violations.len());
    for (mode, overrides, why) in &tally.violations {
        println!("  {mode}: {} -> {why}", overrides.join(" "));
    }
    if !tally.violations.is_empty() {
        std::process::exit(1);
    }
}
