//! Ring contraction: f_c spread equally over a ring's particles, pointing
//! at the axis from each particle's current position.

use super::super::rings::set_bits;
use super::super::Oesophagus;

impl Oesophagus {
    /// f_c spread over each ring of `bits`, the rings `64 * word ..` of the
    /// tube (bit b is ring `64 * word + b`), pointing at the axis from each
    /// particle; `sign` -1 takes a contraction off again.
    #[inline(always)]
    pub(in crate::oesophagus) fn add_contraction(&mut self, word: usize, bits: u64, sign: f64) {
        #[cfg(test)]
        super::counters::bump(&super::counters::CONTRACTION);
        let n = self.scene.particles_per_ring as usize;
        let per_particle = sign * self.scene.f_c / n as f64;
        for bit in set_bits(bits) {
            let start = (word * 64 + bit as usize) * n;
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
