//! Hertzian normal contact between the bolus and a membrane particle.
//!
//! Exactly LAMMPS's `pair_style gran/hertz/history` with no tangential part:
//! f_n = sqrt(delta) sqrt(R_eff) (k_n delta - m_eff gamma_n v_n), where v_n is
//! the normal relative velocity (positive when the pair separates). Like
//! LAMMPS (without `limit_damping`), the damping term may make the force
//! slightly attractive while a pair separates fast.

use nalgebra::Vector3;

/// The constants of one contact pair type (bolus against membrane particle).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Hertz {
    /// r_bolus + r_particle: centres closer than this touch.
    pub r_sum: f64,
    /// k_n sqrt(R_eff): the elastic prefactor.
    pub elastic: f64,
    /// sqrt(R_eff).
    pub sqrt_r_eff: f64,
    /// k_n.
    pub k_n: f64,
    /// m_eff gamma_n: the damping prefactor (0 leaves damping out).
    pub damping: f64,
}

impl Hertz {
    pub fn new(r_bolus: f64, r_particle: f64, m_bolus: f64, m_particle: f64, k_n: f64, gamma_n: f64) -> Hertz {
        let r_eff = r_bolus * r_particle / (r_bolus + r_particle);
        let m_eff = m_bolus * m_particle / (m_bolus + m_particle);
        Hertz {
            r_sum: r_bolus + r_particle,
            elastic: k_n * r_eff.sqrt(),
            sqrt_r_eff: r_eff.sqrt(),
            k_n,
            damping: m_eff * gamma_n,
        }
    }

    /// Force on the particle at `d = x_particle - x_bolus`, moving at
    /// `dv = v_particle - v_bolus` relative to it; `None` when they do not touch.
    /// The bolus feels the opposite force.
    #[inline(always)]
    pub fn force<const DAMPED: bool>(&self, d: Vector3<f64>, dv: Vector3<f64>) -> Option<Vector3<f64>> {
        let r2 = d.norm_squared();
        if r2 >= self.r_sum * self.r_sum || r2 == 0.0 {
            return None;
        }
        let r = r2.sqrt();
        let delta = self.r_sum - r;
        let sqrt_delta_r_eff = (delta).sqrt() * self.sqrt_r_eff;
        let mut normal = self.k_n * delta;
        if DAMPED {
            let v_n = dv.dot(&d) / r;
            normal -= self.damping * v_n;
        }
        Some(d * (sqrt_delta_r_eff * normal / r))
    }

    /// Elastic energy stored in a contact of overlap `delta`: (2/5) k_n sqrt(R_eff) delta^(5/2).
    pub fn energy(&self, delta: f64) -> f64 {
        if delta <= 0.0 {
            0.0
        } else {
            0.4 * self.elastic * delta * delta * delta.sqrt()
        }
    }

    /// Magnitude of the elastic force at overlap `delta` (no damping).
    pub fn elastic_force(&self, delta: f64) -> f64 {
        if delta <= 0.0 {
            0.0
        } else {
            self.elastic * delta * delta.sqrt()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_matches_the_hertz_formula() {
        // Bolus r = 1.25, particle r = 0.2, masses 12 and 1, k_n 1000, gamma_n 1.
        let h = Hertz::new(1.25, 0.2, 12.0, 1.0, 1000.0, 1.0);
        let (r_eff, m_eff): (f64, f64) = (1.25 * 0.2 / 1.45, 12.0 / 13.0);
        let r = 1.3; // overlap 0.15, along x
        let d = Vector3::new(r, 0.0, 0.0);
        let approach = -0.7; // particle moving towards the bolus
        let dv = Vector3::new(approach, 0.0, 0.0);
        let delta: f64 = 0.15;
        let expected = delta.sqrt() * r_eff.sqrt() * (1000.0 * delta - m_eff * 1.0 * approach);
        let f = h.force::<true>(d, dv).unwrap();
        assert!((f.x - expected).abs() < 1e-12 * expected, "{} vs {}", f.x, expected);
        assert_eq!((f.y, f.z), (0.0, 0.0));
        let f0 = h.force::<false>(d, dv).unwrap();
        assert!((f0.x - h.elastic_force(delta)).abs() < 1e-12);
        assert!(h.force::<true>(Vector3::new(1.45, 0.0, 0.0), dv).is_none());
    }

    #[test]
    fn energy_is_the_integral_of_the_force() {
        let h = Hertz::new(1.25, 0.2, 12.0, 1.0, 1000.0, 0.0);
        let (a, b) = (0.05, 0.3);
        let n = 20_000;
        let dx = (b - a) / n as f64;
        let integral: f64 = (0..n).map(|i| h.elastic_force(a + (i as f64 + 0.5) * dx) * dx).sum();
        assert!((integral - (h.energy(b) - h.energy(a))).abs() < 1e-6 * integral);
    }
}
