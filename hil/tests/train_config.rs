//! The RL user's doors of `train`: learner settings from a file
//! (`--config-file`, TOML or a summary.json) and a warm start (`--init-table`).

use assert_cmd::Command;
use serde_json::Value;
use std::path::Path;

/// A short training run into `out`; its summary (or the error text when it fails).
fn train(out: &Path, extra: &[&str]) -> Result<Value, String> {
    let mut args = vec![
        "train",
        "--json",
        "--set",
        "steps=20",
        "--test-episodes",
        "2",
        "--validation-episodes",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    let output = Command::cargo_bin("peristalsis").unwrap().args(&args).output().unwrap();
    if output.status.success() {
        Ok(serde_json::from_slice(&output.stdout).unwrap())
    } else {
        Err(String::from_utf8_lossy(&output.stderr).into_owned())
    }
}

fn bits(dir: &Path) -> Vec<Vec<i64>> {
    let table: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("q_table.json")).unwrap()).unwrap();
    serde_json::from_value(table["bits"].clone()).unwrap()
}

#[test]
fn a_toml_file_sets_the_learner_and_a_summary_repeats_it() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("learner.toml");
    std::fs::write(&file, "name = \"segment-sarsa\"\nepisodes = 24\ngamma = 0.95\nalpha = 1\n").unwrap();
    let first = train(&dir.path().join("a"), &["--config-file", file.to_str().unwrap()]).unwrap();
    let settings = &first["settings"];
    assert_eq!(settings["name"], "segment-sarsa+custom");
    assert_eq!(settings["gamma"], 0.95);
    assert_eq!(settings["alpha"], 1.0);
    assert_eq!(settings["episodes"], 24);
    assert_eq!(settings["update"], "segment_sarsa", "the rest from the named configuration");

    // The summary's settings, read back, train the same table.
    let summary = dir.path().join("a").join("summary.json");
    let again = train(&dir.path().join("b"), &["--config-file", summary.to_str().unwrap()]).unwrap();
    assert_eq!(again["settings"], first["settings"]);
    assert_eq!(bits(&dir.path().join("a")), bits(&dir.path().join("b")));

    // Flags apply on top of the file.
    let more =
        train(&dir.path().join("c"), &["--config-file", file.to_str().unwrap(), "--episodes", "8"]).unwrap();
    assert_eq!(more["settings"]["episodes"], 8);
}

#[test]
fn bad_settings_files_name_the_key_and_the_range() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, &[&str])] = &[
        ("gamma = 1.5\n", &["gamma 1.5", "[0, 1]"]),
        ("gama = 0.5\n", &["unknown setting `gama`", "gamma"]),
        ("alpha = \"fast\"\n", &["`alpha`", "(0, 1]"]),
        ("episodes = -3\n", &["`episodes`", "1 ..="]),
        ("update = \"dqn\"\n", &["`update`", "segment_sarsa"]),
        ("name = \"mine\"\n", &["`name`", "every setting"]),
        ("alpha = [\n", &["learner.toml"]),
    ];
    for (text, expected) in cases {
        let file = dir.path().join("learner.toml");
        std::fs::write(&file, text).unwrap();
        let err = train(&dir.path().join("out"), &["--config-file", file.to_str().unwrap()]).unwrap_err();
        assert!(err.contains("--config-file"), "{text}: {err}");
        for e in *expected {
            assert!(err.contains(e), "{text}: expected `{e}` in: {err}");
        }
    }
}

#[test]
fn init_table_warm_starts_both_learners() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("learner.toml");
    std::fs::write(&file, "name = \"segment-sarsa\"\nepisodes = 24\n").unwrap();
    let trained = dir.path().join("trained");
    train(&trained, &["--config-file", file.to_str().unwrap()]).unwrap();
    let table = trained.join("q_table.json");
    let learned = bits(&trained);
    assert!(learned.iter().flatten().any(|&b| b != 0), "the table learned something");

    // A learning rate too small for the fixed-point format and no exploration: the warm table
    // comes out as it went in, where a cold start stays at zero.
    let frozen = ["--config-file", file.to_str().unwrap(), "--alpha", "1e-12", "--decay", "0"];
    let warm = dir.path().join("warm");
    train(&warm, &[&frozen[..], &["--init-table", table.to_str().unwrap()]].concat()).unwrap();
    assert_eq!(bits(&warm), learned);
    let cold = dir.path().join("cold");
    train(&cold, &frozen).unwrap();
    assert!(bits(&cold).iter().flatten().all(|&b| b == 0));

    // A table of another state encoding is a clear error.
    let err = train(&dir.path().join("x"), &["--state", "paper", "--init-table", table.to_str().unwrap()]);
    let err = err.unwrap_err();
    assert!(err.contains("--init-table") && err.contains("state shared:2,8,32"), "{err}");
    let err = train(&dir.path().join("y"), &["--init-table", "/nonexistent/q_table.json"]).unwrap_err();
    assert!(err.contains("/nonexistent/q_table.json"), "{err}");
}

/// `--write-visits` / `--init-visits`: a warm start with the counts its run ended with goes on
/// as that run would have (one scene off a ring centre, so the bolus moves; greedy; constant
/// alpha: 6 + 6 episodes are 12), and
/// `visits.json` is written only when asked for; counts of other rows are refused.
#[test]
fn init_visits_continue_a_run_through_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let greedy = ["--fixed-start", "--epsilon-start", "0", "--set", "bolus_z0=4.3"];
    let first = dir.path().join("first");
    train(&first, &[&greedy[..], &["--episodes", "6", "--write-visits"]].concat()).unwrap();
    let whole = dir.path().join("whole");
    train(&whole, &[&greedy[..], &["--episodes", "12"]].concat()).unwrap();
    assert!(!whole.join("visits.json").exists(), "written only with --write-visits");
    let (table, visits) = (first.join("q_table.json"), first.join("visits.json"));
    let warm = ["--episodes", "6", "--init-table", table.to_str().unwrap()];
    let continued = dir.path().join("continued");
    train(&continued, &[&greedy[..], &warm, &["--init-visits", visits.to_str().unwrap()]].concat()).unwrap();
    assert_eq!(bits(&continued), bits(&whole));
    let restarted = dir.path().join("restarted");
    train(&restarted, &[&greedy[..], &warm].concat()).unwrap();
    assert_ne!(bits(&restarted), bits(&whole), "without the counts every first update takes all");
    let other = dir.path().join("other.json");
    std::fs::write(&other, r#"{"states": ["none"], "visits": [[0]]}"#).unwrap();
    let err =
        train(&dir.path().join("x"), &[&warm[..], &["--init-visits", other.to_str().unwrap()]].concat());
    assert!(err.unwrap_err().contains("rows are not the --init-table's"));
}

/// The visit counts are the central learner's: the local one refuses both flags before training.
#[test]
fn visit_counts_are_refused_for_the_local_controller() {
    let dir = tempfile::tempdir().unwrap();
    let err = train(&dir.path().join("local"), &["--config", "local", "--episodes", "2", "--write-visits"]);
    assert!(err.unwrap_err().contains("the central learner's counts only"));
}
