//! Times the plant on one scene, for scripts/bench-lammps.sh (the LAMMPS side of the comparison).
//!
//! usage: cargo run --release -p plant --example lammps_bench -- [--rings 8,9] [--repeat N]
//!        [--export DIR] [--window 11000] [--set key=value]...
//! Runs N episodes of `steps` control steps with the rings held contracted (a fixed absolute
//! pattern, like the exported LAMMPS deck), prints JSON {"wall_seconds", "episode_seconds",
//! "final_dz", ...}. With --export DIR it also writes the LAMMPS export of the same scene and
//! pattern into DIR (so the script times LAMMPS on exactly this scene).

use controller::{ActuatorWord, Window};
use plant::lammps::{self, Actuation};
use plant::{Oesophagus, Scene};
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let mut scene = Scene::default();
    let mut actuation = Actuation::Fixed(ActuatorWord::RELAXED.with(8).with(9));
    let mut repeat = 200u32;
    let mut export_dir = None;
    while let Some(arg) = args.next() {
        let mut value = || args.next().unwrap_or_else(|| fail(&format!("{arg} needs a value")));
        match arg.as_str() {
            "--rings" => {
                let v = value();
                let word = v
                    .split(',')
                    .filter(|s| !s.is_empty())
                    .map(|s| s.trim().parse::<u32>().unwrap_or_else(|_| fail(&format!("bad ring `{s}`"))))
                    .fold(ActuatorWord::RELAXED, |w, k| w.with(k));
                actuation = Actuation::Fixed(word);
            }
            "--window" => actuation = Actuation::Window(Window::parse(&value()).unwrap_or_else(|e| fail(&e.to_string()))),
            "--repeat" => repeat = value().parse().unwrap_or_else(|_| fail("--repeat needs a count")),
            "--export" => export_dir = Some(std::path::PathBuf::from(value())),
            "--set" => scene = scene.with_override(&value()).unwrap_or_else(|e| fail(&e.to_string())),
            _ => fail(&format!("unknown argument `{arg}`")),
        }
    }
    let start = Oesophagus::new(&scene).unwrap_or_else(|e| fail(&e.to_string()));
    if let Some(dir) = &export_dir {
        lammps::export(&scene, &start, &actuation, dir).unwrap_or_else(|e| fail(&e.to_string()));
    }
    let rings = scene.rings;
    let mut final_dz = 0.0;
    let started = Instant::now();
    for _ in 0..repeat.max(1) {
        let mut plant = start.clone();
        let z0 = plant.bolus_position().z;
        let mut sensor = plant.sense();
        for _ in 0..scene.steps {
            let word = match actuation {
                Actuation::Fixed(word) => word,
                Actuation::Window(w) => w.actuate(sensor, rings),
            };
            sensor = plant.step(word).sensor;
        }
        final_dz = std::hint::black_box(plant.bolus_position().z - z0);
    }
    let wall = started.elapsed().as_secs_f64();
    let repeat = repeat.max(1);
    println!(
        "{{\"wall_seconds\": {wall}, \"episode_seconds\": {}, \"repeat\": {repeat}, \"steps\": {}, \"substeps\": {}, \"final_dz\": {final_dz}}}",
        wall / f64::from(repeat),
        scene.steps,
        scene.substeps
    );
}

fn fail(message: &str) -> ! {
    eprintln!("lammps_bench: {message}");
    std::process::exit(2)
}
