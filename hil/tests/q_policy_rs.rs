//! The dependency-free `q_policy.rs` compiles on its own (plain `rustc`, no
//! crates, warnings denied) and its `window`/`actuator` lookup gives, for
//! every ring and dwell time, the window and actuator word of the controller
//! on the same table: for the reference table and for each kind of state
//! space, on several tube lengths. Its `actuator` (a restatement of
//! `Window::actuate`) is also held to `Window::actuate` for every window and
//! every ring, one past the tube included.

use controller::{Controller, SensorWord, Side, Window};
use hil::table::{state_labels, TableFile, FRAC_BITS};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Dwell times tried per ring: past the largest edge used below (32).
const MAX_DWELL: u16 = 40;

fn reference() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("firmware/table/q_table.json")
}

/// The reference table's file with another state encoding on a tube of
/// `rings` rings and made-up bits (a fixed LCG, so rows differ and some windows tie).
fn with_state(state: Value, rings: u32) -> TableFile {
    let mut file: Value = serde_json::from_str(&std::fs::read_to_string(reference()).unwrap()).unwrap();
    let kind: hil::learn::StateKind = serde_json::from_value(state.clone()).unwrap();
    let rows = kind.space(rings).unwrap().count();
    let mut x: u32 = 12345;
    let bits: Vec<Vec<i32>> = (0..rows)
        .map(|_| {
            (0..32)
                .map(|_| {
                    x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                    ((x >> 16) % 64) as i32 * (1 << 18) - (1 << 22)
                })
                .collect()
        })
        .collect();
    let values: Vec<Vec<f64>> = bits
        .iter()
        .map(|r| r.iter().map(|&b| f64::from(b) / f64::from(1u32 << FRAC_BITS)).collect())
        .collect();
    file["state"] = state;
    file["rings"] = json!(rings);
    file["bits"] = json!(bits);
    file["values"] = json!(values);
    file["float_values"] = json!(values);
    let mut table: TableFile = serde_json::from_value(file).unwrap();
    let space = table.state.space(table.rings).unwrap();
    table.states = hil::table::state_names(space);
    table.state_labels = state_labels(space);
    table
}

/// Whether the bolus is ahead of the firing ring's centre at this dwell, in
/// the streams of a side state space (both sides in every dwell bucket).
fn ahead(ring: u32, dwell: u16) -> bool {
    (ring + u32::from(dwell)).is_multiple_of(3)
}

/// Compiles `source` with a `main` that prints `ring dwell window actuator`
/// per ring and dwell, then `none window`; returns its output lines. A side
/// space's `window` also takes whether the bolus is ahead ([`ahead`]).
fn run_standalone(source: &str, dir: &Path, side: bool) -> Vec<String> {
    std::fs::write(dir.join("q_policy.rs"), source).unwrap();
    let (ahead, none) = if side { (", (ring + u32::from(dwell)) % 3 == 0", ", false") } else { ("", "") };
    std::fs::write(
        dir.join("main.rs"),
        format!(
            "include!(\"q_policy.rs\");\nfn main() {{\n    for ring in 0..RINGS {{\n        for dwell in 1..={MAX_DWELL}u16 {{\n            \
             let w = window(Some(ring), dwell{ahead});\n            println!(\"{{ring}} {{dwell}} {{w}} {{}}\", actuator(ring, w));\n        \
             }}\n    }}\n    println!(\"none {{}}\", window(None, 1{none}));\n    \
             for w in 0..32u8 {{\n        for ring in 0..=RINGS {{\n            \
             println!(\"act {{ring}} {{w}} {{}}\", actuator(ring, w));\n        }}\n    }}\n}}\n"
        ),
    )
    .unwrap();
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let bin = dir.join("policy");
    let out = Command::new(&rustc)
        .args(["--edition", "2021", "-D", "warnings", "-o"])
        .arg(&bin)
        .arg(dir.join("main.rs"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "q_policy.rs does not compile alone:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let run = Command::new(&bin).output().unwrap();
    assert!(run.status.success());
    String::from_utf8(run.stdout).unwrap().lines().map(str::to_string).collect()
}

/// The same lines from the controller: ring r fires `MAX_DWELL` steps in a
/// row (dwell 1, 2, ..), every ring in turn, then nothing fires. Also checks
/// that every row of the space was reached.
fn controller_lines(table: &TableFile) -> Vec<String> {
    let (space, fixed, _) = table.load(table.rings).unwrap();
    let mut ctl = Controller::new(space, *fixed).unwrap();
    let mut lines = Vec::new();
    let mut seen = vec![false; space.count()];
    for ring in 0..table.rings {
        ctl.reset();
        for dwell in 1..=MAX_DWELL {
            let side = if space.has_side() && ahead(ring, dwell) { Side::Ahead } else { Side::Behind };
            let sensor = SensorWord::firing_side(ring, side, table.rings).unwrap();
            let step = ctl.greedy_step(sensor);
            seen[step.state] = true;
            lines.push(format!("{ring} {dwell} {} {}", step.window.index(), step.actuator.low_bits()));
        }
    }
    let step = ctl.greedy_step(SensorWord::NONE);
    seen[step.state] = true;
    lines.push(format!("none {}", step.window.index()));
    assert!(seen.iter().all(|&s| s), "the stream reaches every row");
    for w in (0..Window::COUNT).filter_map(Window::from_index) {
        for ring in 0..=table.rings {
            let sensor = SensorWord::firing(ring).unwrap_or(SensorWord::NONE);
            lines.push(format!("act {ring} {} {}", w.index(), w.actuate(sensor, table.rings).low_bits()));
        }
    }
    lines
}

fn check(table: &TableFile) {
    let dir = tempfile::tempdir().unwrap();
    let source = table.policy_source().unwrap();
    assert!(!source.contains("controller"), "q_policy.rs names no crate");
    let side = table.state.space(table.rings).unwrap().has_side();
    let ours = run_standalone(&source, dir.path(), side);
    let theirs = controller_lines(table);
    assert_eq!(ours.len(), theirs.len());
    for (a, b) in ours.iter().zip(&theirs) {
        assert_eq!(a, b, "q_policy.rs (left) against the controller (right), state {}", table.state);
    }
}

#[test]
fn reference_table_lookup_equals_controller() {
    let table = TableFile::read(&reference()).unwrap();
    check(&table);
    let source = table.policy_source().unwrap();
    for label in ["// dwell 1: ", "// dwell 2-7: ", "// dwell 8+: ", "// none: "] {
        assert!(source.contains(label), "q_policy.rs labels its rows: {label}");
    }
}

#[test]
fn every_kind_of_state_space_lookup_equals_controller() {
    check(&with_state(json!({"kind": "shared", "edges": [2, 8, 32]}), 20));
    check(&with_state(json!({"kind": "shared", "edges": []}), 20));
    check(&with_state(json!({"kind": "dwell", "edges": [2, 8]}), 20));
    check(&with_state(json!({"kind": "paper"}), 20));
    check(&with_state(json!({"kind": "shared_side", "edges": [2, 8, 32]}), 20));
    check(&with_state(json!({"kind": "shared_side", "edges": []}), 20));
    // Tubes shorter than a window (it wraps onto itself), just as long, and the longest.
    check(&with_state(json!({"kind": "shared_side", "edges": [2]}), 3));
    check(&with_state(json!({"kind": "dwell", "edges": [4]}), 4));
    check(&with_state(json!({"kind": "paper"}), 5));
    check(&with_state(json!({"kind": "shared", "edges": [2, 8]}), 32));
    check(&with_state(json!({"kind": "paper"}), 32));
}

#[test]
fn state_labels_say_the_dwell_ranges() {
    let table = with_state(json!({"kind": "shared", "edges": [2, 8, 32]}), 20);
    assert_eq!(table.state_labels, ["dwell 1", "dwell 2-7", "dwell 8-31", "dwell 32+", "none"]);
    let rs = table.rust_source();
    assert!(rs.contains("pub const STATE_LABELS: [&str; STATES] = [\n    \"dwell 1\",\n    \"dwell 2-7\","));
    assert!(rs.contains("], // dwell 32+\n"), "Q_BITS rows carry the labels");
    let space = with_state(json!({"kind": "dwell", "edges": [3]}), 20).state.space(20).unwrap();
    let labels = state_labels(space);
    assert_eq!(labels[..3], ["ring 0 dwell 1-2", "ring 0 dwell 3+", "ring 1 dwell 1-2"]);
    assert_eq!(labels.last().unwrap(), "none");
}
