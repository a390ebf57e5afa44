//! Hertzian normal contact between the bolus and a membrane particle.
//!
//! Exactly LAMMPS's `pair_style gran/hertz/history` with no tangential part:
//! f_n = sqrt(delta) sqrt(R_eff) (k_n delta - m_eff gamma_n v_n), where v_n is
//! the normal relative velocity (positive when the pair separates). Like
//! LAMMPS (without `limit_damping`), the damping term may make the force
//! slightly attractive while a pair separates fast.

/// The constants of one contact pair type (bolus against membrane particle).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Hertz {
    /// r_bolus + r_particle: centres closer than this touch.
    pub r_sum: f64,
    /// k_n sqrt(R_eff): the elastic prefactor.
    pub elastic: f64,
    /// R_eff = r_i r_j / (r_i + r_j).
    pub r_eff: f64,
    /// k_n.
    pub k_n: f64,
    /// m_eff gamma_n: the damping prefactor (0 leaves damping out).
    pub damping: f64,
}

impl Hertz {
    /// The bolus-membrane pair of `scene`.
    pub fn of(scene: &crate::Scene) -> Hertz {
        Hertz::new(
            0.5 * scene.bolus_diameter,
            0.5 * scene.thickness,
            scene.bolus_mass,
            scene.particle_mass,
            scene.k_n,
            scene.gamma_n,
        )
    }

    pub fn new(
        r_bolus: f64,
        r_particle: f64,
        m_bolus: f64,
        m_particle: f64,
        k_n: f64,
        gamma_n: f64,
    ) -> Hertz {
        let r_eff = r_bolus * r_particle / (r_bolus + r_particle);
        let m_eff = m_bolus * m_particle / (m_bolus + m_particle);
        Hertz {
            r_sum: r_bolus + r_particle,
            elastic: k_n * r_eff.sqrt(),
            r_eff,
            k_n,
            damping: m_eff * gamma_n,
        }
    }

    /// The force on the particle is `scale * d`, with `d = x_particle -
    /// x_bolus`, `r2 = |d|^2` and `dv_dot_d = (v_particle - v_bolus) . d`;
    /// the bolus feels the opposite. Zero, exactly, for a pair out of
    /// contact. Written without branches so the contact loop vectorizes.
    #[inline(always)]
    pub fn scale<const DAMPED: bool>(&self, r2: f64, dv_dot_d: f64) -> f64 {
        let touching = r2 < self.r_sum * self.r_sum && r2 > 0.0;
        let r = if touching { r2.sqrt() } else { self.r_sum };
        // One division per pair, as LAMMPS's gran/hertz/history does.
        let inv_r = 1.0 / r;
        let delta = self.r_sum - r;
        let mut normal = self.k_n * delta * inv_r;
        if DAMPED {
            // m_eff gamma_n v_n / r, with v_n = dv . d / r positive when the pair separates.
            normal -= self.damping * dv_dot_d * (inv_r * inv_r);
        }
        if touching {
            (delta * self.r_eff).sqrt() * normal
        } else {
            0.0
        }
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
    use nalgebra::Vector3;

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
        let f = d * h.scale::<true>(d.norm_squared(), dv.dot(&d));
        assert!((f.x - expected).abs() < 1e-12 * expected, "{} vs {}", f.x, expected);
        assert_eq!((f.y, f.z), (0.0, 0.0));
        let f0 = d * h.scale::<false>(d.norm_squared(), 0.0);
        assert!((f0.x - h.elastic_force(delta)).abs() < 1e-12);
        // Separating fast, the damping term makes the force attractive, as in LAMMPS.
        assert!(h.scale::<true>(d.norm_squared(), 1000.0 * r) < 0.0);
        // Out of contact, and at the contact distance itself, exactly zero.
        assert_eq!(h.scale::<true>(h.r_sum * h.r_sum, -1.0), 0.0);
        assert_eq!(h.scale::<true>(4.0, -1.0), 0.0);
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
