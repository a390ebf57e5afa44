//! `train --out`: checked and locked before training, and committed as a
//! whole: a run killed at any write leaves the previous results intact (or,
//! once past the commit point, the new ones complete after recovery), and a
//! reader right after the kill sees one whole set.

use assert_cmd::Command;
use std::collections::BTreeMap;
use std::path::Path;

fn train(out: &Path, episodes: &str, kill_at: Option<usize>) -> std::process::Output {
    let mut cmd = Command::cargo_bin("peristalsis").unwrap();
    cmd.args(["train", "--config", "paper", "--episodes", episodes, "--json", "--out"]).arg(out);
    if let Some(k) = kill_at {
        cmd.env("PERISTALSIS_TEST_KILL_AT_WRITE", k.to_string());
    }
    cmd.output().unwrap()
}

/// The visible files of `dir` (relative name -> bytes).
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| (e.file_name().to_string_lossy().into_owned(), std::fs::read(e.path()).unwrap()))
        .collect()
}

/// Episodes of the run whose summary.json is in `set`.
fn episodes_of(set: &BTreeMap<String, Vec<u8>>) -> u64 {
    let summary: serde_json::Value = serde_json::from_slice(&set["summary.json"]).unwrap();
    summary["settings"]["episodes"].as_u64().unwrap()
}

/// `set` is exactly the results of the run `expected` holds (summary.json:
/// the same run; its timings and paths differ between directories).
fn assert_same_run(set: &BTreeMap<String, Vec<u8>>, expected: &BTreeMap<String, Vec<u8>>, what: &str) {
    assert_eq!(set.keys().collect::<Vec<_>>(), expected.keys().collect::<Vec<_>>(), "{what}");
    assert_eq!(episodes_of(set), episodes_of(expected), "{what}: summary.json of another run");
    for name in ["learning_curve.csv", "learning_curve.svg", "q_table.json", "q_table.rs", "q_policy.rs"] {
        assert_eq!(set[name], expected[name], "{what}: {name} is from another run");
    }
}

#[test]
fn a_run_killed_at_any_write_leaves_one_whole_set() {
    let root = tempfile::tempdir().unwrap();
    let new_dir = root.path().join("new");
    assert!(train(&new_dir, "30", None).status.success());
    let new = files(&new_dir);
    let old_dir = root.path().join("old");
    assert!(train(&old_dir, "20", None).status.success());
    let old = files(&old_dir);
    assert_eq!(old.len(), 8);
    // 8 staged files (the 6 of the run, map.svg, map_human.svg), the commit point, 8 renames.
    for k in 1..=17 {
        let out = root.path().join(format!("killed-{k}"));
        assert!(train(&out, "20", None).status.success());
        let killed = train(&out, "30", Some(k));
        assert!(!killed.status.success(), "write {k}: the run must have been killed");
        if k <= 9 {
            assert_same_run(&files(&out), &old, &format!("killed at write {k}, before the commit point"));
        }
        // A reader comes first, before any writer opens the directory again:
        // `verify --results` reads the shipped set as one, rolling a commit
        // the kill left half-done forward, so it passes (a mixed set fails it).
        let read =
            Command::cargo_bin("peristalsis").unwrap().args(["verify", "--results"]).arg(&out).output();
        let read = read.unwrap();
        assert!(read.status.success(), "write {k}: the reader saw {}", String::from_utf8_lossy(&read.stderr));
        let expected = if k <= 9 { &old } else { &new };
        assert_same_run(&files(&out), expected, &format!("killed at write {k}, then read"));
        // A committed stage is rolled forward by the reader; an uncommitted one is
        // the next writer's to discard (the files in place are the old set).
        assert!(k <= 9 || !out.join(".staging").exists(), "write {k}: the reader left a committed stage");
        // The next run takes over the dead run's lock and writes normally.
        assert!(train(&out, "20", None).status.success(), "write {k}: stale lock not taken over");
        assert_eq!(files(&out)["q_table.json"], old["q_table.json"]);
    }
}

#[test]
fn a_busy_out_is_a_clear_error_naming_the_holder() {
    let dir = tempfile::tempdir().unwrap();
    // This test process is alive: its pid holds the lock.
    std::fs::write(dir.path().join(".peristalsis.lock"), format!("pid {}\n", std::process::id())).unwrap();
    let out = train(dir.path(), "20", None);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("in use by another run") && err.contains(&format!("pid {}", std::process::id())),
        "{err}"
    );
    assert!(files(dir.path()).is_empty(), "nothing written while locked");
}

#[test]
fn a_bad_out_fails_before_training() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let clock = std::time::Instant::now();
    // 100000 episodes would take minutes: the error must come first.
    let out = train(&file.join("sub"), "100000", None);
    assert!(!out.status.success());
    assert!(clock.elapsed().as_secs() < 20, "--out was checked only after training");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("a-file"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
