//! Blow-up detection: cheap checks folded into the passes the step makes
//! anyway, a full look at the state only when one of them fails, and an
//! energy bound checked every [`ENERGY_CHECK_EVERY`] control steps, at the
//! episode's last step, and every step when an unsafe step is allowed.

use super::error::{BlowUp, Cause};
use super::Oesophagus;
use crate::scene::Scene;
use nalgebra::Vector3;

/// Control steps between two energy checks (a pass over the particles, so
/// not every step).
pub const ENERGY_CHECK_EVERY: u64 = 128;
/// The energy bound: this times (the start energy plus every particle moved a
/// ring radius against its tether and the contraction).
pub const ENERGY_MARGIN: f64 = 10.0;

/// The limits a sane state stays within, and the blow-up that stopped the run.
#[derive(Clone, Debug)]
pub(super) struct Guards {
    /// Beyond this squared offset from its tether point (R^2) a particle may
    /// have crossed the axis, and the particles are examined.
    offset_trigger_sq: f64,
    /// (R + D/2)^2: a bolus centre farther from the axis has left the tube.
    bolus_radial_limit_sq: f64,
    /// No particle may be farther than this from its tether point.
    runaway: f64,
    /// Kinetic + spring energy bound (set once the start energy is known).
    energy_bound: f64,
    /// The bolus's squared speed at which its kinetic energy alone reaches
    /// the energy bound: the oracle for a non-physical bolus, checked every substep.
    bolus_speed_sq_limit: f64,
    /// The blow-up that stopped the run, if any.
    pub fault: Option<BlowUp>,
}

impl Guards {
    /// The limits of `scene`, for the smallest bead (the tube's radius
    /// limit) and the largest (the runaway distance).
    pub fn new(scene: &Scene) -> Guards {
        let n = f64::from(scene.particles_per_ring);
        let diameters = scene.boluses().iter().map(|b| b.diameter).collect::<Vec<_>>();
        let smallest = diameters.iter().copied().fold(f64::INFINITY, f64::min);
        let largest = diameters.iter().copied().fold(0.0, f64::max);
        Guards {
            offset_trigger_sq: scene.radius * scene.radius,
            bolus_radial_limit_sq: (scene.radius + 0.5 * smallest).powi(2),
            // The softest ring (`k_s` faults) gives the contraction the farthest reach.
            runaway: 2.0 * (scene.radius + largest)
                + 4.0 * scene.f_c / n / crate::scene::stiffness_range(scene).0,
            energy_bound: f64::INFINITY,
            bolus_speed_sq_limit: f64::INFINITY,
            fault: None,
        }
    }

    /// The energy bound from the start's energy `e0` for `count` particles.
    pub fn bound_energy(&mut self, scene: &Scene, e0: f64, count: usize) {
        let n = f64::from(scene.particles_per_ring);
        // The stiffest ring's tether (`k_s` faults) bounds every particle's.
        let k_s = crate::scene::stiffness_range(scene).1;
        let per_particle = 0.5 * k_s * scene.radius * scene.radius + scene.f_c / n * scene.radius;
        self.energy_bound = ENERGY_MARGIN * (e0 + count as f64 * per_particle);
        let lightest = scene.bolus_specs().map(|b| b.bead_mass()).fold(f64::INFINITY, f64::min);
        self.bolus_speed_sq_limit = 2.0 * self.energy_bound / lightest;
    }

    /// Whether the membrane's fast check passes: the largest measured
    /// offset `worst` below the trigger (NaN fails).
    #[inline(always)]
    pub fn offsets_pass(&self, worst: f64) -> bool {
        worst <= self.offset_trigger_sq
    }

    /// Whether a bead's fast checks pass: at `bolus` finite and inside the
    /// tube, and its velocity `speed` within the energy bound.
    #[inline(always)]
    pub fn pass(&self, bolus: Vector3<f64>, speed: Vector3<f64>) -> bool {
        bolus.x * bolus.x + bolus.y * bolus.y < self.bolus_radial_limit_sq
            && bolus.z.abs() < f64::MAX
            && speed.norm_squared() <= self.bolus_speed_sq_limit
    }
}

impl Oesophagus {
    /// A fast check failed during `substep` (0-based): looks at the state
    /// and records a blow-up if there is one. Returns whether there was.
    #[cold]
    #[inline(never)]
    pub(super) fn diagnose(&mut self, substep: u32) -> bool {
        match self.find_fault() {
            Some(cause) => {
                self.record(substep + 1, cause);
                true
            }
            None => false,
        }
    }

    fn record(&mut self, substep: u32, cause: Cause) {
        let step = self.steps_done + u64::from(substep > 0);
        self.guards.fault = Some(BlowUp {
            step,
            substep,
            substeps: self.scene.substeps,
            time: step as f64 * self.scene.dt,
            cause,
        });
    }

    /// The first thing wrong with the state, if anything.
    fn find_fault(&self) -> Option<Cause> {
        let limits = &self.guards;
        for bead in &self.bodies.beads {
            let (b, vb) = (bead.body.x, bead.body.v);
            if !(b.iter().chain(vb.iter()).all(|c| c.is_finite())) {
                return Some(Cause::BolusNotFinite);
            }
            if vb.norm_squared() > limits.bolus_speed_sq_limit {
                let bound = limits.bolus_speed_sq_limit.sqrt();
                return Some(Cause::BolusTooFast { speed: vb.norm(), bound });
            }
            let radial = (b.x * b.x + b.y * b.y).sqrt();
            if radial * radial >= limits.bolus_radial_limit_sq {
                return Some(Cause::BolusLeftTube { radial, limit: limits.bolus_radial_limit_sq.sqrt() });
            }
        }
        let n = self.scene.particles_per_ring as usize;
        for i in 0..self.x.len() {
            let (ring, particle) = (i / n, i % n);
            let (x, a) = (self.x.get(i), self.anchor.get(i));
            if !(x.iter().chain(self.v.get(i).iter()).all(|c| c.is_finite())) {
                return Some(Cause::MembraneNotFinite { ring, particle });
            }
            let offset = (x - a).norm();
            if offset > limits.runaway {
                return Some(Cause::Runaway { ring, particle, offset, bound: limits.runaway });
            }
            if x.x * a.x + x.y * a.y <= 0.0 {
                return Some(Cause::AxisCrossing { ring, particle });
            }
        }
        None
    }

    /// Kinetic plus spring energy against the bound.
    pub(super) fn check_energy(&mut self) {
        let e = self.energy();
        let energy = e.kinetic + e.springs;
        let bound = self.guards.energy_bound;
        if !energy.is_finite() {
            let cause = self.find_fault().unwrap_or(Cause::EnergyGrowth { energy, bound });
            self.record(0, cause);
        } else if energy > bound {
            self.record(0, Cause::EnergyGrowth { energy, bound });
        }
    }
}
