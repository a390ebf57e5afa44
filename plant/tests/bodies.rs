//! Several boluses and soft (bonded-bead) boluses: the `[[bolus]]` tables,
//! their validation, the static start, the physics and the family's draws.

use controller::rand_core::SeedableRng;
use controller::{ActuatorWord, Window};
use plant::{Family, Oesophagus, Plant, RingSet, Scene, SceneError};
use rand_pcg::Pcg32;

mod common;

/// A 32-ring tube (ring spacing 0.4) with the given `[[bolus]]` tables.
fn tube(tables: &str) -> Result<Scene, SceneError> {
    Scene::from_toml_str(&format!("rings = 32\nlength = 12.8\n{tables}"))
}

const TWO: &str = "[[bolus]]\ndiameter = 2.5\nmass = 12.0\nz0 = 4.2\n\
                   [[bolus]]\ndiameter = 2.5\nmass = 12.0\nz0 = 10.6\n";

/// Light beads on stiff bonds: two substeps for a safe step.
const SOFT: &str =
    "substeps = 2\n[[bolus]]\ndiameter = 2.5\nmass = 12.0\nz0 = 6.6\nbeads = 3\nbond_k = 200.0\n";

#[test]
fn overlapping_boluses_are_refused_naming_both() {
    let tables = "[[bolus]]\ndiameter = 2.5\nmass = 12\nz0 = 4.2\n\
                  [[bolus]]\ndiameter = 2.0\nmass = 6\nz0 = 1.0\n\
                  [[bolus]]\ndiameter = 2.5\nmass = 12\nz0 = 6.0\n";
    let err = tube(tables).unwrap_err();
    match &err {
        SceneError::BolusOverlap { first, second, distance, contact } => {
            assert_eq!((*first, *second), (0, 2));
            assert!(*distance < *contact, "{distance} {contact}");
        }
        other => panic!("not an overlap: {other:?}"),
    }
    assert!(err.to_string().contains("bolus 0 and bolus 2 overlap"), "{err}");
    // Across the period too: 12.5 and 0.3 are 0.6 apart on a 12.8 tube.
    let wrapped =
        "[[bolus]]\ndiameter = 1\nmass = 1\nz0 = 12.5\n[[bolus]]\ndiameter = 1\nmass = 1\nz0 = 0.3\n";
    assert!(matches!(tube(wrapped), Err(SceneError::BolusOverlap { first: 0, second: 1, .. })));
    // A bead of a soft bolus touching another bolus counts.
    let soft = "[[bolus]]\ndiameter = 2\nmass = 3\nz0 = 3\nbeads = 3\nbond_k = 10\n\
                [[bolus]]\ndiameter = 2\nmass = 3\nz0 = 5.5\n";
    assert!(matches!(tube(soft), Err(SceneError::BolusOverlap { first: 0, second: 1, .. })));
}

#[test]
fn bad_tables_name_the_key_the_bolus_and_the_range() {
    let err = |t: &str| tube(t).unwrap_err().to_string();
    let ok = "diameter = 2.5\nmass = 12\nz0 = 4.2\n";
    let second = |extra: &str| format!("[[bolus]]\n{ok}[[bolus]]\ndiameter = 1\nmass = 1\nz0 = 10\n{extra}");
    let e = err(&second("beads = 0\n"));
    assert!(e.contains("bolus 1") && e.contains("`beads`") && e.contains("1 to 256"), "{e}");
    let e = err(&second("beads = 2\n"));
    assert!(e.contains("bolus 1") && e.contains("`bond_k`") && e.contains("beads > 1"), "{e}");
    let e = err(&second("beads = 2\nbond_k = -1\n"));
    assert!(e.contains("`bond_k`") && e.contains("0 to"), "{e}");
    let e = err(&second("beads = 3\nbond_k = 1\nspacing = 0.2\n"));
    assert!(e.contains("`spacing`") && e.contains("0.5 to 1"), "{e}");
    let e = err("[[bolus]]\ndiameter = 2.5\nz0 = 1\n");
    assert!(e.contains("bolus 0") && e.contains("`mass`") && e.contains("missing"), "{e}");
    let e = err(&format!("[[bolus]]\n{ok}[[bolus]]\ndiameter = 1\nmass = 1\nz0 = 12.8\n"));
    assert!(e.contains("bolus 1") && e.contains("`z0`") && e.contains("[0, 12.8)"), "{e}");
    let e = err("[[bolus]]\ndiameter = 2\nmass = 1\nz0 = 6\nbeads = 12\nbond_k = 1\n");
    assert!(e.contains("`beads`") && e.contains("length - thickness"), "{e}");
    assert!(err("[[bolus]]\ndiameter = 2\nmass = 1\nz0 = 6\nsize = 3\n").contains("size"));
}

/// Without tables nothing changes: the TOML has no `bolus` key and
/// `boluses()` is the shorthand's one; tables round-trip.
#[test]
fn the_shorthand_is_one_bolus_and_tables_round_trip() {
    let s = Scene::default();
    assert!(!s.to_toml().contains("bolus]]"));
    let one = s.boluses();
    assert_eq!(one.len(), 1);
    assert_eq!((one[0].diameter, one[0].mass, one[0].z0, one[0].beads), (2.5, 12.0, 4.2, 1));
    let soft = tube(SOFT).unwrap();
    assert_eq!(Scene::from_toml_str(&soft.to_toml()).unwrap(), soft);
    let b = soft.boluses();
    assert_eq!((b[0].beads, b[0].spacing, b[0].bead_mass()), (3, 1.25, 4.0));
}

/// A `[[bolus]]` table of one bead is the shorthand scene, bit for bit,
/// over a whole episode of the human window.
#[test]
fn a_one_bead_table_is_the_shorthand_bit_for_bit() {
    for (z0, extra) in [("4.2", ""), ("4.05", "gamma_n = 0\n"), ("0.0", "integrator = \"tether_exact\"\n")] {
        let shorthand = Scene::from_toml_str(&format!("bolus_z0 = {z0}\n{extra}")).unwrap();
        let table =
            Scene::from_toml_str(&format!("{extra}[[bolus]]\ndiameter = 2.5\nmass = 12.0\nz0 = {z0}\n"))
                .unwrap();
        let run = |scene: &Scene| {
            let mut plant = Oesophagus::new(scene).unwrap();
            let mut sensor = plant.sense();
            let mut trace = Vec::new();
            for _ in 0..scene.steps {
                let o = plant.step(Window::HUMAN.actuate(sensor, scene.rings)).unwrap();
                sensor = o.sensor;
                trace.push((o.sensor, o.dz.to_bits(), plant.bolus_z().to_bits()));
            }
            let bits = |v: Vec<plant::Vector3<f64>>| {
                v.iter().flat_map(|p| p.map(f64::to_bits).data.0[0]).collect::<Vec<_>>()
            };
            (
                trace,
                bits(plant.membrane_positions()),
                bits(plant.membrane_velocities()),
                plant.energy().total().to_bits(),
            )
        };
        assert!(run(&shorthand) == run(&table), "z0 {z0} {extra}: the one-bead table differs");
    }
}

/// The static start holds every bolus at rest at its z0 on the axis, the
/// membrane balanced to round-off around all of them.
#[test]
fn the_start_holds_every_bolus_at_rest() {
    for tables in [TWO, SOFT] {
        let scene = tube(tables).unwrap();
        let plant = Oesophagus::new(&scene).unwrap();
        for (i, spec) in scene.boluses().iter().enumerate() {
            assert!((plant.bolus_z_of(i) - spec.z0).abs() < 1e-12, "bolus {i}");
        }
        for bead in plant.beads() {
            assert_eq!((bead.position.x, bead.position.y, bead.velocity.norm()), (0.0, 0.0, 0.0));
        }
        let (membrane, _) = plant.residual_forces();
        assert!(membrane < 1e-9, "{tables}: membrane residual {membrane:e}");
    }
}

/// Two boluses on one tube: contracting the two rings behind each (open
/// loop) moves both forward; the step's dz is the mean of their steps.
#[test]
fn both_boluses_move_under_contraction() {
    let scene = tube(TWO).unwrap();
    let mut plant = Oesophagus::new(&scene).unwrap();
    let (start0, start1) = (plant.bolus_z_of(0), plant.bolus_z_of(1));
    let mut behind = RingSet::new(scene.rings);
    for ring in [8, 9, 24, 25] {
        behind.insert(ring);
    }
    for _ in 0..60 {
        let (z0, z1) = (plant.bolus_z_of(0), plant.bolus_z_of(1));
        let dz = plant.step_rings(&behind).unwrap();
        let mean = 0.5 * ((plant.bolus_z_of(0) - z0) + (plant.bolus_z_of(1) - z1));
        assert_eq!(dz.to_bits(), mean.to_bits());
    }
    let (dz0, dz1) = (plant.bolus_z_of(0) - start0, plant.bolus_z_of(1) - start1);
    assert!(dz0 > 0.1 && dz1 > 0.1, "the boluses moved {dz0} and {dz1}");
    assert_eq!(Plant::bolus_count(&plant), 2);
    assert!((Plant::bolus_z(&plant) - 0.5 * (plant.bolus_z_of(0) + plant.bolus_z_of(1))).abs() < 1e-12);
}

/// The bonds of a soft bolus (and its beads' contact) conserve energy
/// without damping, as the one-bolus energy test: driven, then released.
#[test]
fn bead_bonds_conserve_energy_without_damping() {
    let scene = tube(SOFT).unwrap().with_overrides(&["gamma_n=0", "substeps=4"]).unwrap();
    let mut plant = Oesophagus::new(&scene).unwrap();
    let (spread, e0) = common::released_energy_spread(&mut plant, 100, 300);
    assert!(e0.kinetic > 1.0, "nothing moves: {e0:?}");
    eprintln!("soft bolus: energy spread {spread:e} of {} over 300 released steps", e0.total());
    assert!(spread < 2e-4, "energy spread {spread:e} of {}", e0.total());
    // The beads did move relative to each other (the bonds were loaded).
    let beads = plant.beads();
    let gap = (beads[1].position.z - beads[0].position.z) - 1.25;
    assert!(gap.abs() > 1e-6, "the chain never stretched: {gap:e}");
}

/// A family's start range draws every bolus's start, each in its own cell:
/// no draw overlaps (each validates), and the starts do vary.
#[test]
fn family_draws_never_overlap() {
    let tables = "rings = 32\nlength = 12.8\n\
                  [[bolus]]\ndiameter = 2.5\nmass = 12\nz0 = 2.0\n\
                  [[bolus]]\ndiameter = 2.0\nmass = 6\nz0 = 5.5\nbeads = 2\nbond_k = 50\n\
                  [[bolus]]\ndiameter = 2.5\nmass = 12\nz0 = 10.0\n\
                  [family]\nbolus_z0 = [0.0, 12.8]\n";
    let family = Family::from_toml_str(tables).unwrap();
    let mut rng = Pcg32::seed_from_u64(7);
    let mut seen = std::collections::BTreeSet::new();
    for _ in 0..500 {
        let draw = family.draw(&mut rng);
        draw.validate().unwrap();
        for spec in draw.boluses() {
            seen.insert(spec.z0.to_bits());
        }
    }
    assert!(seen.len() > 1000, "the starts barely vary: {} distinct", seen.len());
    // Only the whole tube is a start range on a scene with tables.
    let narrow = tables.replace("[0.0, 12.8]", "[0.0, 4.0]");
    assert!(Family::from_toml_str(&narrow).unwrap_err().to_string().contains("its own cell"));
}

/// The LAMMPS export holds one atom per bead, a type per bolus and a
/// harmonic bond per neighbouring pair (K = k_b / 2, r0 = spacing); the
/// window driver knows every bolus's beads.
#[test]
fn lammps_export_has_every_bead_and_bond() {
    use plant::lammps::{export, Actuation};
    let scene = tube(&format!("{SOFT}[[bolus]]\ndiameter = 2.0\nmass = 8.0\nz0 = 11.0\n")).unwrap();
    let plant = Oesophagus::new(&scene).unwrap();
    let dir = std::env::temp_dir().join(format!("bodies-lammps-{}", std::process::id()));
    let e = export(&plant, &Actuation::Fixed(ActuatorWord::RELAXED), &dir).unwrap();
    let data = std::fs::read_to_string(dir.join("data.lammps")).unwrap();
    let membrane = (scene.rings * scene.particles_per_ring) as usize;
    assert!(data.contains(&format!("{} atoms\n5 atom types\n", membrane + 4)), "{data:.300}");
    assert!(data.contains("2 bonds\n1 bond types\n"));
    assert!(data.contains(&format!(
        "\nBonds\n\n1 1 {} {}\n2 1 {} {}\n",
        membrane + 1,
        membrane + 2,
        membrane + 2,
        membrane + 3
    )));
    let bead_types: Vec<&str> = data
        .lines()
        .filter(|l| l.split_whitespace().count() == 8)
        .filter_map(|l| l.split_whitespace().nth(1))
        .skip(membrane)
        .collect();
    assert_eq!(bead_types, ["2", "3", "4", "5"], "a type per bead");
    let deck = std::fs::read_to_string(&e.input).unwrap();
    for line in [
        "atom_style hybrid sphere bond",
        "bond_style harmonic",
        "bond_coeff 1 100.0 1.25",
        "set type 4 mass 4.0",
        "set type 5 mass 8.0",
        "group bolus type 2:5",
        "group bolus1 type 2:4",
        "group bolus2 type 5",
        "neigh_modify exclude type 2 3\nneigh_modify exclude type 3 4\n",
        "special_bonds lj/coul 0.0 1.0 1.0",
    ] {
        assert!(deck.contains(line), "deck lacks `{line}`");
    }
    let w = export(&plant, &Actuation::Window(controller::Window::HUMAN), &dir).unwrap();
    let py = std::fs::read_to_string(w.driver.unwrap()).unwrap();
    assert!(py.contains("BEADS = (3, 1,)"), "the driver knows every bolus's beads");
    let _ = std::fs::remove_dir_all(&dir);
}
