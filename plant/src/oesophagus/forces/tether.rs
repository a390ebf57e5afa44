//! The tether springs, f = k_s (anchor - x), and where their forces live.
//!
//! The one thing the two integrators keep differently: velocity Verlet adds
//! the tether force to the force columns with every other term, the
//! exact-tether split never puts it there (it integrates the spring as a
//! rotation). [`Tethers`] says which, so no code has to know it from the
//! scene's integrator.

use super::super::state::{per_axis, Columns};
use super::super::Oesophagus;
use crate::scene::Scene;
use nalgebra::Vector3;

/// Where the tether forces are.
#[derive(Clone, Debug)]
pub(in crate::oesophagus) enum Tethers {
    /// Velocity Verlet: the force columns hold all forces, tether included,
    /// so right after the drift they hold k_s times each offset.
    InForces,
    /// Exact tethers: the force columns hold only contact and contraction.
    Exact {
        /// Each particle's displacement from its tether point, kept by the rotation.
        disp: Columns,
        /// The exact tether flow over one physics step.
        rotation: Rotation,
    },
}

impl Tethers {
    /// The tether forces' home for `scene`, and the force columns at positions `x`
    /// (before contact and contraction are added).
    pub fn start(scene: &Scene, x: &Columns, anchor: &Columns) -> (Tethers, Columns) {
        let mut f = Columns::zeros(x.len());
        match scene.integrator {
            crate::Integrator::Verlet => {
                per_axis(|a| tether(&mut f[a], &x[a], &anchor[a], scene.k_s));
                (Tethers::InForces, f)
            }
            crate::Integrator::TetherExact => {
                let mut disp = Columns::zeros(x.len());
                per_axis(|a| {
                    for (d, (x, a)) in disp[a].iter_mut().zip(x[a].iter().zip(&anchor[a])) {
                        *d = x - a;
                    }
                });
                let rotation = Rotation::new(scene.k_s / scene.particle_mass, scene.physics_dt());
                (Tethers::Exact { disp, rotation }, f)
            }
        }
    }
}

/// f = k_s (anchor - x), one component.
#[inline(always)]
fn tether(f: &mut [f64], x: &[f64], anchor: &[f64], k_s: f64) {
    for ((f, x), a) in f.iter_mut().zip(x).zip(anchor) {
        *f = (a - x) * k_s;
    }
}

/// The exact flow of u'' = -omega^2 u over one step h.
#[derive(Clone, Copy, Debug)]
pub(in crate::oesophagus) struct Rotation {
    pub cos: f64,
    pub sin_over_omega: f64,
    pub omega_sin: f64,
}

impl Rotation {
    pub fn new(omega_sq: f64, h: f64) -> Rotation {
        let omega = omega_sq.sqrt();
        let (sin, cos) = (omega * h).sin_cos();
        Rotation { cos, sin_over_omega: sin / omega, omega_sin: omega * sin }
    }
}

impl Oesophagus {
    /// How far each ring's particles are from their tether points, for
    /// sensing, and a bound on the axial offset, for the contact search:
    /// from the tether forces alone (Verlet, right after the drift) or the
    /// displacements (exact tethers). Returns the largest squared value
    /// measured (blow-up detection).
    #[inline(always)]
    pub(in crate::oesophagus) fn measure_offsets(&mut self) -> f64 {
        let n = self.scene.particles_per_ring as usize;
        // Rounded up a little: these are bounds, never underestimates.
        self.max_axial_offset = match &self.tethers {
            Tethers::InForces => {
                let k_s = self.scene.k_s;
                measure(&mut self.ring_offset_sq, &self.f, n, (1.0 + 1e-12) / (k_s * k_s))
            }
            Tethers::Exact { disp, .. } => measure(&mut self.ring_offset_sq, disp, n, 1.0 + 1e-12),
        };
        super::super::state::largest(&self.ring_offset_sq)
    }

    /// The total force on membrane particle `i` now, tether included.
    pub(in crate::oesophagus) fn total_force(&self, i: usize) -> Vector3<f64> {
        match self.tethers {
            Tethers::InForces => self.f.get(i),
            Tethers::Exact { .. } => self.f.get(i) + (self.anchor.get(i) - self.x.get(i)) * self.scene.k_s,
        }
    }
}

/// Per ring, the largest squared offset from the tether point, from the
/// per-particle columns `src` (tether forces, or displacements) scaled by
/// `inverse_sq`. Returns a bound on the axial offset.
#[inline(always)]
fn measure(ring_offset_sq: &mut [f64], src: &Columns, n: usize, inverse_sq: f64) -> f64 {
    let mut axial_sq: f64 = 0.0;
    for (k, offset_sq) in ring_offset_sq.iter_mut().enumerate() {
        let start = k * n;
        let (all, axial) = largest_offsets(&src.x[start..][..n], &src.y[start..][..n], &src.z[start..][..n]);
        *offset_sq = all * inverse_sq;
        axial_sq = if axial > axial_sq { axial } else { axial_sq };
    }
    (axial_sq * inverse_sq).sqrt() * (1.0 + 1e-12)
}

/// The largest |f|^2 and the largest f_z^2 over one ring's columns.
/// As plain `f64::max` reductions, which the compiler vectorizes (lane-wise
/// maxima by hand it did not); a maximum does not depend on the order it is
/// taken in, and like the `>` comparison it skips NaN, so the result is the
/// same.
#[inline(always)]
fn largest_offsets(fx: &[f64], fy: &[f64], fz: &[f64]) -> (f64, f64) {
    let n = fx.len();
    let (fy, fz) = (&fy[..n], &fz[..n]);
    let (mut all, mut axial) = (0.0f64, 0.0f64);
    for i in 0..n {
        let z2 = fz[i] * fz[i];
        all = all.max(fx[i] * fx[i] + fy[i] * fy[i] + z2);
        axial = axial.max(z2);
    }
    (all, axial)
}
