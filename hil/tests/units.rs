//! A scene's `[units]`: `simulate` reports the episode in SI too, the same
//! episode (the plant never reads the units), and the map's axes read in SI.

use assert_cmd::Command;
use serde_json::Value;

const UNITS: &str = "units={ length = 0.01, time = 0.25, mass = 0.0004 }";

fn simulate(args: &[&str]) -> Value {
    let out =
        Command::cargo_bin("peristalsis").unwrap().arg("simulate").args(args).arg("--json").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn simulate_reports_the_same_episode_in_si() {
    let reduced = simulate(&[]);
    let si = simulate(&["--set", UNITS]);
    assert!(reduced.get("si").is_none(), "no units, no SI");
    assert_eq!(reduced["final_dz"], si["final_dz"], "the units change nothing in the physics");
    assert_eq!(reduced["motility"], si["motility"]);
    let (length, time, mass) = (0.01, 0.25, 0.0004);
    let f = |v: &Value| v.as_f64().unwrap();
    let m = &si["motility"];
    let s = &si["si"];
    assert_eq!(f(&s["final_dz_m"]), f(&si["final_dz"]) * length);
    assert_eq!(f(&s["episode_time_s"]), 400.0 * 0.025 * time);
    assert_eq!(f(&s["motility"]["front_velocity"]), f(&m["front_velocity"]) * (length / time));
    assert_eq!(f(&s["motility"]["contraction_duration"]), f(&m["contraction_duration"]) * time);
    let pascal = mass * length / (time * time) / (length * length);
    assert_eq!(f(&s["motility"]["max_wall_pressure"]), f(&m["max_wall_pressure"]) * pascal);
    assert_eq!(s["motility"]["forward_share"], m["forward_share"]);
    // The human window's wave: about 0.97 ring-spacing lengths per time unit, 3.9 cm/s here.
    let v = f(&s["motility"]["front_velocity"]);
    assert!((0.03..0.05).contains(&v), "front velocity {v} m/s");
}

#[test]
fn the_maps_axes_read_in_si() {
    let dir = tempfile::tempdir().unwrap();
    let (plain, si) = (dir.path().join("plain.svg"), dir.path().join("si.svg"));
    simulate(&["--map", plain.to_str().unwrap()]);
    simulate(&["--set", UNITS, "--map", si.to_str().unwrap()]);
    let (plain, si) = (std::fs::read_to_string(plain).unwrap(), std::fs::read_to_string(si).unwrap());
    assert!(plain.contains("reduced time units") && !plain.contains("time (s;"));
    assert!(si.contains("time (s; one control step = 0.0063 s)"), "the time axis in seconds");
    assert!(si.contains("ring spacing 0.40 cm"), "the ring axis names the spacing in cm");
}

#[test]
fn bad_units_name_the_key_and_the_range() {
    let out = Command::cargo_bin("peristalsis")
        .unwrap()
        .args(["simulate", "--set", "units={ length = 0.01, time = 0, mass = 1 }"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("`[units] time` = 0: must be a positive finite number (s per reduced unit)"),
        "{err}"
    );
}
