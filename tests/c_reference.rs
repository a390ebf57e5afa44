//! The C reference plant (bench/c-reference/, the yardstick of `scripts/bench-c.sh`) against the
//! Rust plant: the same default episode in closed loop with a fixed window, per-step actuator words
//! identical and final dz within 1e-12 relative, for each build of the C (baseline x86-64, AVX2,
//! native). Needs a C compiler (`cc`, or `CC`); without one the test says so and is skipped,
//! unless `PERISTALSIS_REQUIRE_TOOLS=1` (CI), where it fails.
#![cfg(target_arch = "x86_64")]

use controller::Window;
use peristalsis_tests::REQUIRE_TOOLS;
use plant::{Oesophagus, Scene};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Largest relative difference of final dz allowed between the two plants.
const FINAL_DZ_REL: f64 = 1e-12;

/// The windows compared: the human window, the paper's machine window, and one that stalls partway.
const WINDOWS: [&str; 3] = ["11000", "11100", "10100"];

/// One episode as either plant reports it: the word held at each control step, the bolus's axial
/// step over it, and the final dz.
#[derive(Debug)]
struct Episode {
    words: Vec<u32>,
    dz: Vec<f64>,
    final_dz: f64,
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("tests/ has a parent").to_path_buf()
}

fn compiler() -> String {
    std::env::var("CC").unwrap_or_else(|_| "cc".to_string())
}

/// Whether a C compiler runs here; without one the test is skipped (or fails under REQUIRE_TOOLS).
fn compiler_or_skip() -> bool {
    let cc = compiler();
    if Command::new(&cc).arg("--version").output().is_ok_and(|o| o.status.success()) {
        return true;
    }
    let required = std::env::var(REQUIRE_TOOLS).is_ok_and(|v| v == "1");
    assert!(!required, "no C compiler `{cc}` ({REQUIRE_TOOLS}=1): apt-get install gcc, or set CC");
    eprintln!("SKIPPED: no C compiler `{cc}` (apt-get install gcc, or set CC)");
    false
}

/// The Rust plant's episode of `window` on the default scene, as `simulate --policy window:W` runs it.
fn rust_episode(window: Window) -> Episode {
    let scene = Scene::default();
    let mut plant = Oesophagus::new(&scene).expect("the default scene starts");
    let z0 = plant.bolus_position().z;
    let mut sensor = plant.sense();
    let (mut words, mut dz) = (Vec::new(), Vec::new());
    for _ in 0..scene.steps {
        let word = window.actuate(sensor, scene.rings);
        let outcome = plant.step(word).expect("the default episode is stable");
        words.push(word.low_bits());
        dz.push(outcome.dz);
        sensor = outcome.sensor;
    }
    Episode { words, dz, final_dz: plant.bolus_position().z - z0 }
}

/// The C binary's episode of `window` (its `--trace` lines and summary).
fn c_episode(binary: &Path, window: &str) -> Episode {
    let out = Command::new(binary).args(["--window", window, "--trace"]).output().expect("the C plant runs");
    assert!(out.status.success(), "{}: {}", binary.display(), String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).expect("the C plant prints text");
    let (mut words, mut dz, mut final_dz) = (Vec::new(), Vec::new(), None);
    for line in text.lines() {
        let fields: Vec<&str> = line.split_whitespace().collect();
        match fields.as_slice() {
            ["step", t, "word", w, "dz", d] => {
                assert_eq!(t.parse::<usize>().ok(), Some(words.len()), "step numbers in order: {line}");
                words.push(w.parse().unwrap_or_else(|_| panic!("a word: {line}")));
                dz.push(d.parse().unwrap_or_else(|_| panic!("a dz: {line}")));
            }
            ["final_dz", d] => final_dz = Some(d.parse().unwrap_or_else(|_| panic!("final_dz: {line}"))),
            _ => {}
        }
    }
    Episode { words, dz, final_dz: final_dz.expect("the C plant prints final_dz") }
}

/// The C builds this machine can run, built into `out` by the script the benchmark uses.
fn build_variants(out: &Path) -> Vec<PathBuf> {
    let _ = std::fs::remove_dir_all(out);
    let script = repo_root().join("bench/c-reference/build.sh");
    let status = Command::new("bash").arg(&script).arg(out).status().expect("bash runs");
    assert!(status.success(), "{} failed", script.display());
    let mut variants = vec![out.join("cref-baseline"), out.join("cref-native")];
    if std::arch::is_x86_feature_detected!("avx2") {
        variants.push(out.join("cref-avx2"));
        variants.push(out.join("cref-avx2-rest"));
    }
    variants
}

#[test]
fn the_c_reference_plant_agrees_with_the_rust_plant() {
    if !compiler_or_skip() {
        return;
    }
    let out = std::env::temp_dir().join(format!("peristalsis-c-reference-{}", std::process::id()));
    let variants = build_variants(&out);
    for bits in WINDOWS {
        let window = Window::parse(bits).expect("a window");
        let rust = rust_episode(window);
        assert!(rust.words.iter().any(|&w| w != 0), "window {bits}: no ring ever contracted");
        for binary in &variants {
            let c = c_episode(binary, bits);
            let name = binary.file_name().unwrap_or_default().to_string_lossy();
            assert_eq!(c.words.len(), rust.words.len(), "{name}, window {bits}: step count");
            if let Some(t) = (0..rust.words.len()).find(|&t| c.words[t] != rust.words[t]) {
                panic!(
                    "{name}, window {bits}: actuator words differ first at step {t}: C {:#x}, Rust {:#x}",
                    c.words[t], rust.words[t]
                );
            }
            let rel = (c.final_dz - rust.final_dz).abs() / rust.final_dz.abs();
            let step_abs = c.dz.iter().zip(&rust.dz).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            println!(
                "{name:<14} window {bits}: final_dz C {:.17e} Rust {:.17e} rel {rel:.1e}, \
                 max |dz step| difference {step_abs:.1e}, bit-identical {}",
                c.final_dz,
                rust.final_dz,
                c.final_dz.to_bits() == rust.final_dz.to_bits()
            );
            assert!(rel <= FINAL_DZ_REL, "{name}, window {bits}: final dz differs by {rel:e} relative");
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// The `s.KEY = VALUE;` lines of `cref_default_scene` in plant.c: the C's scene, key by key.
fn c_default_scene() -> std::collections::BTreeMap<String, String> {
    let path = repo_root().join("bench/c-reference/plant.c");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let body =
        text.split("cref_scene cref_default_scene(void) {").nth(1).expect("cref_default_scene in plant.c");
    let body = body.split("return s;").next().unwrap_or_default();
    body.lines()
        .filter_map(|line| line.trim().strip_prefix("s.")?.strip_suffix(';')?.split_once(" = "))
        .map(|(key, value)| (key.to_string(), value.to_string()))
        .collect()
}

/// The C reference is written for the default scene: every scene key is either a field of its
/// `cref_default_scene` (plant.c) holding the Rust default's value, or one the C does not have,
/// whose default is what the C's code does. The destructuring is exhaustive: a new scene key does
/// not compile here until it is sorted into one of the two (no C compiler needed).
#[test]
fn the_c_reference_holds_every_scene_key_or_does_what_its_default_says() {
    let Scene {
        rings,
        particles_per_ring,
        length,
        radius,
        thickness,
        particle_mass,
        k_s,
        bolus_diameter,
        bolus_mass,
        bolus_z0,
        k_n,
        gamma_n,
        f_c,
        dt,
        substeps,
        steps,
        sensor_threshold,
        integrator,
        unsafe_step,
        sensor,
        bolus,
        sensing,
        faults,
        units,
    } = Scene::default();
    let in_c = [
        ("rings", f64::from(rings)),
        ("particles_per_ring", f64::from(particles_per_ring)),
        ("length", length),
        ("radius", radius),
        ("thickness", thickness),
        ("particle_mass", particle_mass),
        ("k_s", k_s),
        ("bolus_diameter", bolus_diameter),
        ("bolus_mass", bolus_mass),
        ("k_n", k_n),
        ("gamma_n", gamma_n),
        ("f_c", f_c),
        ("dt", dt),
        ("steps", f64::from(steps)),
        ("sensor_threshold", sensor_threshold),
    ];
    let c = c_default_scene();
    for (key, value) in in_c {
        let text = c.get(key).unwrap_or_else(|| panic!("plant.c's default scene has no `{key}`"));
        assert_eq!(text.parse::<f64>().ok(), Some(value), "`{key}`: C {text}, Rust {value}");
    }
    // The start: the centre of ring N/2, computed alike.
    assert_eq!(
        c.get("bolus_z0").map(String::as_str),
        Some("((double)(s.rings / 2) + 0.5) * s.length / (double)s.rings")
    );
    assert_eq!(bolus_z0.to_bits(), ((f64::from(rings / 2) + 0.5) * length / f64::from(rings)).to_bits());
    assert_eq!(c.len(), in_c.len() + 1, "plant.c's default scene has keys this test does not know: {c:?}");
    // Not in the C: what its code does.
    assert_eq!(substeps, 1, "the C takes one physics step per control period");
    assert_eq!(integrator, plant::Integrator::Verlet, "the C integrates with velocity Verlet");
    assert_eq!(sensor, plant::Sensor::Firing, "the C's sensor word is the firing ring's bit");
    assert!(bolus.is_empty(), "the C has the shorthand's one bolus, no [[bolus]] tables");
    assert_eq!(sensing, plant::Sensing::Max, "the C fires the most displaced ring only");
    assert!(faults.is_empty(), "the C's tube is healthy");
    assert!(units.is_none(), "the C runs in reduced units");
    // The step check is the Rust plant's; the default scene's step is safe, so any mode runs it.
    let _ = unsafe_step;
    assert!(plant::Oesophagus::new(&Scene::default()).is_ok_and(|p| p.step_check().safe));
}
