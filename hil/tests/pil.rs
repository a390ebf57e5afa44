//! Processor-in-the-loop: the controller firmware in QEMU against SIL.
//!
//! Needs QEMU and the firmware (`bash scripts/firmware-setup.sh && bash scripts/firmware-build.sh`).
//! Without them a test says exactly what is missing and is skipped, unless
//! `PERISTALSIS_REQUIRE_TOOLS=1` (set by `.ci/run`), where it fails.

mod on_target;

use on_target::{firmware_or_skip, json, pil, root};
use serde_json::Value;

#[test]
fn greedy_episodes_on_target_equal_sil() {
    if !firmware_or_skip("fw-greedy") {
        return;
    }
    let r = json(&pil(&["--episodes", "2", "--json"]));
    assert_eq!(r["identical_to_sil"], true);
    let dz = r["final_dz"].as_array().unwrap();
    assert_eq!(dz.len(), 2);
    assert!(dz[0].as_f64().unwrap() > 1.0, "the reference table moves the bolus: {dz:?}");
    let cost = &r["cost"];
    let mean = cost["greedy_instructions_mean"].as_f64().unwrap();
    eprintln!(
        "greedy step on the M3: mean {mean} max {} instructions, flash {} RAM {} bytes, {} us/step",
        cost["greedy_instructions_max"], cost["flash_bytes"], cost["ram_bytes"], r["round_trip_us_per_step"]
    );
    assert!(mean <= 50.0, "greedy step {mean} instructions > 50");
    assert!(cost["flash_bytes"].as_u64().unwrap() > 1000 && cost["ram_bytes"].as_u64().unwrap() > 100);
}

#[test]
fn learning_on_target_equals_sil() {
    if !firmware_or_skip("fw-learn") {
        return;
    }
    let r = json(&pil(&["--mode", "learn", "--episodes", "3", "--seed", "7", "--json"]));
    assert_eq!(r["identical_to_sil"], true, "{}", r["first_difference"]);
    assert_eq!(r["final_dz"].as_array().unwrap().len(), 4, "3 learning episodes + 1 greedy");
    let explored: u64 =
        r["episodes"].as_array().unwrap().iter().map(|e| e["explored_steps"].as_u64().unwrap()).sum();
    assert!(explored > 100, "epsilon starts at 1: most early steps explore");
    let mean = r["cost"]["learn_instructions_mean"].as_f64().unwrap();
    eprintln!(
        "learning step on the M3: mean {mean} max {} instructions",
        r["cost"]["learn_instructions_max"]
    );
    assert!(mean <= 300.0, "learning step {mean} instructions > 300 on average");
}

#[test]
fn self_scheduled_learning_on_target_equals_sil() {
    if !firmware_or_skip("fw-learn") {
        return;
    }
    // One Schedule frame, then only Begin { episode }: the M3 computes epsilon (exp with micromath,
    // soft float) and alpha (0.1 -> 0.001) itself, bit for bit as the host's SIL twin does.
    for (schedule, tau) in [("on_target_exp", "1.5"), ("on_target", "1")] {
        let args = ["--mode", "learn", "--config", "segment-sarsa", "--episodes", "3", "--seed", "7"];
        let r = json(&pil(&[&args[..], &["--schedule", schedule, "--tau", tau, "--json"]].concat()));
        assert_eq!(r["identical_to_sil"], true, "{schedule}: {}", r["first_difference"]);
        assert_eq!(r["schedule"], schedule);
        let explored: Vec<u64> =
            r["episodes"].as_array().unwrap().iter().map(|e| e["explored_steps"].as_u64().unwrap()).collect();
        assert_eq!(explored.len(), 4, "3 learning episodes + 1 greedy");
        assert!(
            explored[0] > 300 && explored[3] == 0,
            "{schedule}: epsilon 1 first, greedy last: {explored:?}"
        );
        assert!(explored[2] < explored[0], "{schedule}: epsilon decays: {explored:?}");
    }
}

/// A warm start on target (issue 23's adaptation): `--init-table` and `--init-visits` reach
/// fw-learn entry by entry (`Load` frames) and the run on a faulty tube stays bit-identical to its
/// SIL twin started the same way; the table and the counts each change what it learns.
#[test]
fn a_warm_start_on_target_equals_sil() {
    if !firmware_or_skip("fw-learn") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let warm = tmp.path().join("warm");
    let reference = root().join("hil/firmware/table/q_table.json");
    let state = ["--state", "shared:2,8"];
    let train = assert_cmd::Command::cargo_bin("peristalsis")
        .unwrap()
        .args([
            "train",
            "--init-table",
            reference.to_str().unwrap(),
            "--write-visits",
            "--episodes",
            "6",
            "--rollouts",
            "0",
        ])
        .args(["--test-episodes", "4", "--validation-episodes", "4", "--out", warm.to_str().unwrap()])
        .args(state)
        .output()
        .unwrap();
    assert!(train.status.success(), "{}", String::from_utf8_lossy(&train.stderr));
    // The same rows with every entry counted 60000 times: the visits rate at its floor.
    let mut visits: Value =
        serde_json::from_slice(&std::fs::read(warm.join("visits.json")).unwrap()).unwrap();
    for row in visits["visits"].as_array_mut().unwrap() {
        row.as_array_mut().unwrap().iter_mut().for_each(|n| *n = Value::from(60000));
    }
    let many = tmp.path().join("many.json");
    std::fs::write(&many, visits.to_string()).unwrap();

    let table = warm.join("q_table.json");
    let (table, many) = (table.to_str().unwrap(), many.to_str().unwrap());
    let faults = r#"faults=[{ ring = 11, neuron = "silent" }, { ring = 9, muscle = 0.5 }]"#;
    let learn = ["--mode", "learn", "--episodes", "2", "--seed", "5", "--set", faults, "--json", "--no-cost"];
    let run = |more: &[&str]| {
        let r = json(&pil(&[&learn[..], &state[..], more].concat()));
        assert_eq!(r["identical_to_sil"], true, "{more:?}: {}", r["first_difference"]);
        r["final_dz"].clone()
    };
    let zero = run(&[]);
    let from_table = run(&["--init-table", table]);
    let with_counts = run(&["--init-table", table, "--init-visits", many]);
    assert_ne!(zero, from_table, "the table reached the target");
    assert_ne!(from_table, with_counts, "the counts reached the target");
    // A greedy run has no warm start.
    let out = pil(&["--init-table", table]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--mode learn"), "{out:?}");
}

#[test]
fn stdio_controller_equals_sil() {
    let exe = assert_cmd::cargo::cargo_bin("peristalsis");
    let table = root().join("hil/firmware/table/q_table.json");
    let process = format!("{} controller --stdio --table {}", exe.display(), table.display());
    let r = json(&pil(&["--process", &process, "--episodes", "1", "--json"]));
    assert_eq!(r["identical_to_sil"], true);
    let process = format!("{} controller --stdio", exe.display());
    let r = json(&pil(&["--process", &process, "--mode", "learn", "--episodes", "2", "--json"]));
    assert_eq!(r["identical_to_sil"], true);
    // Self-scheduled: Schedule once, then Begin per episode.
    let learn = ["--process", &process, "--mode", "learn", "--episodes", "2", "--json"];
    let r = json(&pil(&[&learn[..], &["--schedule", "on_target_exp", "--tau", "0.7"]].concat()));
    assert_eq!((&r["identical_to_sil"], &r["schedule"]), (&Value::Bool(true), &Value::from("on_target_exp")));
}

#[test]
fn frame_errors_are_reported_not_applied() {
    if !firmware_or_skip("fw-greedy") {
        return;
    }
    // repeat@0: the first step with Start's seq. (A repeat of identical bytes, e.g. two steps on the
    // same ring, is a resend: answered with the cached reply, not applied again.)
    for (fault, what) in [("corrupt@3", "checksum"), ("repeat@0", "repeated"), ("skip@3", "lost")] {
        let out = pil(&["--fault", fault, "--episodes", "1"]);
        assert!(!out.status.success(), "{fault}: must fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("frame error") && err.contains(what) && err.contains("not applied"),
            "{fault}: {err}"
        );
    }
}

#[test]
fn bad_input_is_a_clear_error() {
    let missing = pil(&["--firmware", "/nonexistent/fw-greedy"]);
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("not found: build it with"));
    let no_qemu = pil(&["--qemu", "/nonexistent/qemu-system-arm"]);
    assert!(!no_qemu.status.success());
    assert!(String::from_utf8_lossy(&no_qemu.stderr).contains("QEMU"));
    // The reference table is for 20 rings.
    let wrong_scene = pil(&["--set", "rings=16", "--no-cost"]);
    assert!(!wrong_scene.status.success());
    assert!(String::from_utf8_lossy(&wrong_scene.stderr).contains("does not fit the scene"));
    let zero_timeout = pil(&["--fault-sweep", "--timeout", "0"]);
    assert!(!zero_timeout.status.success());
    assert!(String::from_utf8_lossy(&zero_timeout.stderr)
        .contains("--timeout must be a number of seconds in (0, 3600]"));
    let one_step = pil(&["--fault-sweep", "--sweep-steps", "1"]);
    assert!(!one_step.status.success());
    assert!(String::from_utf8_lossy(&one_step.stderr).contains("--sweep-steps"));
}

/// The byte-fault sweep on fw-greedy, damaging the frames that go `way`: each half runs in its own
/// test, side by side (the sweep mostly waits on reply timeouts).
fn sweep_on_the_firmware(way: &str, direction: &str) {
    if !firmware_or_skip("fw-greedy") {
        return;
    }
    let t = std::time::Instant::now();
    let r = json(&pil(&["--fault-sweep", "--sweep-only", way, "--json"]));
    eprintln!(
        "fault sweep ({way}) on fw-greedy: {} cases in {:.1} s, negative control {}",
        r["cases"],
        t.elapsed().as_secs_f64(),
        r["negative_control"]
    );
    assert_eq!(r["violation_count"], 0, "{}", r["violations"]);
    let rows = r["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4, "4 kinds of damage, one direction");
    let mut cases = 0;
    for row in rows {
        let n = row["cases"].as_u64().unwrap();
        cases += n;
        assert_eq!(row["direction"], direction, "{row}");
        assert!(n > 100, "every byte of every frame: {row}");
        assert_eq!(row["mismatches"], 0, "{row}");
        assert_eq!(row["over_one_resend"], 0, "{row}");
        assert_eq!(row["lock_step_lost"], 0, "{row}");
        // A flipped byte always fails the CRC: every one of them costs its one resend.
        if row["fault"] == "flip" {
            assert_eq!(row["resends"], row["cases"], "{row}");
        }
    }
    assert_eq!(r["cases"].as_u64().unwrap(), cases);
    let control = &r["negative_control"];
    assert!(
        control["doubled_detected"].as_u64().unwrap() >= 1
            && control["skipped_detected"].as_u64().unwrap() >= 1
    );
}

#[test]
fn every_single_byte_fault_of_a_request_on_the_firmware_is_applied_once() {
    sweep_on_the_firmware("requests", "host->controller");
}

#[test]
fn every_single_byte_fault_of_a_reply_from_the_firmware_is_applied_once() {
    sweep_on_the_firmware("replies", "controller->host");
}
