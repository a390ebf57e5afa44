//! The particle researcher's outputs of `simulate`: extended XYZ (read by ASE
//! where it is installed), the ParaView series (opened by VTK's own reader in
//! Python, from `bash scripts/vtk-reader.sh`) and the animated SVG.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

const STEPS: u64 = 12;
const EVERY: u64 = 4;
/// Frames a run of `STEPS` steps writes at a stride of `EVERY`: steps 0, 4, 8, 12.
const FRAMES: usize = (STEPS / EVERY + 1) as usize;

fn simulate(extra: &[&str]) {
    let steps = format!("steps={STEPS}");
    let every = EVERY.to_string();
    let mut args = vec!["simulate", "--set", &steps, "--dump-every", &every];
    args.extend(extra);
    let out = Command::cargo_bin("peristalsis").unwrap().args(&args).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// The scene of `simulate --json`.
fn scene() -> serde_json::Value {
    let out =
        Command::cargo_bin("peristalsis").unwrap().args(["simulate", "--json", "--set", "steps=1"]).output();
    let json: serde_json::Value = serde_json::from_slice(&out.unwrap().stdout).unwrap();
    json["scene"].clone()
}

/// The scene's rings and particles per ring.
fn tube() -> (usize, usize) {
    let scene = scene();
    let n = |k: &str| scene[k].as_u64().unwrap() as usize;
    (n("rings"), n("particles_per_ring"))
}

/// Notes a missing reader, or fails where the readers are required (CI).
fn skip(what: &str) {
    let required = std::env::var("PERISTALSIS_REQUIRE_TOOLS").is_ok_and(|v| v == "1");
    assert!(!required, "{what} not found (PERISTALSIS_REQUIRE_TOOLS=1)");
    eprintln!("SKIPPED: {what} not found");
}

#[test]
fn extended_xyz_frames_name_element_symbols_and_keep_the_kind() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("episode.xyz");
    simulate(&["--dump", path.to_str().unwrap()]);
    let (rings, per_ring) = tube();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let mut frames = 0;
    while let Some(count) = lines.next() {
        let count: usize = count.trim().parse().unwrap();
        assert_eq!(count, rings * per_ring + 1);
        let header = lines.next().unwrap();
        assert!(header.contains(&format!("Properties={}", hil::viz::trajectory::PROPERTIES)), "{header}");
        let columns = 1 + 3 + 3 + 1 + 1 + 1 + 1;
        for i in 0..count {
            let fields: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
            assert_eq!(fields.len(), columns, "{fields:?}");
            let (species, kind, ring) = (fields[0], fields[8], fields[9]);
            if i + 1 < count {
                assert_eq!((species, kind), (hil::viz::trajectory::MEMBRANE_SPECIES, "membrane"));
                assert_eq!(ring.parse::<usize>().unwrap(), i / per_ring);
            } else {
                assert_eq!((species, kind, ring), (hil::viz::trajectory::BOLUS_SPECIES, "bolus", "-1"));
            }
        }
        frames += 1;
    }
    assert_eq!(frames, FRAMES);
    ase_reads(&path, rings * per_ring + 1);
}

/// A Python with ASE: Debian's python3-ase lives in /usr/bin/python3's path.
fn python_with_ase() -> Option<&'static str> {
    ["python3", "/usr/bin/python3"].into_iter().find(|py| {
        std::process::Command::new(py)
            .args(["-c", "import ase.io"])
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

fn ase_reads(path: &Path, atoms: usize) {
    let Some(python) = python_with_ase() else {
        skip("python3 with ASE (apt-get install python3-ase)");
        return;
    };
    let script = "import sys, ase.io\n\
        frames = ase.io.read(sys.argv[1], index=':')\n\
        a = frames[-1]\n\
        kinds = sorted(set(a.arrays['kind']))\n\
        print(len(frames), len(a), ','.join(sorted(set(a.get_chemical_symbols()))), ','.join(kinds), \
              int(a.arrays['ring'].min()), int(a.pbc[2]))\n";
    let out =
        std::process::Command::new(python).args(["-c", script, path.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success(), "ASE failed: {}", String::from_utf8_lossy(&out.stderr));
    let expected = format!("{FRAMES} {atoms} C,O bolus,membrane -1 1");
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), expected);
}

/// A Python with VTK: `PERISTALSIS_VTK_PYTHON`, the venv of `scripts/vtk-reader.sh`, or python3.
fn python_with_vtk() -> Option<PathBuf> {
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/vtk-venv/bin/python");
    let chosen = std::env::var_os("PERISTALSIS_VTK_PYTHON").map(PathBuf::from);
    chosen.into_iter().chain([venv, "python3".into()]).find(|py| {
        std::process::Command::new(py)
            .args(["-c", "import vtkmodules.vtkIOXML"])
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

#[test]
fn vtk_series_opens_in_vtk_with_the_mesh_point_arrays_and_times() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("vtk");
    simulate(&["--vtk", out.to_str().unwrap()]);
    let scene = scene();
    let (rings, per_ring) = tube();
    let pvd = std::fs::read_to_string(out.join(hil::viz::vtk::SERIES_FILE)).unwrap();
    let files: Vec<&str> =
        pvd.lines().filter_map(|l| l.split("file=\"").nth(1)).map(|f| f.trim_end_matches("\"/>")).collect();
    assert_eq!(files.len(), FRAMES, "{pvd}");
    assert_eq!(files[1], format!("frame_{EVERY:06}.vtu"));
    let names: Vec<_> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), FRAMES + 1, "no temporary files left: {names:?}");
    for file in files {
        let vtu = std::fs::read_to_string(out.join(file)).unwrap();
        let piece = format!("<Piece NumberOfPoints=\"{}\"", rings * per_ring + 1);
        assert!(vtu.starts_with("<VTKFile type=\"UnstructuredGrid\"") && vtu.contains(&piece), "{file}");
    }

    let Some(python) = python_with_vtk() else {
        skip("a Python with VTK (bash scripts/vtk-reader.sh)");
        return;
    };
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/vtk_reads.py");
    let args = [
        out.display().to_string(),
        rings.to_string(),
        per_ring.to_string(),
        scene["dt"].as_f64().unwrap().to_string(),
        EVERY.to_string(),
        FRAMES.to_string(),
        hil::viz::vtk::POINT_ARRAYS.join(","),
    ];
    let read = std::process::Command::new(&python).arg(&script).args(&args).output().unwrap();
    assert!(read.status.success(), "VTK: {}", String::from_utf8_lossy(&read.stderr));
    eprintln!("{}", String::from_utf8_lossy(&read.stdout).trim());
}

#[test]
fn animation_has_one_frame_per_stride() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("episode.svg");
    simulate(&["--animate", path.to_str().unwrap()]);
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.contains(&format!("data-frames=\"{FRAMES}\"")));
    assert!(svg.contains(">Bolus in the tube, t = "), "one bolus: the title's singular");
    let bolus = svg.split("id=\"bolus\">").nth(1).unwrap();
    let values = bolus.split("values=\"").nth(1).unwrap().split('"').next().unwrap();
    assert_eq!(values.split(';').count(), FRAMES, "{values}");
    let animations = svg.matches("<animate ").count();
    let (rings, per_ring) = tube();
    let section = if per_ring % 2 == 0 { 2 } else { 1 };
    // Time bar and bolus, then cx, cy and fill of every wall particle in the x-z section.
    assert_eq!(animations, 2 + 3 * section * rings);
}
