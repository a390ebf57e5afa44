//! The tether springs, f = k_s (anchor - x), and where their forces live.
//!
//! The one thing the two integrators keep differently: velocity Verlet adds
//! the tether force to the force columns with every other term, the
//! exact-tether split never puts it there (it integrates the spring as a
//! rotation). [`Tethers`] says which, so no code has to know it from the
//! scene's integrator.

use super::super::state::{largest, largest_square, per_axis, Columns};
use super::super::Oesophagus;
use crate::scene::Scene;
use nalgebra::Vector3;

/// Where the tether forces are.
#[derive(Debug)]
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
        /// With `k_s` faults, each ring's own flow; `None`: `rotation` on every ring.
        per_ring: Option<Vec<Rotation>>,
    },
}

// By hand, for `clone_from`: exact tethers keep their displacements' buffers.
impl Clone for Tethers {
    fn clone(&self) -> Self {
        match self {
            Tethers::InForces => Tethers::InForces,
            Tethers::Exact { disp, rotation, per_ring } => {
                Tethers::Exact { disp: disp.clone(), rotation: *rotation, per_ring: per_ring.clone() }
            }
        }
    }

    fn clone_from(&mut self, source: &Self) {
        match (self, source) {
            (
                Tethers::Exact { disp, rotation, per_ring },
                Tethers::Exact { disp: from, rotation: r, per_ring: p },
            ) => {
                disp.clone_from(from);
                *rotation = *r;
                per_ring.clone_from(p);
            }
            (this, source) => *this = source.clone(),
        }
    }
}

impl Tethers {
    /// The tether forces' home for `scene`, with zero force columns for `count` particles (the
    /// set-up: [`Tethers::start`] sets both for each episode's start).
    pub fn of(scene: &Scene, count: usize) -> (Tethers, Columns) {
        let tethers = match scene.integrator {
            crate::Integrator::Verlet => Tethers::InForces,
            crate::Integrator::TetherExact => Tethers::Exact {
                disp: Columns::zeros(count),
                rotation: flow(scene, scene.k_s),
                per_ring: None,
            },
        };
        (tethers, Columns::zeros(count))
    }

    /// The force columns `f` at positions `x` (before contact and contraction are added), and
    /// the exact tethers' displacements there, in place; `stiffness`, the rings' tether
    /// stiffnesses when they differ (`k_s` faults), or `None` (the scene's `k_s` on every ring).
    pub fn start(
        &mut self,
        f: &mut Columns,
        x: &Columns,
        anchor: &Columns,
        scene: &Scene,
        stiffness: Option<&[f64]>,
    ) {
        let n = scene.particles_per_ring as usize;
        match self {
            Tethers::InForces => match stiffness {
                None => per_axis(|a| tether(&mut f[a], &x[a], &anchor[a], scene.k_s)),
                Some(per_ring) => {
                    for (p, k_s) in super::super::same_stiffness(per_ring, 0..scene.rings, n) {
                        per_axis(|a| {
                            tether(&mut f[a][p.clone()], &x[a][p.clone()], &anchor[a][p.clone()], k_s)
                        });
                    }
                }
            },
            Tethers::Exact { disp, per_ring, .. } => {
                per_axis(|a| {
                    f[a].fill(0.0);
                    for (d, (x, a)) in disp[a].iter_mut().zip(x[a].iter().zip(&anchor[a])) {
                        *d = x - a;
                    }
                });
                match stiffness {
                    None => *per_ring = None,
                    Some(k) => {
                        let flows = per_ring.get_or_insert_with(Vec::new);
                        flows.clear();
                        flows.extend(k.iter().map(|&k_s| flow(scene, k_s)));
                    }
                }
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

/// The exact tether flow of stiffness `k_s` over one physics step of `scene`.
fn flow(scene: &Scene, k_s: f64) -> Rotation {
    Rotation::new(k_s / scene.particle_mass, scene.physics_dt())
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
    /// from the particles' squared offsets in `offset_sq` (kept by the
    /// exact-tether pass, and at the start) and the axial column of the
    /// tether forces (Verlet, right after the drift) or of the displacements
    /// (exact tethers). Returns the largest squared value measured (blow-up
    /// detection). The split step calls [`Self::measure_uniform_offsets`]
    /// directly; the Verlet pass measures the same values as it goes
    /// (`kick_drift_tether`).
    pub(in crate::oesophagus) fn measure_offsets(&mut self) -> f64 {
        match (&self.tethers, &self.stiffness) {
            (Tethers::InForces, Some(_)) => self.measure_stiff_offsets(),
            _ => self.measure_uniform_offsets(),
        }
    }

    /// [`Self::measure_offsets`] where one scaling serves every ring: the
    /// exact tethers' displacements, or Verlet's tether forces of one `k_s`.
    #[inline(always)]
    pub(in crate::oesophagus) fn measure_uniform_offsets(&mut self) -> f64 {
        let n = self.scene.particles_per_ring as usize;
        // Rounded up a little: these are bounds, never underestimates.
        let (axial, inverse_sq) = match &self.tethers {
            Tethers::InForces => (&self.f.z, (1.0 + 1e-12) / (self.scene.k_s * self.scene.k_s)),
            Tethers::Exact { disp, .. } => (&disp.z, 1.0 + 1e-12),
        };
        // Only the awake rings: a resting ring's offsets are +0.0 and stay so (rest.rs).
        let mut axial_sq = 0.0f64;
        for run in self.awake.runs() {
            let (rings, particles) =
                (run.start as usize..run.end as usize, run.start as usize * n..run.end as usize * n);
            let (Some(ring_offset_sq), Some(sq), Some(axial)) = (
                self.ring_offset_sq.get_mut(rings),
                self.offset_sq.get(particles.clone()),
                axial.get(particles),
            ) else {
                continue;
            };
            let run_axial = measure(ring_offset_sq, sq, axial, n, inverse_sq);
            axial_sq = if run_axial > axial_sq { run_axial } else { axial_sq };
        }
        self.max_axial_offset = (axial_sq * inverse_sq).sqrt() * (1.0 + 1e-12);
        largest(&self.ring_offset_sq)
    }

    /// [`Self::measure_offsets`] of Verlet's tether forces when the rings'
    /// stiffnesses differ (`k_s` faults): each piece of rings of one
    /// stiffness scaled by its own, as a healthy run is by the scene's.
    #[inline(never)]
    pub(in crate::oesophagus) fn measure_stiff_offsets(&mut self) -> f64 {
        let n = self.scene.particles_per_ring as usize;
        let Some(per_ring) = self.stiffness.as_deref() else { return largest(&self.ring_offset_sq) };
        let mut axial_bound = 0.0f64;
        for run in self.awake.runs() {
            for (particles, k_s) in super::super::same_stiffness(per_ring, run, n) {
                let inverse_sq = (1.0 + 1e-12) / (k_s * k_s);
                let rings = particles.start / n..particles.end / n;
                let (Some(ring_offset_sq), Some(sq), Some(axial)) = (
                    self.ring_offset_sq.get_mut(rings),
                    self.offset_sq.get(particles.clone()),
                    self.f.z.get(particles),
                ) else {
                    continue;
                };
                let piece = measure(ring_offset_sq, sq, axial, n, inverse_sq) * inverse_sq;
                axial_bound = if piece > axial_bound { piece } else { axial_bound };
            }
        }
        self.max_axial_offset = axial_bound.sqrt() * (1.0 + 1e-12);
        largest(&self.ring_offset_sq)
    }

    /// The particles' squared offsets in `offset_sq` as the membrane pass
    /// leaves them, from the columns alone (at the start, before any pass).
    pub(in crate::oesophagus) fn square_offsets(&mut self) {
        let src = match &self.tethers {
            Tethers::InForces => &self.f,
            Tethers::Exact { disp, .. } => disp,
        };
        let particles = src.x.iter().zip(&src.y).zip(&src.z);
        for (sq, ((x, y), z)) in self.offset_sq.iter_mut().zip(particles) {
            *sq = x * x + y * y + z * z;
        }
    }

    /// The total force on membrane particle `i` now, tether included.
    pub(in crate::oesophagus) fn total_force(&self, i: usize) -> Vector3<f64> {
        match self.tethers {
            Tethers::InForces => self.f.get(i),
            Tethers::Exact { .. } => {
                let n = (self.scene.particles_per_ring as usize).max(1);
                let k_s =
                    self.stiffness.as_ref().and_then(|k| k.get(i / n)).copied().unwrap_or(self.scene.k_s);
                self.f.get(i) + (self.anchor.get(i) - self.x.get(i)) * k_s
            }
        }
    }
}

/// Per ring of a run, the largest of the particles' squared offsets `sq`
/// (tether forces, or displacements) scaled by `inverse_sq`; returns the
/// largest square of the axial column `axial` (unscaled). Lane-wise maxima
/// ([`largest`]): a maximum does not depend on the order it is taken in and
/// the lanes skip NaN as the `>` comparison does, so these are the values a
/// particle-by-particle maximum gives, whatever the runs.
#[inline(always)]
fn measure(ring_offset_sq: &mut [f64], sq: &[f64], axial: &[f64], n: usize, inverse_sq: f64) -> f64 {
    for (offset_sq, ring) in ring_offset_sq.iter_mut().zip(sq.chunks_exact(n)) {
        *offset_sq = largest(ring) * inverse_sq;
    }
    largest_square(axial)
}
