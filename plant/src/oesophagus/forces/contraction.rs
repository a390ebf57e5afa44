//! Ring contraction: f_c spread equally over a ring's particles, pointing
//! at the axis from each particle's current position.

use super::super::Oesophagus;
use controller::ActuatorWord;

impl Oesophagus {
    /// f_c spread over each ring of `rings`, pointing at the axis from each
    /// particle; `sign` -1 takes a contraction off again.
    #[inline(always)]
    pub(in crate::oesophagus) fn add_contraction(&mut self, rings: ActuatorWord, sign: f64) {
        #[cfg(test)]
        super::counters::bump(&super::counters::CONTRACTION);
        let n = self.scene.particles_per_ring as usize;
        let per_particle = sign * self.scene.f_c / n as f64;
        for k in 0..self.scene.rings {
            if !rings.contracts(k) {
                continue;
            }
            let start = k as usize * n;
            let (x, y) = (&self.x.x[start..][..n], &self.x.y[start..][..n]);
            let (fx, fy) = (&mut self.f.x[start..][..n], &mut self.f.y[start..][..n]);
            for i in 0..n {
                let rho = (x[i] * x[i] + y[i] * y[i]).sqrt();
                let s = if rho > 0.0 { per_particle / rho } else { 0.0 };
                fx[i] -= s * x[i];
                fy[i] -= s * y[i];
            }
        }
    }
}
