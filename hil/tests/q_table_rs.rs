//! The exported `q_table.rs` compiles into the controller crate (built with
//! learning switched off, as firmware would) and its greedy window per state
//! round-trips against `q_table.json`.

use hil::learn::{train, Config};
use hil::table::TableFile;
use plant::Scene;
use std::path::{Path, PathBuf};
use std::process::Command;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// Firing rings of a test stream (99: no neuron fires); the crate below has the same.
const SENSORS: &[u32] = &[3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 4, 4, 99, 0, 19, 19];

/// A crate that includes `q_table.rs` and prints, per state, its name and
/// the const table's greedy window, then the actuator words of greedy steps
/// on a sensor stream.
fn write_crate(dir: &Path) {
    let controller = workspace().join("controller");
    std::fs::write(
        dir.join("Cargo.toml"),
        format!(
            "[package]\nname = \"q-table-roundtrip\"\nversion = \"0.0.0\"\nedition = \"2021\"\npublish = false\n\n\
             [dependencies]\ncontroller = {{ path = {:?}, default-features = false }}\n\n[workspace]\n",
            controller.display().to_string()
        ),
    )
    .unwrap();
    std::fs::create_dir_all(dir.join("src")).unwrap();
    std::fs::write(
        dir.join("src/main.rs"),
        r#"include!("../q_table.rs");

const _: () = assert!(Q_BITS.len() == STATES);

fn main() {
    let space = space().expect("the exported state space rebuilds");
    assert_eq!(space.count(), STATES);
    let mut ctl = controller::Controller::new(space, TABLE).expect("the table fits its space");
    for s in 0..STATES {
        let name = space.decode(s).expect("row").to_string();
        assert_eq!(name, STATE_NAMES[s]);
        let window = TABLE.greedy(s).expect("row");
        assert_eq!(window.to_string(), POLICY[s]);
        println!("state\t{name}\t{window}");
    }
    for &ring in SENSORS {
        let sensor = controller::SensorWord::firing(ring).filter(|_| ring < RINGS).unwrap_or(controller::SensorWord::NONE);
        println!("step\t{}", ctl.greedy_step(sensor).actuator.low_bits());
    }
}

/// Firing rings of a test stream (99: no neuron fires).
const SENSORS: &[u32] = &[3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 4, 4, 99, 0, 19, 19];

"#,
    )
    .unwrap();
    if let Ok(lock) = std::fs::read(workspace().join("Cargo.lock")) {
        std::fs::write(dir.join("Cargo.lock"), lock).unwrap();
    }
}

#[test]
fn exported_q_table_rs_compiles_into_the_controller_and_round_trips() {
    let family = plant::Family::fixed(Scene::default());
    let evaluation = hil::learn::Evaluation::new(&family, hil::learn::Protocol::default()).unwrap();
    let mut config = Config::named("invariant-dwell").unwrap();
    config.episodes = 20;
    let run = train(&family, &evaluation, &config, 5, |_| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut results = hil::output::Results::open(dir.path()).unwrap();
    hil::learn::files::write_run(&mut results, std::path::Path::new(""), &run, 20, None, None).unwrap();
    results.commit().unwrap();
    write_crate(dir.path());
    let json = TableFile::read(&dir.path().join("q_table.json")).unwrap();
    // A dedicated target dir under target/: the running `cargo test` holds the lock on its own.
    let target = workspace().join("target").join("q-table-roundtrip");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["run", "--quiet", "--offline", "--manifest-path"])
        .arg(dir.path().join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", &target)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "building the exported table failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<Vec<&str>> = stdout.lines().map(|l| l.split('\t').collect()).collect();
    let states: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == "state").collect();
    assert_eq!(states.len(), json.states.len(), "{stdout}");
    for (row, name) in states.iter().zip(&json.states) {
        assert_eq!(row[1], name);
        assert_eq!(row[2], json.policy[name], "{name}: const table and q_table.json pick the same window");
    }
    // The compiled controller steps as the host's greedy controller on the JSON table does.
    let (space, fixed, _) = json.load(20).unwrap();
    assert_eq!(*fixed, *run.central().unwrap().fixed);
    let mut host = hil::learn::Greedy::new(space, &fixed).unwrap();
    let host_words: Vec<String> = SENSORS
        .iter()
        .map(|&k| {
            let sensor =
                controller::SensorWord::firing(k).filter(|_| k < 20).unwrap_or(controller::SensorWord::NONE);
            hil::BusController::step(&mut host, &sensor, 0.0).unwrap().actuator.low_bits().to_string()
        })
        .collect();
    let words: Vec<String> = rows.iter().filter(|r| r[0] == "step").map(|r| r[1].to_string()).collect();
    assert_eq!(words, host_words);
}
