//! The oesophagus state and its velocity-Verlet time stepping.

use crate::contact::Hertz;
use crate::equilibrium;
use crate::neurons;
use crate::scene::Scene;
use controller::{ActuatorWord, SensorWord};
use nalgebra::Vector3;

/// Why a plant could not be built or stepped.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    #[error("static equilibrium: {0}")]
    Equilibrium(String),
}

/// One rigid sphere's kinematic state.
#[derive(Clone, Copy, Debug)]
struct Body {
    x: Vector3<f64>,
    v: Vector3<f64>,
    f: Vector3<f64>,
}

/// What one control step returns: exactly what crosses the bus from the plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    /// Which ring fires after the step.
    pub sensor: SensorWord,
    /// The bolus's axial displacement over the step (the reward while learning).
    pub dz: f64,
}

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

/// The discrete-multiphysics oesophagus: tethered membrane particles, one
/// bolus, Hertzian contact between them, contracting rings.
///
/// Membrane particles stay near their tether points and are stored
/// unwrapped; the bolus's z is stored unwrapped too (so its displacement is
/// plain subtraction) and every bolus-particle distance takes the minimum
/// periodic image.
#[derive(Clone, Debug)]
pub struct Oesophagus {
    scene: Scene,
    hertz: Hertz,
    /// Tether points, ring-major: particle j of ring k is `k * n + j`.
    anchor: Vec<Vector3<f64>>,
    x: Vec<Vector3<f64>>,
    v: Vec<Vector3<f64>>,
    f: Vec<Vector3<f64>>,
    bolus: Body,
    actuator: ActuatorWord,
    /// Largest |z - z_anchor| of any membrane particle at the current
    /// positions: widens the contact search just enough to stay exact.
    max_axial_offset: f64,
    /// Per ring, the largest squared distance of a particle from its tether
    /// point at the current positions (kept by the spring loop for sensing).
    ring_offset_sq: Vec<f64>,
    steps_done: u64,
}

impl Oesophagus {
    /// The tube relaxed around the bolus at rest at `bolus_z0` on the axis.
    pub fn new(scene: &Scene) -> Result<Oesophagus, PlantError> {
        scene.validate()?;
        let n = scene.particles_per_ring as usize;
        let mut anchor = Vec::with_capacity(scene.rings as usize * n);
        for k in 0..scene.rings {
            let z = scene.ring_z(k);
            for j in 0..n {
                let phi = 2.0 * std::f64::consts::PI * j as f64 / n as f64;
                anchor.push(Vector3::new(scene.radius * phi.cos(), scene.radius * phi.sin(), z));
            }
        }
        let hertz = Hertz::new(
            0.5 * scene.bolus_diameter,
            0.5 * scene.thickness,
            scene.bolus_mass,
            scene.particle_mass,
            scene.k_n,
            scene.gamma_n,
        );
        let bolus_x = Vector3::new(0.0, 0.0, scene.bolus_z0);
        let x = equilibrium::relax(&anchor, bolus_x, scene.length, scene.k_s, &hertz)
            .map_err(PlantError::Equilibrium)?;
        let count = anchor.len();
        let mut plant = Oesophagus {
            scene: scene.clone(),
            hertz,
            anchor,
            x,
            v: vec![Vector3::zeros(); count],
            f: vec![Vector3::zeros(); count],
            bolus: Body { x: bolus_x, v: Vector3::zeros(), f: Vector3::zeros() },
            actuator: ActuatorWord::RELAXED,
            max_axial_offset: 0.0,
            ring_offset_sq: vec![0.0; scene.rings as usize],
            steps_done: 0,
        };
        plant.update_axial_offset();
        plant.compute_forces();
        Ok(plant)
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The firing ring at the current state (what the neuron layer reports).
    ///
    /// A particle's outward radial displacement is at most its distance from
    /// its tether point, so a ring whose particles all sit within the
    /// threshold of their tether points cannot fire and is not measured.
    pub fn sense(&self) -> SensorWord {
        let threshold = self.scene.sensor_threshold;
        let displacements = self.ring_offset_sq.iter().zip(self.rings()).map(|(&offset_sq, ring)| {
            if offset_sq > threshold * threshold {
                self.mean_radial_displacement(ring)
            } else {
                0.0
            }
        });
        neurons::firing_ring(displacements, threshold)
    }

    /// Mean outward radial displacement of each ring's particles.
    pub fn ring_displacements(&self) -> Vec<f64> {
        self.rings().map(|ring| self.mean_radial_displacement(ring)).collect()
    }

    fn mean_radial_displacement(&self, ring: std::ops::Range<usize>) -> f64 {
        let n = ring.len() as f64;
        self.x[ring].iter().map(|p| p.xy().norm() - self.scene.radius).sum::<f64>() / n
    }

    /// Index ranges of the rings' particles, ring 0 first.
    fn rings(&self) -> impl Iterator<Item = std::ops::Range<usize>> {
        let n = self.scene.particles_per_ring as usize;
        (0..self.scene.rings as usize).map(move |k| k * n..(k + 1) * n)
    }

    /// Advances one control period with `actuator` held throughout (zero-order
    /// hold: a new word acts from the period's first half-kick on).
    pub fn step(&mut self, actuator: ActuatorWord) -> StepOutcome {
        if actuator != self.actuator {
            self.actuator = actuator;
            self.compute_forces();
        }
        let z0 = self.bolus.x.z;
        let h = self.scene.physics_dt();
        for _ in 0..self.scene.substeps {
            self.verlet(h);
        }
        self.steps_done += 1;
        StepOutcome { sensor: self.sense(), dz: self.bolus.x.z - z0 }
    }

    /// One velocity-Verlet step of length `h`. The first half-kick, the
    /// drift and the tether forces at the new positions share one pass over
    /// the membrane; contraction and contact then add to those forces.
    fn verlet(&mut self, h: f64) {
        let half_over_m = 0.5 * h / self.scene.particle_mass;
        let k_s = self.scene.k_s;
        let n = self.scene.particles_per_ring as usize;
        let mut max_offset: f64 = 0.0;
        for ((((x, v), f), a), ring_offset_sq) in self
            .x
            .chunks_exact_mut(n)
            .zip(self.v.chunks_exact_mut(n))
            .zip(self.f.chunks_exact_mut(n))
            .zip(self.anchor.chunks_exact(n))
            .zip(self.ring_offset_sq.iter_mut())
        {
            let mut largest_sq: f64 = 0.0;
            for (((x, v), f), a) in x.iter_mut().zip(v.iter_mut()).zip(f.iter_mut()).zip(a) {
                *v += *f * half_over_m;
                *x += *v * h;
                let stretch = a - *x;
                *f = stretch * k_s;
                // Plain comparisons, not f64::max: no NaN handling on the hot path.
                let offset_sq = stretch.norm_squared();
                if offset_sq > largest_sq {
                    largest_sq = offset_sq;
                }
                let axial = stretch.z.abs();
                if axial > max_offset {
                    max_offset = axial;
                }
            }
            *ring_offset_sq = largest_sq;
        }
        self.max_axial_offset = max_offset;
        let half_over_mb = 0.5 * h / self.scene.bolus_mass;
        self.bolus.v += self.bolus.f * half_over_mb;
        self.bolus.x += self.bolus.v * h;

        self.add_active_forces();

        for (v, f) in self.v.iter_mut().zip(&self.f) {
            *v += f * half_over_m;
        }
        self.bolus.v += self.bolus.f * half_over_mb;
    }

    fn update_axial_offset(&mut self) {
        self.max_axial_offset =
            self.x.iter().zip(&self.anchor).map(|(x, a)| (x.z - a.z).abs()).fold(0.0, f64::max);
    }

    /// All forces from scratch at the current positions.
    fn compute_forces(&mut self) {
        let k_s = self.scene.k_s;
        let n = self.scene.particles_per_ring as usize;
        for (((f, x), a), offset_sq) in self
            .f
            .chunks_exact_mut(n)
            .zip(self.x.chunks_exact(n))
            .zip(self.anchor.chunks_exact(n))
            .zip(self.ring_offset_sq.iter_mut())
        {
            *offset_sq = 0.0;
            for ((f, x), a) in f.iter_mut().zip(x).zip(a) {
                let stretch = a - x;
                *offset_sq = offset_sq.max(stretch.norm_squared());
                *f = stretch * k_s;
            }
        }
        self.add_active_forces();
    }

    /// Contraction of the rings in the actuator word and contact, added to
    /// the tether forces; each term only where the scene has it.
    fn add_active_forces(&mut self) {
        self.bolus.f = Vector3::zeros();
        if self.scene.f_c > 0.0 && !self.actuator.is_relaxed() {
            self.add_contraction();
        }
        if self.scene.k_n > 0.0 {
            if self.hertz.damping > 0.0 {
                self.add_contact::<true>();
            } else {
                self.add_contact::<false>();
            }
        }
    }

    /// f_c spread over the ring, pointing at the axis from each particle.
    fn add_contraction(&mut self) {
        let n = self.scene.particles_per_ring as usize;
        let per_particle = self.scene.f_c / n as f64;
        for k in 0..self.scene.rings {
            if !self.actuator.contracts(k) {
                continue;
            }
            let ring = k as usize * n..(k as usize + 1) * n;
            for (f, x) in self.f[ring.clone()].iter_mut().zip(&self.x[ring]) {
                let rho = x.xy().norm();
                if rho > 0.0 {
                    let s = per_particle / rho;
                    f.x -= s * x.x;
                    f.y -= s * x.y;
                }
            }
        }
    }

    /// The rings the bolus can reach now, each once, as unwrapped ring
    /// indices: ring `k` of the tube seen through periodic image
    /// `k.div_euclid(N)`. Only these enter the contact loop.
    fn rings_in_reach(&self) -> std::ops::RangeInclusive<i64> {
        let rings = i64::from(self.scene.rings);
        let spacing = self.scene.ring_spacing();
        let reach = self.hertz.r_sum + self.max_axial_offset;
        let zb = self.bolus.x.z;
        let lo = ((zb - reach) / spacing - 0.5).ceil() as i64;
        let hi = ((zb + reach) / spacing - 0.5).floor() as i64;
        if hi - lo + 1 >= rings {
            // Reach spans the whole period: every ring once, each through its nearest image.
            let first = ((zb - 0.5 * self.scene.length) / spacing - 0.5).ceil() as i64;
            first..=first + rings - 1
        } else {
            lo..=hi
        }
    }

    fn add_contact<const DAMPED: bool>(&mut self) {
        let n = self.scene.particles_per_ring as usize;
        let rings = i64::from(self.scene.rings);
        let length = self.scene.length;
        let hertz = self.hertz;
        let (xb, vb) = (self.bolus.x, self.bolus.v);
        let mut fb = Vector3::zeros();
        for unwrapped in self.rings_in_reach() {
            let k = unwrapped.rem_euclid(rings) as usize;
            let image = unwrapped.div_euclid(rings) as f64 * length;
            let ring = k * n..(k + 1) * n;
            for ((f, x), v) in self.f[ring.clone()].iter_mut().zip(&self.x[ring.clone()]).zip(&self.v[ring]) {
                let dz = (x.z + image) - xb.z;
                if dz.abs() >= hertz.r_sum {
                    continue;
                }
                let d = Vector3::new(x.x - xb.x, x.y - xb.y, dz);
                if let Some(fc) = hertz.force::<DAMPED>(d, v - vb) {
                    *f += fc;
                    fb -= fc;
                }
            }
        }
        self.bolus.f += fb;
    }

    /// The bolus centre; z unwrapped (it keeps counting past the period).
    pub fn bolus_position(&self) -> Vector3<f64> {
        self.bolus.x
    }

    pub fn bolus_velocity(&self) -> Vector3<f64> {
        self.bolus.v
    }

    /// Membrane particle positions, ring-major (`ring * particles_per_ring + j`).
    pub fn membrane_positions(&self) -> &[Vector3<f64>] {
        &self.x
    }

    pub fn membrane_velocities(&self) -> &[Vector3<f64>] {
        &self.v
    }

    /// Tether points (the particles' rest positions without a bolus).
    pub fn anchors(&self) -> &[Vector3<f64>] {
        &self.anchor
    }

    /// The word held during the last step.
    pub fn actuator(&self) -> ActuatorWord {
        self.actuator
    }

    /// Control steps taken since the start.
    pub fn steps_done(&self) -> u64 {
        self.steps_done
    }

    /// Time since the start of the episode.
    pub fn time(&self) -> f64 {
        self.steps_done as f64 * self.scene.dt
    }

    /// Largest force on any membrane particle and the force on the bolus, now.
    pub fn residual_forces(&self) -> (f64, f64) {
        let membrane = self.f.iter().map(|f| f.norm()).fold(0.0, f64::max);
        (membrane, self.bolus.f.norm())
    }

    /// Kinetic, spring and contact energy (contraction work is not counted).
    pub fn energy(&self) -> Energy {
        let m = self.scene.particle_mass;
        let kinetic = 0.5 * m * self.v.iter().map(|v| v.norm_squared()).sum::<f64>()
            + 0.5 * self.scene.bolus_mass * self.bolus.v.norm_squared();
        let springs =
            0.5 * self.scene.k_s * self.x.iter().zip(&self.anchor).map(|(x, a)| (x - a).norm_squared()).sum::<f64>();
        let length = self.scene.length;
        let contact = self
            .x
            .iter()
            .map(|x| {
                let mut d = x - self.bolus.x;
                d.z -= length * (d.z / length).round();
                self.hertz.energy(self.hertz.r_sum - d.norm())
            })
            .sum();
        Energy { kinetic, springs, contact }
    }
}
