//! The four files of a LAMMPS export: the data file (atoms at their tether
//! points), the start state, the input deck, and the window driver's
//! parameters. They must agree atom by atom, so they are written here together.

use super::{num, Actuation, LammpsError, Options, DRIVER_PARAMS, DRIVER_TEMPLATE};
use crate::oesophagus::Oesophagus;
use crate::scene::{Integrator, Scene};
use controller::{Window, WINDOW_LEN};
use std::fmt::Write as _;

/// The deck's lines for bonded beads, before the data file is read: bonded
/// pairs do not touch (their pair force is left out, as the plant leaves
/// out their contact); second neighbours do. LAMMPS 20210929's granular
/// (size) neighbour lists ignore `special_bonds` (measured: a bonded pair
/// still pushed), so every bead has its own atom type and the deck excludes
/// the type pair of each bond; `special_bonds` says the same for a LAMMPS
/// that honours it.
const BONDED: &str = "special_bonds lj/coul 0.0 1.0 1.0\nbond_style harmonic\n";

/// Where each scene key goes in the files, or why it needs none; refuses
/// what LAMMPS cannot run. The destructuring is exhaustive: a new scene key
/// does not compile until it is sorted here (and plant/tests/lammps_export.rs
/// checks that a key said to be written changes the files).
pub(super) fn exportable(scene: &Scene) -> Result<(), LammpsError> {
    let Scene {
        rings: _,              // atoms and groups (data, deck, coupling), RINGS (driver)
        particles_per_ring: _, // the same; PER_RING
        length: _,             // the box's z period; LENGTH
        radius: _,             // the anchors (data); RADIUS, the coupling's radius
        thickness: _,          // the membrane atoms' diameter, the neighbour skin
        particle_mass: _,      // set type 1 mass
        k_s: _,                // fix spring/self
        bolus_diameter: _,     // the bolus atom's diameter
        bolus_mass: _,         // set type 2 mass
        bolus_z0: _,           // the start state (start.lammps)
        k_n: _,                // pair_style gran/hertz/history
        gamma_n: _,            // the same
        f_c: _,                // the contraction's atom variables; F_C
        dt: _,                 // timestep dt / substeps
        substeps: _,           // the same, and the runs' lengths; SUBSTEPS
        steps: _,              // the runs' lengths; STEPS, the coupling's steps
        sensor_threshold: _,   // THRESHOLD, the coupling's threshold
        integrator,            // LAMMPS's fix nve is velocity Verlet: anything else is refused
        unsafe_step: _,        // applied by the plant when built: its substeps are exported
        sensor: _,             // the coupling's sensor (a window acts on the firing ring alone)
        bolus: _,              // one atom type per bolus, one atom per bead, a bond type per bonded bolus
        sensing: _,            // the coupling's sensing (the in-process plant's sensor_word follows it)
        faults: _, // muscles: the contraction's atom variable `share`; k_s: a spring/self a stiffness; neurons: the coupling, driver.py
        units: _,  // not physics: LAMMPS runs in reduced units (units lj), as the plant
    } = scene;
    let stiffnesses = stiff_groups(scene).len();
    if stiffnesses > MAX_STIFFNESSES {
        return Err(LammpsError::Invalid(format!(
            "faults: the `k_s` faults give {stiffnesses} distinct tether stiffnesses, and the deck \
             needs a LAMMPS group for each (LAMMPS allows 32 groups in all): give at most {MAX_STIFFNESSES}"
        )));
    }
    if *integrator != Integrator::Verlet {
        return Err(LammpsError::Invalid(
            "LAMMPS integrates with velocity Verlet (fix nve); set integrator = \"verlet\" to export or run it"
                .into(),
        ));
    }
    Ok(())
}

/// The most distinct tether stiffnesses of `k_s` faults a deck takes: a
/// group each, besides the deck's own few, the coupling's and the
/// in-process plant's, within LAMMPS's 32.
pub(super) const MAX_STIFFNESSES: usize = 12;

/// The rings of `k_s` faults grouped by their tether stiffness (rings at
/// the scene's `k_s`, a factor 1, left out): each stiffness, in order of its
/// first ring, and its rings. Empty on a tube without `k_s` faults.
fn stiff_groups(scene: &Scene) -> Vec<(f64, Vec<u32>)> {
    let Some(per_ring) = crate::scene::tether_stiffness(scene) else {
        return Vec::new();
    };
    let mut groups: Vec<(f64, Vec<u32>)> = Vec::new();
    for (ring, &k) in (0u32..).zip(&per_ring) {
        if k.to_bits() == scene.k_s.to_bits() {
            continue;
        }
        match groups.iter_mut().find(|(g, _)| g.to_bits() == k.to_bits()) {
            Some((_, rings)) => rings.push(ring),
            None => groups.push((k, vec![ring])),
        }
    }
    groups
}

/// The deck's tether fixes: `fix spring/self` with the scene's `k_s` on the
/// membrane; with `k_s` faults, a group `stiff<i>` of the rings of each
/// other stiffness with a `fix spring/self` of its own, and the scene's
/// `k_s` on the rest (`tethered`), so each atom has exactly one tether.
fn tether_fixes(scene: &Scene) -> String {
    let groups = stiff_groups(scene);
    if groups.is_empty() {
        return format!(
            "fix tether membrane spring/self {} xyz
",
            num(scene.k_s)
        );
    }
    let mut s = String::from(
        "# k_s faults: each stiffness its rings' group and spring/self
",
    );
    let mut names = Vec::new();
    for (i, (k, rings)) in groups.iter().enumerate() {
        let ids: Vec<String> = rings.iter().map(|&ring| ring_ids(scene, ring)).collect();
        let _ = writeln!(s, "group stiff{} id {}", i + 1, ids.join(" "));
        let _ = writeln!(s, "fix tether{} stiff{} spring/self {} xyz", i + 1, i + 1, num(*k));
        names.push(format!("stiff{}", i + 1));
    }
    let faulty: usize = groups.iter().map(|(_, rings)| rings.len()).sum();
    if faulty < scene.rings as usize {
        let _ = writeln!(s, "group tethered subtract membrane {}", names.join(" "));
        let _ = writeln!(s, "fix tether tethered spring/self {} xyz", num(scene.k_s));
    }
    s
}

/// Atom IDs of ring `k`'s particles, as a LAMMPS range `a:b`.
pub(super) fn ring_ids(scene: &Scene, k: u32) -> String {
    let n = scene.particles_per_ring;
    format!("{}:{}", k * n + 1, (k + 1) * n)
}

/// Half-width of the box in x and y: the tube, bulged by the widest bolus, with room to spare.
fn half_width(scene: &Scene) -> f64 {
    let widest = scene.boluses().iter().map(|b| b.diameter).fold(0.0, f64::max);
    2.0 * (scene.radius + widest + scene.thickness)
}

/// The bonds of the export: (bond type, first atom ID, second atom ID), the
/// beads' IDs following the membrane's; bolus `i`'s bonds have the type of
/// its place among the boluses with bonds. Empty: the deck has no bonds at all.
pub(super) fn bonds(scene: &Scene) -> Vec<(usize, usize, usize)> {
    let mut id = (scene.rings * scene.particles_per_ring) as usize;
    let mut out = Vec::new();
    let mut kind = 0;
    for spec in scene.boluses() {
        if spec.beads > 1 {
            kind += 1;
            for j in 1..spec.beads as usize {
                out.push((kind, id + j, id + j + 1));
            }
        }
        id += spec.beads as usize;
    }
    out
}

/// Atom types `first` to `last` as a LAMMPS type list (`2`, `2:4`).
fn types(first: usize, last: usize) -> String {
    if first == last {
        first.to_string()
    } else {
        format!("{first}:{last}")
    }
}

pub(super) fn data_file(scene: &Scene, start: &Oesophagus) -> String {
    let anchors = start.anchors();
    let beads = start.beads();
    let bonds = bonds(scene);
    let b = half_width(scene);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "LAMMPS data file: peristalsis scene (membrane at its anchors), written by plant::lammps\n"
    );
    let _ = writeln!(s, "{} atoms\n{} atom types\n", anchors.len() + beads.len(), 1 + beads.len());
    if let Some(&(kinds, _, _)) = bonds.last() {
        let _ = writeln!(s, "{} bonds\n{kinds} bond types\n", bonds.len());
    }
    let _ = writeln!(
        s,
        "{} {} xlo xhi\n{} {} ylo yhi\n0 {} zlo zhi\n",
        num(-b),
        num(b),
        num(-b),
        num(b),
        num(scene.length)
    );
    // Without bonds `atom_style sphere` (id type diameter density x y z); with bonds
    // `hybrid sphere bond` (id type x y z diameter density molecule, the molecule the bolus).
    let hybrid = !bonds.is_empty();
    let _ = writeln!(s, "Atoms # {}\n", if hybrid { "hybrid" } else { "sphere" });
    // Density 1: the masses are set exactly with `set type T mass` in the deck.
    let mut atom = |id: usize, kind: usize, d: f64, x: f64, y: f64, z: f64, molecule: usize| {
        let _ = if hybrid {
            writeln!(s, "{id} {kind} {} {} {} {} 1 {molecule}", num(x), num(y), num(z), num(d))
        } else {
            writeln!(s, "{id} {kind} {} 1 {} {} {}", num(d), num(x), num(y), num(z))
        };
    };
    for (i, a) in anchors.iter().enumerate() {
        atom(i + 1, 1, scene.thickness, a.x, a.y, a.z, 0);
    }
    for (i, bead) in beads.iter().enumerate() {
        let p = bead.position;
        let z = p.z.rem_euclid(scene.length);
        atom(anchors.len() + i + 1, i + 2, bead.diameter, p.x, p.y, z, bead.bolus + 1);
    }
    if !bonds.is_empty() {
        let _ = writeln!(s, "\nBonds\n");
        for (i, (kind, a, b)) in bonds.iter().enumerate() {
            let _ = writeln!(s, "{} {kind} {a} {b}", i + 1);
        }
    }
    s
}

pub(super) fn start_file(scene: &Scene, start: &Oesophagus) -> String {
    let mut s =
        String::from("# the plant's start state (written by plant::lammps); include after fix spring/self\n");
    let length = scene.length;
    let mut line = |id: usize, x: nalgebra::Vector3<f64>, v: nalgebra::Vector3<f64>| {
        // Wrap z into the box and keep the period count in the image flag, so that the
        // unwrapped coordinate (what fix spring/self and zu see) is the plant's.
        let wraps = (x.z / length).floor();
        let z = if wraps == 0.0 { x.z } else { x.z - wraps * length };
        let _ = write!(
            s,
            "set atom {id} x {} y {} z {} vx {} vy {} vz {}",
            num(x.x),
            num(x.y),
            num(z),
            num(v.x),
            num(v.y),
            num(v.z)
        );
        if wraps != 0.0 {
            let _ = write!(s, " image NULL NULL {}", wraps as i64);
        }
        s.push('\n');
    };
    for (i, (x, v)) in start.membrane_positions().iter().zip(start.membrane_velocities().iter()).enumerate() {
        line(i + 1, *x, *v);
    }
    let first = start.membrane_positions().len() + 1;
    for (i, bead) in start.beads().iter().enumerate() {
        line(first + i, bead.position, bead.velocity);
    }
    s
}

pub(super) fn deck(scene: &Scene, actuation: &Actuation) -> String {
    let n = scene.particles_per_ring;
    let per_particle = scene.f_c / f64::from(n);
    // Skin: membrane particles move a small fraction of the ring spacing per step; the lists are
    // rebuilt whenever anything moved half of it (`check yes`), so this only affects speed.
    let skin = 0.5 * scene.thickness;
    let boluses = scene.boluses();
    let bonded = boluses.iter().any(|b| b.beads > 1);
    // Bead k (in bolus order) is atom type k + 2; every bead is in the group
    // `bolus`, and (several boluses) bolus i's in `bolus<i+1>`.
    let mut masses = String::new();
    let mut groups = String::new();
    let mut first = 2;
    for (i, spec) in boluses.iter().enumerate() {
        let last = first + spec.beads as usize - 1;
        for t in first..=last {
            let _ = writeln!(masses, "set type {t} mass {}", num(spec.bead_mass()));
        }
        if boluses.len() > 1 {
            let _ = writeln!(groups, "group bolus{} type {}", i + 1, types(first, last));
        }
        first = last + 1;
    }
    // Bond type k: the k-th bolus with bonds; LAMMPS's harmonic energy is K (r - r0)^2.
    for (k, spec) in boluses.iter().filter(|b| b.beads > 1).enumerate() {
        let _ = writeln!(masses, "bond_coeff {} {} {}", k + 1, num(0.5 * spec.bond_k), num(spec.spacing));
    }
    groups.insert_str(0, &format!("group bolus type {}\n", types(2, first - 1)));
    let membrane = (scene.rings * n) as usize;
    let mut unbonded = String::new();
    for (_, a, b) in bonds(scene) {
        let _ = writeln!(unbonded, "neigh_modify exclude type {} {}", a - membrane + 1, b - membrane + 1);
    }
    let muscles = muscle_variable(scene);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# peristalsis scene for LAMMPS, written by plant::lammps (see the plant crate's docs)\n\
         # rings {} x {} particles, L {}, R {}, dt {} / {} substeps, {} control steps\n",
        scene.rings,
        n,
        num(scene.length),
        num(scene.radius),
        num(scene.dt),
        scene.substeps,
        scene.steps
    );
    let _ = writeln!(
        s,
        "units lj\n\
         dimension 3\n\
         boundary f f p\n\
         atom_style {style}\n\
         atom_modify map array\n\
         comm_modify vel yes\n\
         newton on\n\
         {bonded}read_data data.lammps\n\
         set type 1 mass {m}\n\
         {masses}\
         group membrane type 1\n\
         {groups}\
         \n\
         # Hertz normal contact only: kt = 0, gammat = 0, xmu = 0, dampflag 0\n\
         pair_style gran/hertz/history {kn} 0.0 {gn} 0.0 0.0 0\n\
         pair_coeff * *\n\
         neighbor {skin} bin\n\
         neigh_modify every 1 delay 0 check yes exclude type 1 1\n\
         {unbonded}\
         \n\
         # tethers: rest positions = the atoms' positions now (the anchors), then the start state\n\
         {tethers}\
         include start.lammps\n\
         \n\
         fix integrate all nve\n\
         timestep {h}\n\
         \n\
         # contraction: f_c/n per particle of a contracting ring, towards the axis\n\
         {muscles}\
         variable cfx atom -{c}{share}/sqrt(x*x+y*y)*x\n\
         variable cfy atom -{c}{share}/sqrt(x*x+y*y)*y\n",
        m = num(scene.particle_mass),
        style = if bonded { "hybrid sphere bond" } else { "sphere" },
        bonded = if bonded { BONDED } else { "" },
        masses = masses,
        groups = groups,
        unbonded = unbonded,
        kn = num(scene.k_n),
        gn = num(scene.gamma_n),
        skin = num(skin),
        tethers = tether_fixes(scene),
        h = num(scene.physics_dt()),
        c = num(per_particle),
        muscles = muscles,
        share = if muscles.is_empty() { "" } else { "*v_share" },
    );
    // The bolus neighbours every membrane particle in reach: above LAMMPS's default of 2000
    // neighbours per atom (a finer tube) the lists must be allowed to hold them all.
    let beads: u64 = boluses.iter().map(|b| u64::from(b.beads)).sum();
    let atoms = u64::from(scene.rings) * u64::from(n) + beads;
    if atoms > 2000 {
        let _ = writeln!(s, "neigh_modify one {atoms} page {}", (20 * atoms).max(100_000));
    }
    match actuation {
        Actuation::Fixed(word) => {
            let rings: Vec<String> =
                (0..scene.rings).filter(|&k| word.contracts(k)).map(|k| ring_ids(scene, k)).collect();
            if rings.is_empty() {
                let _ = writeln!(s, "group contract empty   # word {}: nothing contracts", word_hex(word));
            } else {
                let _ = writeln!(s, "group contract id {}   # word {}", rings.join(" "), word_hex(word));
            }
        }
        Actuation::Window(_) => {
            let _ = writeln!(s, "group contract empty   # redefined by driver.py every control step");
        }
    }
    let _ = writeln!(
        s,
        "fix contraction contract addforce v_cfx v_cfy 0.0\n\
         \n\
         thermo 0\n\
         thermo_style custom step pe ke"
    );
    let printed = if beads == 1 {
        let _ = writeln!(
            s,
            "# bolus centre, unwrapped\n\
             compute bzu bolus property/atom zu\n\
             compute bz bolus reduce sum c_bzu\n\
             variable bz equal c_bz\n\
             variable bzs format bz %.17g"
        );
        "${bzs}".to_string()
    } else {
        let _ = writeln!(
            s,
            "# every bolus's centre (the mean of its beads'), unwrapped\ncompute bzu bolus property/atom zu"
        );
        let mut printed = Vec::new();
        for i in 1..=boluses.len() {
            let group = if boluses.len() > 1 { format!("bolus{i}") } else { "bolus".into() };
            let _ = writeln!(
                s,
                "compute bz{i} {group} reduce ave c_bzu\nvariable bz{i} equal c_bz{i}\nvariable bzs{i} format bz{i} %.17g"
            );
            printed.push(format!("${{bzs{i}}}"));
        }
        printed.join(" ")
    };
    let _ = writeln!(s, "variable st equal step");
    match actuation {
        Actuation::Fixed(_) => {
            let _ = writeln!(
                s,
                "\n# one control period = {sub} steps; the bolus z every period, step 0 first\n\
                 fix trajectory all print {sub} \"${{st}} {printed}\" file trajectory.txt screen no title \"# step zu (bolus, unwrapped)\"\n\
                 run {total}",
                sub = scene.substeps,
                total = u64::from(scene.steps) * u64::from(scene.substeps),
            );
        }
        Actuation::Window(_) => {
            let _ = writeln!(s, "\n# no run here: driver.py runs one control period at a time");
        }
    }
    s
}

/// The deck's atom variable `share` of a scene with muscle faults (empty
/// without): each particle's ring's share of `f_c`, written as
/// `1 - in_a - in_b + in_a*s_a + in_b*s_b` so that it is exactly 1 on a
/// healthy ring and exactly `s` on a faulty one (the plant's factor).
fn muscle_variable(scene: &Scene) -> String {
    let Some(shares) = crate::oesophagus::muscle_shares(scene) else {
        return String::new();
    };
    let n = scene.particles_per_ring;
    let faulty: Vec<(String, f64)> = (0..scene.rings)
        .zip(shares)
        .filter(|&(_, share)| share != 1.0)
        .map(|(k, share)| (format!("(id>={}&&id<={})", k * n + 1, (k + 1) * n), share))
        .collect();
    let mut formula = String::from("1");
    for (ring, _) in &faulty {
        let _ = write!(formula, "-{ring}");
    }
    for (ring, share) in &faulty {
        let _ = write!(formula, "+{ring}*{}", num(*share));
    }
    format!("# muscle faults: each particle's ring's share of f_c\nvariable share atom {formula}\n")
}

pub(super) fn driver(scene: &Scene, window: Window, options: &Options) -> String {
    let bits: Vec<String> = (0..WINDOW_LEN).filter(|&d| window.bit(d)).map(|d| d.to_string()).collect();
    let py_bool = |b: bool| if b { "True" } else { "False" };
    fn join(items: impl Iterator<Item = String>) -> String {
        items.collect::<Vec<_>>().join(", ")
    }
    let neurons = crate::NeuronFaults::of(scene);
    let muscles = crate::oesophagus::muscle_shares(scene).unwrap_or_default();
    let params = format!(
        "# scene parameters (written by plant::lammps::export)\n\
         RINGS = {}\nPER_RING = {}\nRADIUS = {}\nLENGTH = {}\nTHRESHOLD = {}\nF_C = {}\n\
         STEPS = {}\nSUBSTEPS = {}\nWINDOW = \"{}\"\nWINDOW_BITS = ({}{})  # d of the set a_(i-2+d)\n\
         SETUP_EVERY_STEP = {}\nBEADS = ({},)  # per bolus, its beads (atoms after the membrane's)\n\
         SILENT = {{{}}}  # rings whose neuron never fires\nSTUCK = {{{}}}  # rings whose neuron fires every step\n\
         MUSCLE = {{{}}}  # ring: its muscle's share of F_C (faulty rings only)\nINPUT = \"in.lammps\"\nTRAJECTORY = \"trajectory.txt\"\nLOG = \"log.lammps\"",
        scene.rings,
        scene.particles_per_ring,
        num(scene.radius),
        num(scene.length),
        num(scene.sensor_threshold),
        num(scene.f_c),
        scene.steps,
        scene.substeps,
        window,
        bits.join(", "),
        if bits.len() == 1 { "," } else { "" },
        py_bool(options.setup_every_step),
        scene.boluses().iter().map(|b| b.beads.to_string()).collect::<Vec<_>>().join(", "),
        join(neurons.silent().iter().map(u32::to_string)),
        join(neurons.stuck().iter().map(u32::to_string)),
        join(muscles.iter().enumerate().filter(|(_, &s)| s != 1.0).map(|(k, &s)| format!("{k}: {}", num(s)))),
    );
    DRIVER_TEMPLATE.replacen(DRIVER_PARAMS, &params, 1)
}

/// An actuator word in hex for a deck's comment: rings 0..32 as one number
/// (the whole word on a tube of up to 32 rings), a wider word's 32-ring
/// words highest first, joined by `_`.
fn word_hex(word: &controller::ActuatorWord) -> String {
    match word.words() {
        [] | [_] => format!("{:#x}", word.low_bits()),
        words => {
            let parts: Vec<String> = words.iter().rev().map(|w| format!("{w:08x}")).collect();
            format!("0x{}", parts.join("_"))
        }
    }
}
