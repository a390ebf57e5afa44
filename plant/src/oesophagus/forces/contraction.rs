//! Ring contraction: f_c spread equally over a ring's particles, pointing
//! at the axis from each particle's current position.

use super::super::lanes::{Lanes, Scalar};
use super::super::rings::set_bits;
use super::super::Oesophagus;

impl Oesophagus {
    /// f_c spread over each ring of `bits`, the rings `64 * word ..` of the
    /// tube (bit b is ring `64 * word + b`), pointing at the axis from each
    /// particle (a faulty muscle: its share of it); `sign` -1 takes a
    /// contraction off again. The baseline build's lanes (see
    /// [`Self::add_contraction_in`]).
    #[inline(always)]
    pub(in crate::oesophagus) fn add_contraction(&mut self, word: usize, bits: u64, sign: f64) {
        self.add_contraction_in::<Scalar>(word, bits, sign);
    }

    /// [`Self::add_contraction`] in [`Lanes`] `V`, four particles a vector
    /// (the ring's rest one by one, the same arithmetic).
    #[inline(always)]
    fn add_contraction_in<V: Lanes>(&mut self, word: usize, bits: u64, sign: f64) {
        #[cfg(test)]
        super::counters::bump(&super::counters::CONTRACTION);
        let n = self.scene.particles_per_ring as usize;
        let per_particle = sign * self.scene.f_c / n as f64;
        let zero = V::splat(0.0);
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
            let (Some(fx), Some(fy)) =
                (self.f.x.get_mut(start..start + n), self.f.y.get_mut(start..start + n))
            else {
                continue;
            };
            let (x, x_rest) = x.as_chunks::<4>();
            let (y, y_rest) = y.as_chunks::<4>();
            let (fx, fx_rest) = fx.as_chunks_mut::<4>();
            let (fy, fy_rest) = fy.as_chunks_mut::<4>();
            let pp = V::splat(per_particle);
            for (((x, y), fx), fy) in x.iter().zip(y).zip(fx.iter_mut()).zip(fy.iter_mut()) {
                let (xv, yv) = (V::load(x), V::load(y));
                let rho = xv.mul(xv).add(yv.mul(yv)).sqrt();
                // rho > 0: per_particle / rho, else +0.0.
                let s = pp.div(rho).and(zero.lt(rho));
                V::load(fx).sub(s.mul(xv)).store(fx);
                V::load(fy).sub(s.mul(yv)).store(fy);
            }
            for (((&x, &y), fx), fy) in
                x_rest.iter().zip(y_rest).zip(fx_rest.iter_mut()).zip(fy_rest.iter_mut())
            {
                let rho = (x * x + y * y).sqrt();
                let s = if rho > 0.0 { per_particle / rho } else { 0.0 };
                *fx -= s * x;
                *fy -= s * y;
            }
        }
    }

    /// Contraction of every ring in the held set, in the step's [`Lanes`].
    #[inline(always)]
    pub(in crate::oesophagus) fn add_held_contraction<V: Lanes>(&mut self) {
        for word in 0..self.contracting.words().len() {
            let bits = self.contracting.words()[word];
            if bits != 0 {
                self.add_contraction_in::<V>(word, bits, 1.0);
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
