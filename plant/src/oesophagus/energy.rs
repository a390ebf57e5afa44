//! Mechanical energy: the one computation, for callers and for the blow-up
//! guard's energy bound.

use super::state::{per_axis, LaneSum, LANES};
use super::Oesophagus;

/// Mechanical energy, split by term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Energy {
    pub kinetic: f64,
    pub springs: f64,
    pub contact: f64,
}

impl Energy {
    pub fn total(&self) -> f64 {
        self.kinetic + self.springs + self.contact
    }
}

impl Oesophagus {
    /// Kinetic, spring and contact energy at the current time (contraction
    /// work is not counted; the bonds of soft boluses are springs, their
    /// beads' contact with each other is contact). The membrane's sums run in lanes (one
    /// vectorized pass); contact takes each ring's periodic image nearest
    /// the bolus, as the contact force does.
    ///
    /// The pass visits the awake rings only, exactly: a ring at rest (rest.rs) adds +0.0 to
    /// both sums (each particle on its tether point, velocity and force +0.0), and a sum of
    /// squares, never -0.0, stays the same bits under +0.0. Every particle visited goes into
    /// the lane a pass over all of them gives it (lane i % LANES, the remainder lane 0), in
    /// the same order.
    pub fn energy(&self) -> Energy {
        let c = self.pending_kick(self.scene.particle_mass);
        let n = self.scene.particles_per_ring as usize;
        let (mut kinetic, mut springs) = (0.0, 0.0);
        per_axis(|axis| {
            let (x, v, f, a) = (&self.x[axis], &self.v[axis], &self.f[axis], &self.anchor[axis]);
            let (mut k, mut s) = (LaneSum::new(), LaneSum::new());
            let one = |k: &mut LaneSum, s: &mut LaneSum, lane: usize, i: usize| {
                let vi = v[i] + f[i] * c;
                let u = x[i] - a[i];
                k.add(lane, vi * vi);
                s.add(lane, u * u);
            };
            // The particles past the last whole chunk of lanes: lane 0, after every chunk.
            let tail = x.len() - x.len() % LANES;
            for run in self.awake.runs() {
                let (first, end) = (run.start as usize * n, run.end as usize * n);
                let body_end = end.min(tail);
                let chunks_from = first.next_multiple_of(LANES).min(body_end);
                let chunks_to = (body_end - body_end % LANES).max(chunks_from);
                for i in first..chunks_from {
                    one(&mut k, &mut s, i % LANES, i);
                }
                let chunks = x[chunks_from..chunks_to]
                    .chunks_exact(LANES)
                    .zip(v[chunks_from..chunks_to].chunks_exact(LANES))
                    .zip(f[chunks_from..chunks_to].chunks_exact(LANES))
                    .zip(a[chunks_from..chunks_to].chunks_exact(LANES));
                for (((x, v), f), a) in chunks {
                    for l in 0..LANES {
                        let vi = v[l] + f[l] * c;
                        let u = x[l] - a[l];
                        k.add(l, vi * vi);
                        s.add(l, u * u);
                    }
                }
                for i in chunks_to..body_end {
                    one(&mut k, &mut s, i % LANES, i);
                }
                for i in first.max(tail)..end {
                    one(&mut k, &mut s, 0, i);
                }
            }
            kinetic += k.value();
            springs += s.value();
        });
        let mut kinetic = 0.5 * self.scene.particle_mass * kinetic;
        for bead in &self.bodies.beads {
            let vb = bead.body.v + bead.body.f * self.pending_kick(bead.mass);
            kinetic += 0.5 * bead.mass * vb.norm_squared();
        }
        let springs = match self.stiffness.as_deref() {
            None => 0.5 * self.scene.k_s * springs,
            Some(per_ring) => 0.5 * self.stiff_tether_energy(per_ring),
        };
        let (mut springs, mut contact) = (springs, self.contact_energy());
        if self.bodies.interact() {
            let (beads, bonds) = self.bodies.energy(self.scene.length);
            contact += beads;
            springs += bonds;
        }
        Energy { kinetic, springs, contact }
    }
}

impl Oesophagus {
    /// Twice the tethers' energy when the rings' stiffnesses differ (`k_s`
    /// faults): each ring's k times its particles' squared offsets.
    #[inline(never)]
    fn stiff_tether_energy(&self, per_ring: &[f64]) -> f64 {
        let n = (self.scene.particles_per_ring as usize).max(1);
        let mut sum = 0.0;
        for (ring, &k) in per_ring.iter().enumerate() {
            let mut ring_sum = 0.0;
            per_axis(|axis| {
                let (x, a) = (&self.x[axis], &self.anchor[axis]);
                for i in ring * n..((ring + 1) * n).min(x.len()) {
                    let u = x[i] - a[i];
                    ring_sum += u * u;
                }
            });
            sum += k * ring_sum;
        }
        sum
    }
}
