//! Bad input through the CLI: every scene key out of range, malformed TOML,
//! unknown keys, bad `--set` values, an unsafe step; each a clear error and a
//! non-zero exit. Table files: the classes are in `training.rs`
//! (`a_table_that_does_not_fit_is_a_clear_error`); here the table parser is
//! fuzzed (proptest): mutated files are errors, never panics.

use assert_cmd::Command;
use plant::SCENE_KEYS;
use proptest::prelude::*;

fn peristalsis() -> Command {
    Command::cargo_bin("peristalsis").unwrap()
}

/// Runs `peristalsis ARGS`; returns (exit code, stderr).
fn fails(args: &[&str]) -> (i32, String) {
    // A reader without a cap would never return on /dev/zero: the timeout makes that a failure.
    let out = peristalsis().args(args).timeout(std::time::Duration::from_secs(120)).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn assert_error(args: &[&str], want: &[&str]) {
    let (code, err) = fails(args);
    assert_ne!(code, 0, "accepted: {args:?}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    for w in want {
        assert!(err.contains(w), "{args:?}: error should say `{w}`, said: {err}");
    }
}

/// A value out of range for each key (and the range the message must give).
fn out_of_range(key: &str) -> (&'static str, &'static str) {
    match key {
        "rings" => ("1025", "5 to 1024"),
        "particles_per_ring" => ("2", "3 to 4096"),
        "length" => ("-8", "1e-9 to 1e9"),
        "radius" => ("0", "1e-9 to 1e9"),
        "thickness" => ("1.5", "< radius"),
        "particle_mass" => ("-1", "1e-9 to 1e9"),
        "k_s" => ("0", "1e-9 to 1e9"),
        "bolus_diameter" => ("7.8", "< length - thickness"),
        "bolus_mass" => ("nan", "1e-9 to 1e9"),
        "bolus_z0" => ("8", "[0, length)"),
        "k_n" => ("-1", "0 to 1e9"),
        "gamma_n" => ("inf", "0 to 1e9"),
        "f_c" => ("-20", "0 to 1e9"),
        "dt" => ("0", "1e-9 to 1e9"),
        "substeps" => ("0", "1 to 100000"),
        "steps" => ("0", "1 to 100000000"),
        "sensor_threshold" => ("-0.1", "0 to 1e9"),
        "integrator" => ("rk4", "tether_exact"),
        "unsafe_step" => ("never", "substep"),
        "sensor" => ("eyes", "`firing` or `side`"),
        "sensing" => ("all", "`threshold`"),
        other => panic!("no bad value for new key `{other}`: add one"),
    }
}

#[test]
fn every_scene_key_out_of_range_is_refused_naming_key_and_range() {
    for key in SCENE_KEYS {
        let (value, range) = out_of_range(key);
        let set = format!("{key}={value}");
        assert_error(&["scene", "--set", &set], &[&format!("`{key}`"), range]);
        // The same from a file.
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("bad.toml");
        let quoted = if matches!(key, "integrator" | "unsafe_step" | "sensor" | "sensing") {
            format!("\"{value}\"")
        } else {
            value.to_string()
        };
        std::fs::write(&file, format!("{key} = {quoted}\n")).unwrap();
        assert_error(&["scene", "--scene", file.to_str().unwrap()], &[&format!("`{key}`"), "bad.toml"]);
    }
}

#[test]
fn malformed_toml_unknown_keys_and_bad_set_values() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let malformed = write("malformed.toml", "k_s = [\n");
    assert_error(&["scene", "--scene", &malformed], &["malformed.toml"]);
    let binary = write("binary.toml", "\u{0}\u{1}\u{2}k_s");
    assert_error(&["simulate", "--scene", &binary], &["binary.toml"]);
    let unknown = write("unknown.toml", "k_s = 100\nspring = 3\n");
    assert_error(&["scene", "--scene", &unknown], &["unknown scene key `spring`"]);
    let section = write("section.toml", "[plant]\nk_s = 100\n");
    assert_error(&["scene", "--scene", &section], &["unknown scene key `plant`"]);
    assert_error(&["scene", "--scene", "/nonexistent/scene.toml"], &["/nonexistent/scene.toml"]);
    assert_error(&["scene", "--set", "mass=3"], &["unknown scene key `mass`"]);
    assert_error(&["scene", "--set", "k_s"], &["key=value"]);
    assert_error(&["scene", "--set", "k_s=abc"], &["`k_s`"]);
    assert_error(&["scene", "--set", "k_s=\"stiff\""], &["`k_s`"]);
    assert_error(&["scene", "--set", "rings=2.5"], &["`rings`"]);
    assert_error(&["scene", "--set", "substeps=1e9"], &["`substeps`"]);
    assert_error(&["scene", "--set", "integrator=7"], &["`integrator`"]);
    assert_error(&["scene", "--set", "="], &["unknown scene key ``"]);
    assert_error(&["simulate", "--set", "k_s=-5"], &["`k_s`"]);
}

#[test]
fn an_unsafe_step_is_refused_or_substepped_as_the_scene_says() {
    assert_error(&["simulate", "--set", "k_s=1e6"], &["unsafe time step", "sqrt(k_s/m)", "at least 18"]);
    let out = peristalsis()
        .args(["simulate", "--json", "--set", "k_s=1e6", "--set", "unsafe_step=substep", "--set", "steps=20"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let scene = peristalsis()
        .args(["scene", "--set", "unsafe_step=substep", "--set", "integrator=tether_exact"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&scene.stdout);
    assert!(
        text.contains("unsafe_step = \"substep\"") && text.contains("integrator = \"tether_exact\""),
        "{text}"
    );
}

/// A stiff segment through `--set` (issue 23 item 4): `simulate` runs it, and reports another
/// episode than the healthy tube's; a factor out of range, or one too stiff for the step, is
/// refused naming `k_s` and the range, or the stiffest ring.
#[test]
fn a_stiff_ring_through_set_runs_and_bad_ones_are_refused() {
    let final_dz = |set: &[&str]| {
        let out =
            peristalsis().args(["simulate", "--json", "--set", "steps=120"]).args(set).output().unwrap();
        assert!(out.status.success(), "{set:?}: {}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["final_dz"].as_f64().unwrap_or(f64::NAN)
    };
    let stiff = final_dz(&["--set", "faults=[{ ring = 12, k_s = 3.0 }]"]);
    let healthy = final_dz(&[]);
    assert!(stiff.is_finite() && (stiff - healthy).abs() > 1e-6, "stiff {stiff}, healthy {healthy}");
    for factor in ["0", "-1", "nan", "1e3"] {
        let set = format!("faults=[{{ ring = 12, k_s = {factor} }}]");
        assert_error(
            &["simulate", "--set", &set],
            &["`faults` entry 1 (ring 12)", "key `k_s`", "0.01 to 100"],
        );
    }
    assert_error(
        &["simulate", "--set", "faults=[{ ring = 20, k_s = 3.0 }]"],
        &["key `ring` = 20: must be 0 to 19"],
    );
    assert_error(
        &["simulate", "--set", "faults=[{ ring = 12, k_s = 100.0 }]"],
        &["unsafe time step", "stiffest ring's, ring 12", "at least 2"],
    );
}

/// A valid `q_table.json` to mutate.
fn good_table() -> String {
    let config = hil::learn::Config::named("paper").unwrap();
    let space = controller::StateSpace::paper(20).unwrap();
    let fixed = Box::new(hil::learn::FixedTable::new());
    let float = Box::new(hil::learn::FloatTable::new());
    serde_json::to_string(&hil::table::TableFile::new(
        &config,
        1,
        &plant::Family::fixed(plant::Scene::default()),
        20,
        &hil::learn::Tables::Central(hil::learn::Central { space, fixed, float }),
    ))
    .unwrap()
}

fn parse_and_load(text: &str) -> Result<(), String> {
    let file: hil::table::TableFile = serde_json::from_str(text).map_err(|e| e.to_string())?;
    file.load(20).map(|_| ()).map_err(|e| e.to_string())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// Byte edits, truncations and number swaps of a valid table: parsed and
    /// checked, an error or (for a harmless edit) a table; never a panic.
    #[test]
    fn mutated_table_files_never_panic(edits in proptest::collection::vec((any::<prop::sample::Index>(), 0u8..4, any::<u8>()), 1..6)) {
        let mut bytes = good_table().into_bytes();
        for (at, kind, byte) in edits {
            if bytes.is_empty() { break; }
            let i = at.index(bytes.len());
            match kind {
                0 => bytes[i] = byte,
                1 => bytes.truncate(i),
                2 => { bytes.remove(i); }
                _ => bytes.splice(i..i, b"1e999,".iter().copied()).for_each(drop),
            }
        }
        let text = String::from_utf8_lossy(&bytes);
        let _ = parse_and_load(&text);
    }
}

#[test]
fn the_unmutated_table_loads() {
    parse_and_load(&good_table()).unwrap();
}

#[test]
fn a_table_for_another_tube_is_a_typed_error() {
    let file: hil::table::TableFile = serde_json::from_str(&good_table()).unwrap();
    let err = file.load(16).map(|_| ()).unwrap_err();
    assert!(matches!(err, hil::table::LoadError::Rings { table: 20, scene: 16 }), "{err:?}");
    assert_eq!(err.to_string(), "table trained on 20 rings, the scene has 16");
}

/// Blow-ups under `unsafe_step = "allow"` that once ended with exit 0 and
/// absurd numbers (final_dz -80785, -405.8): the bolus's speed is now checked
/// against the energy bound every substep.
#[test]
fn a_non_physical_bolus_under_allow_is_a_blow_up() {
    let cases: [&[&str]; 2] = [
        &["unsafe_step=allow", "steps=3", "bolus_mass=0.001", "k_n=1e5"],
        &[
            "bolus_mass=0.3723",
            "bolus_diameter=7.083",
            "particles_per_ring=4",
            "unsafe_step=allow",
            "steps=20",
        ],
    ];
    for (sets, policy) in cases.iter().zip(["human", "none"]) {
        let mut args = vec!["simulate", "--json", "--policy", policy];
        for s in *sets {
            args.extend(["--set", s]);
        }
        assert_error(&args, &["blow-up"]);
    }
}

/// `peristalsis simulate | head`: a reader that closed the pipe ends the run
/// quietly (SIGPIPE, as any Unix filter), never with a panic.
#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_quietly() {
    use std::os::unix::process::ExitStatusExt;
    let bin = assert_cmd::cargo::cargo_bin("peristalsis");
    let mut child = std::process::Command::new(bin)
        .args(["simulate", "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.status.success() || out.status.signal() == Some(13), "{:?}: {err}", out.status);
}

/// A full stdout (`> /dev/full`) ends every command with one line naming
/// the full device and exit 2, never a panic (the standard `println!` panics).
#[cfg(unix)]
#[test]
fn a_full_stdout_is_an_error_not_a_panic() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("results");
    let dir = dir.to_str().unwrap();
    let commands: &[&[&str]] = &[
        &["scene"],
        &["simulate"],
        &["simulate", "--json"],
        &["train", "--episodes", "20", "--out", dir],
        &["train", "--episodes", "20", "--out", dir, "--json"],
        &["verify", "--episodes", "20"],
    ];
    for args in commands {
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
        let bin = assert_cmd::cargo::cargo_bin("peristalsis");
        let run = std::process::Command::new(bin).args(*args).stdout(full).output().unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        let last = err.lines().last().unwrap_or_default();
        assert!(last.starts_with("error: writing to standard output: No space left"), "{args:?}: {err}");
    }
}

/// `pil --process` with a controller that holds another table: the advice is
/// to start it with the table, not to rebuild firmware it does not run.
#[test]
fn a_process_controller_without_the_table_is_told_to_take_it() {
    let bin = assert_cmd::cargo::cargo_bin("peristalsis");
    let process = format!("{} controller --stdio", bin.display());
    let (code, err) = fails(&["pil", "--process", &process]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("start it with the same table (`--table"), "{err}");
    assert!(!err.contains("firmware-build"), "{err}");
}

/// The command line's other bad inputs: each a clear error naming what is
/// wrong, and a non-zero exit (docs/reliability.md counts these cases).
#[test]
fn bad_flags_and_values_are_clear_errors() {
    let cases: &[(&[&str], &[&str])] = &[
        (&["scene", "--set", "k_s=200\nunsafe_step=\"allow\""], &["`k_s`", "one line"]),
        (&["scene", "--set", "length=1e308"], &["`length`", "1e9"]),
        (&["scene", "--set", "radius=1e308"], &["`radius`"]),
        (&["scene", "--set", "thickness=1e-300"], &["`thickness`"]),
        (&["scene", "--set", "particle_mass=1e308"], &["`particle_mass`"]),
        (&["scene", "--scene", "/dev/zero"], &["larger than"]),
        (&["simulate", "--policy", "rings:"], &["at least one ring"]),
        (&["simulate", "--policy", "rings:1024"], &["beyond the bus"]),
        (&["simulate", "--policy", "rings:40"], &["ring 40 does not exist"]),
        (&["simulate", "--policy", "rings:1,,2"], &["--policy", "single commas"]),
        (&["simulate", "--policy", "rings:8,9,"], &["--policy", "single commas"]),
        // Already in substep mode: the advice is the cap, not "set substeps" or "substep".
        (
            &[
                "simulate",
                "--set",
                "unsafe_step=substep",
                "--set",
                "k_n=1e6",
                "--set",
                "bolus_mass=1e-5",
                "--set",
                "dt=0.5",
                "--set",
                "steps=20",
            ],
            &["146320 substeps", "more than the 100000", "lower `dt`"],
        ),
        (&["scene", "--set", "k_s=1e308"], &["`k_s` = 1e308", "1e-9 to 1e9"]),
        (
            &["scene", "--set", "radius=1e9", "--set", "thickness=1e8"],
            &["`thickness` = 100000000", "< length (8)"],
        ),
        (
            &["pil", "--fault", "corrupt@9999"],
            &["--fault", "step 9999", "beyond the run's 1200 control steps"],
        ),
        (&["simulate", "--policy", "window:1100"], &["--policy"]),
        (&["simulate", "--policy", "table:/nonexistent/q_table.json"], &["/nonexistent/q_table.json"]),
        (&["train", "--seeds", "2", "--threads", "0"], &["--threads"]),
        (&["train", "--config", "nonsense"], &["nonsense"]),
        (&["train", "--state", "shared:1"], &["state"]),
        (&["train", "--out", "/proc/peristalsis-x"], &["/proc/peristalsis-x"]),
        (&["simulate", "--set", "steps=100000000", "--set", "substeps=100000"], &["budget", "--force"]),
        (&["train", "--episodes", "100000000"], &["budget", "--force"]),
        (&["simulate", "--dump", "/dev/full"], &["--dump", "No space left"]),
        // Every file the tool reads is read to a cap (docs/reliability.md lists them).
        (&["simulate", "--policy", "table:/dev/zero"], &["/dev/zero", "larger than 16777216 bytes"]),
        (&["simulate", "--policy", "windows:/dev/zero"], &["/dev/zero", "larger than"]),
        (&["controller", "--stdio", "--table", "/dev/zero"], &["--table", "larger than"]),
        (
            &["train", "--init-table", "/dev/zero", "--out", "/tmp/never-written"],
            &["--init-table", "larger than"],
        ),
        (&["train", "--config-file", "/dev/zero"], &["--config-file", "larger than 1048576 bytes"]),
        (&["verify", "--config-file", "/dev/zero"], &["--config-file", "larger than"]),
        (&["sweep", "/dev/zero", "--out", "/tmp/never-written"], &["grid file /dev/zero", "larger than"]),
        (&["simulate", "--dump", "/tmp/x.xyz", "--dump-every", "0"], &["--dump-every"]),
    ];
    for (args, want) in cases {
        assert_error(args, want);
    }
}
