//! Training, export and verify: determinism, bad table files, the CLI.

use assert_cmd::Command;
use hil::learn::{train, Config, ConfigError, Evaluation, Protocol, StateKind};
use hil::table::TableFile;
use plant::{Family, Scene};
use serde_json::Value;
use std::path::Path;

/// A short training run (few episodes: these tests check plumbing, not learning).
fn short(name: &str, episodes: u32) -> Config {
    let mut c = Config::named(name).unwrap();
    c.episodes = episodes;
    c
}

/// The paper's one scene (fixed start), its evaluation sets (one episode each).
fn paper() -> (Family, Evaluation) {
    let family = Family::fixed(Scene::default());
    let evaluation = Evaluation::new(&family, Protocol::default()).unwrap();
    (family, evaluation)
}

fn peristalsis() -> Command {
    Command::cargo_bin("peristalsis").unwrap()
}

fn json(out: &[u8]) -> Value {
    serde_json::from_slice(out).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(out)))
}

#[test]
fn a_seed_fully_determines_a_training_run() {
    let (family, evaluation) = paper();
    for config in [short("invariant", 12), short("invariant-dwell", 12), short("paper", 12)] {
        let a = train(&family, &evaluation, &config, 7, |_| {}).unwrap();
        let b = train(&family, &evaluation, &config, 7, |_| {}).unwrap();
        let c = train(&family, &evaluation, &config, 8, |_| {}).unwrap();
        assert_eq!(a.curve, b.curve, "{}: same seed, same curve", config.name);
        assert_eq!(
            a.central().unwrap().fixed,
            b.central().unwrap().fixed,
            "{}: same seed, same fixed table",
            config.name
        );
        assert_eq!(a.central().unwrap().float, b.central().unwrap().float);
        assert_eq!(a.machine_dz.to_bits(), b.machine_dz.to_bits());
        assert_ne!(a.curve, c.curve, "{}: another seed explores differently", config.name);
        assert_ne!(a.central().unwrap().fixed, c.central().unwrap().fixed);
        assert_eq!(a.curve.len(), 12);
        assert!(a.human_dz > 9.0, "human window moves the bolus over a period: {}", a.human_dz);
    }
}

#[test]
fn schedules_and_state_spellings() {
    let c = short("paper", 100);
    assert_eq!(c.epsilon(0), controller::Epsilon::ONE);
    assert_eq!(c.epsilon(40).to_f64(), 0.5);
    assert_eq!(c.epsilon(80), controller::Epsilon::ZERO);
    assert_eq!((c.alpha_at(0), c.alpha_at(99)), (0.8, 0.8));
    let s = short("invariant-dwell", 101);
    assert!((s.alpha_at(50) - 0.5 * (s.alpha + s.alpha_end)).abs() < 1e-12);
    for text in ["paper", "dwell:2,8", "shared", "shared:4,12"] {
        assert_eq!(StateKind::parse(text).unwrap().to_string(), text);
    }
    assert!(StateKind::parse("ring").is_err() && StateKind::parse("dwell:2,x").is_err());
    let mut bad = short("invariant-dwell", 10);
    bad.state = StateKind::Shared { edges: vec![8, 2] };
    let err = bad.validate(20).unwrap_err();
    assert!(matches!(err, ConfigError::StateSpace { rings: 20, .. }), "{err:?}");
    assert!(err.to_string().contains("not a valid state space"));
    bad.state = StateKind::Paper;
    bad.alpha = 0.0;
    assert!(matches!(bad.validate(20), Err(ConfigError::Range { key: "alpha", .. })));
    bad.alpha = 0.5;
    bad.decay = 1.5;
    let err = bad.validate(20).unwrap_err();
    assert!(matches!(err, ConfigError::Range { key: "decay", .. }), "{err:?}");
    assert!(err.to_string().contains("decay 1.5: must be in [0, 1]"), "{err}");
    assert_eq!(Config::default_config().name, hil::learn::config_names()[0]);
    assert!(CONFIG_NAMES_KNOWN());
}

#[allow(non_snake_case)]
fn CONFIG_NAMES_KNOWN() -> bool {
    hil::learn::config_names().iter().all(|n| Config::named(n).is_some_and(|c| c.validate(20).is_ok()))
}

/// Trains through the CLI into `dir` and returns the summary.
fn cli_train(dir: &Path, extra: &[&str]) -> Value {
    let out = peristalsis()
        .args(["train", "--episodes", "16", "--seed", "3", "--json", "--out"])
        .arg(dir)
        .args(extra)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    json(&out.stdout)
}

#[test]
fn train_simulate_and_verify_through_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let summary = cli_train(dir.path(), &["--config", "invariant-dwell"]);
    for file in ["learning_curve.csv", "learning_curve.svg", "q_table.json", "q_table.rs", "summary.json"] {
        assert!(dir.path().join(file).is_file(), "{file} written");
    }
    assert_eq!(summary["config"], "invariant-dwell");
    assert_eq!(summary["seed"], 3);
    let (machine, human) = (summary["machine_dz"].as_f64().unwrap(), summary["human_dz"].as_f64().unwrap());
    assert!((summary["ratio"].as_f64().unwrap() - machine / human).abs() < 1e-12);
    let policy = summary["policy"].as_object().unwrap();
    assert!(policy.contains_key("none") && policy.contains_key("dwell 0"));
    assert!(policy.values().all(|w| controller::Window::parse(w.as_str().unwrap()).is_ok()));
    let csv = std::fs::read_to_string(dir.path().join("learning_curve.csv")).unwrap();
    assert_eq!(csv.lines().count(), 17, "header + one line per episode");
    assert!(std::fs::read_to_string(dir.path().join("learning_curve.svg")).unwrap().contains("<svg"));

    // The exported table, run greedily by `simulate`, moves the bolus exactly as far.
    let table = dir.path().join("q_table.json");
    let out = peristalsis()
        .args(["simulate", "--json", "--policy"])
        .arg(format!("table:{}", table.display()))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(json(&out.stdout)["final_dz"].as_f64().unwrap().to_bits(), machine.to_bits());

    // verify on the results dir: retrains identically, and both checks report.
    let out = peristalsis().args(["verify", "--json", "--results"]).arg(dir.path()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v = json(&out.stdout);
    assert_eq!(v["retrained_table_identical"], true);
    let check = &v["table_check"];
    assert_eq!(check["states"].as_array().unwrap().len(), policy.len());
    assert!(check["agreeing"].as_u64().unwrap() >= 1);
    let lockstep = v["lockstep"].as_array().unwrap();
    assert_eq!(lockstep.last().unwrap()["episode"], 16);
    assert!(lockstep.iter().all(|l| l["max_q_difference"].as_f64().unwrap() < 1e-3));
    let out = peristalsis().args(["verify", "--results"]).arg(dir.path()).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("(1) exported const table") && text.contains("(2) lockstep"), "{text}");
}

#[test]
fn seed_study_through_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let out = peristalsis()
        .args([
            "train",
            "--config",
            "paper",
            "--episodes",
            "6",
            "--seeds",
            "3",
            "--threads",
            "2",
            "--json",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let study = json(&out.stdout);
    let seeds = study["seeds"].as_array().unwrap();
    assert_eq!(seeds.iter().map(|s| s["seed"].as_u64().unwrap()).collect::<Vec<_>>(), [1, 2, 3]);
    let mut ratios: Vec<f64> = seeds.iter().map(|s| s["ratio"].as_f64().unwrap()).collect();
    ratios.sort_by(f64::total_cmp);
    assert_eq!(study["median"].as_f64().unwrap(), ratios[1]);
    // Three seeds: floor(3 / 4) = 0 dropped each side, the IQM is their mean, inside its interval.
    let iqm = study["iqm"].as_f64().unwrap();
    assert!((iqm - ratios.iter().sum::<f64>() / 3.0).abs() < 1e-12);
    let (lo, hi) = (study["iqm_interval"][0].as_f64().unwrap(), study["iqm_interval"][1].as_f64().unwrap());
    assert!(ratios[0] <= lo && lo <= iqm && iqm <= hi && hi <= ratios[2], "[{lo}, {hi}] around {iqm}");
    assert_eq!(study["config"]["name"], "paper");
    for file in [
        "seed_study.json",
        "seed_study.md",
        "learning_curve_seeds.csv",
        "learning_curve_seeds.svg",
        "seed-2/q_table.json",
        "seed-1/map.svg",
        "seed-3/map.svg",
        "map_human.svg",
    ] {
        assert!(dir.path().join(file).is_file(), "{file} written");
    }
    // Each seed's map is of its own table (named in the title), the human window's once.
    let map = std::fs::read_to_string(dir.path().join("seed-3/map.svg")).unwrap();
    assert!(map.contains("seed 3") && !map.contains("seed 1"), "seed 3's map");
    let md = std::fs::read_to_string(dir.path().join("seed_study.md")).unwrap();
    assert!(md.contains("| seed | test ratio | mean dz | worst dz | propelled |") && md.contains("median"));
    assert!(md.contains("IQM ") && md.contains("95% bootstrap interval over seeds"));
    // A study's seed is the same run as training that seed alone.
    let one = tempfile::tempdir().unwrap();
    let out = peristalsis()
        .args(["train", "--config", "paper", "--episodes", "6", "--seed", "2", "--json", "--out"])
        .arg(one.path())
        .output()
        .unwrap();
    let alone = json(&out.stdout);
    assert_eq!(alone["test"]["shipped"]["ratio"], seeds[1]["ratio"]);
    // The wave metrics: per policy in the study, per run in each summary, the same run alike.
    let waves = &study["motility"];
    assert_eq!(waves["learned"]["episodes"], 3);
    assert_eq!(waves["human"]["episodes"], 1);
    assert!(waves["human"]["front_velocity"].as_f64().unwrap() > 0.0, "{waves}");
    let seed_2 = json(&std::fs::read(dir.path().join("seed-2/summary.json")).unwrap());
    assert_eq!(seed_2["motility"], alone["motility"]);
    assert_eq!(alone["motility"]["human"]["front_velocity"], waves["human"]["front_velocity"]);
    assert!(md.contains("wave metrics on the first test start"), "{md}");
    // The paper's space has 20 searched rows: the study's ceiling is skipped, saying how to get it.
    let ceiling = &study["ceiling"];
    assert_eq!(
        (ceiling["status"].as_str(), ceiling["rows"].as_u64()),
        (Some("skipped"), Some(20)),
        "{ceiling}"
    );
    let command = ceiling["command"].as_str().unwrap();
    assert!(command.starts_with("peristalsis optimum --table ") && command.contains("seed-"), "{command}");
    assert!(md.contains("not searched") && md.contains(command), "{md}");
    // The IQM over (seed, episode) pairs, in its interval; the per-episode ratios average to
    // each seed's ratio; the profile is drawn.
    let file = json(&std::fs::read(dir.path().join("seed_study.json")).unwrap());
    let episodes = file["episode_ratios"].as_array().unwrap();
    assert_eq!(episodes.len(), 3);
    for (e, s) in episodes.iter().zip(seeds) {
        let e: Vec<f64> = e.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert_eq!(e.len() as u64, study["test_episodes"].as_u64().unwrap());
        let mean = e.iter().sum::<f64>() / e.len() as f64;
        assert!((mean - s["ratio"].as_f64().unwrap()).abs() < 1e-9, "{mean} vs {}", s["ratio"]);
    }
    let pairs = study["iqm_pairs"].as_f64().unwrap();
    let (lo, hi) =
        (study["iqm_pairs_interval"][0].as_f64().unwrap(), study["iqm_pairs_interval"][1].as_f64().unwrap());
    assert!(lo <= pairs && pairs <= hi, "[{lo}, {hi}] around {pairs}");
    assert!(md.contains("stratified bootstrap") && dir.path().join("profile.svg").is_file());
}

/// A study of a small space (`invariant`: one searched row) searches its ceiling once, from the
/// seed table best on validation, and gives every seed its share of it.
#[test]
fn a_small_space_study_reports_its_ceiling_and_each_seeds_share() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["train", "--config", "invariant", "--episodes", "6", "--seeds", "2", "--threads", "2"];
    let out = peristalsis()
        .args(args)
        .args(["--validation-episodes", "4", "--test-episodes", "4", "--json", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let study = json(&out.stdout);
    let ceiling = &study["ceiling"];
    assert_eq!(ceiling["status"], "found", "{ceiling}");
    assert_eq!(ceiling["test"]["episodes"], 4);
    assert!([1, 2].contains(&study["ceiling_start_seed"].as_u64().unwrap()));
    let top = ceiling["test"]["ratio"].as_f64().unwrap();
    for s in study["seeds"].as_array().unwrap() {
        assert_eq!(s["share_of_ceiling"].as_f64().unwrap(), s["ratio"].as_f64().unwrap() / top);
    }
    let md = std::fs::read_to_string(dir.path().join("seed_study.md")).unwrap();
    assert!(md.contains("share of the ceiling per seed: 1 "), "{md}");
}

/// Writes a variant of a trained `q_table.json` and runs `simulate` on it.
fn simulate_table(dir: &Path, table: &Value, extra: &[&str]) -> (bool, String) {
    let path = dir.join("bad.json");
    std::fs::write(&path, serde_json::to_string(table).unwrap()).unwrap();
    let out = peristalsis()
        .args(["simulate", "--policy"])
        .arg(format!("table:{}", path.display()))
        .args(extra)
        .output()
        .unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn a_table_that_does_not_fit_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let (family, evaluation) = paper();
    let run = train(&family, &evaluation, &short("paper", 3), 1, |_| {}).unwrap();
    let file = TableFile::new(&run.config, run.seed, &family, 20, &run.tables);
    let good = serde_json::to_value(&file).unwrap();
    assert!(simulate_table(dir.path(), &good, &[]).0);
    type Edit = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(Edit, &[&str], &str)> = vec![
        (Box::new(|_| {}), &["--set", "rings=16"], "trained on 20 rings, the scene has 16"),
        (Box::new(|t| t["window_len"] = 4.into()), &[], "window of 4 rings"),
        (Box::new(|t| t["format"] = "I16F16".into()), &[], "value format I16F16"),
        (Box::new(|t| t["frac_bits"] = 16.into()), &[], "16 fractional bits"),
        (
            Box::new(|t| {
                t["bits"].as_array_mut().unwrap().pop();
            }),
            &[],
            "bits: 20 rows, expected 21",
        ),
        (
            Box::new(|t| {
                t["bits"][4].as_array_mut().unwrap().pop();
            }),
            &[],
            "bits: row 4 has 31 values",
        ),
        (
            Box::new(|t| t["float_values"][2][3] = Value::Null),
            &[],
            "float_values at state 2 (ring 2), action 11000: null/NaN",
        ),
        (Box::new(|t| t["values"][0][0] = 0.5.into()), &[], "is not bits"),
        (Box::new(|t| t["states"][0] = "ring zero".into()), &[], "states:"),
        (
            Box::new(|t| t["state"] = serde_json::json!({"kind": "shared", "edges": [2]})),
            &[],
            "states: 21 names listed",
        ),
        (
            Box::new(|t| {
                t.as_object_mut().unwrap().remove("bits");
            }),
            &[],
            "missing field `bits`",
        ),
    ];
    for (edit, extra, want) in cases {
        let mut t = good.clone();
        edit(&mut t);
        let (ok, err) = simulate_table(dir.path(), &t, extra);
        assert!(!ok, "accepted a bad table (want: {want})");
        assert!(err.contains(want), "error should say `{want}`, said: {err}");
    }
    let out =
        peristalsis().args(["simulate", "--policy", "table:/nonexistent/q_table.json"]).output().unwrap();
    assert!(
        !out.status.success() && String::from_utf8_lossy(&out.stderr).contains("/nonexistent/q_table.json")
    );
    std::fs::write(dir.path().join("nan.json"), "{\"format\": NaN}").unwrap();
    let out = peristalsis()
        .args(["simulate", "--policy"])
        .arg(format!("table:{}", dir.path().join("nan.json").display()))
        .output()
        .unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("not a q_table.json"));
}

/// A family's fault draws reach training, its test set and the table's
/// provenance: every path that rebuilds the family (the learner's sensor,
/// `--set`) keeps them, so the faulty family's human window is not the
/// healthy one's on the same starts.
#[test]
fn a_faulty_family_trains_and_tests_with_its_faults() {
    let root = env!("CARGO_MANIFEST_DIR");
    let faulty = format!("{root}/../plant/scenes/faulty.toml");
    let run = |scene: &[&str], dir: &Path| {
        let out = peristalsis()
            .args(["train", "--episodes", "20", "--json", "--out", dir.to_str().unwrap()])
            .args(scene)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        json(&out.stdout)
    };
    let tmp = tempfile::tempdir().unwrap();
    let sick = run(&["--scene", &faulty, "--set", "k_s=100"], &tmp.path().join("sick"));
    let healthy = run(&[], &tmp.path().join("healthy"));
    assert_ne!(
        sick["test"]["shipped"]["human_mean_dz"], healthy["test"]["shipped"]["human_mean_dz"],
        "the faults reach the test set"
    );
    assert!(sick["test"]["shipped"]["human_mean_dz"].is_f64());
    let table = TableFile::read(&tmp.path().join("sick/q_table.json")).unwrap();
    let provenance = table.provenance.unwrap();
    assert_eq!(provenance.faults.len(), 2, "the provenance keeps the fault draws");
    assert_eq!(provenance.family().unwrap().fault_draws(), provenance.faults.as_slice());
}

/// The rollout pass (setting `rollouts`) runs after the same learning episodes, writes its
/// choice into the fixed table and its f64 twin alike (each row keeps its values, at most two of
/// them swapped, and both agree on every greedy window), scores its choice at least as well as
/// the learned policy on its own starts, and is determined by the seed.
#[test]
fn a_rollout_pass_keeps_the_learning_and_writes_its_choice_into_both_tables() {
    let family = Family::random_start(Scene::default());
    let plain = short("segment-sarsa-visits-side-08", 150);
    let evaluation = plain.evaluation(&family, Protocol { test: 2, validation: 2 }).unwrap();
    let mut config = plain.clone();
    config.rollouts = 4;
    let a = train(&family, &evaluation, &config, 5, |_| {}).unwrap();
    let b = train(&family, &evaluation, &config, 5, |_| {}).unwrap();
    let learned = train(&family, &evaluation, &plain, 5, |_| {}).unwrap();
    assert_eq!(a.tables, b.tables, "a seed determines the pass");
    assert_eq!(a.curve, learned.curve, "the same learning episodes");
    let rollout = a.rollout.as_ref().expect("a rollout report");
    assert!(learned.rollout.is_none() && rollout.starts == 4 && rollout.evaluations > 31, "{rollout:?}");
    assert!(rollout.ratio.1 >= rollout.ratio.0, "never worse on its starts: {rollout:?}");
    assert!(a.selection.contains("a rollout pass on 4 training starts"), "{}", a.selection);
    let (c, l) = (a.central().unwrap(), learned.central().unwrap());
    let mut changed = 0;
    for row in 0..c.space.count() {
        assert_eq!(c.fixed.greedy(row), c.float.greedy(row), "row {row}: fixed and f64 agree");
        let values = |t: &controller::QTable<f64, { controller::MAX_STATES }>| {
            let mut v: Vec<u64> = t.row(row).unwrap().iter().map(|x| x.to_bits()).collect();
            v.sort_unstable();
            v
        };
        let differ = (0..controller::ACTIONS)
            .filter(|&w| c.float.row(row).unwrap()[w] != l.float.row(row).unwrap()[w])
            .count();
        assert!(differ == 0 || differ == 2, "row {row}: {differ} values moved");
        if differ == 2 {
            assert_eq!(values(&c.float), values(&l.float), "row {row}: a swap, no new value");
            changed += 1;
        }
    }
    assert_eq!(changed, rollout.changed.len(), "{rollout:?}");
}

/// A local table's pass over every visited node row (`rollout_rows = visited`): fixed and f64
/// agree on every node's greedy muscle, and the pass scores no worse on its starts.
#[test]
fn a_rollout_pass_over_every_visited_node_row_keeps_both_tables_agreeing() {
    let family = Family::random_start(Scene::default());
    let mut config = short("local", 100);
    (config.evaluations, config.rollouts, config.rollout_rows) = (0, 4, hil::learn::RolloutRows::Visited);
    let evaluation = config.evaluation(&family, Protocol { test: 2, validation: 2 }).unwrap();
    let run = train(&family, &evaluation, &config, 2, |_| {}).unwrap();
    let rollout = run.rollout.as_ref().expect("a rollout report");
    assert!(rollout.ratio.1 >= rollout.ratio.0 && rollout.evaluations > 4, "{rollout:?}");
    let hil::learn::Tables::Local(l) = &run.tables else { panic!("a local table") };
    for row in 0..l.space.count() {
        assert_eq!(l.fixed.greedy_index(row), l.float.greedy_index(row), "row {row}");
    }
}
