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

/// One control period of physics: `substeps` velocity-Verlet steps. Compiled
/// for AVX2 as well as for baseline x86-64 and picked at run time; the
/// arithmetic is the same (no fused multiply-add), only the vector width
/// differs, so results are bit-identical on every machine.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn advance(plant: &mut Oesophagus) {
    let h = plant.scene.physics_dt();
    for _ in 0..plant.scene.substeps {
        plant.verlet(h);
    }
}

/// Accumulator lanes for the vectorized maxima.
const LANES: usize = 4;

/// v += c f, then x += h v, one component: the first half-kick and the drift.
#[inline(always)]
fn kick_drift(x: &mut [f64], v: &mut [f64], f: &[f64], c: f64, h: f64) {
    for ((x, v), f) in x.iter_mut().zip(v.iter_mut()).zip(f) {
        *v += f * c;
        *x += *v * h;
    }
}

/// Tether forces of one ring, f = k_s (anchor - x); returns the largest
/// |f|^2. A free function: slices passed as arguments are known not to
/// alias, which lets the loops vectorize.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn tether_ring(
    fx: &mut [f64],
    fy: &mut [f64],
    fz: &mut [f64],
    x: &[f64],
    y: &[f64],
    z: &[f64],
    ax: &[f64],
    ay: &[f64],
    az: &[f64],
    k_s: f64,
) -> f64 {
    let n = fx.len();
    let (fy, fz, x, y, z, ax, ay, az) = (&mut fy[..n], &mut fz[..n], &x[..n], &y[..n], &z[..n], &ax[..n], &ay[..n], &az[..n]);
    for i in 0..n {
        fx[i] = (ax[i] - x[i]) * k_s;
        fy[i] = (ay[i] - y[i]) * k_s;
        fz[i] = (az[i] - z[i]) * k_s;
    }
    // In lanes over whole chunks: a single running maximum is a reduction
    // the compiler keeps scalar, lane-wise maxima vectorize.
    let mut lanes = [0.0f64; LANES];
    let chunks = fx.chunks_exact(LANES).zip(fy.chunks_exact(LANES)).zip(fz.chunks_exact(LANES));
    for ((cx, cy), cz) in chunks {
        for l in 0..LANES {
            let d2 = cx[l] * cx[l] + cy[l] * cy[l] + cz[l] * cz[l];
            lanes[l] = if d2 > lanes[l] { d2 } else { lanes[l] };
        }
    }
    let whole = n - n % LANES;
    for i in whole..n {
        let d2 = fx[i] * fx[i] + fy[i] * fy[i] + fz[i] * fz[i];
        lanes[0] = if d2 > lanes[0] { d2 } else { lanes[0] };
    }
    lanes.iter().fold(0.0, |a, &b| if b > a { b } else { a })
}

/// Contact forces of the bolus on one ring's particles, seen through the
/// periodic image shifted by `image` along z; returns the force on the bolus.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn contact_ring<const DAMPED: bool>(
    hertz: &Hertz,
    fx: &mut [f64],
    fy: &mut [f64],
    fz: &mut [f64],
    x: &[f64],
    y: &[f64],
    z: &[f64],
    vx: &[f64],
    vy: &[f64],
    vz: &[f64],
    xb: Vector3<f64>,
    vb: Vector3<f64>,
    image: f64,
    scale: &mut [f64],
) -> Vector3<f64> {
    let n = fx.len();
    let (fy, fz, x, y, z, vx, vy, vz) = (&mut fy[..n], &mut fz[..n], &x[..n], &y[..n], &z[..n], &vx[..n], &vy[..n], &vz[..n]);
    let scale = &mut scale[..n];
    for i in 0..n {
        let (dx, dy, dz) = (x[i] - xb.x, y[i] - xb.y, (z[i] + image) - xb.z);
        let r2 = dx * dx + dy * dy + dz * dz;
        let dv_dot_d = if DAMPED { (vx[i] - vb.x) * dx + (vy[i] - vb.y) * dy + (vz[i] - vb.z) * dz } else { 0.0 };
        let s = hertz.scale::<DAMPED>(r2, dv_dot_d);
        scale[i] = s;
        fx[i] += s * dx;
        fy[i] += s * dy;
        fz[i] += s * dz;
    }
    // The bolus feels the sum of the opposite forces: summed in lanes, so
    // that this loop vectorizes too.
    let (mut sx, mut sy, mut sz) = ([0.0f64; LANES], [0.0f64; LANES], [0.0f64; LANES]);
    let chunks = scale.chunks_exact(LANES).zip(x.chunks_exact(LANES)).zip(y.chunks_exact(LANES)).zip(z.chunks_exact(LANES));
    for (((cs, cx), cy), cz) in chunks {
        for l in 0..LANES {
            sx[l] -= cs[l] * (cx[l] - xb.x);
            sy[l] -= cs[l] * (cy[l] - xb.y);
            sz[l] -= cs[l] * ((cz[l] + image) - xb.z);
        }
    }
    let whole = n - n % LANES;
    for i in whole..n {
        sx[0] -= scale[i] * (x[i] - xb.x);
        sy[0] -= scale[i] * (y[i] - xb.y);
        sz[0] -= scale[i] * ((z[i] + image) - xb.z);
    }
    let sum = |l: [f64; LANES]| l.iter().sum::<f64>();
    Vector3::new(sum(sx), sum(sy), sum(sz))
}

/// v += c f, one component.
#[inline(always)]
fn kick(v: &mut [f64], f: &[f64], c: f64) {
    for (v, f) in v.iter_mut().zip(f) {
        *v += f * c;
    }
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

/// Three components of a per-particle vector quantity, stored as separate
/// arrays so the per-particle loops vectorize.
#[derive(Clone, Debug, Default)]
struct Columns {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
}

impl Columns {
    fn from_vectors(v: &[Vector3<f64>]) -> Columns {
        Columns { x: v.iter().map(|p| p.x).collect(), y: v.iter().map(|p| p.y).collect(), z: v.iter().map(|p| p.z).collect() }
    }

    fn zeros(count: usize) -> Columns {
        Columns { x: vec![0.0; count], y: vec![0.0; count], z: vec![0.0; count] }
    }

    fn to_vectors(&self) -> Vec<Vector3<f64>> {
        self.x.iter().zip(&self.y).zip(&self.z).map(|((&x, &y), &z)| Vector3::new(x, y, z)).collect()
    }

    fn get(&self, i: usize) -> Vector3<f64> {
        Vector3::new(self.x[i], self.y[i], self.z[i])
    }
}

/// The discrete-multiphysics oesophagus: tethered membrane particles, one
/// bolus, Hertzian contact between them, contracting rings.
///
/// Membrane particles stay near their tether points and are stored
/// unwrapped; the bolus's z is stored unwrapped too (so its displacement is
/// plain subtraction) and every bolus-particle distance takes the periodic
/// image of the particle's ring nearest the bolus. Particle j of ring k is
/// index `k * n + j` in every array.
#[derive(Clone, Debug)]
pub struct Oesophagus {
    scene: Scene,
    hertz: Hertz,
    /// Tether points.
    anchor: Columns,
    x: Columns,
    v: Columns,
    f: Columns,
    bolus: Body,
    actuator: ActuatorWord,
    /// A bound on |z - z_anchor| of every membrane particle at the current
    /// positions: widens the contact search just enough to stay exact.
    max_axial_offset: f64,
    /// Per ring, the largest squared distance of a particle from its tether
    /// point at the current positions (kept by the tether loop, for sensing).
    ring_offset_sq: Vec<f64>,
    /// Scratch for one ring's contact force scales (no allocation per step).
    scale: Vec<f64>,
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
            anchor: Columns::from_vectors(&anchor),
            x: Columns::from_vectors(&x),
            v: Columns::zeros(count),
            f: Columns::zeros(count),
            bolus: Body { x: bolus_x, v: Vector3::zeros(), f: Vector3::zeros() },
            actuator: ActuatorWord::RELAXED,
            max_axial_offset: 0.0,
            ring_offset_sq: vec![0.0; scene.rings as usize],
            scale: vec![0.0; n],
            steps_done: 0,
        };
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
        let radius = self.scene.radius;
        let (x, y) = (&self.x.x[ring.clone()], &self.x.y[ring.clone()]);
        x.iter().zip(y).map(|(x, y)| (x * x + y * y).sqrt() - radius).sum::<f64>() / ring.len() as f64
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
            // Zero-order hold: only the contraction forces change, at the
            // current positions; tethers and contact keep the values of the
            // last force evaluation, as in any other Verlet step.
            let turned_on = ActuatorWord::from_bits(actuator.bits() & !self.actuator.bits());
            let turned_off = ActuatorWord::from_bits(self.actuator.bits() & !actuator.bits());
            self.actuator = actuator;
            if self.scene.f_c > 0.0 {
                self.add_contraction(turned_on, 1.0);
                self.add_contraction(turned_off, -1.0);
            }
        }
        let z0 = self.bolus.x.z;
        advance(self);
        self.steps_done += 1;
        StepOutcome { sensor: self.sense(), dz: self.bolus.x.z - z0 }
    }

    /// One velocity-Verlet step of length `h`.
    #[inline(always)]
    fn verlet(&mut self, h: f64) {
        let half_over_m = 0.5 * h / self.scene.particle_mass;
        let (x, v, f) = (&mut self.x, &mut self.v, &self.f);
        kick_drift(&mut x.x, &mut v.x, &f.x, half_over_m, h);
        kick_drift(&mut x.y, &mut v.y, &f.y, half_over_m, h);
        kick_drift(&mut x.z, &mut v.z, &f.z, half_over_m, h);
        let half_over_mb = 0.5 * h / self.scene.bolus_mass;
        self.bolus.v += self.bolus.f * half_over_mb;
        self.bolus.x += self.bolus.v * h;

        self.compute_forces();

        let (v, f) = (&mut self.v, &self.f);
        kick(&mut v.x, &f.x, half_over_m);
        kick(&mut v.y, &f.y, half_over_m);
        kick(&mut v.z, &f.z, half_over_m);
        self.bolus.v += self.bolus.f * half_over_mb;
    }

    /// All forces at the current positions: tether springs, then
    /// contraction of the rings in the actuator word, then contact; each
    /// term only where the scene has it.
    #[inline(always)]
    fn compute_forces(&mut self) {
        self.tether_forces();
        self.bolus.f = Vector3::zeros();
        if self.scene.f_c > 0.0 && !self.actuator.is_relaxed() {
            self.add_contraction(self.actuator, 1.0);
        }
        if self.scene.k_n > 0.0 {
            if self.hertz.damping > 0.0 {
                self.add_contact::<true>();
            } else {
                self.add_contact::<false>();
            }
        }
    }

    /// F = -k_s (x - anchor), ring by ring, noting how far each ring's
    /// particles are from their tether points (for sensing and contact reach).
    #[inline(always)]
    fn tether_forces(&mut self) {
        let k_s = self.scene.k_s;
        // Rounded up a little: the offsets are bounds, never underestimates.
        let inverse_k_s_sq = (1.0 + 1e-12) / (k_s * k_s);
        let n = self.scene.particles_per_ring as usize;
        let mut largest_sq: f64 = 0.0;
        for (k, offset_sq) in self.ring_offset_sq.iter_mut().enumerate() {
            let ring = k * n..(k + 1) * n;
            let (x, y, z) = (&self.x.x[ring.start..][..n], &self.x.y[ring.start..][..n], &self.x.z[ring.start..][..n]);
            let (ax, ay, az) = (&self.anchor.x[ring.start..][..n], &self.anchor.y[ring.start..][..n], &self.anchor.z[ring.start..][..n]);
            let (fx, fy, fz) = (&mut self.f.x[ring.start..][..n], &mut self.f.y[ring.start..][..n], &mut self.f.z[ring.start..][..n]);
            let largest_f_sq = tether_ring(fx, fy, fz, x, y, z, ax, ay, az, k_s);
            *offset_sq = largest_f_sq * inverse_k_s_sq;
            largest_sq = if *offset_sq > largest_sq { *offset_sq } else { largest_sq };
        }
        // An axial offset is at most the whole offset: a bound, which is all
        // the contact search needs to stay exact.
        self.max_axial_offset = largest_sq.sqrt();
    }

    /// f_c spread over each ring of `rings`, pointing at the axis from each
    /// particle; `sign` -1 takes a contraction off again.
    #[inline(always)]
    fn add_contraction(&mut self, rings: ActuatorWord, sign: f64) {
        let n = self.scene.particles_per_ring as usize;
        let per_particle = sign * self.scene.f_c / n as f64;
        for k in 0..self.scene.rings {
            if !rings.contracts(k) {
                continue;
            }
            let ring = k as usize * n..(k as usize + 1) * n;
            let (x, y) = (&self.x.x[ring.start..][..n], &self.x.y[ring.start..][..n]);
            let (fx, fy) = (&mut self.f.x[ring.start..][..n], &mut self.f.y[ring.start..][..n]);
            for i in 0..n {
                let rho = (x[i] * x[i] + y[i] * y[i]).sqrt();
                let s = if rho > 0.0 { per_particle / rho } else { 0.0 };
                fx[i] -= s * x[i];
                fy[i] -= s * y[i];
            }
        }
    }

    /// The rings the bolus can reach now, each once, as unwrapped ring
    /// indices: ring `k` of the tube seen through periodic image
    /// `k.div_euclid(N)`. Only these enter the contact loop.
    #[inline(always)]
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

    /// Hertz contact of the bolus with the particles of the rings in reach.
    #[inline(always)]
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
            let (x, y, z) = (&self.x.x[ring.start..][..n], &self.x.y[ring.start..][..n], &self.x.z[ring.start..][..n]);
            let (vx, vy, vz) = (&self.v.x[ring.start..][..n], &self.v.y[ring.start..][..n], &self.v.z[ring.start..][..n]);
            let (fx, fy, fz) = (&mut self.f.x[ring.start..][..n], &mut self.f.y[ring.start..][..n], &mut self.f.z[ring.start..][..n]);
            fb += contact_ring::<DAMPED>(&hertz, fx, fy, fz, x, y, z, vx, vy, vz, xb, vb, image, &mut self.scale);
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
    pub fn membrane_positions(&self) -> Vec<Vector3<f64>> {
        self.x.to_vectors()
    }

    pub fn membrane_velocities(&self) -> Vec<Vector3<f64>> {
        self.v.to_vectors()
    }

    /// Tether points (the particles' rest positions without a bolus).
    pub fn anchors(&self) -> Vec<Vector3<f64>> {
        self.anchor.to_vectors()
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
        let membrane = (0..self.f.x.len()).map(|i| self.f.get(i).norm()).fold(0.0, f64::max);
        (membrane, self.bolus.f.norm())
    }

    /// Kinetic, spring and contact energy (contraction work is not counted).
    pub fn energy(&self) -> Energy {
        let m = self.scene.particle_mass;
        let count = self.x.x.len();
        let kinetic = 0.5 * m * (0..count).map(|i| self.v.get(i).norm_squared()).sum::<f64>()
            + 0.5 * self.scene.bolus_mass * self.bolus.v.norm_squared();
        let springs =
            0.5 * self.scene.k_s * (0..count).map(|i| (self.x.get(i) - self.anchor.get(i)).norm_squared()).sum::<f64>();
        let length = self.scene.length;
        let contact = (0..count)
            .map(|i| {
                let mut d = self.x.get(i) - self.bolus.x;
                d.z -= length * (d.z / length).round();
                self.hertz.energy(self.hertz.r_sum - d.norm())
            })
            .sum();
        Energy { kinetic, springs, contact }
    }
}
