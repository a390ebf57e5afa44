//! Issue 9: training over a scene family, the evaluation protocol, verify's
//! exit codes and the provenance of a table.

use assert_cmd::Command;
use hil::learn::eval::{TEST_SEED, VALIDATION_SEED};
use hil::learn::{train, training_scenes, Config, EpisodeSet, Evaluation, Protocol};
use plant::{Family, Scene};
use serde_json::Value;
use std::path::Path;

fn peristalsis() -> Command {
    Command::cargo_bin("peristalsis").unwrap()
}

fn json(out: &[u8]) -> Value {
    serde_json::from_slice(out).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(out)))
}

fn random_start() -> Family {
    Family::random_start(Scene::default())
}

fn starts(set: &EpisodeSet) -> Vec<u64> {
    set.starts.iter().map(|s| s.scene().bolus_z0.to_bits()).collect()
}

#[test]
fn the_draws_are_determined_by_the_seed() {
    let family = random_start();
    let a = EpisodeSet::draw(&family, 5, 6).unwrap();
    let b = EpisodeSet::draw(&family, 5, 6).unwrap();
    let c = EpisodeSet::draw(&family, 6, 6).unwrap();
    assert_eq!(starts(&a), starts(&b));
    assert_eq!(a.human_dz, b.human_dz);
    assert_ne!(starts(&a), starts(&c));
    let train_a: Vec<Scene> = training_scenes(&family, 3).unwrap().take(50).collect();
    let train_b: Vec<Scene> = training_scenes(&family, 3).unwrap().take(50).collect();
    let train_c: Vec<Scene> = training_scenes(&family, 4).unwrap().take(50).collect();
    assert_eq!(train_a, train_b);
    assert_ne!(train_a, train_c);
    assert!(training_scenes(&Family::fixed(Scene::default()), 3).is_none(), "a fixed scene draws nothing");
    // A whole run, and the same run again: same tables, curves and test scores.
    let mut config = Config::default_config();
    config.episodes = 30;
    let evaluation = config.evaluation(&family, Protocol { test: 4, validation: 2 }).unwrap();
    let r1 = train(&family, &evaluation, &config, 9, |_| {}).unwrap();
    let r2 = train(&family, &evaluation, &config, 9, |_| {}).unwrap();
    assert_eq!((&r1.tables, &r1.curve), (&r2.tables, &r2.curve));
    assert_eq!(r1.test, r2.test);
}

#[test]
fn the_test_set_is_disjoint_from_training_and_validation() {
    let family =
        Family::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../plant/scenes/family.toml"))
            .unwrap();
    let protocol = Protocol::default();
    let mut rng = <rand_pcg::Pcg32 as controller::rand_core::SeedableRng>::seed_from_u64(TEST_SEED);
    let test: Vec<Scene> = (0..protocol.test).map(|_| family.draw(&mut rng)).collect();
    let mut rng = <rand_pcg::Pcg32 as controller::rand_core::SeedableRng>::seed_from_u64(VALIDATION_SEED);
    let validation: Vec<Scene> = (0..protocol.validation).map(|_| family.draw(&mut rng)).collect();
    assert!(validation.iter().all(|v| !test.contains(v)), "validation and test share a scene");
    for seed in 0..20 {
        for scene in training_scenes(&family, seed).unwrap().take(2000) {
            assert!(!test.contains(&scene), "seed {seed} trains on a test scene");
            assert!(test.iter().all(|t| t.bolus_z0 != scene.bolus_z0), "seed {seed}: a test start");
        }
    }
    // The sets the evaluation builds are these draws.
    let random = random_start();
    let evaluation = Evaluation::new(&random, Protocol { test: 5, validation: 3 }).unwrap();
    let mut rng = <rand_pcg::Pcg32 as controller::rand_core::SeedableRng>::seed_from_u64(TEST_SEED);
    let want: Vec<u64> = (0..5).map(|_| random.draw(&mut rng).bolus_z0.to_bits()).collect();
    assert_eq!(starts(&evaluation.test), want);
    assert_eq!(evaluation.validation.starts.len(), 3);
}

#[test]
fn a_short_training_beats_the_untrained_table_on_the_test_set() {
    let mut config = Config::default_config();
    config.episodes = 300;
    let family = random_start();
    let evaluation = config.evaluation(&family, Protocol { test: 16, validation: 4 }).unwrap();
    let run = train(&family, &evaluation, &config, 1, |_| {}).unwrap();
    let untrained =
        evaluation.test.score(run.central().unwrap().space, &hil::learn::FixedTable::new()).unwrap();
    let trained = run.test.shipped;
    assert_eq!(trained.episodes, 16);
    assert!(
        trained.mean_dz > untrained.mean_dz + 1.0,
        "300 episodes: mean dz {} vs untrained {}",
        trained.mean_dz,
        untrained.mean_dz
    );
    assert!(trained.ratio > 0.5, "trained ratio {}", trained.ratio);
    assert!(untrained.propelled_share < trained.propelled_share);
    assert!(
        run.selection.starts_with(
            "the final table (no snapshot chosen): the learner's after a rollout pass on 64 training starts"
        ),
        "{}",
        run.selection
    );
    assert_eq!(run.test.final_table, run.test.shipped, "the final table is shipped");
}

fn cli_train(dir: &Path, extra: &[&str]) -> Value {
    let out = peristalsis()
        .args(["train", "--episodes", "40", "--test-episodes", "4", "--validation-episodes", "2", "--json"])
        .arg("--out")
        .arg(dir)
        .args(extra)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    json(&out.stdout)
}

fn verify(dir: &Path) -> (bool, Value) {
    let out = peristalsis().args(["verify", "--json", "--results"]).arg(dir).output().unwrap();
    (out.status.success(), json(&out.stdout))
}

#[test]
fn verify_passes_a_good_table_and_fails_a_tampered_one() {
    let dir = tempfile::tempdir().unwrap();
    cli_train(dir.path(), &[]);
    let (ok, report) = verify(dir.path());
    assert!(ok, "{report}");
    assert_eq!(report["retrained_table_identical"], true);
    assert_eq!(report["passed"], true);

    let table_path = dir.path().join("q_table.json");
    let good: Value = serde_json::from_str(&std::fs::read_to_string(&table_path).unwrap()).unwrap();
    // Another seed recorded: retraining gives another table.
    let mut t = good.clone();
    t["seed"] = 2.into();
    std::fs::write(&table_path, serde_json::to_string(&t).unwrap()).unwrap();
    let (ok, report) = verify(dir.path());
    assert!(!ok, "a table that retraining does not reproduce passed");
    assert_eq!(report["retrained_table_identical"], false);
    // The f64 reference prefers another window in a visited row (row 0, dwell 1-31 behind: every
    // episode visits it).
    let mut t = good.clone();
    let greedy = t["policy"]["dwell 0 behind"].as_str().unwrap().to_string();
    let other = if greedy == "00000" { 1 } else { 0 };
    let row = t["float_values"][0].as_array_mut().unwrap();
    let best = row.iter().map(|v| v.as_f64().unwrap()).fold(f64::MIN, f64::max);
    row[other] = (best.abs() + 1.0).into();
    std::fs::write(&table_path, serde_json::to_string(&t).unwrap()).unwrap();
    let (ok, report) = verify(dir.path());
    assert!(!ok, "fixed and f64 disagreeing in a visited state passed");
    assert!(
        report["visited_disagreeing"].as_array().unwrap().iter().any(|s| s == "dwell 0 behind"),
        "{report}"
    );
}

#[test]
fn a_table_trained_on_k_s_150_simulates_on_k_s_150() {
    let dir = tempfile::tempdir().unwrap();
    let summary = cli_train(dir.path(), &["--set", "k_s=150", "--fixed-start"]);
    let provenance = &summary["provenance"];
    assert_eq!(provenance["scene"]["k_s"], 150.0);
    assert!(provenance["family"].as_object().unwrap().is_empty(), "--fixed-start: one scene");
    assert_eq!(provenance["crate_version"], env!("CARGO_PKG_VERSION"));
    assert!(!provenance["git_commit"].as_str().unwrap().is_empty());
    let table: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("q_table.json")).unwrap()).unwrap();
    assert_eq!(&table["provenance"], provenance);
    let policy = format!("table:{}", dir.path().join("q_table.json").display());
    let out = peristalsis().args(["simulate", "--json", "--policy", &policy]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let sim = json(&out.stdout);
    assert_eq!(sim["scene"]["k_s"], 150.0, "no flag: the table's scene");
    assert_eq!(
        sim["final_dz"].as_f64().unwrap().to_bits(),
        summary["machine_dz"].as_f64().unwrap().to_bits()
    );
    assert!(out.stderr.is_empty(), "no warning without --set: {}", String::from_utf8_lossy(&out.stderr));
    // A --set on top is applied and printed, with a warning: the table never saw k_s = 100.
    let out =
        peristalsis().args(["simulate", "--json", "--policy", &policy, "--set", "k_s=100"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert_eq!(json(&out.stdout)["scene"]["k_s"], 100.0);
    assert!(
        err.contains("--set k_s=100 applied") && err.contains("warning") && err.contains("k_s = 150"),
        "{err}"
    );
    // A start inside the trained family is no warning: train over random starts, simulate at 4.05.
    let random = tempfile::tempdir().unwrap();
    let summary = cli_train(random.path(), &[]);
    assert_eq!(summary["provenance"]["family"]["bolus_z0"], serde_json::json!([0.0, 8.0]));
    let policy = format!("table:{}", random.path().join("q_table.json").display());
    let out =
        peristalsis().args(["simulate", "--policy", &policy, "--set", "bolus_z0=4.05"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && !err.contains("warning"), "{err}");
}

/// `peristalsis optimum` (issue 24): the ceiling is the best policy found on validation, no start
/// ends below where it began, it is scored on the test set, and a table's share is its test ratio
/// over the ceiling's. Small sets, one pass: the command, not the study.
#[test]
fn optimum_searches_on_validation_and_reports_on_test() {
    let dir = std::env::temp_dir().join(format!("peristalsis-optimum-{}", std::process::id()));
    // `train` (text) prints the ceiling near its table (a climb from the shipped table on its
    // validation set, 4 episodes here) and writes it into summary.json.
    let train = peristalsis()
        .args(["train", "--episodes", "300", "--validation-episodes", "4", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(train.status.success(), "{}", String::from_utf8_lossy(&train.stderr));
    let stdout = String::from_utf8_lossy(&train.stdout);
    let line = stdout.lines().find(|l| l.starts_with("ceiling ")).unwrap_or_else(|| panic!("{stdout}"));
    let ceiling: f64 = line.split_whitespace().nth(2).unwrap().parse().unwrap();
    assert!(ceiling > 0.5 && line.contains("of it"), "{line}");
    let summary = json(&std::fs::read(dir.join("summary.json")).unwrap());
    let c = &summary["ceiling"];
    let top = c["test"]["ratio"].as_f64().unwrap();
    assert!(c["status"] == "found" && (top - ceiling).abs() < 1e-4, "{c}");
    let shipped = summary["test"]["shipped"]["ratio"].as_f64().unwrap();
    assert_eq!(c["share"].as_f64(), Some(shipped / top));
    let verify = peristalsis().args(["verify", "--results"]).arg(&dir).output().unwrap();
    assert!(
        verify.status.success(),
        "verify --results reads it: {}",
        String::from_utf8_lossy(&verify.stderr)
    );
    // An older summary.json, from before the ceiling, still passes.
    let mut older = summary.clone();
    older.as_object_mut().unwrap().remove("ceiling");
    std::fs::write(dir.join("summary.json"), serde_json::to_vec_pretty(&older).unwrap()).unwrap();
    let verify = peristalsis().args(["verify", "--results"]).arg(&dir).output().unwrap();
    assert!(verify.status.success(), "an older summary: {}", String::from_utf8_lossy(&verify.stderr));
    let args = ["optimum", "--validation-episodes", "6", "--test-episodes", "5", "--random-starts", "1"];
    let out = peristalsis()
        .args(args)
        .args(["--passes", "1", "--json", "--table"])
        .arg(dir.join("q_table.json"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r = json(&out.stdout);
    assert_eq!((r["validation_episodes"].as_u64(), r["test_episodes"].as_u64()), (Some(6), Some(5)));
    let climbs = r["optimum"]["climbs"].as_array().unwrap();
    let names: Vec<&str> = climbs.iter().map(|c| c["start"].as_str().unwrap()).collect();
    assert_eq!(names, ["table", "human", "random 1"]);
    let best = climbs.iter().map(|c| c["validation_ratio"].as_f64().unwrap()).fold(f64::MIN, f64::max);
    for c in climbs {
        assert!(c["validation_ratio"].as_f64() >= c["start_validation_ratio"].as_f64(), "{c}");
    }
    let chosen = climbs.iter().find(|c| c["validation_ratio"].as_f64() == Some(best)).unwrap();
    assert_eq!(r["optimum"]["windows"], chosen["windows"], "the ceiling is the best on validation");
    assert_eq!(r["optimum"]["test"]["episodes"], 5);
    let share = r["share_of_ceiling"].as_f64().unwrap();
    let ratio = r["table_test"]["ratio"].as_f64().unwrap() / r["optimum"]["test"]["ratio"].as_f64().unwrap();
    assert_eq!(share, ratio);
    // The exhaustive search (one searched row) runs one start whatever the starts: the bar counts 1.
    let small = peristalsis()
        .args(["optimum", "--state", "shared", "--validation-episodes", "2", "--test-episodes", "2"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&small.stdout);
    assert!(small.status.success() && text.contains("every policy tried"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The guard (issue 24): a space past `NEAR_TABLE_MAX_ROWS` searched rows (the paper's, 20) gets
/// no climb in `train`; its summary, `--json` and text say so and name the command. Fast: no
/// search runs.
#[test]
fn train_skips_the_ceiling_of_a_large_space_and_names_the_command() {
    let dir = std::env::temp_dir().join(format!("peristalsis-guard-{}", std::process::id()));
    let args = ["train", "--config", "paper", "--episodes", "20", "--set", "k_s=200"];
    let out = peristalsis().args(args).args(["--json", "--out"]).arg(&dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let c = json(&out.stdout)["ceiling"].clone();
    assert_eq!(
        (c["status"].as_str(), c["rows"].as_u64(), c["limit"].as_u64()),
        (Some("skipped"), Some(20), Some(8))
    );
    let command = c["command"].as_str().unwrap();
    let table = dir.join("q_table.json");
    let want = format!("peristalsis optimum --table {} --set k_s=200 --validation-episodes 16 --test-episodes 64 --random-starts 0", table.display());
    assert_eq!(command, want);
    assert_eq!(json(&std::fs::read(dir.join("summary.json")).unwrap())["ceiling"], c);
    let text = peristalsis().args(args).arg("--out").arg(&dir).output().unwrap();
    let stdout = String::from_utf8_lossy(&text.stdout);
    let line = stdout.lines().find(|l| l.starts_with("ceiling ")).unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        line.contains("not searched") && line.contains("20 searched rows") && line.contains(command),
        "{line}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
