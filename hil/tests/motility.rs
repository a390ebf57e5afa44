//! `simulate --json`'s wave metrics (`motility`) on the default scene: the
//! human window is a travelling peristaltic window, so its front runs aborally
//! at about the bolus's speed and carries the bolus one tube length.

use assert_cmd::Command;

/// `simulate --json` with `args`, parsed.
fn simulate(args: &[&str]) -> serde_json::Value {
    let out =
        Command::cargo_bin("peristalsis").unwrap().args(["simulate", "--json"]).args(args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn the_human_window_is_a_forward_wave_that_carries_the_bolus() {
    let report = simulate(&["--policy", "human"]);
    let m = &report["motility"];
    let scene = &report["scene"];
    let (dt, steps, length) =
        (scene["dt"].as_f64().unwrap(), scene["steps"].as_f64().unwrap(), scene["length"].as_f64().unwrap());
    let velocity = m["front_velocity"].as_f64().unwrap();
    // The bolus rides the wave: its mean speed is near the front's.
    let bolus_speed = report["final_dz"].as_f64().unwrap() / (steps * dt);
    assert!(velocity > 0.0, "{m}");
    assert!((velocity / bolus_speed - 1.0).abs() < 0.2, "front {velocity}, bolus {bolus_speed}");
    let duration = m["contraction_duration"].as_f64().unwrap();
    assert!(duration >= dt && duration < steps * dt, "{m}");
    let pressure = m["max_wall_pressure"].as_f64().unwrap();
    assert!(pressure.is_finite() && pressure > 0.0, "{m}");
    // The default episode carries the bolus past one tube length (final_dz > length).
    assert!(report["final_dz"].as_f64().unwrap() > length);
    let transit = m["transit_time"][0].as_f64().unwrap();
    assert!(transit > 0.0 && transit <= steps * dt, "{m}");
    let forward = m["forward_share"][0].as_f64().unwrap();
    assert!(forward > 0.9 && forward <= 1.0, "{m}");
    assert_eq!(m["transit_time"].as_array().unwrap().len(), 1);
}

#[test]
fn no_contraction_has_no_front_and_no_transit() {
    // The null policy never contracts: nothing moves the bolus one length.
    let report = simulate(&["--policy", "none", "--set", "steps=20"]);
    let m = &report["motility"];
    assert!(m["front_velocity"].is_null() && m["contraction_duration"].is_null(), "{m}");
    assert!(m["transit_time"][0].is_null(), "{m}");
}

/// The metrics `simulate` measures as the episode runs ([`hil::motility::Meter`]) are those of
/// the episode's record (what `train` measures), on several boluses too.
#[test]
fn the_meter_and_the_record_agree() {
    use hil::motility::{EpisodeRecord, Meter, Motility};
    let two = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../plant/scenes/two-boluses.toml");
    for (file, set) in [(None, "steps=120"), (Some(two.to_str().unwrap()), "steps=200")] {
        let base = file.map_or_else(plant::Scene::default, |f| plant::Scene::from_file(f.as_ref()).unwrap());
        let scene = base.with_override(set).unwrap();
        let policy = hil::sil::choice::Choice::parse("human", &scene).unwrap();
        let start = plant::Oesophagus::new(&scene).unwrap();
        let (mut meter, mut record) = (Meter::new(&start), EpisodeRecord::new(&start));
        hil::run_episode(&mut start.clone(), &mut policy.controller(), |m| {
            meter.record(m.plant, m.actuator());
            record.record(m.plant, m.actuator());
        })
        .unwrap();
        let metered = meter.motility();
        assert_eq!(metered, Motility::of(&record), "{set}");
        let cli = match file {
            Some(f) => simulate(&["--scene", f, "--set", set]),
            None => simulate(&["--set", set]),
        };
        assert_eq!(metered.transit_time.len(), if file.is_some() { 2 } else { 1 });
        assert_eq!(cli["motility"], serde_json::to_value(&metered).unwrap(), "{set}");
    }
}
