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

use super::state::per_axis;
use super::Oesophagus;
use crate::equilibrium::{rest_among, Balance};
use crate::scene::Scene;
use crate::PlantError;
use controller::ActuatorWord;
use nalgebra::Vector3;

impl Oesophagus {
    /// Restarts the plant for `scene`: afterwards it is exactly the plant
    /// [`Oesophagus::new`] (or [`Oesophagus::open_loop`], for a plant built
    /// so) builds for `scene`, with the same errors. When `scene` differs
    /// from the plant's own only in what the start reads (`bolus_z0`, each
    /// `[[bolus]]` table's `z0`, the `faults`) or what
    /// is read live (`steps`, `sensor_threshold`, `sensor`), only the start is
    /// set again, in the plant's buffers; otherwise the plant is built anew.
    /// On an error the plant is left as it was.
    pub fn restart(&mut self, scene: &Scene) -> Result<(), PlantError> {
        if self.open_loop {
            scene.validate_open_loop()?;
        } else {
            scene.validate()?;
        }
        if !same_set_up(&self.scene, self.step_check.requested_substeps, scene) {
            *self = Self::build(scene, self.open_loop)?;
            return Ok(());
        }
        // The one step that can fail, before anything of the plant's changes.
        self.bodies.hold_start(scene.bolus_specs());
        crate::scene::set_tether_stiffness(scene, &mut self.next_stiffness);
        self.relax_to_next()?;
        self.scene.clone_from(scene);
        self.scene.substeps = self.step_check.substeps;
        self.set_start();
        Ok(())
    }

    /// Sets the episode's start state from the set-up and the scene's
    /// `bolus_z0`: the membrane relaxed around the bolus at rest there (the
    /// static start), at rest, nothing contracting, no step taken; the
    /// forces, offsets, resting rings and start energy (the guards' bound)
    /// at that state.
    /// The one place a plant's start is set, for built and restarted plants
    /// (a restart relaxes the membrane for its scene first, then sets the rest).
    /// Fails, changing nothing, only when a particle has no balance point.
    pub(super) fn start_episode(&mut self) -> Result<(), PlantError> {
        self.bodies.hold_start(self.scene.bolus_specs());
        crate::scene::set_tether_stiffness(&self.scene, &mut self.next_stiffness);
        self.relax_to_next()?;
        self.set_start();
        Ok(())
    }

    /// The membrane relaxed on the tethers of `next_stiffness` (the start's
    /// scene's rings), which become the plant's only if relaxing succeeds:
    /// the one step of a start that can fail, so on an error the plant is as
    /// it was.
    fn relax_to_next(&mut self) -> Result<(), PlantError> {
        let next = self.next_stiffness.take();
        let relaxed = self.relax_membrane(next.as_deref());
        self.next_stiffness = match relaxed {
            // The first start with stiff rings gives the scratch its buffer.
            Ok(()) => std::mem::replace(&mut self.stiffness, next).or_else(|| self.stiffness.clone()),
            Err(_) => next,
        };
        relaxed
    }

    /// The start once the membrane is relaxed around the beads held at their start: the beads
    /// put there, and everything else of the start state, in the plant's buffers.
    fn set_start(&mut self) {
        self.bodies.place_held();
        self.neurons.set_of(&self.scene);
        super::faults::set_muscle_shares(&self.scene, &mut self.muscle);
        self.tethers.start(&mut self.f, &self.x, &self.anchor, &self.scene, self.stiffness.as_deref());
        per_axis(|axis| self.v[axis].fill(0.0));
        self.actuator = ActuatorWord::RELAXED;
        self.contracting.clear();
        // Every ring measured and offered to contact; then those exactly at rest are found.
        self.awake.insert_all();
        self.max_axial_offset = 0.0;
        self.kick_pending = false;
        self.kicked.clear();
        self.steps_done = 0;
        self.guards.fault = None;
        self.square_offsets();
        self.measure_offsets();
        // The start is no hot path: the baseline build's lanes (the same bits).
        self.add_active_forces::<super::lanes::Scalar>();
        self.find_resting_rings();
        let e0 = self.energy().total();
        self.guards.bound_energy(&self.scene, e0, self.x.len());
    }

    /// Moves the membrane to its static balance with the beads held at their
    /// start (the bodies' `held`; [`Balance`] for one bead, [`rest_among`]
    /// for several; particle by particle), each particle against its ring's
    /// tether (`stiffness` per ring, or the scene's `k_s` on every ring). The
    /// positions are written into the scratch columns and swapped in
    /// once all are found, so a failure leaves the membrane as it was. Of the
    /// plant's scene it reads only set-up keys (a restart calls it before
    /// taking the new scene, whose set-up is this one, with the new scene's `stiffness`).
    fn relax_membrane(&mut self, stiffness: Option<&[f64]>) -> Result<(), PlantError> {
        let (length, mut k_s) = (self.scene.length, self.scene.k_s);
        let n = self.scene.particles_per_ring as usize;
        let held = &self.bodies.held;
        let mut balance = Balance::new(held[0].0, length, k_s, &held[0].1);
        let rest = &mut self.pair_force;
        let slots = rest.x.iter_mut().zip(rest.y.iter_mut()).zip(rest.z.iter_mut());
        let anchors = self.anchor.x.iter().zip(&self.anchor.y).zip(&self.anchor.z);
        // Each particle's ring's stiffness (`k_s` faults), or the scene's on every ring.
        let mut ring_k = stiffness.map(|k| k.iter().flat_map(|&k| std::iter::repeat_n(k, n)));
        for (((x, y), z), ((&ax, &ay), &az)) in slots.zip(anchors) {
            // A ring of another stiffness balances on its own tether (a new solver: its memo is k_s's).
            if let Some(k) = ring_k.as_mut().and_then(Iterator::next) {
                if k.to_bits() != k_s.to_bits() {
                    k_s = k;
                    balance = Balance::new(held[0].0, length, k_s, &held[0].1);
                }
            }
            let anchor = Vector3::new(ax, ay, az);
            let p = if held.len() == 1 {
                balance.rest_position(anchor)
            } else {
                rest_among(anchor, held, length, k_s)
            };
            let p = p.map_err(PlantError::Equilibrium)?;
            (*x, *y, *z) = (p.x, p.y, p.z);
        }
        std::mem::swap(&mut self.x, &mut self.pair_force);
        Ok(())
    }
}

/// Whether scene `a`, with `a_substeps` substeps asked for, and scene `b`
/// have the same set-up: every key but those only
/// the start reads (`bolus_z0`, `faults`) or the plant reads live each step
/// (`steps`, `sensor_threshold`, `sensor`) equal, reals bit for bit (so
/// -0.0 is not 0.0). The destructuring is exhaustive: a new key of
/// [`Scene`] does not compile until it is sorted into one of the two. Of
/// the faults, the step check and the guards read the softest and the
/// stiffest ring's tether stiffness: those must be equal too (a family
/// drawing a `k_s` fault's ring keeps the set-up, the start places it).
fn same_set_up(a: &Scene, a_substeps: u32, b: &Scene) -> bool {
    let stiffness = |s: &Scene| {
        let (lo, hi) = crate::scene::stiffness_range(s);
        (lo.to_bits(), hi.to_bits())
    };
    same_keys(a, a_substeps, b) && stiffness(a) == stiffness(b)
}

/// [`same_set_up`]'s keys.
fn same_keys(a: &Scene, a_substeps: u32, b: &Scene) -> bool {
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
        substeps: _,
        integrator,
        unsafe_step,
        bolus_z0: _,
        steps: _,
        sensor_threshold: _,
        sensor: _,
        bolus,
        sensing: _,
        faults: _,
        units: _,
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
        && a_substeps == b.substeps
        && *integrator == b.integrator
        && *unsafe_step == b.unsafe_step
        && reals.iter().all(|(x, y)| x.to_bits() == y.to_bits())
        && same_bodies(bolus, &b.bolus)
}

/// Whether two scenes' `[[bolus]]` tables build the same bodies: equal but
/// for each bolus's `z0` (which only the start reads), reals bit for bit.
fn same_bodies(a: &[crate::scene::BolusTable], b: &[crate::scene::BolusTable]) -> bool {
    let set_up = |t: &crate::scene::BolusTable| {
        let real = |v: Option<f64>| v.map(f64::to_bits);
        (real(t.diameter), real(t.mass), t.beads, real(t.bond_k), real(t.spacing))
    };
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| set_up(x) == set_up(y))
}

#[cfg(test)]
mod tests {
    use super::super::state::Columns;
    use super::Oesophagus;
    use crate::{PlantError, RingSet, Scene};
    use controller::Window;

    fn scene(overrides: &[&str]) -> Scene {
        Scene::default().with_overrides(overrides).unwrap()
    }

    /// Every field of the plant, reals exactly (Debug prints the shortest
    /// digits that read back to the same bits, and -0.0 as such); the
    /// scratch columns and the next start's stiffness left out
    /// (scratches, written before every read).
    fn state(plant: &Oesophagus) -> String {
        let mut plant = plant.clone();
        plant.pair_force = Columns::default();
        plant.next_stiffness = None;
        format!("{plant:?}")
    }

    /// A whole episode of the human window (or, open loop, rings 0 and 1
    /// held): what every step returned, as text, bits exactly.
    fn episode(plant: &mut Oesophagus) -> Vec<String> {
        let rings = plant.scene().rings;
        let mut sensor = plant.sense();
        let mut held = RingSet::new(rings);
        held.insert(0);
        held.insert(1);
        (0..plant.scene().steps)
            .map(|_| {
                if rings > 32 {
                    format!("{:?}", plant.step_rings(&held).map(f64::to_bits))
                } else {
                    let outcome = plant.step(Window::HUMAN.actuate(sensor, rings));
                    if let Ok(o) = outcome {
                        sensor = o.sensor;
                    }
                    format!("{:?}", outcome.map(|o| (o.sensor, o.dz.to_bits())))
                }
            })
            .collect()
    }

    /// `plant`, after an episode, restarted for `next` is the plant built
    /// for `next`, field by field, and stays so over a whole episode.
    fn restarted_is_built(plant: &mut Oesophagus, next: &Scene, build: fn(&Scene) -> Oesophagus) {
        episode(plant);
        plant.restart(next).unwrap();
        let mut built = build(next);
        assert_eq!(state(plant), state(&built), "at the start of {next:?}");
        assert_eq!(episode(plant), episode(&mut built), "over the episode of {next:?}");
        assert_eq!(state(plant), state(&built), "at the end of {next:?}");
    }

    fn new(scene: &Scene) -> Oesophagus {
        Oesophagus::new(scene).unwrap()
    }

    /// New starts on one plant (the training family's draws): each restart is
    /// the plant `new` builds, through a whole episode; a scene that differs
    /// in a key the set-up reads (k_s, the integrator, the substeps) is built
    /// anew, and so is equal too; keys read live (steps, the threshold) keep
    /// the set-up and are the new scene's.
    #[test]
    fn a_restarted_plant_is_the_plant_new_builds() {
        let mut plant = new(&Scene::default());
        for z0 in ["4.05", "0", "1.2345678", "7.99", "4.2", "0.2"] {
            restarted_is_built(&mut plant, &scene(&[&format!("bolus_z0={z0}")]), new);
        }
        for other in [
            &["k_s=120", "bolus_z0=3.3"][..],
            &["k_s=120", "bolus_z0=1.1"],
            &["integrator=tether_exact", "bolus_z0=2.7"],
            &["integrator=tether_exact", "bolus_z0=5.05"],
            &["substeps=2", "bolus_z0=5.05"],
            &["f_c=0", "bolus_z0=4.4"],
            &["gamma_n=0", "k_n=600", "bolus_z0=4.4"],
            &["steps=37", "sensor_threshold=0.001", "bolus_z0=6.1"],
            &["unsafe_step=substep", "k_n=3000", "bolus_z0=6.1"],
            &["unsafe_step=substep", "k_n=3000", "bolus_z0=0.7"],
            // A family's faults drawn per episode: the set-up stays, the start compiles them.
            &["faults=[{ ring = 9, neuron = \"silent\" }, { ring = 11, muscle = 0.5 }]", "bolus_z0=4.3"],
            &["faults=[{ ring = 3, neuron = \"stuck\" }]", "bolus_z0=4.3"],
            // Stiff rings: a family drawing a k_s fault's ring keeps the set-up (the
            // same stiffest ring's k_s); another factor changes it (the step check).
            &["faults=[{ ring = 11, k_s = 3.0 }]", "bolus_z0=4.3"],
            &["faults=[{ ring = 12, k_s = 3.0 }]", "bolus_z0=4.5"],
            &["faults=[{ ring = 12, k_s = 1.5 }, { ring = 12, k_s = 2.0 }, { ring = 2, k_s = 0.5 }]"],
            &["integrator=tether_exact", "faults=[{ ring = 10, k_s = 4.0 }]", "bolus_z0=4.1"],
            &["integrator=tether_exact", "faults=[{ ring = 9, k_s = 4.0 }]", "bolus_z0=4.1"],
            &["bolus_z0=4.3"],
        ] {
            restarted_is_built(&mut plant, &scene(other), new);
        }
        // The ring of a k_s fault moved: the set-up (the tether points' buffer) is kept.
        let mut plant = new(&scene(&["faults=[{ ring = 11, k_s = 3.0 }]"]));
        let first = plant.anchor.x.as_ptr();
        plant.restart(&scene(&["faults=[{ ring = 14, k_s = 3.0 }]"])).unwrap();
        assert_eq!(plant.anchor.x.as_ptr(), first, "a drawn ring keeps the set-up");
        plant.restart(&scene(&["faults=[{ ring = 14, k_s = 5.0 }]"])).unwrap();
        assert_ne!(plant.anchor.x.as_ptr(), first, "another stiffest k_s: built anew");
    }

    /// A plant of several boluses (a soft one among them) restarted for new
    /// starts of its boluses is the plant built for them, through an
    /// episode; other bodies build it anew.
    #[test]
    fn a_restarted_plant_of_several_boluses_is_the_plant_new_builds() {
        let tables = |z0: [f64; 2], beads: u32| {
            Scene::from_toml_str(&format!(
                "rings = 32\nlength = 12.8\nsteps = 120\nunsafe_step = \"substep\"\n\
                 [[bolus]]\ndiameter = 2.5\nmass = 12\nz0 = {}\n\
                 [[bolus]]\ndiameter = 2\nmass = 9\nz0 = {}\nbeads = {beads}\nbond_k = 100\n",
                z0[0], z0[1]
            ))
            .unwrap()
        };
        let mut plant = new(&tables([3.4, 10.2], 3));
        for (z0, beads) in [([1.0, 7.0], 3), ([12.5, 5.3], 3), ([3.4, 10.2], 2)] {
            restarted_is_built(&mut plant, &tables(z0, beads), new);
        }
    }

    /// A plant that blew up (an unsafe step allowed) restarts as a new one:
    /// the fault is cleared, and the next episode blows up as the new plant's does.
    #[test]
    fn a_blown_up_plant_restarts_as_new() {
        let unsafe_step = ["unsafe_step=allow", "dt=0.2", "steps=60"];
        let mut plant = new(&scene(&unsafe_step));
        episode(&mut plant);
        assert!(plant.fault().is_some(), "the unsafe step blows up");
        restarted_is_built(&mut plant, &scene(&[&unsafe_step[..], &["bolus_z0=1.3"]].concat()), new);
        assert!(plant.fault().is_some());
        restarted_is_built(&mut plant, &Scene::default(), new);
        assert!(plant.fault().is_none());
    }

    /// The fast path is taken exactly when only episode keys differ: the
    /// tether points stay in the same buffer then, and are rebuilt otherwise
    /// (-0.0 is another f_c than 0.0, though the two compare equal).
    #[test]
    fn only_episode_keys_keep_the_set_up() {
        let mut plant = new(&scene(&["f_c=0"]));
        let buffer = |p: &Oesophagus| p.anchor.x.as_ptr();
        let first = buffer(&plant);
        plant.restart(&scene(&["f_c=0", "bolus_z0=1.5", "steps=10", "sensor_threshold=0.02"])).unwrap();
        assert_eq!(buffer(&plant), first, "only episode keys differ: set-up kept");
        plant.restart(&scene(&["f_c=-0.0", "bolus_z0=1.5"])).unwrap();
        assert_ne!(buffer(&plant), first, "f_c = -0.0: built anew");
        assert_eq!(plant.scene().f_c.to_bits(), (-0.0f64).to_bits());
        assert_eq!(state(&plant), state(&new(&scene(&["f_c=-0.0", "bolus_z0=1.5"]))));
    }

    /// A plant built open loop (more rings than a bus word) restarts as
    /// `open_loop` builds, and validates as it does; a bus plant refuses
    /// the open-loop scene as `new` does.
    #[test]
    fn an_open_loop_plant_restarts_as_open_loop_builds() {
        let open = |s: &Scene| Oesophagus::open_loop(s).unwrap();
        // By hand, past the bus words: `with_override` validates for the bus.
        let long = Scene { rings: controller::MAX_RINGS + 16, length: 416.0, steps: 60, ..Scene::default() };
        let mut plant = open(&long);
        for bolus_z0 in [3.1, 15.9] {
            restarted_is_built(&mut plant, &Scene { bolus_z0, ..long.clone() }, open);
        }
        let mut bus = new(&Scene::default());
        let before = state(&bus);
        let err = bus.restart(&long).unwrap_err().to_string();
        assert_eq!(err, Oesophagus::new(&long).unwrap_err().to_string());
        assert_eq!(state(&bus), before, "a refused restart leaves the plant as it was");
    }

    /// A bad scene is refused with the error `new` gives (out of range; an
    /// unsafe step, found only when building), and the plant is unchanged,
    /// mid-episode as it was.
    #[test]
    fn a_bad_scene_gives_the_error_new_gives() {
        let mut plant = new(&Scene::default());
        for _ in 0..17 {
            plant.step(Window::HUMAN.actuate(plant.sense(), 20)).unwrap();
        }
        let before = state(&plant);
        // Built by hand: `with_override` would refuse them itself.
        let (mut start_out, mut thick) = (Scene::default(), Scene::default());
        start_out.bolus_z0 = 8.0;
        thick.thickness = 1.5;
        for bad in [start_out, thick, scene(&["k_n=3000"])] {
            let expected = Oesophagus::new(&bad).unwrap_err();
            let got = plant.restart(&bad).unwrap_err();
            assert_eq!(got.to_string(), expected.to_string());
            assert!(
                matches!(
                    (&got, &expected),
                    (PlantError::Scene(_), PlantError::Scene(_))
                        | (PlantError::UnsafeStep { .. }, PlantError::UnsafeStep { .. })
                ),
                "{got:?}"
            );
            assert_eq!(state(&plant), before, "refused {bad:?}");
        }
        // And it goes on from where it was.
        assert!(plant.step(Window::HUMAN.actuate(plant.sense(), 20)).is_ok());
    }
}
