//! A full disk (ENOSPC) at every write of `train --out`, `simulate --dump`,
//! `simulate --picture`, `lammps --out` and `report --out`: the failed run exits non-zero with a message naming
//! the file and the full disk, and the previous results are left whole.
//!
//! Two ways in: the write-failure seam (`PERISTALSIS_TEST_ENOSPC_AT_WRITE=N`
//! fails the N-th write step and every later one) hits each write exactly;
//! a real, small tmpfs filled up to a given number of free bytes shows the
//! same on a real file system. Mounting needs root; without it the tmpfs
//! tests say so and pass, and the seam tests still cover every write.

use assert_cmd::Command;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;

const FULL_AT: &str = "PERISTALSIS_TEST_ENOSPC_AT_WRITE";

fn peristalsis(args: &[&str], out: &Path, full_at: Option<usize>) -> Output {
    let mut cmd = Command::cargo_bin("peristalsis").unwrap();
    cmd.args(args).arg(out);
    if let Some(n) = full_at {
        cmd.env(FULL_AT, n.to_string());
    }
    cmd.output().unwrap()
}

fn train(out: &Path, episodes: &str, full_at: Option<usize>) -> Output {
    peristalsis(&["train", "--config", "paper", "--episodes", episodes, "--json", "--out"], out, full_at)
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Every file under `dir` (relative name -> bytes), hidden ones included.
fn all_files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, into: &mut BTreeMap<String, Vec<u8>>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, into);
            } else {
                let name = path.strip_prefix(root).unwrap().display().to_string();
                into.insert(name, std::fs::read(&path).unwrap());
            }
        }
    }
    let mut files = BTreeMap::new();
    walk(dir, dir, &mut files);
    files
}

/// A failed run left exactly `old` in `dir`: no stage, no temporary file, no lock.
fn assert_untouched(dir: &Path, old: &BTreeMap<String, Vec<u8>>, what: &str) {
    let now = all_files(dir);
    assert_eq!(now.keys().collect::<Vec<_>>(), old.keys().collect::<Vec<_>>(), "{what}: other files");
    for (name, bytes) in old {
        assert!(now[name] == *bytes, "{what}: {name} changed");
    }
}

/// The failed run's message names the full disk and says what was kept.
fn assert_clear_failure(out: &Output, what: &str) {
    assert!(!out.status.success(), "{what}: exited 0");
    let err = stderr(out);
    assert!(err.contains("No space left on device"), "{what}: {err}");
    assert!(!err.contains("panicked"), "{what}: {err}");
}

/// `set` holds the same training run as `expected` (summary.json: the same
/// number of episodes; its timings and paths differ between runs).
fn assert_same_training(set: &BTreeMap<String, Vec<u8>>, expected: &BTreeMap<String, Vec<u8>>, what: &str) {
    assert_eq!(set.keys().collect::<Vec<_>>(), expected.keys().collect::<Vec<_>>(), "{what}");
    for name in ["learning_curve.csv", "learning_curve.svg", "q_table.json", "q_table.rs", "q_policy.rs"] {
        assert!(set[name] == expected[name], "{what}: {name} is from another run");
    }
    let episodes = |s: &BTreeMap<String, Vec<u8>>| {
        let v: serde_json::Value = serde_json::from_slice(&s["summary.json"]).unwrap();
        v["settings"]["episodes"].as_u64()
    };
    assert_eq!(episodes(set), episodes(expected), "{what}: summary.json of another run");
}

#[test]
fn train_with_the_disk_full_at_each_write_keeps_the_previous_results() {
    let root = tempfile::tempdir().unwrap();
    let new_dir = root.path().join("new");
    assert!(train(&new_dir, "30", None).status.success());
    let new = all_files(&new_dir);
    // 8 staged files (the 6 of the run, map.svg, map_human.svg), the commit point, 8 renames into place.
    for k in 1..=17 {
        let out = root.path().join(format!("full-{k}"));
        assert!(train(&out, "20", None).status.success());
        let old = all_files(&out);
        let failed = train(&out, "30", Some(k));
        let what = format!("disk full from write {k}");
        assert_clear_failure(&failed, &what);
        let err = stderr(&failed);
        if k <= 9 {
            assert!(err.contains("nothing committed: the previous results"), "{what}: {err}");
            assert_untouched(&out, &old, &what);
        } else {
            // Past the commit point: the set is whole once the next run (or recover) moves it in.
            assert!(err.contains("committed but not all in place"), "{what}: {err}");
            hil::output::results::recover(&out).unwrap();
            assert_same_training(&all_files(&out), &new, &what);
        }
    }
}

#[test]
fn a_dump_with_the_disk_full_at_each_frame_stops_at_once_and_keeps_the_previous_dump() {
    let root = tempfile::tempdir().unwrap();
    let dump = root.path().join("run.xyz");
    let simulate = |steps: &str, full_at: Option<usize>| {
        peristalsis(&["simulate", "--set", steps, "--json", "--dump"], &dump, full_at)
    };
    assert!(simulate("steps=2", None).status.success());
    let old = all_files(root.path());
    // 20 steps: 21 frames (the start and each step), then putting the file in place.
    for k in 1..=22 {
        let failed = simulate("steps=20", Some(k));
        let what = format!("dump: disk full from write {k}");
        assert_clear_failure(&failed, &what);
        let err = stderr(&failed);
        assert!(err.contains("--dump") && err.contains("run.xyz"), "{what}: {err}");
        if k <= 21 {
            let at = format!("the run stopped at control step {}", k - 1);
            assert!(err.contains(&at), "{what}: not stopped at once: {err}");
        }
        assert_untouched(root.path(), &old, &what);
    }
    // A long episode stops at the failed frame, not at its end.
    let clock = std::time::Instant::now();
    let failed = simulate("steps=100000", Some(3));
    assert!(stderr(&failed).contains("the run stopped at control step 2"), "{}", stderr(&failed));
    assert!(clock.elapsed().as_secs() < 20, "the dump error ended the run only at its end");
    assert_untouched(root.path(), &old, "long run");
}

#[test]
fn a_picture_with_the_disk_full_keeps_the_previous_picture() {
    let root = tempfile::tempdir().unwrap();
    let picture = root.path().join("tube.svg");
    let simulate = |steps: &str, full_at| {
        peristalsis(&["simulate", "--set", steps, "--json", "--picture"], &picture, full_at)
    };
    assert!(simulate("steps=2", None).status.success());
    let old = all_files(root.path());
    let failed = simulate("steps=20", Some(1));
    assert_clear_failure(&failed, "picture");
    assert!(stderr(&failed).contains("tube.svg"), "{}", stderr(&failed));
    assert_untouched(root.path(), &old, "picture");
    assert!(simulate("steps=20", None).status.success());
    assert!(all_files(root.path()) != old, "the picture of 20 steps is the one of 2");
}

#[test]
fn a_lammps_export_with_the_disk_full_at_each_write_keeps_the_previous_deck() {
    let root = tempfile::tempdir().unwrap();
    let export = |out: &Path, steps: &str, full_at| {
        peristalsis(&["lammps", "--set", steps, "--json", "--out"], out, full_at)
    };
    let new_dir = root.path().join("new");
    assert!(export(&new_dir, "steps=30", None).status.success());
    let new = all_files(&new_dir);
    let n = new.len();
    assert!(n >= 4, "{n} files in the deck");
    // n files adopted into the commit, the commit point, n renames into place.
    for k in 1..=2 * n + 1 {
        let out = root.path().join(format!("full-{k}"));
        assert!(export(&out, "steps=20", None).status.success());
        let old = all_files(&out);
        let failed = export(&out, "steps=30", Some(k));
        let what = format!("lammps --out: disk full from write {k}");
        assert_clear_failure(&failed, &what);
        if k <= n + 1 {
            assert_untouched(&out, &old, &what);
        } else {
            hil::output::results::recover(&out).unwrap();
            assert!(all_files(&out) == new, "{what}: the committed deck is not the new one");
        }
    }
}

#[test]
fn report_with_the_disk_full_keeps_the_previous_report() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("report");
    let report = |full_at| peristalsis(&["report", "--quick", "--out"], &out, full_at);
    let first = report(None);
    assert!(first.status.success(), "{}", stderr(&first));
    let old = all_files(&out);
    let n = old.len();
    assert!(n > 10, "{n} files");
    // n staged files, the commit point, n renames: the first and the last
    // file, the commit point. (Each report takes a while; train covers every write.)
    for k in [1, n, n + 1] {
        let failed = report(Some(k));
        let what = format!("report: disk full from write {k}");
        assert_clear_failure(&failed, &what);
        assert!(stderr(&failed).contains("nothing committed"), "{what}: {}", stderr(&failed));
        assert_untouched(&out, &old, &what);
    }
}

/// A tmpfs of `bytes` mounted on a fresh directory; unmounted when dropped.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(at: PathBuf, bytes: u64) -> Option<Tmpfs> {
        std::fs::create_dir_all(&at).unwrap();
        let status = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={bytes}"), "tmpfs"])
            .arg(&at)
            .stderr(std::process::Stdio::null())
            .status();
        match status {
            Ok(s) if s.success() => Some(Tmpfs(at)),
            _ => {
                eprintln!(
                    "SKIP: cannot mount a tmpfs here (needs root); the seam tests in this file cover every write"
                );
                None
            }
        }
    }

    /// Fills the file system but `free` bytes (rounded to its pages).
    fn fill_but(&self, free: u64) -> PathBuf {
        use std::io::Write as _;
        let filler = self.0.join("filler");
        let mut file = std::fs::File::create(&filler).unwrap();
        let block = vec![0u8; 4096];
        let mut len = 0u64;
        while file.write_all(&block).is_ok() {
            len += 4096;
        }
        file.set_len(len.saturating_sub(free)).unwrap();
        filler
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn train_onto_a_real_full_tmpfs_keeps_the_previous_results() {
    let root = tempfile::tempdir().unwrap();
    let new_dir = root.path().join("new");
    assert!(train(&new_dir, "30", None).status.success());
    let new = all_files(&new_dir);
    let Some(disk) = Tmpfs::mount(root.path().join("disk"), 4 << 20) else { return };
    let out = disk.0.join("out");
    assert!(train(&out, "20", None).status.success());
    let old = all_files(&out);
    // More free space, a page at a time, until the run fits: each failure
    // is on the next file the run writes.
    let mut failed_on = Vec::<String>::new();
    let mut free = 0;
    loop {
        let filler = disk.fill_but(free);
        let run = train(&out, "30", None);
        std::fs::remove_file(&filler).unwrap();
        if run.status.success() {
            assert_same_training(&all_files(&out), &new, &format!("{free} bytes free"));
            break;
        }
        let what = format!("tmpfs with {free} bytes free");
        assert_clear_failure(&run, &what);
        assert!(stderr(&run).contains("the previous results"), "{what}: {}", stderr(&run));
        assert_untouched(&out, &old, &what);
        let file =
            stderr(&run).split(".staging/").nth(1).and_then(|s| s.split(':').next()).map(str::to_string);
        if let Some(file) = file.filter(|f| failed_on.last() != Some(f)) {
            failed_on.push(file);
        }
        free += 4096;
        assert!(free < 4 << 20, "never fitted");
    }
    eprintln!("tmpfs: failed on {failed_on:?} before fitting with {free} bytes free");
    // Each file takes at least a page, so a page at a time hits every staged write and the commit point.
    let every = [
        "learning_curve.csv",
        "learning_curve.svg",
        "q_table.json",
        "q_table.rs",
        "q_policy.rs",
        "summary.json",
        "map.svg",
        "map_human.svg",
        "COMMIT",
    ];
    assert_eq!(failed_on, every, "the sweep missed a write");
}

#[test]
fn a_dump_onto_a_real_full_tmpfs_stops_at_once_and_keeps_the_previous_dump() {
    let root = tempfile::tempdir().unwrap();
    let Some(disk) = Tmpfs::mount(root.path().join("disk"), 1 << 20) else { return };
    let dump = disk.0.join("run.xyz");
    let simulate = |steps: &str| peristalsis(&["simulate", "--set", steps, "--json", "--dump"], &dump, None);
    assert!(simulate("steps=2").status.success());
    let old = all_files(&disk.0);
    let filler = disk.fill_but(64 << 10);
    let mut with_filler = old.clone();
    with_filler.insert("filler".into(), std::fs::read(&filler).unwrap());
    // The default episode's dump is about 18 MB: the disk fills within a few frames.
    let failed = simulate("steps=400");
    assert_clear_failure(&failed, "dump onto a full tmpfs");
    let err = stderr(&failed);
    let step: u32 = err
        .split("the run stopped at control step ")
        .nth(1)
        .and_then(|s| s.split(')').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no stopping step in: {err}"));
    assert!(step < 20, "stopped only at step {step}: {err}");
    assert_untouched(&disk.0, &with_filler, "dump onto a full tmpfs");
}
