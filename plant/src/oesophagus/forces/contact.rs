//! Hertz contact of the bolus with the membrane particles in its reach
//! (the pair law itself is [`crate::contact::Hertz`]), bead by bead: every
//! bead of every bolus is a sphere seen by the membrane as the paper's
//! bolus is (one bead: exactly the paper's loop).
//!
//! Only the rings the bolus can reach are visited: those within
//! `r_bolus + r_particle` plus a bound on the membrane's current axial
//! offset (kept by the tether pass), so the search stays exact; of those,
//! a ring that provably cannot touch the bolus (radially too far, from its
//! largest offset) is skipped. Each ring is seen through its periodic image
//! nearest the bolus: the one convention of the contact force and the
//! contact energy.

use super::super::bodies::Bead;
use super::super::lanes::Lanes;
use super::super::Oesophagus;
use super::pairs::contact_pairs;
use nalgebra::Vector3;

/// One ring in reach of the bolus: its index, its particles' first index,
/// the shift along z of the periodic image the bolus sees and the z of that
/// image's tether circle.
pub(in crate::oesophagus) struct RingImage {
    pub ring: usize,
    pub start: usize,
    pub image: f64,
    pub centre: f64,
}

/// Particles `start..end` (whole rings, neighbours in the arrays), all
/// seen through the image shifted by `image` along z.
struct Run {
    start: usize,
    end: usize,
    image: f64,
}

impl Oesophagus {
    /// The rings bead `bead` can reach now, each once, as unwrapped ring
    /// indices: ring `k` of the tube seen through periodic image
    /// `k.div_euclid(N)`. Only these enter the contact loop.
    #[inline(always)]
    pub(in crate::oesophagus) fn rings_in_reach(&self, bead: usize) -> std::ops::RangeInclusive<i64> {
        let rings = i64::from(self.scene.rings);
        let spacing = self.scene.ring_spacing();
        let b = &self.bodies.beads[bead];
        let reach = b.hertz.r_sum + self.max_axial_offset;
        let zb = b.body.x.z;
        if !(zb.is_finite() && reach.is_finite()) {
            // A state that is blowing up (the step's checks report it): no
            // ring is in reach, rather than a range of 2^64 rings.
            return std::ops::RangeInclusive::new(1, 0);
        }
        let (lo, hi) = (((zb - reach) / spacing - 0.5).ceil(), ((zb + reach) / spacing - 0.5).floor());
        // The span is decided in floating point, where it cannot wrap.
        if hi - lo + 1.0 >= rings as f64 {
            // Reach spans the whole period: every ring once, each through its nearest image.
            let first = ((zb - 0.5 * self.scene.length) / spacing - 0.5).ceil() as i64;
            first..=first.saturating_add(rings - 1)
        } else {
            lo as i64..=hi as i64
        }
    }

    /// The rings in reach with the image each is seen through. The ring
    /// index and the image are stepped along the range (one division for
    /// the first ring, not two a ring: this runs every substep).
    #[inline(always)]
    pub(in crate::oesophagus) fn ring_images(&self, bead: usize) -> impl Iterator<Item = RingImage> + use<> {
        let n = self.scene.particles_per_ring as usize;
        let rings = i64::from(self.scene.rings);
        let length = self.scene.length;
        let spacing = self.scene.ring_spacing();
        let reach = self.rings_in_reach(bead);
        let first = *reach.start();
        // At most one period (rings_in_reach's bound); i128 cannot wrap.
        let count = (i128::from(*reach.end()) - i128::from(first) + 1).clamp(0, i128::from(rings)) as i64;
        // One division for both (rem_euclid beside div_euclid is a second
        // one): the remainder, in 0..rings, is exact in wrapping arithmetic.
        let mut wraps = first.div_euclid(rings);
        let mut ring = first.wrapping_sub(wraps.wrapping_mul(rings));
        (0..count).map(move |i| {
            let image = RingImage {
                ring: ring as usize,
                start: ring as usize * n,
                image: wraps as f64 * length,
                centre: (first.saturating_add(i) as f64 + 0.5) * spacing,
            };
            ring += 1;
            if ring == rings {
                (ring, wraps) = (0, wraps + 1);
            }
            image
        })
    }

    /// Whether no particle of ring `ring`, seen through the image whose
    /// tether circle is at z = `centre`, can touch bead `bead` now: a lower
    /// bound on every such distance, from the ring's largest offset from its
    /// tether points (radially) and the membrane's axial bound, is beyond
    /// contact by a margin far above round-off. Such a ring's contact force
    /// is exactly zero, so skipping it changes no result.
    #[inline(always)]
    fn out_of_reach(&self, ring: usize, centre: f64, bead: &Bead) -> bool {
        let Some(&offset_sq) = self.ring_offset_sq.get(ring) else {
            return false;
        };
        let b = bead.body.x;
        let radial_gap = self.scene.radius - offset_sq.sqrt() - (b.x * b.x + b.y * b.y).sqrt();
        let axial_gap = (centre - b.z).abs() - self.max_axial_offset;
        let (radial_gap, axial_gap) = (radial_gap.max(0.0), axial_gap.max(0.0));
        let r_sum = bead.hertz.r_sum;
        radial_gap * radial_gap + axial_gap * axial_gap > r_sum * r_sum * (1.0 + 1e-9)
    }

    /// How many rings the contact loop visits at the current state (those in
    /// reach and not provably out of contact), and how many it skips of
    /// those in reach, summed over the beads: what the force evaluation that
    /// ended the last step paid for. A diagnostic for benchmarks; the loop
    /// itself keeps no count.
    pub fn contact_rings(&self) -> (usize, usize) {
        let (mut visited, mut skipped) = (0, 0);
        for (b, bead) in self.bodies.beads.iter().enumerate() {
            for RingImage { ring, centre, .. } in self.ring_images(b) {
                if self.out_of_reach(ring, centre, bead) {
                    skipped += 1;
                } else {
                    visited += 1;
                }
            }
        }
        (visited, skipped)
    }

    /// Per ring, the normal contact force the boluses press on its particles
    /// now (summed over its particles and every bead; positive pushes the
    /// wall outward), recomputed from the current positions and velocities
    /// with the pair law the step uses. What a manometry sensor on the ring
    /// integrates; read by `hil`'s wave metrics for the wall pressure. Zero
    /// for a ring out of contact. Not used by the step itself.
    pub fn ring_contact_forces(&self) -> Vec<f64> {
        let n = self.scene.particles_per_ring as usize;
        let mut forces = vec![0.0; self.scene.rings as usize];
        if self.scene.k_n <= 0.0 {
            return forces;
        }
        for (b, bead) in self.bodies.beads.iter().enumerate() {
            let (xb, vb, hertz) = (bead.body.x, bead.body.v, &bead.hertz);
            for RingImage { ring, start, image, .. } in self.ring_images(b) {
                let mut sum = 0.0;
                for i in start..start + n {
                    let mut d = self.x.get(i) - xb;
                    d.z = (self.x.z[i] + image) - xb.z;
                    let r2 = d.norm_squared();
                    let s = if hertz.damping > 0.0 {
                        hertz.scale::<true>(r2, (self.v.get(i) - vb).dot(&d))
                    } else {
                        hertz.scale::<false>(r2, 0.0)
                    };
                    // The pair force s d, along the line of centres: s |d| outward.
                    sum += s * r2.sqrt();
                }
                if let Some(f) = forces.get_mut(ring) {
                    *f += sum;
                }
            }
        }
        forces
    }

    /// Hertz contact of every bead with the particles of the rings in its
    /// reach, bead after bead ([`Self::add_bead_contact`]).
    #[inline(always)]
    pub(in crate::oesophagus) fn add_contact<const DAMPED: bool, V: Lanes>(&mut self) {
        #[cfg(test)]
        super::counters::bump(if DAMPED {
            &super::counters::CONTACT_DAMPED
        } else {
            &super::counters::CONTACT_UNDAMPED
        });
        match self.bodies.beads.len() {
            // The paper's one bolus: no loop over the beads is live across
            // the pair loop (its state cost the pair loop registers).
            1 => self.add_bead_contact::<DAMPED, V>(0),
            beads => {
                for bead in 0..beads {
                    self.add_bead_contact::<DAMPED, V>(bead);
                }
            }
        }
    }

    /// Hertz contact of bead `bead` with the particles of the rings in reach.
    ///
    /// Neighbouring rings visited through the same image are one run of
    /// particles, and each run is one pass of the pair loop (the rings'
    /// set-up paid once a run, not once a ring); the bead's force is still
    /// summed ring by ring, in ring order, so its rounding is that of a
    /// loop over the rings.
    #[inline(always)]
    fn add_bead_contact<const DAMPED: bool, V: Lanes>(&mut self, b: usize) {
        let n = self.scene.particles_per_ring as usize;
        let mut fb = Vector3::zeros();
        let mut run: Option<Run> = None;
        // A copy: the loops below see locals only (a reference into the
        // beads costs the pair loop its vectorization).
        let Some(&bead) = self.bodies.beads.get(b) else {
            return;
        };
        for RingImage { ring, start, image, centre } in self.ring_images(b) {
            if self.out_of_reach(ring, centre, &bead) {
                continue;
            }
            // A ring the contact may push is moved by the next membrane pass (rest.rs).
            self.awake.insert(ring as u32);
            match &mut run {
                Some(r) if r.end == start && r.image == image => r.end += n,
                _ => {
                    if let Some(done) = run.take() {
                        self.contact_run::<DAMPED, V>(done, &bead, &mut fb);
                    }
                    run = Some(Run { start, end: start + n, image });
                }
            }
        }
        if let Some(done) = run {
            self.contact_run::<DAMPED, V>(done, &bead, &mut fb);
        }
        self.bodies.beads[b].body.f += fb;
    }

    /// The contact forces on the particles of `run`, added to the force
    /// columns; the force on the bolus is added to `fb` ring by ring (not
    /// summed over the run first: that would round differently).
    #[inline(always)]
    fn contact_run<const DAMPED: bool, V: Lanes>(
        &mut self,
        Run { start, end, image }: Run,
        bead: &Bead,
        fb: &mut Vector3<f64>,
    ) {
        let n = self.scene.particles_per_ring as usize;
        let (x, v, f) = (&self.x, &self.v, &mut self.f);
        let Bead { body, hertz, .. } = *bead;
        // Through the image at +0.0 (the tube's own period) the kernel leaves the shift out:
        // (z + 0.0) - zb is z - zb for every z unless zb is +0.0 (z = -0.0 then gives +0.0
        // against -0.0), and one vector fewer live in the pair loop spares it moves.
        macro_rules! pairs {
            ($imaged:literal) => {
                contact_pairs::<DAMPED, $imaged, V>(
                    &hertz,
                    &mut f.x[start..end],
                    &mut f.y[start..end],
                    &mut f.z[start..end],
                    &x.x[start..end],
                    &x.y[start..end],
                    &x.z[start..end],
                    &v.x[start..end],
                    &v.y[start..end],
                    &v.z[start..end],
                    body.x,
                    body.v,
                    image,
                    n,
                    fb,
                )
            };
        }
        if image.to_bits() == 0 && body.x.z.to_bits() != 0 {
            pairs!(false);
        } else {
            pairs!(true);
        }
    }

    /// Elastic energy of the membrane contacts now, bead after bead.
    pub(in crate::oesophagus) fn contact_energy(&self) -> f64 {
        let n = self.scene.particles_per_ring as usize;
        let mut energy = 0.0;
        for (b, bead) in self.bodies.beads.iter().enumerate() {
            let (xb, hertz) = (bead.body.x, &bead.hertz);
            for RingImage { start, image, .. } in self.ring_images(b) {
                for i in start..start + n {
                    let d =
                        Vector3::new(self.x.x[i] - xb.x, self.x.y[i] - xb.y, (self.x.z[i] + image) - xb.z);
                    energy += hertz.energy(hertz.r_sum - d.norm());
                }
            }
        }
        energy
    }
}

#[cfg(test)]
mod tests {
    use super::super::super::state::LANES;
    use super::super::super::Oesophagus;
    use super::RingImage;
    use crate::Scene;
    use controller::Window;

    /// The contact force on the bolus, as a plain loop over the rings in
    /// reach computes it: each ring's pair forces summed in lanes, the rings
    /// added one after the other.
    fn bolus_force_ring_by_ring(plant: &Oesophagus) -> nalgebra::Vector3<f64> {
        let n = plant.scene.particles_per_ring as usize;
        let bead = &plant.bodies.beads[0];
        let (xb, vb) = (bead.body.x, bead.body.v);
        let mut fb = nalgebra::Vector3::zeros();
        for RingImage { ring, start, image, centre } in plant.ring_images(0) {
            if plant.out_of_reach(ring, centre, bead) {
                continue;
            }
            let mut lanes = [nalgebra::Vector3::zeros(); LANES];
            for j in 0..n {
                let i = start + j;
                let mut d = plant.x.get(i) - xb;
                d.z = (plant.x.z[i] + image) - xb.z;
                let s = bead.hertz.scale::<true>(d.norm_squared(), (plant.v.get(i) - vb).dot(&d));
                let lane = if j < n - n % LANES { j % LANES } else { 0 };
                lanes[lane] -= d * s;
            }
            let ring_sum = lanes.iter().fold(nalgebra::Vector3::zeros(), |a, l| a + l);
            fb += ring_sum;
        }
        fb
    }

    /// Contact over runs of rings rounds the bolus's force exactly as the
    /// ring-by-ring loop, also where the rings in reach wrap round the
    /// period (two runs) and for a ring size that is not a multiple of the lanes.
    #[test]
    fn contact_runs_round_as_a_loop_over_the_rings() {
        let mut compared = 0;
        for (n, z0) in [(24, 0.2), (24, 7.9), (27, 0.05), (24, 4.2)] {
            let scene = Scene::default()
                .with_override(&format!("particles_per_ring={n}"))
                .unwrap()
                .with_override(&format!("bolus_z0={z0}"))
                .unwrap();
            let mut plant = Oesophagus::new(&scene).unwrap();
            let mut sensor = plant.sense();
            for _ in 0..100 {
                sensor = plant.step(Window::HUMAN.actuate(sensor, scene.rings)).unwrap().sensor;
                let (got, want) = (plant.bodies.beads[0].body.f, bolus_force_ring_by_ring(&plant));
                assert!(got.iter().zip(want.iter()).all(|(a, b)| a.to_bits() == b.to_bits()), "{got} {want}");
                compared += usize::from(want.norm() > 0.0);
            }
        }
        assert!(compared > 300, "the bolus was in contact at only {compared} steps");
    }

    /// Each ring's contact force adds up to at least the force on the bolus
    /// (undamped, every pair pushes: the sum of magnitudes bounds the
    /// magnitude of the sum), is nonzero on some ring exactly when the bolus
    /// is pushed, and is zero far from the bolus.
    #[test]
    fn ring_contact_forces_bound_the_bolus_force() {
        let scene = Scene::default().with_override("gamma_n=0").unwrap();
        let mut plant = Oesophagus::new(&scene).unwrap();
        let mut sensor = plant.sense();
        let mut touching = 0;
        for _ in 0..100 {
            sensor = plant.step(Window::HUMAN.actuate(sensor, scene.rings)).unwrap().sensor;
            let rings = plant.ring_contact_forces();
            let bolus = plant.bodies.beads[0].body.f.norm();
            let sum: f64 = rings.iter().sum();
            assert!(rings.iter().all(|&f| f >= 0.0), "{rings:?}");
            assert!(sum >= bolus * (1.0 - 1e-12), "rings {sum}, bolus {bolus}");
            assert_eq!(sum > 0.0, bolus > 0.0);
            let z = plant.bolus_position().z.rem_euclid(scene.length) / scene.ring_spacing();
            let far = (z.floor() as usize + scene.rings as usize / 2) % scene.rings as usize;
            assert_eq!(rings[far], 0.0, "ring {far}, bolus at ring {z}");
            touching += usize::from(bolus > 0.0);
        }
        assert!(touching > 50, "the bolus touched the wall at {touching} steps");
    }

    /// A ring the contact loop skips has no particle in contact, over whole
    /// episodes; and the skip does happen (the test is not vacuous).
    #[test]
    fn skipped_rings_are_out_of_contact() {
        for overrides in [&[][..], &["gamma_n=0", "f_c=40"][..], &["integrator=tether_exact"][..]] {
            let scene = overrides.iter().fold(Scene::default(), |s, o| s.with_override(o).unwrap());
            let mut plant = Oesophagus::new(&scene).unwrap();
            let n = scene.particles_per_ring as usize;
            let (mut skipped, mut visited) = (0, 0);
            let mut sensor = plant.sense();
            for _ in 0..scene.steps {
                for RingImage { ring, start, image, centre } in plant.ring_images(0) {
                    if !plant.out_of_reach(ring, centre, &plant.bodies.beads[0]) {
                        visited += 1;
                        continue;
                    }
                    skipped += 1;
                    for i in start..start + n {
                        let bead = &plant.bodies.beads[0];
                        let mut d = plant.x.get(i) - bead.body.x;
                        d.z += image;
                        assert!(
                            d.norm() >= bead.hertz.r_sum,
                            "{overrides:?}: ring {ring} skipped in contact"
                        );
                    }
                }
                sensor = plant.step(Window::HUMAN.actuate(sensor, scene.rings)).unwrap().sensor;
            }
            assert!(skipped > 0 && visited > 0, "{overrides:?}: {skipped} skipped, {visited} visited");
        }
    }
}
