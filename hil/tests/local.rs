//! The local controller (issue 22): a node in every ring on one shared table.
//!
//! - Converted from any central shared policy, the nodes act as the central table bit for bit in
//!   the closed loop (every window in every row of the side and the dwell space, and the shipped
//!   table), so the local space expresses every central window policy.
//! - A local table trained on the paper's 20-ring tube runs on 100 rings and on two boluses.
//! - Training is determined by its seed; fixed point and f64 agree in every visited node row.
//! - A local table where a central one is wanted (or the reverse) is a clear error.

use controller::{ActuatorWord, NodeSpace, StateSpace, Window};
use hil::learn::{Config, ControllerKind, Greedy, NodeGreedy, Protocol, Tables, TrainError};
use hil::run_episode;
use hil::table::TableFile;
use plant::{Family, Oesophagus, Scene};

/// Every step's actuator word and the bolus's z, bit for bit.
fn trajectory<C: hil::BusController<Error = plant::BlowUp>>(
    start: &Oesophagus,
    controller: &mut C,
) -> Vec<(ActuatorWord, u64)> {
    let mut plant = start.clone();
    let mut out = Vec::new();
    run_episode(&mut plant, controller, |m| {
        out.push((m.actuator(), m.plant.bolus_position().z.to_bits()));
    })
    .unwrap();
    out
}

fn central_table(space: StateSpace, windows: &[Window]) -> hil::learn::FixedTable {
    let mut values = [[controller::DefaultFixed::ZERO; 32]; controller::MAX_STATES];
    for (row, w) in windows.iter().enumerate() {
        values[row][w.index()] = controller::DefaultFixed::from_num(1);
    }
    assert!(space.count() <= windows.len());
    controller::QTable::from_values(values)
}

/// All 32 windows in every row of the default side space and of the dwell space: the converted
/// nodes give the central controller's trajectory bit for bit, from a start where the bolus
/// moves (so every row is reached) and one from rest.
#[test]
fn converted_central_tables_give_identical_trajectories() {
    let starts: Vec<Oesophagus> = ["bolus_z0=4.2", "bolus_z0=6.3"]
        .iter()
        .map(|o| {
            Oesophagus::new(&Scene::default().with_override(o).unwrap().with_override("sensor=side").unwrap())
                .unwrap()
        })
        .collect();
    let mut episodes = 0;
    for space in [StateSpace::shared_side(20, &[32]).unwrap(), StateSpace::shared(20, &[2, 8, 32]).unwrap()] {
        let nodes = NodeSpace::new(space).unwrap();
        for row in 0..space.none_index() {
            for w in 0..Window::COUNT {
                let mut windows = vec![Window::HUMAN; space.count()];
                windows[row] = Window::from_index(w).unwrap();
                let table = central_table(space, &windows);
                for start in &starts {
                    let central = trajectory(start, &mut Greedy::new(space, &table).unwrap());
                    let local = trajectory(start, &mut NodeGreedy::from_central(nodes, &windows).unwrap());
                    assert_eq!(central, local, "{space:?} row {row} window {w}");
                    episodes += 1;
                }
            }
        }
    }
    assert_eq!(episodes, 2 * 32 * (4 + 4));
}

/// The shipped firmware table (the default learner's), converted, runs as it does centrally.
#[test]
fn the_shipped_table_converted_runs_identically() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("firmware/table/q_table.json");
    let file = TableFile::read(&dir).unwrap();
    let Tables::Central(c) = file.load_tables(file.rings).unwrap() else { panic!("a central table") };
    let windows: Vec<Window> = (0..c.space.count()).map(|s| c.fixed.greedy(s).unwrap()).collect();
    let nodes = NodeSpace::new(c.space).unwrap();
    let scene = file.config.sensed(Scene::default());
    for z0 in [0.0, 2.9, 4.2, 7.7] {
        let start = Oesophagus::new(&scene.with_override(&format!("bolus_z0={z0}")).unwrap()).unwrap();
        let central = trajectory(&start, &mut Greedy::new(c.space, &c.fixed).unwrap());
        let local = trajectory(&start, &mut NodeGreedy::from_central(nodes, &windows).unwrap());
        assert_eq!(central, local, "z0 {z0}");
    }
}

fn local_config(episodes: u32) -> Config {
    let mut c = Config::default_config();
    c.controller = ControllerKind::Local;
    c.episodes = episodes;
    c
}

/// A short local run on the paper scene with random starts.
fn short_run(seed: u64, episodes: u32) -> hil::learn::Run {
    let family = Family::random_start(Scene::default());
    let config = local_config(episodes);
    let evaluation = config.evaluation(&family, Protocol { test: 4, validation: 2 }).unwrap();
    hil::learn::train(&family, &evaluation, &config, seed, |_| {}).unwrap()
}

/// A seed fully determines a local run; another seed gives another table. Fixed point and f64
/// pick the same muscle in every node row the run visited.
#[test]
fn local_training_is_determined_by_its_seed_and_fixed_follows_f64() {
    let (a, b, c) = (short_run(1, 300), short_run(1, 300), short_run(2, 300));
    assert_eq!(a.tables, b.tables, "same seed, same node tables");
    assert_eq!(a.curve, b.curve);
    assert!(!a.tables.same_fixed(&c.tables), "another seed, another table");
    let check = hil::learn::verify::check_tables(&a.tables);
    let names = a.tables.state_names();
    let visited: Vec<&String> = names.iter().zip(&a.visits).filter(|(_, &v)| v > 0).map(|(n, _)| n).collect();
    assert!(visited.len() >= 10, "only {} node rows visited", visited.len());
    for name in &visited {
        assert!(!check.disagreeing.contains(name), "fixed and f64 disagree in visited row {name}");
    }
    assert!(a.lockstep.last().unwrap().max_q_difference < 1e-4);
}

/// A table trained on the 20-ring tube runs on the 100-ring, three-bolus tube, and through
/// `simulate --policy table:FILE`, which says it runs on another length; a central build
/// (`load`) refuses it clearly, and so does a local run started from a central table.
#[test]
fn a_twenty_ring_local_table_runs_on_a_hundred_rings() {
    let run = short_run(1, 200);
    let family = Family::random_start(Scene::default());
    let file = TableFile::new(&run.config, run.seed, &family, 20, &run.tables);
    let long = Scene::from_file(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../plant/scenes/long-tube.toml"),
    )
    .unwrap();
    assert_eq!((long.rings, long.bolus.len()), (100, 3));
    let tables = file.load_tables(100).unwrap();
    let start = Oesophagus::new(&file.config.sensed(long.clone())).unwrap();
    let dz = tables.greedy_dz(&start).unwrap();
    assert!(dz.is_finite());
    // A central build refuses it by name.
    let err = file.load(20).unwrap_err();
    assert_eq!(err.to_string(), "a local table (controller = \"local\"); this takes a central one");
    // The command line: the length difference is printed.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("q_table.json");
    std::fs::write(&path, serde_json::to_string(&file).unwrap()).unwrap();
    let out = assert_cmd::Command::cargo_bin("peristalsis")
        .unwrap()
        .args(["simulate", "--scene"])
        .arg(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../plant/scenes/long-tube.toml"))
        .arg("--policy")
        .arg(format!("table:{}", path.display()))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("trained on 20 rings, run on 100"), "{text}");
    // Training a local controller from a central table is refused, naming both.
    let mut two = Config::default_config();
    two.episodes = 2;
    let fixed = Family::fixed(Scene::default());
    let central_evaluation = two.evaluation(&fixed, Protocol { test: 1, validation: 1 }).unwrap();
    let central = hil::learn::train(&fixed, &central_evaluation, &two, 1, |_| {}).unwrap();
    let evaluation = local_config(2).evaluation(&family, Protocol { test: 1, validation: 1 }).unwrap();
    let err =
        hil::learn::train_from(&family, &evaluation, &local_config(2), 1, Some(&central.tables), |_| {})
            .unwrap_err();
    assert!(matches!(err, TrainError::InitKind { .. }), "{err:?}");
    assert_eq!(
        err.to_string(),
        "the starting table is a central table; the configuration trains a local controller (controller = \"local\")"
    );
}

/// The nodes of a local table keep every bolus of a two-bolus tube moving: a table trained on
/// the paper's tube (one bolus, `"max"`), run on 40 rings with two boluses under `"peaks"`.
#[test]
fn a_trained_local_table_propels_two_boluses() {
    let run = short_run(1, 3000);
    let scene = Scene::from_toml_str(
        "rings = 40\nlength = 16.0\nsensing = \"peaks\"\n\
         [[bolus]]\ndiameter = 2.5\nmass = 12.0\nz0 = 3.4\n\
         [[bolus]]\ndiameter = 2.5\nmass = 12.0\nz0 = 11.4\n",
    )
    .unwrap();
    let scene = run.config.sensed(scene);
    let Tables::Local(local) = &run.tables else { panic!("a local run") };
    let mut plant = Oesophagus::new(&scene).unwrap();
    let z0: Vec<f64> = (0..2).map(|i| plant.bolus_z_of(i)).collect();
    let mut nodes = NodeGreedy::new(local.space, &local.fixed, scene.rings).unwrap();
    let summary = run_episode(&mut plant, &mut nodes, |_| {}).unwrap();
    assert!(summary.max_firing >= 2, "both boluses fire: {}", summary.max_firing);
    for (i, z) in z0.iter().enumerate() {
        let dz = plant.bolus_z_of(i) - z;
        assert!(dz >= hil::learn::eval::PROPELLED_DZ, "bolus {i} moved {dz}");
    }
}

/// A local controller needs a shared state on at least 5 rings and takes no central hold.
#[test]
fn local_settings_that_cannot_work_are_refused() {
    let mut c = local_config(10);
    c.state = hil::learn::StateKind::parse("paper").unwrap();
    assert_eq!(
        c.nodes(20).unwrap_err().to_string(),
        "controller local: state paper on 20 rings has no node space (the nodes read a shared state, shared:EDGES or side:EDGES, on a tube of at least 5 rings)"
    );
    let mut c = local_config(10);
    c.update = hil::learn::Update::OneStep;
    c.hold = 1;
    assert!(c.nodes(20).unwrap_err().to_string().starts_with("controller local: hold 1"));
    assert!(local_config(10).nodes(4).is_err());
}

/// `q_policy.rs` of a local table compiles alone and gives the controller's node rows and the
/// table's greedy muscles for every pattern, dwell and side.
#[test]
fn the_local_q_policy_rs_is_the_node_rule() {
    let run = short_run(3, 300);
    let Tables::Local(local) = &run.tables else { panic!("a local run") };
    let file =
        TableFile::new(&run.config, run.seed, &Family::random_start(Scene::default()), 20, &run.tables);
    let source = file.node_policy_source(local);
    assert!(!source.contains("controller::"), "q_policy.rs names no crate");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("q_policy.rs"), &source).unwrap();
    std::fs::write(
        dir.path().join("main.rs"),
        "include!(\"q_policy.rs\");\nfn main() {\n    for pattern in 0..32u32 {\n        for dwell in 1..=40u16 {\n            \
         for ahead in [false, true] {\n                let row = row(pattern, dwell, ahead);\n                \
         println!(\"{pattern} {dwell} {ahead} {row} {} {}\", CONTRACT[row], if pattern == 0 { 0 } else { nearest(pattern) });\n            \
         }\n        }\n    }\n}\n",
    )
    .unwrap();
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let bin = dir.path().join("policy");
    let out = std::process::Command::new(&rustc)
        .args(["--edition", "2021", "-D", "warnings", "-o"])
        .arg(&bin)
        .arg(dir.path().join("main.rs"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "q_policy.rs does not compile alone:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines = String::from_utf8(std::process::Command::new(&bin).output().unwrap().stdout).unwrap();
    let space = local.space;
    let mut count = 0;
    for line in lines.lines() {
        let f: Vec<&str> = line.split(' ').collect();
        let (pattern, dwell, ahead): (u32, u16, bool) =
            (f[0].parse().unwrap(), f[1].parse().unwrap(), f[2] == "true");
        let side = if ahead { controller::Side::Ahead } else { controller::Side::Behind };
        let want = space.row(pattern, space.central().bucket(dwell), side).unwrap();
        assert_eq!(f[3].parse::<usize>().unwrap(), want, "{line}");
        let greedy = local.fixed.greedy_index(want).unwrap() == 1;
        assert_eq!(f[4] == "true", greedy, "{line}");
        if pattern != 0 {
            let nearest = space.decode(want).unwrap().nearest();
            assert_eq!(f[5].parse::<i32>().unwrap(), nearest, "{line}");
        }
        count += 1;
    }
    assert_eq!(count, 32 * 40 * 2);
}

/// A node table that contracts as the human window reads back as the human window in every
/// central row (the study's policy column).
#[test]
fn a_local_table_reads_back_as_windows() {
    let central = StateSpace::shared_side(20, &[32]).unwrap();
    let space = NodeSpace::new(central).unwrap();
    let mut values = [[controller::DefaultFixed::ZERO; 2]; controller::MAX_NODE_ROWS];
    let human = [Window::HUMAN; 5];
    for (row, v) in values.iter_mut().enumerate().take(space.count()) {
        if space.central_muscle(row, &human).unwrap().contracts() {
            v[1] = controller::DefaultFixed::from_num(1);
        }
    }
    let fixed = Box::new(controller::QTable::from_values(values));
    let float = Box::new(controller::QTable::new());
    let tables = Tables::Local(hil::learn::Local { space, fixed, float });
    let windows = tables.window_policy();
    assert_eq!(windows.len(), 4);
    assert!(windows.values().all(|w| w == "11000"), "{windows:?}");
    // Every node row does what the human rule does there.
    let policy = tables.policy_map();
    for (name, human) in tables.state_names().iter().zip(tables.human_policy()) {
        assert_eq!(policy[name], human, "{name}");
    }
}

/// A central table of a shared state (rows that do not depend on the ring count) runs on a longer
/// tube too, and `simulate` says so; a table with rows per ring is still refused there.
#[test]
fn a_shared_central_table_runs_on_another_tube() {
    let shipped = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("firmware/table/q_table.json");
    let out = assert_cmd::Command::cargo_bin("peristalsis")
        .unwrap()
        .args(["simulate", "--set", "rings=40", "--set", "length=16", "--policy"])
        .arg(format!("table:{}", shipped.display()))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("(trained on 20 rings, run on 40)"), "{text}");
    let file = TableFile::read(&shipped).unwrap();
    assert!(file.load(40).is_ok());
    let mut paper = file.clone();
    paper.state = hil::learn::StateKind::parse("paper").unwrap();
    assert_eq!(paper.load(40).unwrap_err().to_string(), "table trained on 20 rings, the scene has 40");
}
