//! Several boluses through the CLI and the viewers: `simulate --json` keeps
//! `final_dz` (the mean over the boluses) and adds `bolus_dz`; the XYZ dump,
//! the VTK grid and the animation hold every bead.

use assert_cmd::Command;
use controller::ActuatorWord;
use hil::viz::vtu::CellType;
use plant::{Oesophagus, Scene};
use std::path::Path;

fn two_boluses() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../plant/scenes/two-boluses.toml").display().to_string()
}

fn simulate_json(args: &[&str]) -> serde_json::Value {
    let out =
        Command::cargo_bin("peristalsis").unwrap().args(["simulate", "--json"]).args(args).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The shipped two-bolus scene simulates; both boluses move under the
/// human window, and `final_dz` is the mean of `bolus_dz`.
#[test]
fn simulate_reports_every_bolus() {
    let json = simulate_json(&["--scene", &two_boluses()]);
    let each: Vec<f64> = json["bolus_dz"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(each.len(), 2);
    assert!(each.iter().all(|dz| *dz > 0.5), "not both moved: {each:?}");
    let mean = 0.5 * (each[0] + each[1]);
    let final_dz = json["final_dz"].as_f64().unwrap();
    assert!((final_dz - mean).abs() < 1e-9 * mean.abs().max(1.0), "{final_dz} {mean}");
    // One bolus: one entry, the final_dz itself.
    let json = simulate_json(&["--set", "steps=40"]);
    assert_eq!(json["bolus_dz"][0].as_f64(), json["final_dz"].as_f64());
    assert_eq!(json["bolus_dz"].as_array().map(Vec::len), Some(1));
}

/// The XYZ dump writes every bead (kind `bolus`, its own radius); the
/// animation has a circle per bead; the picture's and the animation's titles
/// count the boluses.
#[test]
fn dumps_show_every_bead() {
    let dir = tempfile::tempdir().unwrap();
    let (xyz, svg) = (dir.path().join("two.xyz"), dir.path().join("two.svg"));
    let picture = dir.path().join("tube.svg");
    let out = Command::cargo_bin("peristalsis")
        .unwrap()
        .args(["simulate", "--scene", &two_boluses(), "--set", "steps=4", "--dump"])
        .arg(&xyz)
        .arg("--animate")
        .arg(&svg)
        .arg("--picture")
        .arg(&picture)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let scene = Scene::from_file(Path::new(&two_boluses())).unwrap();
    let membrane = (scene.rings * scene.particles_per_ring) as usize;
    let beads: u32 = scene.boluses().iter().map(|b| b.beads).sum();
    let text = std::fs::read_to_string(&xyz).unwrap();
    let first: Vec<&str> = text.lines().collect();
    assert_eq!(first[0].trim().parse::<usize>().unwrap(), membrane + beads as usize);
    let radii: Vec<&str> = first[2 + membrane..2 + membrane + beads as usize]
        .iter()
        .map(|line| {
            let fields: Vec<&str> = line.split_whitespace().collect();
            assert_eq!(fields[8], "bolus", "{line}");
            fields[7]
        })
        .collect();
    assert_eq!(radii, ["1.25", "1", "1", "1"]);
    let svg = std::fs::read_to_string(&svg).unwrap();
    assert!(svg.contains("id=\"bolus\"") && svg.contains(&format!("id=\"bolus-bead-{}\"", beads - 1)));
    let title = format!("{} boluses in the tube", scene.boluses().len());
    assert!(svg.contains(&format!(">{title}, t = ")), "the animation's title: {title}");
    let picture = std::fs::read_to_string(&picture).unwrap();
    assert!(picture.contains(&format!("{title} (x-z section")), "the picture's title: {title}");
    assert!(!picture.contains("Bolus in the tube") && !svg.contains("Bolus in the tube"));
}

/// The VTK grid has one vertex cell per bead after the membrane's quads.
#[test]
fn the_vtk_grid_has_a_vertex_per_bead() {
    let scene = Scene::from_file(Path::new(&two_boluses())).unwrap();
    let plant = Oesophagus::new(&scene).unwrap();
    let grid = hil::viz::vtk::grid(&plant, ActuatorWord::RELAXED);
    let vertices = grid.types.iter().filter(|t| matches!(t, CellType::Vertex)).count();
    assert_eq!(vertices, 4);
    let membrane = (scene.rings * scene.particles_per_ring) as usize;
    assert_eq!(grid.points.len(), 3 * (membrane + 4));
    assert_eq!(grid.offsets.len(), grid.types.len());
    assert_eq!(grid.offsets.last().copied(), Some(grid.connectivity.len() as u64));
}
