//! The episode's start, and restarting a plant for a new episode.
//!
//! A plant is the set-up its scene fixes (tether points, contact constants,
//! step check, guard limits, buffers) plus the state an episode starts from:
//! the tube relaxed around the bolus at rest, and what follows from it
//! (forces, offsets, the guards' energy bound). [`Oesophagus::start_episode`]
//! sets that state, for a new plant and for a restarted one alike, so a
//! plant restarted for a scene that differs only in keys the set-up does not
//! read is, bit for bit, the plant built for that scene. Training draws a
//! start per episode and restarts one plant instead of building one each
//! time (no allocation of the buffers, no tether points, no step check).

use super::forces::Tethers;
use super::state::{per_axis, Body};
use super::Oesophagus;
use crate::equilibrium::Balance;
use crate::scene::Scene;
use crate::PlantError;
use controller::ActuatorWord;
use nalgebra::Vector3;

impl Oesophagus {
    /// Restarts the plant for `scene`: afterwards it is exactly the plant
    /// [`Oesophagus::new`] (or [`Oesophagus::open_loop`], for a plant built
    /// so) builds for `scene`, with the same errors. When `scene` differs
    /// from the plant's own only in what the start reads (`bolus_z0`) or what
    /// is read live (`steps`, `sensor_threshold`, `sensor`), only the start is
    /// set again, in the plant's buffers; otherwise the plant is built anew.
    /// On an error the plant is left as it was.
    pub fn restart(&mut self, scene: &Scene) -> Result<(), PlantError> {
        if self.open_loop {
            scene.validate_open_loop()?;
        } else {
            scene.validate()?;
        }
        let built = Scene { substeps: self.step_check.requested_substeps, ..self.scene.clone() };
        if !same_set_up(&built, scene) {
            *self = Self::build(scene, self.open_loop)?;
            return Ok(());
        }
        let previous =
            std::mem::replace(&mut self.scene, Scene { substeps: self.step_check.substeps, ..scene.clone() });
        self.start_episode().inspect_err(|_| self.scene = previous)
    }

    /// Sets the episode's start state from the set-up and the scene's
    /// `bolus_z0`: the membrane relaxed around the bolus at rest there (the
    /// static start), at rest, nothing contracting, no step taken; the
    /// forces, offsets and start energy (the guards' bound) at that state.
    /// The one place a plant's start is set, for built and restarted plants.
    /// Fails, changing nothing, only when a particle has no balance point.
    pub(super) fn start_episode(&mut self) -> Result<(), PlantError> {
        let bolus = Vector3::new(0.0, 0.0, self.scene.bolus_z0);
        self.relax_membrane(bolus)?;
        (self.tethers, self.f) = Tethers::start(&self.scene, &self.x, &self.anchor);
        per_axis(|axis| self.v[axis].fill(0.0));
        self.bolus = Body { x: bolus, v: Vector3::zeros(), f: Vector3::zeros() };
        self.actuator = ActuatorWord::RELAXED;
        self.contracting.clear();
        self.max_axial_offset = 0.0;
        self.kick_pending = false;
        self.steps_done = 0;
        self.guards.fault = None;
        self.square_offsets();
        self.measure_offsets();
        self.add_active_forces();
        let e0 = self.energy().total();
        self.guards.bound_energy(&self.scene, e0, self.x.len());
        Ok(())
    }

    /// Moves the membrane to its static balance with the bolus held at
    /// `bolus` ([`Balance`], particle by particle). The
    /// positions are written into the contact scratch columns and swapped
    /// in once all are found, so a failure leaves the membrane as it was.
    fn relax_membrane(&mut self, bolus: Vector3<f64>) -> Result<(), PlantError> {
        let mut balance = Balance::new(bolus, self.scene.length, self.scene.k_s, &self.hertz);
        let rest = &mut self.pair_force;
        let slots = rest.x.iter_mut().zip(rest.y.iter_mut()).zip(rest.z.iter_mut());
        let anchors = self.anchor.x.iter().zip(&self.anchor.y).zip(&self.anchor.z);
        for (((x, y), z), ((&ax, &ay), &az)) in slots.zip(anchors) {
            let p = balance.rest_position(Vector3::new(ax, ay, az)).map_err(PlantError::Equilibrium)?;
            (*x, *y, *z) = (p.x, p.y, p.z);
        }
        std::mem::swap(&mut self.x, &mut self.pair_force);
        Ok(())
    }
}

/// Whether scenes `a` and `b` have the same set-up: every key but those only
/// the start reads (`bolus_z0`) or the plant reads live each step
/// (`steps`, `sensor_threshold`, `sensor`) equal, reals bit for bit (so
/// -0.0 is not 0.0). The destructuring is exhaustive: a new key of
/// [`Scene`] does not compile until it is sorted into one of the two.
fn same_set_up(a: &Scene, b: &Scene) -> bool {
    let Scene {
        rings,
        particles_per_ring,
        length,
        radius,
        thickness,
        particle_mass,
        k_s,
        bolus_diameter,
        bolus_mass,
        k_n,
        gamma_n,
        f_c,
        dt,
        substeps,
        integrator,
        unsafe_step,
        bolus_z0: _,
        steps: _,
        sensor_threshold: _,
        sensor: _,
    } = a;
    let reals = [
        (length, b.length),
        (radius, b.radius),
        (thickness, b.thickness),
        (particle_mass, b.particle_mass),
        (k_s, b.k_s),
        (bolus_diameter, b.bolus_diameter),
        (bolus_mass, b.bolus_mass),
        (k_n, b.k_n),
        (gamma_n, b.gamma_n),
        (f_c, b.f_c),
        (dt, b.dt),
    ];
    *rings == b.rings
        && *particles_per_ring == b.particles_per_ring
        && *substeps == b.substeps
        && *integrator == b.integrator
        && *unsafe_step == b.unsafe_step
        && reals.iter().all(|(x, y)| x.to_bits() == y.to_bits())
}
