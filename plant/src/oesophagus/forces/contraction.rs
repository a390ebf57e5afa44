//! Ring contraction: f_c spread equally over a ring's particles, pointing
//! at the axis from each particle's current position.

use super::super::rings::set_bits;
use super::super::Oesophagus;

impl Oesophagus {
    /// f_c spread over each ring of `bits`, the rings `64 * word ..` of the
    /// tube (bit b is ring `64 * word + b`), pointing at the axis from each
    /// particle (a faulty muscle: its share of it); `sign` -1 takes a
    /// contraction off again.
    #[inline(always)]
    pub(in crate::oesophagus) fn add_contraction(&mut self, word: usize, bits: u64, sign: f64) {
        #[cfg(test)]
        super::counters::bump(&super::counters::CONTRACTION);
        let n = self.scene.particles_per_ring as usize;
        let per_particle = sign * self.scene.f_c / n as f64;
        for bit in set_bits(bits) {
            let ring = word * 64 + bit as usize;
            let per_particle = match &self.muscle {
                Some(shares) => per_particle * shares.get(ring).copied().unwrap_or(1.0),
                None => per_particle,
            };
            let start = ring * n;
            let (Some(x), Some(y)) = (self.x.x.get(start..start + n), self.x.y.get(start..start + n)) else {
                continue;
            };
            let (fx, fy) = (&mut self.f.x[start..][..n], &mut self.f.y[start..][..n]);
            for i in 0..n {
                let rho = (x[i] * x[i] + y[i] * y[i]).sqrt();
                let s = if rho > 0.0 { per_particle / rho } else { 0.0 };
                fx[i] -= s * x[i];
                fy[i] -= s * y[i];
            }
        }
    }

    /// Contraction of every ring in the held set.
    #[inline(always)]
    pub(in crate::oesophagus) fn add_held_contraction(&mut self) {
        for word in 0..self.contracting.words().len() {
            let bits = self.contracting.words()[word];
            if bits != 0 {
                self.add_contraction(word, bits, 1.0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{Oesophagus, Scene};

    /// The force one ring's contraction adds to each particle: of a healthy
    /// ring, and of ring 4 with its muscle at `share`.
    fn contraction_of_ring_4(faults: &str) -> Vec<(f64, f64)> {
        let scene = Scene::default().with_override(faults).unwrap();
        let mut plant = Oesophagus::new(&scene).unwrap();
        let before = plant.f.clone();
        plant.add_contraction(0, (1 << 4) | (1 << 6), 1.0);
        let after = &plant.f;
        (0..before.x.len()).map(|i| (after.x[i] - before.x[i], after.y[i] - before.y[i])).collect()
    }

    /// A muscle at 0.5 pulls each of its particles with half the healthy
    /// force; a healthy ring beside it pulls as before, bit for bit.
    #[test]
    fn a_muscle_at_half_share_gives_half_the_force() {
        let healthy = contraction_of_ring_4("steps=400");
        let weak = contraction_of_ring_4("faults=[{ ring = 4, muscle = 0.5 }]");
        let n = Scene::default().particles_per_ring as usize;
        for (i, (h, w)) in healthy.iter().zip(&weak).enumerate() {
            match i / n {
                4 => {
                    assert!(h.0.hypot(h.1) > 0.0, "particle {i}: ring 4 contracts");
                    let close = |a: f64, b: f64| (a - 0.5 * b).abs() <= 1e-12 * b.abs().max(1e-300);
                    assert!(close(w.0, h.0) && close(w.1, h.1), "particle {i}: {w:?} vs half of {h:?}");
                }
                _ => {
                    assert_eq!((w.0.to_bits(), w.1.to_bits()), (h.0.to_bits(), h.1.to_bits()), "particle {i}")
                }
            }
        }
    }
}
