//! The oesophagus: its state, and the control step that advances it.
//!
//! The pieces, each in its own file: the membrane and bolus state
//! ([`state`]), the time integrators ([`integrator`]) and their passes over
//! the membrane ([`membrane`]), the four-lane vectors those and the contact
//! pairs are written in ([`lanes`]), the force terms ([`forces`], one file a
//! term), the neuron layer ([`sensing`]), blow-up
//! detection ([`guards`]), the mechanical energy ([`energy`]) and the error
//! types ([`error`]).

/// `Clone` for a struct of named fields, field by field: `clone_from` clones each field into the
/// one it replaces, so vectors keep their buffers (training resets its plant to the start without
/// allocating). The list must name every field: the destructuring does not compile otherwise.
macro_rules! clone_by_field {
    ($ty:ident { $($field:ident),* $(,)? }) => {
        impl Clone for $ty {
            fn clone(&self) -> Self {
                let $ty { $($field),* } = self;
                $ty { $($field: $field.clone()),* }
            }

            fn clone_from(&mut self, source: &Self) {
                let $ty { $($field),* } = source;
                $(self.$field.clone_from($field);)*
            }
        }
    };
}

mod bodies;
mod energy;
mod error;
mod faults;
mod forces;
mod guards;
mod integrator;
mod lanes;
mod membrane;
mod rest;
mod rings;
mod sensing;
mod start;
mod state;

pub use bodies::BeadState;
pub use energy::Energy;
pub use error::{BlowUp, Cause, PlantError};
pub(crate) use faults::muscle_shares;
pub use faults::NeuronFaults;
pub use guards::ENERGY_CHECK_EVERY;
pub use rings::RingSet;
pub use sensing::{firing_ring, sensor_word};

use crate::scene::{Scene, UnsafeStep, MAX_SUBSTEPS};
use crate::stability::{StepCheck, StepEstimate};
use bodies::Bodies;
use controller::{ActuatorWord, SensorWord};
use forces::Tethers;
use guards::Guards;
use nalgebra::Vector3;
use state::Columns;

/// What one control step returns: exactly what crosses the bus from the plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    /// Which ring fires after the step.
    pub sensor: SensorWord,
    /// The bolus's axial displacement over the step (the reward while
    /// learning); with several boluses, the mean of theirs.
    pub dz: f64,
}

/// The discrete-multiphysics oesophagus: tethered membrane particles, the
/// boluses (beads, see [`bodies`]), Hertzian contact between them,
/// contracting rings.
///
/// Membrane particles stay near their tether points and are stored
/// unwrapped; the bolus's z is stored unwrapped too (so its displacement is
/// plain subtraction) and every bolus-particle distance takes the periodic
/// image of the particle's ring nearest the bolus. Particle j of ring k is
/// index `k * n + j` in every array.
#[derive(Debug)]
pub struct Oesophagus {
    scene: Scene,
    /// Tether points.
    anchor: Columns,
    x: Columns,
    v: Columns,
    /// Forces on the membrane particles at the current positions; whether
    /// they include the tether forces is what `tethers` says.
    f: Columns,
    /// Where the tether forces are, which depends on the integrator.
    tethers: Tethers,
    /// The beads of every bolus (one for the paper's rigid bolus).
    bodies: Bodies,
    /// The word held during the last bus step (relaxed in open loop).
    actuator: ActuatorWord,
    /// The rings contracting now: the held word's rings, or the open-loop set.
    contracting: RingSet,
    /// The rings the membrane pass moves. The others are at rest, exactly:
    /// every particle on its tether point with velocity and force +0.0, a
    /// state the Verlet pass leaves bit for bit as it is, so skipping them
    /// changes no result. A ring wakes when it contracts or the contact
    /// loop visits it, and never rests again (the tethers are undamped).
    awake: RingSet,
    /// A bound on |z - z_anchor| of every membrane particle at the current
    /// positions: widens the contact search just enough to stay exact.
    max_axial_offset: f64,
    /// Per ring, the largest squared distance of a particle from its tether
    /// point at the current positions (measured by the Verlet pass itself,
    /// or from `offset_sq`; for sensing and the contact search).
    ring_offset_sq: Vec<f64>,
    /// Per particle, its squared offset from its tether point, unscaled
    /// (|f|^2 of the tether force, or |displacement|^2): written by the
    /// exact-tether pass and at the start, measured per ring by
    /// [`Self::measure_offsets`] (the Verlet pass measures its own).
    offset_sq: Vec<f64>,
    /// Scratch for the start's relaxed positions (no allocation per start).
    pair_force: Columns,
    /// The last step's second half-kick is not yet applied to `v`.
    kick_pending: bool,
    /// The rings whose pending half-kick is applied already, if it is pending:
    /// those whose contraction just changed; empty but between a hold and the next pass.
    kicked: RingSet,
    steps_done: u64,
    /// What the step check decided.
    step_check: StepCheck,
    /// Blow-up detection's limits, and the blow-up that stopped the run.
    guards: Guards,
    /// Built by [`Self::open_loop`] (validated for any ring count, not only a
    /// bus word's): [`Self::restart`] validates as the plant's constructor did.
    open_loop: bool,
    /// The scene's faulty neurons (none: the pruned sensing of a healthy tube).
    neurons: NeuronFaults,
    /// Per ring, its muscle's share of `f_c`; `None` when every muscle is healthy.
    muscle: Option<Vec<f64>>,
    /// Per ring, its tether stiffness (the scene's `k_s` times the ring's
    /// `k_s` faults); `None` when no ring has one, and every tether pulls
    /// with the scene's `k_s` as on a healthy tube.
    stiffness: Option<Vec<f64>>,
    /// The next start's `stiffness`, found before a restart takes its scene
    /// (a scratch swapped with `stiffness`, so restarts keep both buffers).
    next_stiffness: Option<Vec<f64>>,
}

clone_by_field!(Oesophagus {
    scene,
    anchor,
    x,
    v,
    f,
    tethers,
    bodies,
    actuator,
    contracting,
    awake,
    max_axial_offset,
    ring_offset_sq,
    offset_sq,
    pair_force,
    kick_pending,
    kicked,
    steps_done,
    step_check,
    guards,
    open_loop,
    neurons,
    muscle,
    stiffness,
    next_stiffness,
});

impl Oesophagus {
    /// The tube relaxed around the bolus at rest at `bolus_z0` on the axis.
    pub fn new(scene: &Scene) -> Result<Oesophagus, PlantError> {
        scene.validate()?;
        Self::build(scene, false)
    }

    /// A plant driven open loop, without the bus: the same physics, stepped
    /// by [`Self::step_rings`] with the contracting rings as a [`RingSet`],
    /// so the tube may have more rings than the 32 a bus word holds (up to
    /// [`crate::scene::MAX_OPEN_LOOP_RINGS`]). Sensing is still available
    /// ([`Self::ring_displacements`]); the sensor word only for 32 rings or fewer.
    pub fn open_loop(scene: &Scene) -> Result<Oesophagus, PlantError> {
        scene.validate_open_loop()?;
        Self::build(scene, true)
    }

    /// The plant of a validated scene (`open_loop`: validated as [`Self::open_loop`]
    /// does): the set-up every episode of the scene shares, then the episode's start.
    fn build(scene: &Scene, open_loop: bool) -> Result<Oesophagus, PlantError> {
        let step_check = Self::check_step(scene)?;
        let scene = Scene { substeps: step_check.substeps, ..scene.clone() };
        let anchor = tether_points(&scene);
        let count = anchor.len();
        // The start puts the tethers where the relaxed tube is.
        let (tethers, f) = Tethers::of(&scene, count);
        let mut plant = Oesophagus {
            anchor,
            x: Columns::zeros(count),
            v: Columns::zeros(count),
            f,
            tethers,
            bodies: Bodies::of(&scene),
            actuator: ActuatorWord::RELAXED,
            contracting: RingSet::new(scene.rings),
            awake: RingSet::all(scene.rings),
            max_axial_offset: 0.0,
            ring_offset_sq: vec![0.0; scene.rings as usize],
            offset_sq: vec![0.0; count],
            pair_force: Columns::zeros(count),
            kick_pending: false,
            kicked: RingSet::new(scene.rings),
            steps_done: 0,
            step_check,
            guards: Guards::new(&scene),
            open_loop,
            neurons: NeuronFaults::NONE,
            muscle: None,
            stiffness: None,
            next_stiffness: None,
            scene,
        };
        plant.start_episode()?;
        Ok(plant)
    }

    /// The step check: the substeps the plant runs, or the refusal.
    fn check_step(scene: &Scene) -> Result<StepCheck, PlantError> {
        let estimate = StepEstimate::of(scene);
        let needed = estimate.substeps_needed(scene.dt);
        let safe = needed <= u64::from(scene.substeps);
        let refuse = || PlantError::UnsafeStep {
            step: scene.physics_dt(),
            estimate,
            needed,
            stiffest: crate::stability::stiffest_ring(scene),
        };
        let substeps = match scene.unsafe_step {
            UnsafeStep::Refuse if !safe => return Err(refuse()),
            UnsafeStep::Substep if !safe => {
                if needed > u64::from(MAX_SUBSTEPS) {
                    let largest_dt = estimate.safe_step * f64::from(MAX_SUBSTEPS);
                    return Err(PlantError::SubstepsBeyondCap { needed, cap: MAX_SUBSTEPS, largest_dt });
                }
                needed as u32
            }
            _ => scene.substeps,
        };
        Ok(StepCheck {
            estimate,
            requested_substeps: scene.substeps,
            substeps,
            step: scene.dt / f64::from(substeps),
            safe: u64::from(substeps) >= needed,
        })
    }

    /// Advances one control period with `actuator` held throughout (zero-order
    /// hold: a new word acts from the period's first half-kick on). The word
    /// by value or by reference (it is a few hundred bytes).
    ///
    /// A detected blow-up (here or at an earlier step) is an error naming the
    /// step and the cause: a run never goes on with non-finite or exploded
    /// values, and a plant that blew up stays stopped.
    pub fn step(&mut self, actuator: impl std::borrow::Borrow<ActuatorWord>) -> Result<StepOutcome, BlowUp> {
        let mut now = StepOutcome { sensor: SensorWord::NONE, dz: 0.0 };
        self.step_into(actuator.borrow(), &mut now)?;
        Ok(now)
    }

    /// [`Self::step`] writing the outcome into `now` in place (the closed
    /// loop's: a sensor word is a few hundred bytes, and only its words in
    /// use are rewritten). `now` is unchanged on an error.
    pub fn step_into(&mut self, actuator: &ActuatorWord, now: &mut StepOutcome) -> Result<(), BlowUp> {
        if let Some(fault) = self.guards.fault {
            return Err(fault);
        }
        // Bits beyond the tube contract nothing.
        let rings = self.scene.rings;
        // Copied only when it changed (a word is a few hundred bytes), and
        // compared word by word in use: no memcmp call for the paper's one word.
        let (held, new) = (self.actuator.words(), actuator.words());
        if held.len() != new.len() || held.iter().zip(new).any(|(a, b)| a != b) {
            self.actuator = *actuator;
        }
        self.hold(|word| actuator.word64(word) & rings::low_bits(rings.saturating_sub(word as u32 * 64)));
        now.dz = self.advance()?;
        self.sense_into(&mut now.sensor);
        Ok(())
    }

    /// Advances one control period with the rings of `contracting` held
    /// throughout (zero-order hold, as [`Self::step`]), without the bus:
    /// returns the bolus's axial displacement over the step. For plants of
    /// any length ([`Self::open_loop`]); `contracting` must be a set of this
    /// tube's rings.
    pub fn step_rings(&mut self, contracting: &RingSet) -> Result<f64, PlantError> {
        if contracting.rings() != self.scene.rings {
            return Err(PlantError::RingCount { given: contracting.rings(), rings: self.scene.rings });
        }
        if let Some(fault) = self.guards.fault {
            return Err(fault.into());
        }
        self.actuator = ActuatorWord::RELAXED;
        let words = contracting.words();
        self.hold(|word| words.get(word).copied().unwrap_or(0));
        Ok(self.advance()?)
    }

    /// Zero-order hold of the rings whose 64-ring words `word_of` gives: if
    /// they differ from the rings held, the pending half-kick is done (of the
    /// rings that change only, where it can: [`Self::kick_changing`]) and
    /// only the contraction forces change, at the current positions;
    /// tethers and contact keep the values of the last force evaluation, as
    /// in any other Verlet step.
    #[inline(always)]
    fn hold(&mut self, word_of: impl Fn(usize) -> u64) {
        let words = self.contracting.words().len();
        if (0..words).all(|w| self.contracting.words()[w] == word_of(w)) {
            return;
        }
        self.kick_changing(&word_of);
        for word in 0..words {
            let (new, old) = (word_of(word), self.contracting.words()[word]);
            let (turned_on, turned_off) = (new & !old, old & !new);
            self.contracting.words_mut()[word] = new;
            self.awake.words_mut()[word] |= turned_on;
            if self.scene.f_c > 0.0 {
                if turned_on != 0 {
                    self.add_contraction(word, turned_on, 1.0);
                }
                if turned_off != 0 {
                    self.add_contraction(word, turned_off, -1.0);
                }
            }
        }
    }

    /// The physics of one control period and its checks; the bolus's axial
    /// step (several boluses: the mean of theirs). Inline: its one caller a
    /// control step is the bus step (or the open-loop step).
    #[inline(always)]
    fn advance(&mut self) -> Result<f64, BlowUp> {
        let single = self.bodies.beads.len() == 1;
        let z0 = self.bodies.beads[0].body.x.z;
        if !single {
            self.note_bolus_z();
        }
        integrator::advance(self);
        self.steps_done += 1;
        // Also at the episode's last step (a short run must not end unchecked),
        // and every step when an unsafe step is allowed to run.
        let energy_due = self.steps_done.is_multiple_of(ENERGY_CHECK_EVERY)
            || self.steps_done == u64::from(self.scene.steps)
            || !self.step_check.safe;
        if energy_due && self.guards.fault.is_none() {
            self.check_energy();
        }
        if let Some(fault) = self.guards.fault {
            return Err(fault);
        }
        if single {
            Ok(self.bodies.beads[0].body.x.z - z0)
        } else {
            Ok(self.mean_bolus_step())
        }
    }

    /// What the step check estimated and decided (substeps may have been raised).
    pub fn step_check(&self) -> &StepCheck {
        &self.step_check
    }

    /// The blow-up that stopped the run, if one was detected.
    pub fn fault(&self) -> Option<&BlowUp> {
        self.guards.fault.as_ref()
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The (first) bolus's centre, the mean of its beads'; z unwrapped (it
    /// keeps counting past the period).
    pub fn bolus_position(&self) -> Vector3<f64> {
        match self.bodies.beads.as_slice() {
            [one] => one.body.x,
            _ => self.mean_of_first_bolus(|b| b.position),
        }
    }

    /// The (first) bolus's velocity, the mean of its beads'.
    pub fn bolus_velocity(&self) -> Vector3<f64> {
        match self.bodies.beads.as_slice() {
            [one] => one.body.v + one.body.f * self.pending_kick(one.mass),
            _ => self.mean_of_first_bolus(|b| b.velocity),
        }
    }

    /// The mean of `of` over the first bolus's beads.
    fn mean_of_first_bolus(&self, of: impl Fn(&BeadState) -> Vector3<f64>) -> Vector3<f64> {
        let beads: Vec<_> = self.beads().into_iter().filter(|b| b.bolus == 0).collect();
        beads.iter().map(of).sum::<Vector3<f64>>() / beads.len().max(1) as f64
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
        (0..self.v.len()).map(|i| self.membrane_velocity(i)).collect()
    }

    /// Tether points (the particles' rest positions without a bolus).
    pub fn anchors(&self) -> Vec<Vector3<f64>> {
        self.anchor.to_vectors()
    }

    /// The word held during the last step (relaxed after an open-loop step).
    pub fn actuator(&self) -> ActuatorWord {
        self.actuator
    }

    /// The rings contracting during the last step.
    pub fn contracting(&self) -> &RingSet {
        &self.contracting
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
        let membrane = (0..self.f.len()).map(|i| self.total_force(i).norm()).fold(0.0, f64::max);
        let bolus = self.bodies.beads.iter().map(|b| b.body.f.norm()).fold(0.0, f64::max);
        (membrane, bolus)
    }
}

/// Consecutive rings of `run` (ring indices) whose tethers have the same
/// stiffness in `per_ring`: each piece's particle range (`n` a ring) and
/// its stiffness. The kernels run once a piece, as over a healthy run.
fn same_stiffness(
    per_ring: &[f64],
    run: std::ops::Range<u32>,
    n: usize,
) -> impl Iterator<Item = (std::ops::Range<usize>, f64)> + '_ {
    let (mut ring, end) = (run.start as usize, (run.end as usize).min(per_ring.len()));
    std::iter::from_fn(move || {
        let k = *per_ring.get(ring).filter(|_| ring < end)?;
        let first = ring;
        while ring < end && per_ring[ring].to_bits() == k.to_bits() {
            ring += 1;
        }
        Some((first * n..ring * n, k))
    })
}

/// The tether points of `scene`'s rings: ring k at z_k, particle j at angle
/// 2 pi j / n on the circle of radius R.
fn tether_points(scene: &Scene) -> Columns {
    let n = scene.particles_per_ring as usize;
    let mut anchor = Vec::with_capacity(scene.rings as usize * n);
    for k in 0..scene.rings {
        let z = scene.ring_z(k);
        for j in 0..n {
            let phi = 2.0 * std::f64::consts::PI * j as f64 / n as f64;
            anchor.push(Vector3::new(scene.radius * phi.cos(), scene.radius * phi.sin(), z));
        }
    }
    Columns::from_vectors(&anchor)
}
