//! The particle researcher's outputs of `simulate`: extended XYZ (read by ASE
//! where it is installed), the ParaView series (read back with `vtkio`) and
//! the animated SVG.

use assert_cmd::Command;
use std::path::Path;
use vtkio::model::{CellType, DataSet, IOBuffer, Piece, VertexNumbers, Vtk};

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

/// The scene's rings and particles per ring, from `simulate --json`.
fn tube() -> (usize, usize) {
    let out =
        Command::cargo_bin("peristalsis").unwrap().args(["simulate", "--json", "--set", "steps=1"]).output();
    let json: serde_json::Value = serde_json::from_slice(&out.unwrap().stdout).unwrap();
    let n = |k: &str| json["scene"][k].as_u64().unwrap() as usize;
    (n("rings"), n("particles_per_ring"))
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
        assert!(header.contains(&format!("Properties={}", hil::trajectory::PROPERTIES)), "{header}");
        let columns = 1 + 3 + 3 + 1 + 1 + 1 + 1;
        for i in 0..count {
            let fields: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
            assert_eq!(fields.len(), columns, "{fields:?}");
            let (species, kind, ring) = (fields[0], fields[8], fields[9]);
            if i + 1 < count {
                assert_eq!((species, kind), (hil::trajectory::MEMBRANE_SPECIES, "membrane"));
                assert_eq!(ring.parse::<usize>().unwrap(), i / per_ring);
            } else {
                assert_eq!((species, kind, ring), (hil::trajectory::BOLUS_SPECIES, "bolus", "-1"));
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
        let required = std::env::var("PERISTALSIS_REQUIRE_TOOLS").is_ok_and(|v| v == "1");
        assert!(
            !required,
            "python3 with ASE not found (PERISTALSIS_REQUIRE_TOOLS=1; apt-get install python3-ase)"
        );
        eprintln!("SKIPPED the ASE read: python3 with ASE not found (apt-get install python3-ase)");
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

#[test]
fn vtk_series_parses_back_with_the_mesh_and_point_arrays() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("vtk");
    simulate(&["--vtk", out.to_str().unwrap()]);
    let (rings, per_ring) = tube();
    let pvd = std::fs::read_to_string(out.join(hil::vtk::SERIES_FILE)).unwrap();
    let files: Vec<&str> =
        pvd.lines().filter_map(|l| l.split("file=\"").nth(1)).map(|f| f.trim_end_matches("\"/>")).collect();
    assert_eq!(files.len(), FRAMES, "{pvd}");
    assert_eq!(files[1], format!("frame_{EVERY:06}.vtu"));
    let names: Vec<_> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), FRAMES + 1, "no temporary files left: {names:?}");
    for file in files {
        let vtk = Vtk::import(out.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
            panic!("{file}: not an unstructured grid")
        };
        let Some(Piece::Inline(piece)) = pieces.into_iter().next() else { panic!("{file}: no inline piece") };
        let points = rings * per_ring + 1;
        assert_eq!(piece.num_points(), points);
        let quads = (rings - 1) * per_ring;
        let types = &piece.cells.types;
        assert_eq!(types.iter().filter(|t| **t == CellType::Quad).count(), quads);
        assert_eq!(types.iter().filter(|t| **t == CellType::Vertex).count(), 1);
        let VertexNumbers::XML { connectivity, .. } = &piece.cells.cell_verts else { panic!("legacy cells") };
        assert_eq!(connectivity.len(), 4 * quads + 1);
        assert_eq!(connectivity.last().copied(), Some(points as u64 - 1), "the bolus is the last point");
        let arrays: Vec<(String, usize)> = piece
            .data
            .point
            .iter()
            .map(|a| match a {
                vtkio::model::Attribute::DataArray(d) => (d.name.clone(), d.data.len()),
                vtkio::model::Attribute::Field { name, .. } => (name.clone(), 0),
            })
            .collect();
        for name in hil::vtk::POINT_ARRAYS {
            let len = arrays.iter().find(|(n, _)| n == name).map(|a| a.1);
            let per_point = if matches!(name, "displacement" | "velocity") { 3 } else { 1 };
            assert_eq!(len, Some(per_point * points), "{file}: {name}");
        }
        let ring = piece.data.point.iter().find_map(|a| match a {
            vtkio::model::Attribute::DataArray(d) if d.name == "ring" => Some(d.data.clone()),
            _ => None,
        });
        let Some(IOBuffer::I32(ring)) = ring else { panic!("ring is not Int32") };
        assert_eq!(ring.last(), Some(&-1));
        assert_eq!(ring.get(per_ring), Some(&1));
    }
}

#[test]
fn animation_has_one_frame_per_stride() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("episode.svg");
    simulate(&["--animate", path.to_str().unwrap()]);
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.contains(&format!("data-frames=\"{FRAMES}\"")));
    let bolus = svg.split("id=\"bolus\">").nth(1).unwrap();
    let values = bolus.split("values=\"").nth(1).unwrap().split('"').next().unwrap();
    assert_eq!(values.split(';').count(), FRAMES, "{values}");
    let animations = svg.matches("<animate ").count();
    let (rings, per_ring) = tube();
    let section = if per_ring % 2 == 0 { 2 } else { 1 };
    // Time bar and bolus, then cx, cy and fill of every wall particle in the x-z section.
    assert_eq!(animations, 2 + 3 * section * rings);
}
