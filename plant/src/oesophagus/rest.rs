//! Rings at rest: the membrane pass skips them, exactly.
//!
//! At the static start the rings out of the bolus's reach sit on their
//! tether points with zero velocity and zero force. Under velocity Verlet
//! such a particle is a fixed point bit for bit: `v + (+0.0) c = +0.0`,
//! `x + (+0.0) h = x`, `(a - x) k_s = +0.0`. So the pass, the offset bounds
//! and the contraction loop can leave those rings out and every result is
//! the same bits. A ring wakes ([`Oesophagus::awake`]) when it starts to
//! contract or the contact loop visits it; nothing else puts force on it.
//! On the paper's episode about a third of the ring-steps are at rest (the
//! tube ahead of the bolus); on a long tube most of it.
//!
//! Only the Verlet integrator skips: the exact-tether rotation turns a zero
//! displacement into -0.0 for some step sizes, which is not the same bits.

use super::forces::Tethers;
use super::Oesophagus;

impl Oesophagus {
    /// Marks as resting every ring whose particles are exactly at rest (see
    /// the module doc); the others stay awake. Called once, on the start
    /// (where nothing contracts).
    pub(super) fn find_resting_rings(&mut self) {
        if !matches!(self.tethers, Tethers::InForces) {
            return;
        }
        let n = self.scene.particles_per_ring as usize;
        let zero = 0.0f64.to_bits();
        let at_rest = |i: usize| {
            let (x, a, v, f) = (self.x.get(i), self.anchor.get(i), self.v.get(i), self.f.get(i));
            (0..3).all(|c| {
                x[c].to_bits() == a[c].to_bits()
                    && (x[c] + 0.0).to_bits() == x[c].to_bits()
                    && v[c].to_bits() == zero
                    && f[c].to_bits() == zero
            })
        };
        self.awake.clear();
        for ring in 0..self.scene.rings {
            let first = ring as usize * n;
            if !(first..first + n).all(at_rest) {
                self.awake.insert(ring);
            }
        }
    }

    /// The rings the membrane pass moves now (the others are exactly at rest).
    pub fn awake_rings(&self) -> &super::RingSet {
        &self.awake
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Oesophagus, RingSet};
    use crate::Scene;
    use controller::Window;

    /// Every bit of the state that the episode's physics writes.
    fn bits(plant: &Oesophagus) -> Vec<u64> {
        let columns = [&plant.x, &plant.v, &plant.f];
        let mut out: Vec<u64> = columns
            .iter()
            .flat_map(|c| c.x.iter().chain(&c.y).chain(&c.z).map(|v| v.to_bits()))
            .chain(plant.offset_sq.iter().chain(&plant.ring_offset_sq).map(|v| v.to_bits()))
            .collect();
        let b = &plant.bodies.beads[0].body;
        out.extend(b.x.iter().chain(b.v.iter()).chain(b.f.iter()).map(|v| v.to_bits()));
        out.push(plant.max_axial_offset.to_bits());
        out
    }

    /// Skipping the resting rings changes no bit of the state or of the
    /// energy, at any step, against the same plant with every ring awake; the skip does happen
    /// (rings rest at the start and some still rest late in the episode);
    /// and a ring marked resting is exactly on its tether points at rest.
    #[test]
    fn skipping_resting_rings_changes_no_bit() {
        let scenes = [
            vec![],
            vec!["bolus_z0=0.1"],
            vec!["gamma_n=0"],
            vec!["k_n=0"],
            vec!["substeps=3"],
            vec!["rings=32", "length=12.8"],
            vec!["particles_per_ring=27"],
        ];
        for overrides in scenes {
            let scene = overrides.iter().fold(Scene::default(), |s, o| s.with_override(o).unwrap());
            let mut skipping = Oesophagus::new(&scene).unwrap();
            let mut every = skipping.clone();
            every.awake = RingSet::all(scene.rings);
            let resting_at_start = scene.rings as usize - skipping.awake.iter().count();
            assert!(resting_at_start > 0, "{overrides:?}: no ring rests at the start");
            let n = scene.particles_per_ring as usize;
            let (mut sensor, mut resting_ring_steps) = (skipping.sense(), 0);
            for step in 0..scene.steps.min(200) {
                let word = Window::HUMAN.actuate(sensor, scene.rings);
                let (a, b) = (skipping.step(word).unwrap(), every.step(word).unwrap());
                assert_eq!(
                    (a.sensor, a.dz.to_bits()),
                    (b.sensor, b.dz.to_bits()),
                    "{overrides:?} step {step}"
                );
                assert!(bits(&skipping) == bits(&every), "{overrides:?}: the states differ at step {step}");
                let energy = |p: &Oesophagus| {
                    let e = p.energy();
                    [e.kinetic, e.springs, e.contact].map(f64::to_bits)
                };
                assert_eq!(
                    energy(&skipping),
                    energy(&every),
                    "{overrides:?}: the energy differs at step {step}"
                );
                sensor = a.sensor;
                for ring in (0..scene.rings).filter(|&r| !skipping.awake.contains(r)) {
                    resting_ring_steps += 1;
                    for i in ring as usize * n..(ring as usize + 1) * n {
                        assert!(
                            skipping.x.get(i) == skipping.anchor.get(i)
                                && skipping.v.get(i).norm() == 0.0
                                && skipping.f.get(i).norm() == 0.0
                        );
                    }
                }
            }
            assert!(resting_ring_steps > 0, "{overrides:?}: the skip never happened");
        }
    }

    /// Under the exact-tether split every ring is moved (no skip), and an
    /// open-loop contraction wakes the rings it contracts.
    #[test]
    fn only_verlet_skips_and_contraction_wakes() {
        let scene = Scene::default().with_override("integrator=tether_exact").unwrap();
        let plant = Oesophagus::new(&scene).unwrap();
        assert_eq!(plant.awake_rings().iter().count(), scene.rings as usize);
        let scene = Scene::default().with_override("k_n=0").unwrap();
        let mut plant = Oesophagus::open_loop(&scene).unwrap();
        assert_eq!(plant.awake_rings().iter().count(), 0, "nothing moves without contact or contraction");
        let mut rings = RingSet::new(scene.rings);
        rings.insert(7);
        plant.step_rings(&rings).unwrap();
        assert_eq!(plant.awake_rings().iter().collect::<Vec<_>>(), vec![7]);
    }
}
