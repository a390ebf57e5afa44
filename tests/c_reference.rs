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
        words.push(word.bits());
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
