//! Trajectories as extended XYZ: one frame per control step, which OVITO and
//! ASE (`ase.io.read(path, index=":")`) open as an animation.
//!
//! ASE accepts only element symbols as species, so the membrane particles are
//! written as carbon ([`MEMBRANE_SPECIES`]) and the bolus as oxygen
//! ([`BOLUS_SPECIES`]); what each atom is stays in the `kind` column
//! (`membrane` or `bolus`) beside `ring` (-1 for the bolus) and `contracting`.

use controller::ActuatorWord;
use plant::Oesophagus;
use std::io::{self, Write};

/// The element symbol the membrane particles are written as (a stand-in ASE knows).
pub const MEMBRANE_SPECIES: &str = "C";
/// The element symbol the bolus is written as.
pub const BOLUS_SPECIES: &str = "O";
/// The per-atom columns of every frame, in the `Properties` syntax of extended XYZ.
pub const PROPERTIES: &str = "species:S:1:pos:R:3:velo:R:3:radius:R:1:kind:S:1:ring:I:1:contracting:I:1";

/// Writes frames of the plant to an extended-XYZ stream.
pub struct XyzWriter<W: Write> {
    out: W,
}

impl<W: Write> XyzWriter<W> {
    pub fn new(out: W) -> Self {
        XyzWriter { out }
    }

    /// One frame: every membrane particle ([`MEMBRANE_SPECIES`], kind
    /// `membrane`) then every bead of every bolus ([`BOLUS_SPECIES`], kind `bolus`), with velocity, radius, ring index (-1 for the bolus) and
    /// whether the ring contracts. Positions are wrapped into the periodic
    /// cell along z, as a viewer expects.
    pub fn write_frame(&mut self, plant: &Oesophagus, word: ActuatorWord) -> io::Result<()> {
        let scene = plant.scene();
        let n = scene.particles_per_ring as usize;
        let x = plant.membrane_positions();
        let v = plant.membrane_velocities();
        let widest = plant.beads().iter().map(|b| b.diameter).fold(0.0, f64::max);
        let half = scene.radius + widest + scene.thickness;
        let side = 2.0 * half;
        let beads = plant.beads();
        writeln!(self.out, "{}", x.len() + beads.len())?;
        writeln!(
            self.out,
            "Lattice=\"{side} 0 0 0 {side} 0 0 0 {l}\" Origin=\"{o} {o} 0\" pbc=\"F F T\" \
             Properties={PROPERTIES} Time={t}",
            l = scene.length,
            o = -half,
            t = plant.time()
        )?;
        let wrap = |z: f64| z.rem_euclid(scene.length);
        for (i, (p, u)) in x.iter().zip(v).enumerate() {
            let ring = (i / n) as u32;
            writeln!(
                self.out,
                "{MEMBRANE_SPECIES} {:.10} {:.10} {:.10} {:.8e} {:.8e} {:.8e} {} membrane {} {}",
                p.x,
                p.y,
                wrap(p.z),
                u.x,
                u.y,
                u.z,
                0.5 * scene.thickness,
                ring,
                u8::from(word.contracts(ring))
            )?;
        }
        for bead in beads {
            let (b, u) = (bead.position, bead.velocity);
            writeln!(
                self.out,
                "{BOLUS_SPECIES} {:.10} {:.10} {:.10} {:.8e} {:.8e} {:.8e} {} bolus -1 0",
                b.x,
                b.y,
                wrap(b.z),
                u.x,
                u.y,
                u.z,
                0.5 * bead.diameter
            )?;
        }
        Ok(())
    }

    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}
