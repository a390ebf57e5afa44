//! `verify --results` checks every file a user ships against the table: an
//! edit of a file meant to be pasted into firmware, or a cut summary, fails
//! it (exit non-zero, naming the file); the untouched set passes.

use assert_cmd::Command;
use std::path::Path;

fn peristalsis() -> Command {
    Command::cargo_bin("peristalsis").unwrap()
}

/// `verify --results DIR`: (passed, stderr).
fn verify(dir: &Path) -> (bool, String) {
    let out = peristalsis().args(["verify", "--results"]).arg(dir).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// Replaces the first `from` in `dir/name` by `to`; the edit must change the file.
fn edit(dir: &Path, name: &str, from: &str, to: &str) {
    let path = dir.join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(from), "{name} has no `{from}`");
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
}

fn copy(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        if path.is_file() {
            std::fs::copy(&path, to.join(path.file_name().unwrap())).unwrap();
        }
    }
}

#[test]
fn every_edit_of_a_shipped_file_fails_verify() {
    let tmp = tempfile::tempdir().unwrap();
    let good = tmp.path().join("good");
    let run = peristalsis().args(["train", "--episodes", "200", "--out"]).arg(&good).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let (passed, err) = verify(&good);
    assert!(passed, "the untouched set fails: {err}");

    let json = std::fs::read_to_string(good.join("q_table.json")).unwrap();
    let table: serde_json::Value = serde_json::from_str(&json).unwrap();
    let first = table["policy"].as_object().unwrap().values().next().unwrap().as_str().unwrap().to_string();
    let other = if first == "11111" { "00000" } else { "11111" };
    let bits = |w: &str| format!("0b{}", w.chars().rev().collect::<String>());
    let names = ["q_policy.rs", "q_table.rs", "q_table.json", "summary.json", "summary.json"];
    for (i, name) in names.into_iter().enumerate() {
        let dir = tmp.path().join(format!("edit-{i}"));
        copy(&good, &dir);
        match i {
            // A window of the pasted lookup, a POLICY string of the const table.
            0 => edit(&dir, name, &format!("    {},", bits(&first)), &format!("    {},", bits(other))),
            1 => edit(&dir, name, &format!("\"{first}\", //"), &format!("\"{other}\", //")),
            2 => {
                let mut t = table.clone();
                for w in t["policy"].as_object_mut().unwrap().values_mut() {
                    *w = serde_json::Value::from("11111");
                }
                std::fs::write(dir.join(name), serde_json::to_string_pretty(&t).unwrap()).unwrap();
            }
            3 => {
                let text = std::fs::read_to_string(dir.join(name)).unwrap();
                std::fs::write(dir.join(name), &text[..text.len() / 2]).unwrap();
            }
            _ => edit(&dir, name, "\"seed\": 1", "\"seed\": 2"),
        }
        let (passed, err) = verify(&dir);
        assert!(!passed, "verify passed with {name} edited");
        assert!(
            err.contains(name) && !err.contains("panicked"),
            "edit {i}: the error should name {name}: {err}"
        );
    }
}
