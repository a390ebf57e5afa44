//! `peristalsis sweep`: shards add up to the full sweep, a killed sweep
//! resumes without redoing finished cells, bad grid files are refused.

use assert_cmd::Command;
use hil::learn::{Overrides, ScheduleKind, StateKind, Update};
use hil::sweep::{merge, run, LearnerSettings, Outcome, Shard, Sweep, SweepError};
use std::path::Path;

/// 3 grid points x 2 seeds, few episodes (these tests check the plumbing, not learning; no
/// rollout pass, which would add 64 greedy starts to every cell).
const GRID: &str = r#"
[grid]
k_s = [60, 150]
f_c = [15]
bolus_mass = [12]
[learner]
episodes = 30
test_episodes = 3
validation_episodes = 2
rollouts = 0
"#;

/// The same cells as `GRID`'s, for a second point on the first key.
const GRID_3: &str = r#"
[grid]
k_s = [60, 100, 150]
[learner]
episodes = 30
test_episodes = 3
validation_episodes = 2
rollouts = 0
"#;

fn sweep(text: &str) -> Sweep {
    Sweep::from_toml_str(text, LearnerSettings::default(), vec![1, 2]).unwrap()
}

fn quiet(_: hil::sweep::Event<'_>) {}

fn run_shard(s: &Sweep, out: &Path, shard: Shard) -> Outcome {
    run(s, out, shard, 2, &quiet).unwrap()
}

fn peristalsis() -> Command {
    Command::cargo_bin("peristalsis").unwrap()
}

#[test]
fn the_union_of_the_shards_is_the_full_sweep() {
    let s = sweep(GRID_3);
    assert_eq!(s.len(), 6);
    let names: Vec<String> = s.cells().map(|c| s.cell_name(&c)).collect();
    assert_eq!(names[0], "k_s=60,seed=1");
    assert_eq!(names[5], "k_s=150,seed=2");
    let dir = tempfile::tempdir().unwrap();
    let (full, sharded) = (dir.path().join("full"), dir.path().join("sharded"));
    let all = run_shard(&s, &full, Shard::ALL);
    assert_eq!((all.trained.len(), all.skipped.len()), (6, 0));
    let mut union = Vec::new();
    for i in 0..4 {
        let part = run_shard(&s, &sharded, Shard::parse(&format!("{i}/4")).unwrap());
        assert!(part.skipped.is_empty(), "shard {i} met another shard's cell: {part:?}");
        // Cells i, i + 4, ...: 2 for shards 0 and 1, 1 for shards 2 and 3.
        assert_eq!(part.trained.len(), if i < 2 { 2 } else { 1 }, "shard {i}");
        union.extend(part.trained);
    }
    union.sort();
    let mut expected = names.clone();
    expected.sort();
    assert_eq!(union, expected);
    let (a, b) = (merge(&full).unwrap(), merge(&sharded).unwrap());
    assert_eq!(a.rows, b.rows);
    let (csv_a, csv_b) = (std::fs::read(&a.csv).unwrap(), std::fs::read(&b.csv).unwrap());
    assert_eq!(csv_a, csv_b, "merged CSVs of the full and the sharded sweep");

    // The CSV is tidy: a header, one row per cell and seed, the table path relative.
    let mut reader = csv::Reader::from_reader(csv_a.as_slice());
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header[..4], ["k_s", "seed", "test_ratio", "mean_dz"]);
    let records: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(records.len(), 6);
    assert_eq!(&records[2][0], "100");
    assert_eq!(&records[2][1], "1");
    let ratio: f64 = records[2][2].parse().unwrap();
    assert!(ratio.is_finite() && ratio > -1.0 && ratio < 2.0, "{ratio}");
    let table = full.join(&records[2][header.len() - 1]);
    assert!(table.ends_with("cells/k_s=100,seed=1/q_table.json") && table.exists(), "{}", table.display());
    assert!(std::fs::read_to_string(&a.svg).unwrap().contains("<svg"));
}

#[test]
fn a_killed_or_partial_sweep_resumes_and_skips_finished_cells() {
    let s = sweep(GRID);
    assert_eq!(s.len(), 4);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let half = run_shard(&s, &out, Shard::parse("1/2").unwrap());
    assert_eq!(half.trained.len(), 2);
    match merge(&out) {
        Err(SweepError::Missing { missing: 2, cells: 4, .. }) => {}
        other => panic!("merge of half a sweep: {other:?}"),
    }
    let rest = run_shard(&s, &out, Shard::ALL);
    assert_eq!(rest.trained.len(), 2, "{rest:?}");
    assert_eq!(rest.skipped, half.trained, "the finished cells are skipped");
    let again = run_shard(&s, &out, Shard::ALL);
    assert_eq!((again.trained.len(), again.skipped.len()), (0, 4));
    assert_eq!(merge(&out).unwrap().rows.len(), 4);

    // Another sweep into the same directory is refused, naming the plan.
    let other = Sweep::from_toml_str(GRID, LearnerSettings::default(), vec![1, 2, 3]).unwrap();
    let e = run(&other, &out, Shard::ALL, 1, &quiet).unwrap_err().to_string();
    assert!(e.contains("sweep.json") && e.contains("another sweep"), "{e}");
}

/// Runs the CLI sweep of `grid` into `out` on one thread, killed at write step `kill_at` if given.
fn cli_sweep(grid: &Path, out: &Path, kill_at: Option<usize>) -> std::process::Output {
    let mut cmd = peristalsis();
    cmd.args([
        "sweep",
        grid.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--seeds",
        "2",
        "--threads",
        "1",
    ]);
    cmd.arg("--quiet");
    if let Some(step) = kill_at {
        cmd.env("PERISTALSIS_TEST_KILL_AT_WRITE", step.to_string());
    }
    cmd.output().unwrap()
}

fn stdout(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn a_sweep_killed_while_writing_a_cell_resumes_with_the_same_results() {
    let dir = tempfile::tempdir().unwrap();
    let grid = dir.path().join("grid.toml");
    std::fs::write(&grid, GRID).unwrap();
    let whole = dir.path().join("whole");
    assert!(cli_sweep(&grid, &whole, None).status.success());
    assert!(peristalsis()
        .args(["sweep", "merge", whole.to_str().unwrap()])
        .assert()
        .success()
        .get_output()
        .status
        .success());
    // A cell's writing is 6 staged files (steps 1-6), the commit point (7) and 6 moves (8-13).
    // Killed in the first cell's moves: the next run rolls it forward and does not retrain it.
    // Killed before the second cell's commit point: the next run discards its stage and retrains it.
    for (kill_at, trained, skipped) in [(10, 3, 1), (16, 3, 1)] {
        let out = dir.path().join(format!("killed-{kill_at}"));
        let killed = cli_sweep(&grid, &out, Some(kill_at));
        assert!(!killed.status.success(), "the test seam aborts the run at step {kill_at}");
        let resumed = cli_sweep(&grid, &out, None);
        assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
        let line = stdout(&resumed);
        assert!(
            line.contains(&format!("{trained} trained, {skipped} already done")),
            "kill at {kill_at}: {line}"
        );
        peristalsis().args(["sweep", "merge", out.to_str().unwrap()]).assert().success();
        let list = peristalsis()
            .args(["sweep", grid.to_str().unwrap(), "--out", out.to_str().unwrap(), "--seeds", "2", "--list"])
            .output()
            .unwrap();
        assert_eq!(stdout(&list).matches("(done)").count(), 4, "{}", stdout(&list));
        assert_eq!(
            std::fs::read(out.join("sweep.csv")).unwrap(),
            std::fs::read(whole.join("sweep.csv")).unwrap(),
            "kill at {kill_at}: the resumed sweep's CSV"
        );
        let leftovers: Vec<_> =
            walk(&out).into_iter().filter(|p| p.contains(".staging") || p.contains(".tmp-")).collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
    }
}

fn walk(dir: &Path) -> Vec<String> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        found.push(path.display().to_string());
        if path.is_dir() {
            found.extend(walk(&path));
        }
    }
    found
}

#[test]
fn bad_grid_files_are_refused_naming_the_key_and_range() {
    let bad = |text: &str, needles: &[&str]| {
        // The message as the CLI prints it: the error and its causes.
        let e =
            anyhow::Error::from(Sweep::from_toml_str(text, LearnerSettings::default(), vec![1]).unwrap_err());
        let e = format!("{e:#}");
        for n in needles {
            assert!(e.contains(n), "{text:?}: {e:?} lacks {n:?}");
        }
    };
    bad("k_s = 100", &["[grid]"]);
    bad("[grid]\nk_q = [1, 2]", &["k_q", "not a scene key", "k_s"]);
    bad("[grid]\nk_s = [60, 1e12]", &["k_s", "1e-9 to 1e9"]);
    bad("[grid]\nk_s = 60", &["k_s", "list of values"]);
    bad("[grid]\nk_s = []", &["k_s", "empty"]);
    bad("[grid]\nk_s = [60, 60.0]", &["k_s", "60 and 60.0", "same cell"]);
    bad("[grid]\nk_s = [[1, 2]]", &["k_s", "number or a word"]);
    bad("[grid]\nradius = [0.3, 1]", &["radius=0.3", "thickness", "< radius"]);
    bad("[grid]\nrings = [2]", &["rings", "5 to"]);
    bad("[grid]\nintegrator = [\"verlet\", \"leapfrog\"]", &["integrator", "tether_exact"]);
    bad("k_t = 3\n[grid]\nk_s = [60]", &["base scene", "k_t"]);
    bad("[grid]\nk_s = [60]\n[learner]\nepisods = 3", &["[learner]", "episods", "episodes"]);
    bad("[grid]\nk_s = [60]\n[learner]\ntest_episodes = 0", &["test_episodes", "1 to 10000"]);
    bad("[grid]\nk_s = [60]\n[learner]\nconfig = \"nope\"", &["config", "nope", "paper"]);
    bad("[grid]\nk_s = [60]\n[learner]\ngamma = 2.0", &["gamma"]);
    bad("[grid]\nk_s = [60]\n[learner]\nstate = \"ring\"", &["[learner] `state`", "ring", "side[:E1,E2..]"]);
    bad("[grid]\nk_s = [60]\n[learner]\nepisodes = \"x\"", &["[learner] `episodes`", "1 ..= 4294967295"]);
    bad("[grid]\nk_s = [60]\n[learner]\nupdate = 3", &["[learner] `update`", "segment_sarsa_visits"]);
    bad("[grid]\nk_s = [60", &["line 2", "expected `]`"]);
    let e = Sweep::from_toml_str("[grid]\nk_s = [60]", LearnerSettings::default(), vec![3, 3]).unwrap_err();
    assert!(e.to_string().contains("seed 3 is listed twice"), "{e}");
    for text in ["4/4", "1", "a/2", "0/0", "-1/2"] {
        let e = Shard::parse(text).unwrap_err().to_string();
        assert!(e.contains("--shard") && e.contains("I/N"), "{e}");
    }

    // On the command line: exit status 2, the message, no panic, nothing trained.
    let dir = tempfile::tempdir().unwrap();
    let grid = dir.path().join("grid.toml");
    std::fs::write(&grid, "[grid]\nf_c = [20, -1]\n").unwrap();
    let out = dir.path().join("out");
    let output = peristalsis()
        .args(["sweep", grid.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("grid.toml") && stderr.contains("f_c") && stderr.contains("0 to 1e9"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!out.exists(), "a refused grid writes nothing");
}

#[test]
fn command_line_learner_flags_win_over_the_grid_file() {
    let overrides = Overrides { episodes: Some(7), ..Default::default() };
    let cli = LearnerSettings { overrides, ..LearnerSettings::default() };
    let s = Sweep::from_toml_str(GRID, cli, vec![1]).unwrap();
    assert_eq!(s.config.episodes, 7);
    assert_eq!(s.protocol.test, 3);
    // Each point trains on its own scene, the start drawn over the tube.
    let point = &s.points[1];
    assert_eq!(point.values, ["150", "15", "12"]);
    assert_eq!(point.family.base().k_s, 150.0);
    assert_eq!(point.family.base().f_c, 15.0);
    assert_eq!(point.family.ranges().iter().map(|r| r.key).collect::<Vec<_>>(), ["bolus_z0"]);
    // The file's settings are train's overrides, by their spellings; the command line wins.
    let file = format!("{GRID}update = \"segment\"\nschedule = \"on_target\"\nstate = \"shared:2,8\"\n");
    let s = Sweep::from_toml_str(&file, LearnerSettings::default(), vec![1]).unwrap();
    assert_eq!((s.config.update, s.config.schedule), (Update::Segment, ScheduleKind::OnTarget));
    assert_eq!((s.config.state.to_string(), s.config.episodes), ("shared:2,8".to_string(), 30));
    let cli = Overrides { state: Some(StateKind::Paper), ..Overrides::default() };
    let s = Sweep::from_toml_str(&file, LearnerSettings { overrides: cli, ..Default::default() }, vec![1])
        .unwrap();
    assert_eq!((s.config.state, s.config.update), (StateKind::Paper, Update::Segment));
    let fixed = LearnerSettings { fixed_start: Some(true), ..LearnerSettings::default() };
    assert!(Sweep::from_toml_str(GRID, fixed, vec![1]).unwrap().points[0].family.is_fixed());
}
