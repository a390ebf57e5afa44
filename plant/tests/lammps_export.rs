//! Every scene key reaches the LAMMPS export (data file, start, deck, window driver, coupling), or
//! is one the export needs not carry, for a reason named here: a key declared later that the
//! export ignores fails this test. No LAMMPS needed: only the written text is compared.

use controller::Window;
use plant::lammps::{export_coupled, export_with, Actuation, Options};
use plant::{Oesophagus, Range, Scene, Value, KEYS};
use std::path::Path;

/// Keys the export writes nothing of, and why.
const NOT_WRITTEN: [(&str, &str); 1] =
    [("unsafe_step", "the plant applies it when it is built; the export writes the substeps it runs")];

/// Every file of both exports of `scene` (a window driver's and the coupled plant's), or the
/// export's refusal.
fn exported(scene: &Scene, dir: &Path) -> Result<String, String> {
    let plant = Oesophagus::new(scene).map_err(|e| e.to_string())?;
    let window = export_with(&plant, &Actuation::Window(Window::HUMAN), &dir.join("w"), &Options::default())
        .map_err(|e| e.to_string())?;
    let coupling = export_coupled(&plant, &dir.join("c")).map_err(|e| e.to_string())?;
    let mut text = String::new();
    for path in [window.input, window.driver.unwrap_or_default(), coupling] {
        text += &std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    for name in ["data.lammps", "start.lammps"] {
        text += &std::fs::read_to_string(dir.join("w").join(name)).map_err(|e| e.to_string())?;
    }
    Ok(text)
}

/// `key` moved off the default by a little (a number; 0.01 from 0), or each other word.
fn moved(key: &str, range: &Range, default: Value) -> Vec<String> {
    match (range, default) {
        (Range::Word(words), Value::Word(w)) => {
            words.iter().filter(|o| **o != w).map(|o| format!("{key}={o}")).collect()
        }
        (Range::Start, Value::Real(v)) => vec![format!("{key}={:?}", v + 0.01)],
        (_, Value::Real(0.0)) => vec![format!("{key}=0.01")],
        (_, Value::Real(v)) => vec![format!("{key}={:?}", v * 1.01)],
        (_, Value::Count(n)) => vec![format!("{key}={}", n + 1)],
        _ => panic!("{key}: a value of another kind than its range"),
    }
}

#[test]
fn every_scene_key_reaches_the_lammps_export_or_says_why_not() {
    let dir = std::env::temp_dir().join(format!("plant-lammps-keys-{}", std::process::id()));
    let base = Scene::default();
    let reference = exported(&base, &dir.join("base")).unwrap();
    for key in KEYS {
        let why_not = NOT_WRITTEN.iter().find(|(k, _)| *k == key.name).map(|(_, why)| *why);
        let default = base.value(key.name).unwrap();
        for assignment in moved(key.name, &key.range, default) {
            let scene = base.with_override(&assignment).unwrap();
            match (exported(&scene, &dir.join(key.name)), why_not) {
                // Refused (a word the export cannot run, e.g. another integrator): handled.
                (Err(e), _) => assert!(e.contains(key.name), "{assignment}: refused without naming it: {e}"),
                (Ok(text), None) => assert!(text != reference, "{assignment}: the export does not carry it"),
                (Ok(text), Some(why)) => {
                    assert!(text == reference, "{assignment} is written after all ({why})")
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `k_s` faults reach the deck: each stiffness other than the scene's has a group of its rings
/// and a `fix spring/self` of its own, the other rings keep the scene's `k_s` (each atom one
/// tether); a healthy deck has the one fix on the membrane, and no group more. Too many
/// distinct stiffnesses for LAMMPS's groups are refused naming `faults`.
#[test]
fn stiff_rings_have_their_own_tethers_in_the_deck() {
    let dir = std::env::temp_dir().join(format!("plant-lammps-stiff-{}", std::process::id()));
    let deck = |faults: &str| {
        let scene = Scene::default().with_override(&format!("faults=[{faults}]")).unwrap();
        let text = exported(&scene, &dir).unwrap();
        text.lines()
            .filter(|l| l.contains("spring/self") || l.starts_with("group"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let healthy = deck("");
    assert!(healthy.contains("fix tether membrane spring/self 100.0 xyz"), "{healthy}");
    assert!(!healthy.contains("stiff") && !healthy.contains("tethered"), "{healthy}");
    let stiff = deck("{ ring = 12, k_s = 3.0 }, { ring = 2, k_s = 0.5 }, { ring = 14, k_s = 3.0 }, { ring = 5, k_s = 1.0 }");
    for line in [
        "group stiff1 id 49:72",
        "fix tether1 stiff1 spring/self 50.0 xyz",
        "group stiff2 id 289:312 337:360",
        "fix tether2 stiff2 spring/self 300.0 xyz",
        "group tethered subtract membrane stiff1 stiff2",
        "fix tether tethered spring/self 100.0 xyz",
    ] {
        assert!(stiff.lines().any(|l| l == line), "missing {line:?} in\n{stiff}");
    }
    assert!(!stiff.contains("fix tether membrane"), "{stiff}");
    // Every ring stiff: no healthy tether is left.
    let all: Vec<String> = (0..20).map(|k| format!("{{ ring = {k}, k_s = 2.0 }}")).collect();
    let every = deck(&all.join(", "));
    assert!(every.contains("group stiff1 id 1:24 25:48") && !every.contains("tethered"), "{every}");
    let many: Vec<String> =
        (0..14).map(|k| format!("{{ ring = {k}, k_s = {} }}", 1.0 + 0.1 * f64::from(k + 1))).collect();
    let scene = Scene::default().with_override(&format!("faults=[{}]", many.join(", "))).unwrap();
    let err = exported(&scene, &dir).unwrap_err();
    assert!(err.contains("faults") && err.contains("14 distinct tether stiffnesses"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
