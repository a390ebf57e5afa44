//! Processor-in-the-loop with the local controller (a node in every ring): `fw-greedy-local`
//! and `fw-learn-local` in QEMU, and `controller --stdio`, each bit for bit against SIL, on the
//! paper's tube and on the 100-ring, three-bolus long tube.
//!
//! Needs QEMU and the firmware, as `pil.rs` says (skipped without them, unless
//! `PERISTALSIS_REQUIRE_TOOLS=1`).

mod on_target;

use on_target::{firmware_or_skip, json, pil, root};

/// The project's reference node table (`train --config local`, seed 1, on the paper's tube).
fn local_table() -> String {
    root().join("hil/firmware/table/local/q_table.json").display().to_string()
}

fn long_tube() -> String {
    root().join("plant/scenes/long-tube.toml").display().to_string()
}

#[test]
fn local_greedy_on_target_equals_sil_on_any_tube() {
    if !firmware_or_skip("fw-greedy-local") {
        return;
    }
    let table = local_table();
    let r = json(&pil(&["--table", &table, "--episodes", "1", "--json"]));
    assert_eq!(r["identical_to_sil"], true, "{}", r["first_difference"]);
    assert!(
        r["final_dz"][0].as_f64().unwrap() > 4.7,
        "the node table propels the paper's bolus: {}",
        r["final_dz"]
    );
    assert!(r["controller"].as_str().unwrap().ends_with("fw-greedy-local"), "{}", r["controller"]);
    // The table trained on 20 rings, on 100 rings with three boluses and several neurons firing.
    let r = json(&pil(&["--table", &table, "--scene", &long_tube(), "--episodes", "1", "--json"]));
    assert_eq!(r["identical_to_sil"], true, "{}", r["first_difference"]);
    let mean = r["cost"]["greedy_instructions_mean"].as_f64().unwrap();
    eprintln!(
        "local greedy step on the M3, 100 rings: mean {mean} max {}",
        r["cost"]["greedy_instructions_max"]
    );
    assert!(mean > 0.0);
}

#[test]
fn local_learning_on_target_equals_sil() {
    if !firmware_or_skip("fw-learn-local") {
        return;
    }
    let r = json(&pil(&["--mode", "learn", "--config", "local", "--episodes", "2", "--seed", "5", "--json"]));
    assert_eq!(r["identical_to_sil"], true, "{}", r["first_difference"]);
    assert!(r["controller"].as_str().unwrap().ends_with("fw-learn-local"), "{}", r["controller"]);
    let explored: Vec<u64> =
        r["episodes"].as_array().unwrap().iter().map(|e| e["explored_steps"].as_u64().unwrap()).collect();
    assert_eq!(explored.len(), 3, "2 learning episodes + 1 greedy");
    assert!(explored[0] > 0 && explored[2] == 0, "epsilon > 0 while learning, greedy last: {explored:?}");
    // Self-scheduled: the M3 computes epsilon and alpha itself.
    let args =
        ["--mode", "learn", "--config", "local", "--episodes", "2", "--schedule", "on_target", "--json"];
    let r = json(&pil(&args));
    assert_eq!(r["identical_to_sil"], true, "{}", r["first_difference"]);
}

#[test]
fn local_stdio_controller_equals_sil() {
    let exe = assert_cmd::cargo::cargo_bin("peristalsis");
    let table = local_table();
    let process = format!("{} controller --stdio --table {table}", exe.display());
    let r = json(&pil(&[
        "--process",
        &process,
        "--table",
        &table,
        "--scene",
        &long_tube(),
        "--episodes",
        "1",
        "--json",
    ]));
    assert_eq!(r["identical_to_sil"], true, "{}", r["first_difference"]);
    // Started with a central table, the process refuses a local Setup (no silent zero table).
    let central = root().join("hil/firmware/table/q_table.json");
    let process = format!("{} controller --stdio --table {}", exe.display(), central.display());
    let out = pil(&["--process", &process, "--table", &table, "--episodes", "1"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("does not fit"));
    let process = format!("{} controller --stdio", exe.display());
    let r = json(&pil(&[
        "--process",
        &process,
        "--mode",
        "learn",
        "--config",
        "local",
        "--episodes",
        "2",
        "--json",
    ]));
    assert_eq!(r["identical_to_sil"], true, "{}", r["first_difference"]);
}

#[test]
fn a_table_of_the_other_topology_is_refused_by_the_firmware() {
    if !firmware_or_skip("fw-greedy-local") || !firmware_or_skip("fw-greedy") {
        return;
    }
    let elf = |name: &str| {
        root().join("target/embedded/thumbv7m-none-eabi/release").join(name).display().to_string()
    };
    // The central reference table asked of the local build, and the local table of the central one.
    let central = root().join("hil/firmware/table/q_table.json").display().to_string();
    for (table, firmware) in [(central, elf("fw-greedy-local")), (local_table(), elf("fw-greedy"))] {
        let out = pil(&["--table", &table, "--firmware", &firmware, "--episodes", "1", "--no-cost"]);
        assert!(!out.status.success(), "{table} on {firmware} must be refused");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("does not fit"), "{table} on {firmware}: {err}");
    }
}

/// A tube past the build's capacity (128 rings by default: its nodes, and since issue 22 every
/// build's bus words, `PERISTALSIS_BUS_RINGS`) is refused at `Setup` as not fitting, by the local
/// builds and by a central one, although the host's words are 1024 rings wide.
#[test]
fn a_tube_longer_than_the_build_holds_is_refused() {
    if !firmware_or_skip("fw-greedy-local")
        || !firmware_or_skip("fw-learn-local")
        || !firmware_or_skip("fw-learn")
    {
        return;
    }
    let table = local_table();
    let long = ["--set", "rings=200", "--set", "length=80", "--episodes", "1", "--no-cost"];
    let runs: [&[&str]; 3] =
        [&["--table", &table], &["--mode", "learn", "--config", "local"], &["--mode", "learn"]];
    for run in runs {
        let out = pil(&[run, &long[..]].concat());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{run:?} on 200 rings must be refused");
        assert!(err.contains("does not fit") && err.contains("tube length"), "{run:?}: {err}");
    }
}

/// The byte-fault sweep on fw-learn-local, damaging the frames that go `way` (each half its own
/// test, side by side).
fn sweep_on_the_local_learner(way: &str) {
    if !firmware_or_skip("fw-learn-local") {
        return;
    }
    // Dwell edges 2 and 8 (shared:2,8, 94 node rows): a step applied twice or left out moves a later
    // decision, so the negative controls can see it (the `local` configuration's edge 32 is beyond
    // a short conversation). The full 8-step sweeps are in docs/firmware.md.
    let args = ["--fault-sweep", "--mode", "learn", "--config", "local", "--state", "shared:2,8"];
    let r = json(&pil(&[&args[..], &["--sweep-steps", "4", "--sweep-only", way, "--json"]].concat()));
    assert_eq!(r["violation_count"], 0, "{}", r["violations"]);
    assert!(r["cases"].as_u64().unwrap() > 250, "{}", r["cases"]);
    let control = &r["negative_control"];
    assert!(
        control["doubled_detected"].as_u64().unwrap() >= 1
            && control["skipped_detected"].as_u64().unwrap() >= 1
    );
}

#[test]
fn every_single_byte_fault_of_a_request_on_the_local_learner_is_applied_once() {
    sweep_on_the_local_learner("requests");
}

#[test]
fn every_single_byte_fault_of_a_reply_from_the_local_learner_is_applied_once() {
    sweep_on_the_local_learner("replies");
}

/// The local controller distributed over a chain of targets (`--chain N`): each QEMU instance owns
/// a segment of rings and gets only its neighbours' boundary neurons (a node's reach, 2 a side);
/// together they act as one controller on the whole tube, bit for bit. With fewer boundary
/// neurons (the negative control) the nodes at the segments' ends see a wrong neighbourhood, and
/// the command says so and fails.
#[test]
fn a_chain_of_targets_equals_one_controller() {
    if !firmware_or_skip("fw-greedy-local") {
        return;
    }
    let table = local_table();
    let r = json(&pil(&["--table", &table, "--episodes", "1", "--chain", "3", "--json"]));
    assert_eq!(r["identical_to_sil"], true, "{}", r["first_difference"]);
    let segments = r["segments"].as_array().unwrap();
    let owned: Vec<(u64, u64, u64)> = segments
        .iter()
        .map(|s| {
            (
                s["first_ring"].as_u64().unwrap(),
                s["rings"].as_u64().unwrap(),
                s["tube_rings"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        owned,
        [(0, 6, 10), (6, 7, 11), (13, 7, 11)],
        "3 targets on 20 rings, 2 boundary rings a side"
    );
    assert!(r["final_dz"][0].as_f64().unwrap() > 4.7, "{}", r["final_dz"]);
    // The 100-ring tube with three boluses, on four targets.
    let r = json(&pil(&[
        "--table",
        &table,
        "--scene",
        &long_tube(),
        "--episodes",
        "1",
        "--chain",
        "4",
        "--json",
    ]));
    assert_eq!(r["identical_to_sil"], true, "{}", r["first_difference"]);
    assert_eq!(r["segments"].as_array().unwrap().len(), 4);
    // One boundary neuron a side instead of two: the chain is not the controller.
    for boundary in ["1", "0"] {
        let out = pil(&["--table", &table, "--episodes", "1", "--chain", "3", "--chain-boundary", boundary]);
        assert!(!out.status.success(), "boundary {boundary}: must differ from SIL");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("identical_to_sil false"), "boundary {boundary}: {text}");
    }
    // Bad input names the flag and its range.
    let out = pil(&["--table", &table, "--episodes", "1", "--chain", "21"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--chain 21: must be 1 to 20"));
    let out = pil(&["--episodes", "1", "--chain", "2"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("needs a local table in greedy mode"));
}
