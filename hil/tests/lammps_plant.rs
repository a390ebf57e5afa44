//! `peristalsis simulate|train --plant lammps`: the in-process LAMMPS plant in the closed loop,
//! on one rank and under `mpirun -np 2`, against the native plant.

use assert_cmd::Command;
use serde_json::Value;
use std::path::Path;

const REQUIRE_TOOLS: &str = "PERISTALSIS_REQUIRE_TOOLS";

/// Whether LAMMPS's library loads and `mpirun` runs; without them the test says what is missing
/// and is skipped, unless `PERISTALSIS_REQUIRE_TOOLS=1` (CI), where it fails.
fn lammps_and_mpi_or_skip() -> bool {
    let library = plant::lammps::library_available();
    let mpirun =
        std::process::Command::new("mpirun").arg("--version").output().is_ok_and(|o| o.status.success());
    if library && mpirun {
        return true;
    }
    let what = if library { "`mpirun` not found" } else { "liblammps cannot be loaded" };
    let required = std::env::var(REQUIRE_TOOLS).is_ok_and(|v| v == "1");
    assert!(!required, "{what} ({REQUIRE_TOOLS}=1). {}", plant::lammps::INSTALL_HINT);
    eprintln!("SKIPPED: {what}. {}", plant::lammps::INSTALL_HINT);
    false
}

fn json(out: &[u8]) -> Value {
    serde_json::from_slice(out).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(out)))
}

fn binary() -> &'static str {
    env!("CARGO_BIN_EXE_peristalsis")
}

/// `peristalsis ARGS` on `ranks` MPI ranks (0: without mpirun); its stdout as JSON.
fn run(ranks: u32, args: &[&str]) -> Value {
    let mut command = if ranks == 0 {
        Command::new(binary())
    } else {
        let mut c = Command::new("mpirun");
        c.args(["--allow-run-as-root", "--oversubscribe", "-np", &ranks.to_string(), binary()]);
        c
    };
    let out = command.args(args).output().unwrap();
    assert!(out.status.success(), "{args:?} on {ranks} ranks: {}", String::from_utf8_lossy(&out.stderr));
    json(&out.stdout)
}

fn final_dz(v: &Value) -> f64 {
    v["final_dz"].as_f64().unwrap_or(f64::NAN)
}

#[test]
fn simulate_on_lammps_at_one_and_two_ranks_matches_the_native_plant() {
    if !lammps_and_mpi_or_skip() {
        return;
    }
    // Two fixed windows and a trained table (the firmware's reference table).
    let table = format!("table:{}/firmware/table/q_table.json", env!("CARGO_MANIFEST_DIR"));
    for policy in ["human", "window:11100", table.as_str()] {
        let args = ["simulate", "--policy", policy, "--json"];
        let native = final_dz(&run(0, &args));
        let lammps_args = [&args[..], &["--plant", "lammps"]].concat();
        let one = run(0, &lammps_args);
        let two = run(2, &lammps_args);
        assert_eq!(one["ranks"], 1);
        assert_eq!(two["ranks"], 2, "mpirun -np 2: LAMMPS should run on two ranks");
        let (one, two) = (final_dz(&one), final_dz(&two));
        println!("{policy}: final_dz native {native:.15} lammps 1 rank {one:.15} 2 ranks {two:.15}");
        assert!((one - native).abs() <= 1e-9 * native.abs(), "{policy}: 1 rank {one} vs native {native}");
        assert!((two - one).abs() <= 1e-9 * one.abs(), "{policy}: 2 ranks {two} vs 1 rank {one}");
    }
}

fn bolus_dz(v: &Value) -> Vec<f64> {
    v["bolus_dz"].as_array().map_or_else(Vec::new, |a| a.iter().filter_map(Value::as_f64).collect())
}

/// Three rigid boluses, a bolus of three bonded beads (20 rings) and a faulty tube, on 1 and 2 ranks.
#[test]
fn several_boluses_and_bonded_beads_on_one_and_two_ranks_match_the_native_plant() {
    if !lammps_and_mpi_or_skip() {
        return;
    }
    let three = "steps = 150\n\
                 [[bolus]]\ndiameter = 2.0\nmass = 8.0\nz0 = 1.4\n\
                 [[bolus]]\ndiameter = 2.5\nmass = 12.0\nz0 = 4.2\n\
                 [[bolus]]\ndiameter = 2.0\nmass = 8.0\nz0 = 6.8\n";
    let soft = "steps = 150\nunsafe_step = \"substep\"\n\
                [[bolus]]\ndiameter = 2.0\nmass = 9.0\nz0 = 4.2\nbeads = 3\nbond_k = 100.0\n";
    let tmp = tempfile::tempdir().unwrap();
    // A sick tube: the coupling's silent neuron, the deck's weak and paralysed muscles.
    let faulty = "steps = 150\nfaults = [{ ring = 11, neuron = \"silent\" }, { ring = 9, muscle = 0.5 }, \
                  { ring = 12, muscle = 0.0 }]\n";
    for (name, text, boluses) in [("three-boluses", three, 3), ("soft-bolus", soft, 1), ("faulty", faulty, 1)]
    {
        let path = tmp.path().join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        let path = path.display().to_string();
        let args = ["simulate", "--scene", &path, "--policy", "human", "--json"];
        let native = bolus_dz(&run(0, &args));
        let lammps_args = [&args[..], &["--plant", "lammps"]].concat();
        let (one, two) = (run(0, &lammps_args), run(2, &lammps_args));
        assert_eq!(two["ranks"], 2, "mpirun -np 2: LAMMPS should run on two ranks");
        let (one, two) = (bolus_dz(&one), bolus_dz(&two));
        println!("{name}: bolus_dz native {native:?}\n  lammps 1 rank {one:?}\n  2 ranks {two:?}");
        assert_eq!(native.len(), boluses, "{name}: a distance per bolus");
        for (ranks, lammps) in [(1, &one), (2, &two)] {
            assert_eq!(lammps.len(), boluses, "{name}, {ranks} rank(s)");
            for (i, (n, l)) in native.iter().zip(lammps).enumerate() {
                assert!(
                    (n - l).abs() <= 1e-9 * n.abs(),
                    "{name}, {ranks} rank(s), bolus {i}: {l} vs native {n}"
                );
            }
        }
    }
}

/// A tube with stiff and soft segments (`k_s` faults: a stiffness group and `fix spring/self`
/// each in the deck): the in-process LAMMPS plant on 1 and 2 ranks, and the exported deck run
/// by `peristalsis lammps --run` (the window driver), agree with the native plant within the
/// same tolerance as the healthy tube's.
#[test]
fn stiff_rings_on_lammps_match_the_native_plant() {
    if !lammps_and_mpi_or_skip() {
        return;
    }
    let faults = "faults=[{ ring = 12, k_s = 3.0 }, { ring = 9, k_s = 0.5 }, { ring = 11, muscle = 0.5 }]";
    let args = ["simulate", "--set", faults, "--set", "steps=150", "--policy", "human", "--json"];
    let native = final_dz(&run(0, &args));
    let healthy = final_dz(&run(0, &["simulate", "--set", "steps=150", "--policy", "human", "--json"]));
    assert!((native - healthy).abs() > 1e-6, "the stiff rings change the episode: {native} vs {healthy}");
    let lammps_args = [&args[..], &["--plant", "lammps"]].concat();
    let (one, two) = (final_dz(&run(0, &lammps_args)), final_dz(&run(2, &lammps_args)));
    println!("stiff rings: final_dz native {native:.15} lammps 1 rank {one:.15} 2 ranks {two:.15}");
    assert!((one - native).abs() <= 1e-9 * native.abs(), "1 rank {one} vs native {native}");
    assert!((two - native).abs() <= 1e-9 * native.abs(), "2 ranks {two} vs native {native}");
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("deck");
    let checked = run(
        0,
        &["lammps", "--run", "--json", "--set", faults, "--set", "steps=150", "--out", out.to_str().unwrap()],
    );
    assert_eq!(checked["agrees"], true, "{checked}");
    let deck = std::fs::read_to_string(out.join("in.lammps")).unwrap();
    assert!(deck.contains("fix tether2 stiff2 spring/self 300.0 xyz"), "{deck}");
    let plant_dz = checked["crosscheck"]["agreement"]["final_dz_plant"].as_f64().unwrap_or(f64::NAN);
    assert!((plant_dz - native).abs() <= 1e-12 * native.abs(), "{plant_dz} vs simulate's {native}");
}

/// The Q table's bits, row after row.
fn bits(dir: &Path) -> (Vec<i64>, Value) {
    let table: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("q_table.json")).unwrap()).unwrap();
    let rows = table["bits"].as_array().unwrap();
    let flat = rows.iter().flat_map(|r| r.as_array().unwrap().iter().map(|b| b.as_i64().unwrap())).collect();
    (flat, table["policy"].clone())
}

#[test]
fn training_on_lammps_learns_the_native_table() {
    if !lammps_and_mpi_or_skip() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let args = |out: &Path| -> Vec<String> {
        [
            "train",
            "--rollouts",
            "0",
            "--episodes",
            "100",
            "--test-episodes",
            "4",
            "--validation-episodes",
            "2",
            "--json",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.display().to_string()])
        .collect()
    };
    let (native_dir, lammps_dir) = (tmp.path().join("native"), tmp.path().join("lammps"));
    let native_args = args(&native_dir);
    run(0, &native_args.iter().map(String::as_str).collect::<Vec<_>>());
    let lammps_args: Vec<String> =
        args(&lammps_dir).into_iter().chain(["--plant".into(), "lammps".into()]).collect();
    run(0, &lammps_args.iter().map(String::as_str).collect::<Vec<_>>());
    // Under mpirun every rank trains the same controller; only rank 0 prints (one JSON document
    // on stdout, or `run` fails to parse it) and writes.
    let mpi_dir = tmp.path().join("lammps-2-ranks");
    let mpi_args: Vec<String> =
        args(&mpi_dir).into_iter().chain(["--plant".into(), "lammps".into()]).collect();
    run(2, &mpi_args.iter().map(String::as_str).collect::<Vec<_>>());
    let (native, native_policy) = bits(&native_dir);
    for (ranks, dir) in [(1, &lammps_dir), (2, &mpi_dir)] {
        let (lammps, lammps_policy) = bits(dir);
        assert_eq!(native.len(), lammps.len());
        let lsb = native.iter().zip(&lammps).map(|(a, b)| (a - b).abs()).max().unwrap_or(0);
        println!(
            "100 episodes, seed 1, {ranks} rank(s): largest |Q difference| {lsb} LSB of I8F24; policy \
             {lammps_policy}"
        );
        assert_eq!(native_policy, lammps_policy, "{ranks} rank(s): the greedy policies differ");
        assert!(lsb <= 16, "{ranks} rank(s): Q tables differ by {lsb} LSB");
    }
}

/// `peristalsis lammps --run` is a check: it agrees with LAMMPS within the default tolerance,
/// and a tolerance below the round-off it finds fails the command (exit 2) with the verdict in
/// the JSON and the reason on stderr.
#[test]
fn the_lammps_command_fails_on_a_disagreement() {
    if !plant::lammps::lmp_available() {
        let required = std::env::var(REQUIRE_TOOLS).is_ok_and(|v| v == "1");
        assert!(!required, "`lmp` not found ({REQUIRE_TOOLS}=1). {}", plant::lammps::INSTALL_HINT);
        eprintln!("SKIPPED: `lmp` not found. {}", plant::lammps::INSTALL_HINT);
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("deck");
    let args = ["lammps", "--run", "--json", "--set", "steps=60", "--policy", "window:11000", "--out"];
    let agreed = run(0, &[&args[..], &[out.to_str().unwrap()]].concat());
    assert_eq!(agreed["agrees"], true, "{agreed}");
    let found = agreed["crosscheck"]["agreement"]["max_step_abs"].as_f64().unwrap();
    assert!(found > 0.0 && found < 1e-12, "{agreed}");
    assert!(agreed["crosscheck"]["agreement"]["final_dz_plant"].as_f64().unwrap() > 0.1, "{agreed}");

    let strict = format!("{:e}", found / 2.0);
    let failed =
        Command::new(binary()).args(&args[..]).arg(&out).args(["--tolerance", &strict]).output().unwrap();
    assert_eq!(failed.status.code(), Some(2), "{}", String::from_utf8_lossy(&failed.stderr));
    assert_eq!(json(&failed.stdout)["agrees"], false);
    let stderr = String::from_utf8_lossy(&failed.stderr);
    assert!(stderr.contains("disagree") && stderr.contains("--tolerance"), "{stderr}");
}
