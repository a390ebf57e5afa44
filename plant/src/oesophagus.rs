//! The oesophagus state and its time stepping (velocity Verlet, or exact
//! tethers with split kicks), with blow-up detection folded into the passes
//! the step makes anyway.

use crate::contact::Hertz;
use crate::equilibrium;
use crate::neurons;
use crate::scene::{Integrator, Scene, UnsafeStep};
use crate::stability::{StepCheck, StepEstimate, SAFETY, STEPS_PER_CONTACT};
use controller::{ActuatorWord, SensorWord};
use nalgebra::Vector3;

/// Why a plant could not be built or stepped.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    #[error("static equilibrium: {0}")]
    Equilibrium(String),
    /// The physics step is above the safe step and the scene says `unsafe_step = "refuse"`.
    #[error(
        "unsafe time step: dt / substeps = {step:.4e} is above the safe step {safe:.4e}, set by the {limit} \
         (stability limit {critical:.4e} x safety {SAFETY}; omega_tether = sqrt(k_s/m) = {omega_tether:.4e}, \
         Hertz stiffness {k_c:.4e} at the largest overlap {overlap:.4e}, bolus omega {omega_bolus:.4e}; \
         contact duration {duration:.4e} / {STEPS_PER_CONTACT}); set `substeps` to at least {needed}, \
         or `unsafe_step = \"substep\"` to have it chosen (or \"allow\" to run it anyway)"
    )]
    UnsafeStep {
        step: f64,
        safe: f64,
        limit: crate::stability::Limit,
        critical: f64,
        omega_tether: f64,
        k_c: f64,
        overlap: f64,
        omega_bolus: f64,
        duration: f64,
        needed: u64,
    },
    #[error(transparent)]
    BlowUp(#[from] BlowUp),
}

/// What went wrong in a blow-up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cause {
    /// The bolus position or velocity is not finite.
    BolusNotFinite,
    /// A membrane particle's position or velocity is not finite.
    MembraneNotFinite { ring: usize, particle: usize },
    /// The bolus centre is farther from the axis than R + D/2: the whole
    /// bolus is outside the tube at rest, it went through the membrane.
    BolusLeftTube { radial: f64, limit: f64 },
    /// A membrane particle is on the far side of the axis from its tether point.
    AxisCrossing { ring: usize, particle: usize },
    /// A membrane particle is farther from its tether point than any scene allows.
    Runaway { ring: usize, particle: usize, offset: f64, bound: f64 },
    /// Kinetic plus spring energy above the scene's bound.
    EnergyGrowth { energy: f64, bound: f64 },
}

impl std::fmt::Display for Cause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Cause::BolusNotFinite => write!(f, "the bolus state is not finite"),
            Cause::MembraneNotFinite { ring, particle } => {
                write!(f, "membrane particle {particle} of ring {ring} is not finite")
            }
            Cause::BolusLeftTube { radial, limit } => write!(
                f,
                "the bolus left the tube (its centre is {radial:.4e} from the axis, beyond radius + bolus radius = {limit})"
            ),
            Cause::AxisCrossing { ring, particle } => write!(f, "membrane particle {particle} of ring {ring} crossed the axis"),
            Cause::Runaway { ring, particle, offset, bound } => write!(
                f,
                "membrane particle {particle} of ring {ring} is {offset:.4e} from its tether point (bound {bound:.4e})"
            ),
            Cause::EnergyGrowth { energy, bound } => {
                write!(f, "kinetic + spring energy {energy:.4e} grew beyond the bound {bound:.4e}")
            }
        }
    }
}

/// A run stopped by blow-up detection: where and why.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("blow-up at control step {step} (t = {time:.4}), physics substep {substep} of {substeps}: {cause}")]
pub struct BlowUp {
    /// The control step (1-based) during which it was detected.
    pub step: u64,
    /// The physics substep (1-based) of that control step; 0 when found by the energy check after it.
    pub substep: u32,
    /// Substeps per control step.
    pub substeps: u32,
    /// Time at the end of that control step.
    pub time: f64,
    /// What was detected.
    pub cause: Cause,
}

/// Control steps between two energy checks (a pass over the particles, so
/// not every step).
pub const ENERGY_CHECK_EVERY: u64 = 128;
/// The energy bound: this times (the start energy plus every particle moved a
/// ring radius against its tether and the contraction).
pub const ENERGY_MARGIN: f64 = 10.0;

/// Counters of force-kernel invocations, for the test that a scene pays
/// only for the terms it has (compiled only into the crate's unit tests).
#[cfg(test)]
pub(crate) mod counters {
    use std::cell::Cell;
    thread_local! {
        pub static CONTRACTION: Cell<u64> = const { Cell::new(0) };
        pub static CONTACT_DAMPED: Cell<u64> = const { Cell::new(0) };
        pub static CONTACT_UNDAMPED: Cell<u64> = const { Cell::new(0) };
    }
    pub fn bump(c: &'static std::thread::LocalKey<Cell<u64>>) {
        c.with(|c| c.set(c.get() + 1));
    }
    pub fn read() -> (u64, u64, u64) {
        (CONTRACTION.with(Cell::get), CONTACT_DAMPED.with(Cell::get), CONTACT_UNDAMPED.with(Cell::get))
    }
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
    match plant.scene.integrator {
        Integrator::Verlet => {
            for i in 0..plant.scene.substeps {
                if !plant.verlet(h) && plant.diagnose(i) {
                    return;
                }
            }
        }
        Integrator::TetherExact => {
            let rotation = Rotation::new(plant.scene.k_s / plant.scene.particle_mass, h);
            for i in 0..plant.scene.substeps {
                if !plant.split(h, &rotation) && plant.diagnose(i) {
                    return;
                }
            }
        }
    }
}

/// The exact flow of u'' = -omega^2 u over one step h.
#[derive(Clone, Copy, Debug)]
struct Rotation {
    cos: f64,
    sin_over_omega: f64,
    omega_sin: f64,
}

impl Rotation {
    fn new(omega_sq: f64, h: f64) -> Rotation {
        let omega = omega_sq.sqrt();
        let (sin, cos) = (omega * h).sin_cos();
        Rotation { cos, sin_over_omega: sin / omega, omega_sin: omega * sin }
    }
}

/// One component of the split step's pass over the membrane: the pending
/// and the first half-kick of the non-tether forces `f`, then the exact
/// tether flow of the displacement from the anchor; `f` is cleared for the
/// next evaluation and `disp` keeps the new displacement.
#[inline(always)]
fn kick_rotate<const PENDING: bool>(
    x: &mut [f64],
    v: &mut [f64],
    f: &mut [f64],
    anchor: &[f64],
    disp: &mut [f64],
    c: f64,
    r: &Rotation,
) {
    let n = x.len();
    let (v, f, anchor, disp) = (&mut v[..n], &mut f[..n], &anchor[..n], &mut disp[..n]);
    for i in 0..n {
        let mut vi = v[i];
        if PENDING {
            vi += f[i] * c;
        }
        vi += f[i] * c;
        let u = x[i] - anchor[i];
        let u_new = u * r.cos + vi * r.sin_over_omega;
        v[i] = vi * r.cos - u * r.omega_sin;
        x[i] = anchor[i] + u_new;
        disp[i] = u_new;
        f[i] = 0.0;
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

/// The largest per-ring offset: a separate short loop over the rings (one
/// value each), kept out of `measure` so that loop vectorizes as before.
#[inline(always)]
fn largest(values: &[f64]) -> f64 {
    let mut lanes = [0.0f64; LANES];
    let chunks = values.chunks_exact(LANES);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..LANES {
            lanes[l] = if c[l] > lanes[l] { c[l] } else { lanes[l] };
        }
    }
    for &v in rest {
        lanes[0] = if v > lanes[0] { v } else { lanes[0] };
    }
    lanes.iter().fold(0.0, |a, &b| if b > a { b } else { a })
}

/// Accumulator lanes for the vectorized maxima.
const LANES: usize = 4;

/// One component of a velocity-Verlet step's first pass over the membrane:
/// the previous step's second half-kick if it is still pending, this step's
/// first half-kick, the drift, and the tether force at the new position.
/// `(v + c f) + c f` rounds exactly as two separate half-kicks do, so fusing
/// them changes no result.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn kick_drift_tether<const PENDING: bool>(
    x: &mut [f64],
    v: &mut [f64],
    f: &mut [f64],
    anchor: &[f64],
    c: f64,
    h: f64,
    k_s: f64,
) {
    let n = x.len();
    let (v, f, anchor) = (&mut v[..n], &mut f[..n], &anchor[..n]);
    for i in 0..n {
        let mut vi = v[i];
        if PENDING {
            vi += f[i] * c;
        }
        vi += f[i] * c;
        v[i] = vi;
        let xi = x[i] + vi * h;
        x[i] = xi;
        f[i] = (anchor[i] - xi) * k_s;
    }
}

/// f = k_s (anchor - x), one component.
#[inline(always)]
fn tether(f: &mut [f64], x: &[f64], anchor: &[f64], k_s: f64) {
    for ((f, x), a) in f.iter_mut().zip(x).zip(anchor) {
        *f = (a - x) * k_s;
    }
}

/// The largest |f|^2 and the largest f_z^2 over one ring's tether forces.
/// In lanes over whole chunks: a single running maximum is a reduction the
/// compiler keeps scalar, lane-wise maxima vectorize.
#[inline(always)]
fn largest_offsets(fx: &[f64], fy: &[f64], fz: &[f64]) -> (f64, f64) {
    let n = fx.len();
    let (fy, fz) = (&fy[..n], &fz[..n]);
    let (mut all, mut axial) = ([0.0f64; LANES], [0.0f64; LANES]);
    let chunks = fx.chunks_exact(LANES).zip(fy.chunks_exact(LANES)).zip(fz.chunks_exact(LANES));
    for ((cx, cy), cz) in chunks {
        for l in 0..LANES {
            let z2 = cz[l] * cz[l];
            let d2 = cx[l] * cx[l] + cy[l] * cy[l] + z2;
            all[l] = if d2 > all[l] { d2 } else { all[l] };
            axial[l] = if z2 > axial[l] { z2 } else { axial[l] };
        }
    }
    for i in n - n % LANES..n {
        let z2 = fz[i] * fz[i];
        let d2 = fx[i] * fx[i] + fy[i] * fy[i] + z2;
        all[0] = if d2 > all[0] { d2 } else { all[0] };
        axial[0] = if z2 > axial[0] { z2 } else { axial[0] };
    }
    let largest = |l: [f64; LANES]| l.iter().fold(0.0, |a, &b| if b > a { b } else { a });
    (largest(all), largest(axial))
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
    let (fy, fz, x, y, z, vx, vy, vz) =
        (&mut fy[..n], &mut fz[..n], &x[..n], &y[..n], &z[..n], &vx[..n], &vy[..n], &vz[..n]);
    let scale = &mut scale[..n];
    for i in 0..n {
        let (dx, dy, dz) = (x[i] - xb.x, y[i] - xb.y, (z[i] + image) - xb.z);
        let r2 = dx * dx + dy * dy + dz * dz;
        let dv_dot_d =
            if DAMPED { (vx[i] - vb.x) * dx + (vy[i] - vb.y) * dy + (vz[i] - vb.z) * dz } else { 0.0 };
        let s = hertz.scale::<DAMPED>(r2, dv_dot_d);
        scale[i] = s;
        fx[i] += s * dx;
        fy[i] += s * dy;
        fz[i] += s * dz;
    }
    // The bolus feels the sum of the opposite forces: summed in lanes, so
    // that this loop vectorizes too.
    let (mut sx, mut sy, mut sz) = ([0.0f64; LANES], [0.0f64; LANES], [0.0f64; LANES]);
    let chunks = scale
        .chunks_exact(LANES)
        .zip(x.chunks_exact(LANES))
        .zip(y.chunks_exact(LANES))
        .zip(z.chunks_exact(LANES));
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
        Columns {
            x: v.iter().map(|p| p.x).collect(),
            y: v.iter().map(|p| p.y).collect(),
            z: v.iter().map(|p| p.z).collect(),
        }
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
    /// The last step's second half-kick is not yet applied to `v`.
    kick_pending: bool,
    steps_done: u64,
    /// Exact-tether integrator only: displacement from the tether point (empty otherwise).
    disp: Columns,
    /// What the step check decided.
    step_check: StepCheck,
    /// Blow-up detection: beyond this squared offset from its tether point
    /// (R^2) a particle may have crossed the axis, and the particles are examined.
    offset_trigger_sq: f64,
    /// (R + D/2)^2: a bolus centre farther from the axis has left the tube.
    bolus_radial_limit_sq: f64,
    /// No particle may be farther than this from its tether point.
    runaway: f64,
    /// Kinetic + spring energy bound.
    energy_bound: f64,
    /// The blow-up that stopped the run, if any.
    fault: Option<BlowUp>,
}

impl Oesophagus {
    /// The tube relaxed around the bolus at rest at `bolus_z0` on the axis.
    pub fn new(scene: &Scene) -> Result<Oesophagus, PlantError> {
        scene.validate()?;
        let estimate = StepEstimate::of(scene);
        let needed = estimate.substeps_needed(scene.dt);
        let requested = scene.substeps;
        let mut scene = scene.clone();
        let safe = needed <= u64::from(requested);
        let refuse = || PlantError::UnsafeStep {
            step: scene.physics_dt(),
            safe: estimate.safe_step,
            limit: estimate.limit,
            critical: estimate.critical_step,
            omega_tether: estimate.omega_tether,
            k_c: estimate.contact_stiffness,
            overlap: estimate.max_overlap,
            omega_bolus: estimate.omega_bolus,
            duration: estimate.contact_duration,
            needed,
        };
        match scene.unsafe_step {
            UnsafeStep::Refuse if !safe => return Err(refuse()),
            UnsafeStep::Substep if !safe => {
                if needed > 100_000 {
                    return Err(refuse());
                }
                scene.substeps = needed as u32;
            }
            _ => {}
        }
        let step_check = StepCheck {
            estimate,
            requested_substeps: requested,
            substeps: scene.substeps,
            step: scene.physics_dt(),
            safe: u64::from(scene.substeps) >= needed,
        };
        let scene = &scene;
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
            kick_pending: false,
            steps_done: 0,
            disp: match scene.integrator {
                Integrator::Verlet => Columns::default(),
                Integrator::TetherExact => Columns::zeros(count),
            },
            step_check,
            offset_trigger_sq: scene.radius * scene.radius,
            bolus_radial_limit_sq: (scene.radius + 0.5 * scene.bolus_diameter).powi(2),
            runaway: 2.0 * (scene.radius + scene.bolus_diameter) + 4.0 * scene.f_c / n as f64 / scene.k_s,
            energy_bound: f64::INFINITY,
            fault: None,
        };
        plant.compute_forces();
        let e0 = plant.energy().total();
        let per_particle =
            0.5 * scene.k_s * scene.radius * scene.radius + scene.f_c / n as f64 * scene.radius;
        plant.energy_bound = ENERGY_MARGIN * (e0 + count as f64 * per_particle);
        Ok(plant)
    }

    /// What the step check estimated and decided (substeps may have been raised).
    pub fn step_check(&self) -> &StepCheck {
        &self.step_check
    }

    /// The blow-up that stopped the run, if one was detected.
    pub fn fault(&self) -> Option<&BlowUp> {
        self.fault.as_ref()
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
    ///
    /// A detected blow-up (here or at an earlier step) is an error naming the
    /// step and the cause: a run never goes on with non-finite or exploded
    /// values, and a plant that blew up stays stopped.
    pub fn step(&mut self, actuator: ActuatorWord) -> Result<StepOutcome, BlowUp> {
        if let Some(fault) = self.fault {
            return Err(fault);
        }
        if actuator != self.actuator {
            self.finish_kick();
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
        if self.steps_done.is_multiple_of(ENERGY_CHECK_EVERY) && self.fault.is_none() {
            self.check_energy();
        }
        if let Some(fault) = self.fault {
            return Err(fault);
        }
        Ok(StepOutcome { sensor: self.sense(), dz: self.bolus.x.z - z0 })
    }

    /// Whether the fast checks pass: the largest measured offset below the
    /// trigger (NaN fails) and the bolus finite and inside the tube.
    #[inline(always)]
    fn fast_checks(&self, worst: f64) -> bool {
        let b = self.bolus.x;
        worst <= self.offset_trigger_sq
            && b.x * b.x + b.y * b.y < self.bolus_radial_limit_sq
            && b.z.abs() < f64::MAX
    }

    /// A fast check failed during `substep` (0-based): looks at the state
    /// and records a blow-up if there is one. Returns whether there was.
    #[cold]
    #[inline(never)]
    fn diagnose(&mut self, substep: u32) -> bool {
        match self.find_fault() {
            Some(cause) => {
                self.record(substep + 1, cause);
                true
            }
            None => false,
        }
    }

    fn record(&mut self, substep: u32, cause: Cause) {
        self.fault = Some(BlowUp {
            step: self.steps_done + u64::from(substep > 0),
            substep,
            substeps: self.scene.substeps,
            time: (self.steps_done + u64::from(substep > 0)) as f64 * self.scene.dt,
            cause,
        });
    }

    /// The first thing wrong with the state, if anything.
    fn find_fault(&self) -> Option<Cause> {
        let (b, vb) = (self.bolus.x, self.bolus.v);
        if !(b.iter().chain(vb.iter()).all(|c| c.is_finite())) {
            return Some(Cause::BolusNotFinite);
        }
        let radial = (b.x * b.x + b.y * b.y).sqrt();
        if radial * radial >= self.bolus_radial_limit_sq {
            return Some(Cause::BolusLeftTube { radial, limit: self.bolus_radial_limit_sq.sqrt() });
        }
        let n = self.scene.particles_per_ring as usize;
        for i in 0..self.x.x.len() {
            let (ring, particle) = (i / n, i % n);
            let (x, a) = (self.x.get(i), self.anchor.get(i));
            if !(x.iter().chain(self.v.get(i).iter()).all(|c| c.is_finite())) {
                return Some(Cause::MembraneNotFinite { ring, particle });
            }
            let offset = (x - a).norm();
            if offset > self.runaway {
                return Some(Cause::Runaway { ring, particle, offset, bound: self.runaway });
            }
            if x.x * a.x + x.y * a.y <= 0.0 {
                return Some(Cause::AxisCrossing { ring, particle });
            }
        }
        None
    }

    /// Kinetic plus spring energy against the bound (one vectorized pass).
    fn check_energy(&mut self) {
        let c = self.pending_kick(self.scene.particle_mass);
        let mut kinetic = 0.0;
        let mut springs = 0.0;
        for (x, v, f, a) in [
            (&self.x.x, &self.v.x, &self.f.x, &self.anchor.x),
            (&self.x.y, &self.v.y, &self.f.y, &self.anchor.y),
            (&self.x.z, &self.v.z, &self.f.z, &self.anchor.z),
        ] {
            let mut k = [0.0f64; LANES];
            let mut s = [0.0f64; LANES];
            let chunks = x
                .chunks_exact(LANES)
                .zip(v.chunks_exact(LANES))
                .zip(f.chunks_exact(LANES))
                .zip(a.chunks_exact(LANES));
            for (((x, v), f), a) in chunks {
                for l in 0..LANES {
                    let vi = v[l] + f[l] * c;
                    let u = x[l] - a[l];
                    k[l] += vi * vi;
                    s[l] += u * u;
                }
            }
            for i in x.len() - x.len() % LANES..x.len() {
                let vi = v[i] + f[i] * c;
                let u = x[i] - a[i];
                k[0] += vi * vi;
                s[0] += u * u;
            }
            kinetic += k.iter().sum::<f64>();
            springs += s.iter().sum::<f64>();
        }
        let vb = self.bolus_velocity();
        let energy = 0.5 * self.scene.particle_mass * kinetic
            + 0.5 * self.scene.k_s * springs
            + 0.5 * self.scene.bolus_mass * vb.norm_squared();
        if !energy.is_finite() {
            let cause = self.find_fault().unwrap_or(Cause::EnergyGrowth { energy, bound: self.energy_bound });
            self.record(0, cause);
        } else if energy > self.energy_bound {
            self.record(0, Cause::EnergyGrowth { energy, bound: self.energy_bound });
        }
    }

    /// One velocity-Verlet step of length `h`. The second half-kick is left
    /// pending and done in the next step's first pass over the membrane
    /// (or by [`Self::finish_kick`] when something needs the velocities).
    #[inline(always)]
    fn verlet(&mut self, h: f64) -> bool {
        let c = 0.5 * h / self.scene.particle_mass;
        let k_s = self.scene.k_s;
        let (x, v, f, a) = (&mut self.x, &mut self.v, &mut self.f, &self.anchor);
        if self.kick_pending {
            kick_drift_tether::<true>(&mut x.x, &mut v.x, &mut f.x, &a.x, c, h, k_s);
            kick_drift_tether::<true>(&mut x.y, &mut v.y, &mut f.y, &a.y, c, h, k_s);
            kick_drift_tether::<true>(&mut x.z, &mut v.z, &mut f.z, &a.z, c, h, k_s);
        } else {
            kick_drift_tether::<false>(&mut x.x, &mut v.x, &mut f.x, &a.x, c, h, k_s);
            kick_drift_tether::<false>(&mut x.y, &mut v.y, &mut f.y, &a.y, c, h, k_s);
            kick_drift_tether::<false>(&mut x.z, &mut v.z, &mut f.z, &a.z, c, h, k_s);
        }
        self.finish_step(h)
    }

    /// One exact-tether split step of length `h`: half-kick with the
    /// non-tether forces, the exact tether flow (the bolus drifts), the
    /// non-tether forces at the new positions, and their second half-kick
    /// left pending as in [`Self::verlet`].
    #[inline(always)]
    fn split(&mut self, h: f64, rotation: &Rotation) -> bool {
        let c = 0.5 * h / self.scene.particle_mass;
        let (x, v, f, a, d) = (&mut self.x, &mut self.v, &mut self.f, &self.anchor, &mut self.disp);
        if self.kick_pending {
            kick_rotate::<true>(&mut x.x, &mut v.x, &mut f.x, &a.x, &mut d.x, c, rotation);
            kick_rotate::<true>(&mut x.y, &mut v.y, &mut f.y, &a.y, &mut d.y, c, rotation);
            kick_rotate::<true>(&mut x.z, &mut v.z, &mut f.z, &a.z, &mut d.z, c, rotation);
        } else {
            kick_rotate::<false>(&mut x.x, &mut v.x, &mut f.x, &a.x, &mut d.x, c, rotation);
            kick_rotate::<false>(&mut x.y, &mut v.y, &mut f.y, &a.y, &mut d.y, c, rotation);
            kick_rotate::<false>(&mut x.z, &mut v.z, &mut f.z, &a.z, &mut d.z, c, rotation);
        }
        self.finish_step(h)
    }

    /// What both integrators do after their pass over the membrane: the
    /// bolus's (pending and first) half-kicks and drift, then the forces at
    /// the new positions, their second half-kick left pending. Returns
    /// whether the cheap blow-up checks passed.
    #[inline(always)]
    fn finish_step(&mut self, h: f64) -> bool {
        let cb = 0.5 * h / self.scene.bolus_mass;
        if self.kick_pending {
            self.bolus.v += self.bolus.f * cb;
        }
        self.bolus.v += self.bolus.f * cb;
        self.bolus.x += self.bolus.v * h;
        self.kick_pending = true;
        let worst = self.measure_offsets();
        self.add_active_forces();
        self.fast_checks(worst)
    }

    /// The pending second half-kick, now (before forces change under it).
    fn finish_kick(&mut self) {
        if self.kick_pending {
            let h = self.scene.physics_dt();
            let c = 0.5 * h / self.scene.particle_mass;
            kick(&mut self.v.x, &self.f.x, c);
            kick(&mut self.v.y, &self.f.y, c);
            kick(&mut self.v.z, &self.f.z, c);
            self.bolus.v += self.bolus.f * (0.5 * h / self.scene.bolus_mass);
            self.kick_pending = false;
        }
    }

    /// All forces from scratch at the current positions (the start).
    fn compute_forces(&mut self) {
        let k_s = self.scene.k_s;
        match self.scene.integrator {
            Integrator::Verlet => {
                tether(&mut self.f.x, &self.x.x, &self.anchor.x, k_s);
                tether(&mut self.f.y, &self.x.y, &self.anchor.y, k_s);
                tether(&mut self.f.z, &self.x.z, &self.anchor.z, k_s);
            }
            Integrator::TetherExact => {
                // f holds only the non-tether forces; disp the offsets.
                for (d, (x, a)) in [
                    (&mut self.disp.x, (&self.x.x, &self.anchor.x)),
                    (&mut self.disp.y, (&self.x.y, &self.anchor.y)),
                    (&mut self.disp.z, (&self.x.z, &self.anchor.z)),
                ] {
                    for (d, (x, a)) in d.iter_mut().zip(x.iter().zip(a)) {
                        *d = x - a;
                    }
                }
                self.f = Columns::zeros(self.x.x.len());
            }
        }
        self.measure_offsets();
        self.add_active_forces();
    }

    /// Contraction of the rings in the actuator word and contact, added to
    /// the tether forces; each term only where the scene has it.
    #[inline(always)]
    fn add_active_forces(&mut self) {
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

    /// From the tether forces alone (f = k_s x offset): how far each ring's
    /// particles are from their tether points, for sensing, and a bound on
    /// the axial offset, for the contact search.
    /// Returns the largest squared value measured (blow-up detection).
    #[inline(always)]
    fn measure_offsets(&mut self) -> f64 {
        let n = self.scene.particles_per_ring as usize;
        // Rounded up a little: these are bounds, never underestimates.
        self.max_axial_offset = match self.scene.integrator {
            Integrator::Verlet => {
                let k_s = self.scene.k_s;
                measure(&mut self.ring_offset_sq, &self.f, n, (1.0 + 1e-12) / (k_s * k_s))
            }
            Integrator::TetherExact => measure(&mut self.ring_offset_sq, &self.disp, n, 1.0 + 1e-12),
        };
        largest(&self.ring_offset_sq)
    }

    /// f_c spread over each ring of `rings`, pointing at the axis from each
    /// particle; `sign` -1 takes a contraction off again.
    #[inline(always)]
    fn add_contraction(&mut self, rings: ActuatorWord, sign: f64) {
        #[cfg(test)]
        counters::bump(&counters::CONTRACTION);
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
        if !(zb.is_finite() && reach.is_finite()) {
            // A state that is blowing up (the step's checks report it): no
            // ring is in reach, rather than a range of 2^64 rings.
            return std::ops::RangeInclusive::new(1, 0);
        }
        let (lo, hi) = (((zb - reach) / spacing - 0.5).ceil(), ((zb + reach) / spacing - 0.5).floor());
        // The span is decided in floating point, where it cannot wrap.
        if hi - lo + 1.0 >= rings as f64 {
            // Reach spans the whole period: every ring once, each through its nearest image.
            let first = ((zb - 0.5 * self.scene.length) / spacing - 0.5).ceil() as i64;
            first..=first.saturating_add(rings - 1)
        } else {
            lo as i64..=hi as i64
        }
    }

    /// Hertz contact of the bolus with the particles of the rings in reach.
    #[inline(always)]
    fn add_contact<const DAMPED: bool>(&mut self) {
        #[cfg(test)]
        counters::bump(if DAMPED { &counters::CONTACT_DAMPED } else { &counters::CONTACT_UNDAMPED });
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
            let (x, y, z) =
                (&self.x.x[ring.start..][..n], &self.x.y[ring.start..][..n], &self.x.z[ring.start..][..n]);
            let (vx, vy, vz) =
                (&self.v.x[ring.start..][..n], &self.v.y[ring.start..][..n], &self.v.z[ring.start..][..n]);
            let (fx, fy, fz) = (
                &mut self.f.x[ring.start..][..n],
                &mut self.f.y[ring.start..][..n],
                &mut self.f.z[ring.start..][..n],
            );
            fb += contact_ring::<DAMPED>(
                &hertz,
                fx,
                fy,
                fz,
                x,
                y,
                z,
                vx,
                vy,
                vz,
                xb,
                vb,
                image,
                &mut self.scale,
            );
        }
        self.bolus.f += fb;
    }

    /// The bolus centre; z unwrapped (it keeps counting past the period).
    pub fn bolus_position(&self) -> Vector3<f64> {
        self.bolus.x
    }

    pub fn bolus_velocity(&self) -> Vector3<f64> {
        self.bolus.v + self.bolus.f * self.pending_kick(self.scene.bolus_mass)
    }

    /// The factor of the pending half-kick, v(t) = v + c f, for mass `m`
    /// (0 when no kick is pending).
    fn pending_kick(&self, m: f64) -> f64 {
        if self.kick_pending {
            0.5 * self.scene.physics_dt() / m
        } else {
            0.0
        }
    }

    /// Velocity of membrane particle `i` at the current time.
    fn membrane_velocity(&self, i: usize) -> Vector3<f64> {
        self.v.get(i) + self.f.get(i) * self.pending_kick(self.scene.particle_mass)
    }

    /// Membrane particle positions, ring-major (`ring * particles_per_ring + j`).
    pub fn membrane_positions(&self) -> Vec<Vector3<f64>> {
        self.x.to_vectors()
    }

    pub fn membrane_velocities(&self) -> Vec<Vector3<f64>> {
        (0..self.v.x.len()).map(|i| self.membrane_velocity(i)).collect()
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
        let total = |i: usize| match self.scene.integrator {
            Integrator::Verlet => self.f.get(i),
            Integrator::TetherExact => self.f.get(i) + (self.anchor.get(i) - self.x.get(i)) * self.scene.k_s,
        };
        let membrane = (0..self.f.x.len()).map(|i| total(i).norm()).fold(0.0, f64::max);
        (membrane, self.bolus.f.norm())
    }

    /// Kinetic, spring and contact energy (contraction work is not counted).
    pub fn energy(&self) -> Energy {
        let m = self.scene.particle_mass;
        let count = self.x.x.len();
        let kinetic = 0.5 * m * (0..count).map(|i| self.membrane_velocity(i).norm_squared()).sum::<f64>()
            + 0.5 * self.scene.bolus_mass * self.bolus_velocity().norm_squared();
        let springs = 0.5
            * self.scene.k_s
            * (0..count).map(|i| (self.x.get(i) - self.anchor.get(i)).norm_squared()).sum::<f64>();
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

#[cfg(test)]
mod tests {
    use super::*;
    use controller::Window;

    /// Kernel invocations over 50 steps of the human window on `overrides`.
    fn kernels(overrides: &[&str]) -> (u64, u64, u64) {
        let scene = overrides.iter().fold(Scene::default(), |s, o| s.with_override(o).unwrap());
        let before = counters::read();
        let mut plant = Oesophagus::new(&scene).unwrap();
        let mut sensor = plant.sense();
        for _ in 0..50 {
            sensor = plant.step(Window::HUMAN.actuate(sensor, scene.rings)).unwrap().sensor;
        }
        let after = counters::read();
        (after.0 - before.0, after.1 - before.1, after.2 - before.2)
    }

    /// The contact search stays bounded on a state that is blowing up
    /// (found by fuzzing: an infinite offset once made the ring range wrap
    /// to 2^64 rings), and is the whole period, once, for a huge reach.
    #[test]
    fn contact_search_is_bounded_for_any_state() {
        // Rings in a range, counted without walking it (i128: cannot wrap).
        let len =
            |r: std::ops::RangeInclusive<i64>| (i128::from(*r.end()) - i128::from(*r.start()) + 1).max(0);
        let mut plant = Oesophagus::new(&Scene::default()).unwrap();
        let rings = i128::from(plant.scene.rings);
        let normal = len(plant.rings_in_reach());
        assert!((5..20).contains(&normal), "{normal} rings in reach");
        plant.max_axial_offset = f64::INFINITY;
        assert_eq!(len(plant.rings_in_reach()), 0);
        plant.max_axial_offset = 1e300;
        assert_eq!(len(plant.rings_in_reach()), rings);
        plant.max_axial_offset = 0.0;
        plant.bolus.x.z = f64::NAN;
        assert_eq!(len(plant.rings_in_reach()), 0);
        plant.bolus.x.z = 1e17;
        assert!(len(plant.rings_in_reach()) <= rings);
    }

    /// A scene without contraction, damping or contact never evaluates that
    /// term: counted per kernel invocation (counters exist only in this
    /// test build), not timed.
    #[test]
    fn terms_a_scene_lacks_are_never_evaluated() {
        let (contraction, damped, undamped) = kernels(&[]);
        assert!(contraction >= 50 && damped >= 50 && undamped == 0, "{contraction} {damped} {undamped}");
        let (contraction, damped, undamped) = kernels(&["f_c=0"]);
        assert_eq!(contraction, 0);
        assert!(damped > 0 && undamped == 0);
        let (contraction, damped, undamped) = kernels(&["gamma_n=0"]);
        assert!(contraction > 0 && damped == 0 && undamped > 0);
        let (contraction, damped, undamped) = kernels(&["k_n=0"]);
        assert_eq!((damped, undamped), (0, 0), "contact evaluated without contact");
        // Without contact the bolus never fires a neuron, so the window contracts nothing either.
        assert_eq!(contraction, 0);
        let (contraction, damped, undamped) = kernels(&["k_n=0", "f_c=0", "gamma_n=0"]);
        assert_eq!((contraction, damped, undamped), (0, 0, 0));
    }

    #[test]
    fn the_exact_tether_split_matches_verlet_as_the_step_shrinks() {
        let z = |integrator: &str, substeps: u32| {
            let scene = Scene::default()
                .with_override(&format!("integrator={integrator}"))
                .unwrap()
                .with_override(&format!("substeps={substeps}"))
                .unwrap()
                .with_override("steps=80")
                .unwrap();
            let mut plant = Oesophagus::new(&scene).unwrap();
            let mut sensor = plant.sense();
            for _ in 0..scene.steps {
                sensor = plant.step(Window::HUMAN.actuate(sensor, scene.rings)).unwrap().sensor;
            }
            plant.bolus_position().z
        };
        let reference = z("verlet", 64);
        let coarse = (z("tether_exact", 2) - reference).abs();
        let fine = (z("tether_exact", 16) - reference).abs();
        assert!(fine < 1e-4 && fine < coarse, "coarse {coarse:e}, fine {fine:e}");
        // Its start is the same static equilibrium (residual forces near round-off).
        let scene = Scene::default().with_override("integrator=tether_exact").unwrap();
        let (membrane, bolus) = Oesophagus::new(&scene).unwrap().residual_forces();
        assert!(membrane < 1e-9 && bolus < 1e-9, "{membrane:e} {bolus:e}");
    }
}
