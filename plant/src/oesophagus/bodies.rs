//! The boluses as bodies: each bolus is a chain of beads (spheres, one for
//! a rigid bolus), every bead touches the membrane through the Hertz law
//! (`forces/contact.rs`), beads touch each other through the same law, and
//! the beads of one bolus are joined by harmonic bonds.
//!
//! Bead-bead contact, for beads of radii r_i, r_j and masses m_i, m_j (the
//! granular law for unequal spheres, as for bead-membrane pairs):
//! f_n = sqrt(delta R_eff) (k_n delta - m_eff gamma_n v_n), delta = r_i + r_j - |x_i - x_j|,
//! R_eff = r_i r_j / (r_i + r_j), m_eff = m_i m_j / (m_i + m_j).
//! A bond between neighbouring beads of one bolus: F = -k_b (r - s) along
//! the bond, s the spacing (energy k_b (r - s)^2 / 2; LAMMPS's
//! `bond_style harmonic` K is k_b / 2). Bonded pairs do not touch: their
//! contact is left out, as LAMMPS's `special_bonds lj 0.0 1.0 1.0` leaves
//! out the pair force of 1-2 neighbours (second neighbours do touch).
//! Distances along z take the nearest periodic image.

use super::state::Body;
use super::Oesophagus;
use crate::contact::Hertz;
use crate::scene::{BolusSpec, Scene};
use nalgebra::Vector3;

/// One bead: its state, its contact constants against a membrane particle, its mass.
#[derive(Clone, Copy, Debug)]
pub(super) struct Bead {
    pub body: Body,
    pub hertz: Hertz,
    pub mass: f64,
    pub diameter: f64,
}

/// A harmonic bond between beads `a` and `b`.
#[derive(Clone, Copy, Debug)]
struct Bond {
    a: usize,
    b: usize,
    k: f64,
    rest: f64,
}

/// Two beads that may touch, and their contact constants.
#[derive(Clone, Copy, Debug)]
struct Pair {
    a: usize,
    b: usize,
    hertz: Hertz,
}

/// Every bead of the scene, which bolus each belongs to, and the pair
/// terms between them (none for one rigid bolus: its step is the paper's).
#[derive(Debug)]
pub(super) struct Bodies {
    pub beads: Vec<Bead>,
    /// Per bolus, its beads' indices in `beads`.
    pub boluses: Vec<std::ops::Range<usize>>,
    bonds: Vec<Bond>,
    pairs: Vec<Pair>,
    /// Per bolus, its centre's z before the step (scratch of the step's dz).
    pub z_before: Vec<f64>,
    /// Every bead's position at an episode's start, with its contact constants: what the
    /// start relaxes the membrane around before the beads are put there (scratch).
    pub held: Vec<(Vector3<f64>, Hertz)>,
}

clone_by_field!(Bodies { beads, boluses, bonds, pairs, z_before, held });

impl Bodies {
    /// The bodies of `scene`, at their start (at rest on the axis).
    pub fn of(scene: &Scene) -> Bodies {
        let specs = scene.boluses();
        let r_particle = 0.5 * scene.thickness;
        let (mut beads, mut boluses, mut bonds) = (Vec::new(), Vec::new(), Vec::new());
        for spec in &specs {
            let first = beads.len();
            let mass = spec.bead_mass();
            for j in 0..spec.beads {
                let hertz = Hertz::new(
                    0.5 * spec.diameter,
                    r_particle,
                    mass,
                    scene.particle_mass,
                    scene.k_n,
                    scene.gamma_n,
                );
                let x = Vector3::new(0.0, 0.0, spec.bead_z0(j));
                let body = Body { x, v: Vector3::zeros(), f: Vector3::zeros() };
                beads.push(Bead { body, hertz, mass, diameter: spec.diameter });
                if j > 0 {
                    let a = beads.len() - 2;
                    bonds.push(Bond { a, b: a + 1, k: spec.bond_k, rest: spec.spacing });
                }
            }
            boluses.push(first..beads.len());
        }
        let mut pairs = Vec::new();
        for a in 0..beads.len() {
            for b in a + 1..beads.len() {
                if bonds.iter().any(|bond| bond.a == a && bond.b == b) {
                    continue;
                }
                let (i, j) = (&beads[a], &beads[b]);
                let hertz =
                    Hertz::new(0.5 * i.diameter, 0.5 * j.diameter, i.mass, j.mass, scene.k_n, scene.gamma_n);
                pairs.push(Pair { a, b, hertz });
            }
        }
        let z_before = vec![0.0; boluses.len()];
        Bodies { beads, boluses, bonds, pairs, z_before, held: Vec::new() }
    }

    /// Sets `held` to every bead's start for `specs` (the scene's boluses, with the beads this
    /// set-up has), on the axis; the beads stay as they are.
    pub fn hold_start(&mut self, specs: impl Iterator<Item = BolusSpec>) {
        self.held.clear();
        for (spec, range) in specs.zip(&self.boluses) {
            for (j, bead) in self.beads[range.clone()].iter().enumerate() {
                self.held.push((Vector3::new(0.0, 0.0, spec.bead_z0(j as u32)), bead.hertz));
            }
        }
    }

    /// Puts every bead where `held` has it, at rest; the scratch cleared as built.
    pub fn place_held(&mut self) {
        self.z_before.fill(0.0);
        for (bead, &(x, _)) in self.beads.iter_mut().zip(&self.held) {
            bead.body = Body { x, v: Vector3::zeros(), f: Vector3::zeros() };
        }
    }

    /// Whether there are terms between beads (several beads).
    #[inline(always)]
    pub fn interact(&self) -> bool {
        !(self.pairs.is_empty() && self.bonds.is_empty())
    }

    /// The axial position of bolus `i`'s centre, the mean of its bead
    /// centres (a one-bead bolus: its bead's, exactly).
    #[inline(always)]
    pub fn bolus_z(&self, i: usize) -> f64 {
        let Some(range) = self.boluses.get(i) else {
            return f64::NAN;
        };
        match &self.beads[range.clone()] {
            [one] => one.body.x.z,
            beads => beads.iter().map(|b| b.body.x.z).sum::<f64>() / beads.len() as f64,
        }
    }

    /// The vector from bead `a` to bead `b`, z through the nearest periodic image.
    fn separation(&self, a: usize, b: usize, length: f64) -> Vector3<f64> {
        let mut d = self.beads[b].body.x - self.beads[a].body.x;
        d.z -= length * (d.z / length).round();
        d
    }

    /// Bead-bead contact and the bonds, added to the beads' forces.
    pub fn add_forces<const DAMPED: bool>(&mut self, length: f64) {
        for p in 0..self.pairs.len() {
            let Pair { a, b, hertz } = self.pairs[p];
            let d = self.separation(a, b, length);
            let dv = self.beads[b].body.v - self.beads[a].body.v;
            let s = hertz.scale::<DAMPED>(d.norm_squared(), if DAMPED { dv.dot(&d) } else { 0.0 });
            // `s d` is the force on b, pushed away from a.
            self.beads[b].body.f += d * s;
            self.beads[a].body.f -= d * s;
        }
        for i in 0..self.bonds.len() {
            let Bond { a, b, k, rest } = self.bonds[i];
            let d = self.separation(a, b, length);
            let r = d.norm();
            if r > 0.0 {
                let pull = d * (k * (r - rest) / r);
                self.beads[a].body.f += pull;
                self.beads[b].body.f -= pull;
            }
        }
    }

    /// Elastic energy of the bead-bead contacts and of the bonds.
    pub fn energy(&self, length: f64) -> (f64, f64) {
        let contact = self
            .pairs
            .iter()
            .map(|p| p.hertz.energy(p.hertz.r_sum - self.separation(p.a, p.b, length).norm()))
            .sum();
        let bonds = self
            .bonds
            .iter()
            .map(|b| {
                let stretch = self.separation(b.a, b.b, length).norm() - b.rest;
                0.5 * b.k * stretch * stretch
            })
            .sum();
        (contact, bonds)
    }
}

/// One bead as a caller sees it (the picture, the dumps).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeadState {
    /// The bolus it belongs to (0-based, in table order).
    pub bolus: usize,
    pub diameter: f64,
    /// Its centre, z unwrapped.
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
}

impl Oesophagus {
    /// Boluses in the scene (1 without `[[bolus]]` tables).
    pub fn bolus_count(&self) -> usize {
        self.bodies.boluses.len()
    }

    /// Bolus `i`'s centre, the mean of its bead centres, z unwrapped (NaN past the last bolus).
    pub fn bolus_z_of(&self, i: usize) -> f64 {
        self.bodies.bolus_z(i)
    }

    /// Every bead, bolus by bolus, at the current time.
    pub fn beads(&self) -> Vec<BeadState> {
        let mut out = Vec::with_capacity(self.bodies.beads.len());
        for (bolus, range) in self.bodies.boluses.iter().enumerate() {
            for bead in &self.bodies.beads[range.clone()] {
                out.push(BeadState {
                    bolus,
                    diameter: bead.diameter,
                    position: bead.body.x,
                    velocity: bead.body.v + bead.body.f * self.pending_kick(bead.mass),
                });
            }
        }
        out
    }

    /// The mean over the boluses of their axial steps since [`Self::note_bolus_z`].
    pub(super) fn mean_bolus_step(&self) -> f64 {
        let b = &self.bodies;
        let steps = b.z_before.iter().enumerate().map(|(i, z0)| b.bolus_z(i) - z0);
        steps.sum::<f64>() / b.z_before.len() as f64
    }

    /// Keeps each bolus's z before a step (for [`Self::mean_bolus_step`]).
    pub(super) fn note_bolus_z(&mut self) {
        for i in 0..self.bodies.z_before.len() {
            self.bodies.z_before[i] = self.bodies.bolus_z(i);
        }
    }
}
