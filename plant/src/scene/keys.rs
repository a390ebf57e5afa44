//! The scene keys, each declared once: field, type, default, allowed range,
//! whether a family may vary it, how the fuzz draws it; the first doc line
//! is its help (the README's key table). A new key is one more entry here
//! plus the code that uses its value.

use super::bolus::{BolusSpec, BolusTable};
use super::declare::{declare_scene, Fuzz, Key, KeyValue, Range, Value};
use super::fault::Fault;
use super::units::Units;
use super::words::{Integrator, Sensing, Sensor, UnsafeStep};
use serde::{Deserialize, Serialize};

declare_scene! {
    /// All parameters of MODEL.md's table, in the paper's reduced units; the
    /// default is the paper's Table 1, with the bolus at rest on the centre of
    /// ring N/2.
    ///
    /// `dt` is the control period: one sensor word in, one actuator word out.
    /// The physics advances `substeps` velocity-Verlet steps of `dt / substeps`
    /// inside it. An episode is `steps` control periods.
    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct Scene {
        /// Rings along the tube, N (each ring is one neuron and one muscle).
        rings: u32 = 20, Range::Rings, family: false, fuzz: Fuzz::Count(5, 32);
        /// Membrane particles per ring, n.
        particles_per_ring: u32 = 24, Range::Count(3, 4096), family: false, fuzz: Fuzz::Count(3, 48);
        /// Tube length L; the tube is periodic in z with this period.
        length: f64 = 8.0, Range::Positive, family: true, fuzz: Fuzz::Geometry;
        /// Ring radius R of the particle centres at rest.
        radius: f64 = 1.0, Range::Positive, family: true, fuzz: Fuzz::Geometry;
        /// Membrane thickness h = membrane particle diameter (at least 0.01 R, below R).
        thickness: f64 = 0.4, Range::Positive, family: true, fuzz: Fuzz::Geometry;
        /// Mass m of one membrane particle.
        particle_mass: f64 = 1.0, Range::Positive, family: true, fuzz: Fuzz::Decades(1.5);
        /// Tether spring stiffness k_s.
        k_s: f64 = 100.0, Range::Positive, family: true, fuzz: Fuzz::Decades(1.5);
        /// Bolus diameter D (below length - thickness).
        bolus_diameter: f64 = 2.5, Range::Positive, family: true, fuzz: Fuzz::Geometry;
        /// Bolus mass M.
        bolus_mass: f64 = 12.0, Range::Positive, family: true, fuzz: Fuzz::Decades(1.5);
        /// Initial axial position of the bolus centre.
        ///
        /// The default, 4.2, is ring N/2's centre (N/2 + 1/2) L / N.
        bolus_z0: f64 = 4.2, Range::Start, family: true, fuzz: Fuzz::Geometry;
        /// Hertz contact stiffness k_n.
        k_n: f64 = 1000.0, Range::NonNegative, family: true, fuzz: Fuzz::Decades(2.0);
        /// Hertz contact damping gamma_n.
        gamma_n: f64 = 1.0, Range::NonNegative, family: true, fuzz: Fuzz::Decades(2.0);
        /// Contraction force of one ring f_c, spread equally over its particles.
        f_c: f64 = 20.0, Range::NonNegative, family: true, fuzz: Fuzz::Decades(1.5);
        /// Control period dt.
        dt: f64 = 0.025, Range::Positive, family: true, fuzz: Fuzz::Decades(1.0);
        /// Velocity-Verlet substeps per control period.
        substeps: u32 = 1, Range::Count(1, MAX_SUBSTEPS), family: false, fuzz: Fuzz::Count(1, 8);
        /// Control steps per episode, N_t.
        steps: u32 = 400, Range::Count(1, 100_000_000), family: false, fuzz: Fuzz::Short(200);
        /// Mean outward radial displacement above which a ring's neuron may fire.
        sensor_threshold: f64 = 0.05, Range::NonNegative, family: true, fuzz: Fuzz::Decades(1.0);
        /// The integrator of the physics substeps: velocity Verlet, or the tethers solved exactly (Numerics).
        ///
        /// See [`Integrator`].
        integrator: Integrator = Integrator::Verlet, Range::Word(Integrator::SPELLINGS),
            family: false, fuzz: Fuzz::Word("tether_exact");
        /// What to do when the physics step is above the safe step: refuse the scene, raise substeps, or run it.
        ///
        /// See [`UnsafeStep`].
        unsafe_step: UnsafeStep = UnsafeStep::Refuse, Range::Word(UnsafeStep::SPELLINGS),
            family: false, fuzz: Fuzz::EachRun;
        /// What the sensor word tells: which rings fire, or also on which side of each firing ring the bolus is.
        ///
        /// See [`Sensor`]. Left out of a scene's TOML when it is the paper's
        /// `firing`, so older files and outputs read and print as before.
        #[serde(default, skip_serializing_if = "Sensor::is_firing")]
        sensor: Sensor = Sensor::Firing, Range::Word(Sensor::SPELLINGS), family: false, fuzz: Fuzz::Default;
        /// Which neurons fire: the most displaced one, every one more displaced than both neighbours, or every one above the threshold.
        ///
        /// See [`Sensing`]. Left out of a scene's TOML when it is the paper's
        /// `max`, so older files and outputs read and print as before.
        #[serde(default, skip_serializing_if = "Sensing::is_max")]
        sensing: Sensing = Sensing::Max, Range::Word(Sensing::SPELLINGS), family: false, fuzz: Fuzz::Word("threshold");
        tables {
            /// The `[[bolus]]` tables (see [`BolusTable`]); none: one bolus from
            /// `bolus_diameter`, `bolus_mass` and `bolus_z0`. Left out of a
            /// scene's TOML when empty, so older files and outputs read and print as before.
            #[serde(default, skip_serializing_if = "Vec::is_empty")]
            bolus: Vec<BolusTable> = Vec::new();
            /// The faults of a sick oesophagus (see [`Fault`]): a neuron
            /// silent or stuck, a muscle at a share of `f_c`, a segment's
            /// tethers at a factor of `k_s` (stiffer or softer). Left out of a
            /// scene's TOML when empty, so older files and outputs read and print as before.
            #[serde(default, skip_serializing_if = "Vec::is_empty")]
            faults: Vec<Fault> = Vec::new();
            /// What a reduced unit is in SI (see [`Units`]); none: outputs
            /// stay in reduced units. The plant never reads it.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            units: Option<Units> = None;
        }
    }
}

/// The most velocity-Verlet substeps a control period may have (also the
/// most that `unsafe_step = "substep"` may choose).
pub const MAX_SUBSTEPS: u32 = 100_000;

/// The keys a scene file may hold, in file order.
pub const SCENE_KEYS: [&str; KEYS.len()] = {
    let mut names = [""; KEYS.len()];
    let mut i = 0;
    while i < KEYS.len() {
        names[i] = KEYS[i].name;
        i += 1;
    }
    names
};

/// How many keys a family may vary.
const FAMILY_LEN: usize = {
    let (mut n, mut i) = (0, 0);
    while i < KEYS.len() {
        n += KEYS[i].family as usize;
        i += 1;
    }
    n
};

/// The keys a family may vary, in file order: the real-valued ones (counts and words stay fixed).
pub const FAMILY_KEYS: [&str; FAMILY_LEN] = {
    let mut names = [""; FAMILY_LEN];
    let (mut n, mut i) = (0, 0);
    while i < KEYS.len() {
        if KEYS[i].family {
            names[n] = KEYS[i].name;
            n += 1;
        }
        i += 1;
    }
    names
};

/// The declaration of `name`.
pub fn key(name: &str) -> Option<&'static Key> {
    KEYS.iter().find(|k| k.name == name)
}

impl Scene {
    /// Axial distance between neighbouring rings, L / N.
    pub fn ring_spacing(&self) -> f64 {
        self.length / f64::from(self.rings)
    }

    /// Axial position of ring `k`'s centre, (k + 1/2) L / N.
    pub fn ring_z(&self, k: u32) -> f64 {
        (f64::from(k) + 0.5) * self.ring_spacing()
    }

    /// The boluses the plant builds, in table order: one per `[[bolus]]`
    /// table, or without tables the one bolus of the shorthand keys
    /// (`bolus_diameter`, `bolus_mass`, `bolus_z0`; one bead). A table
    /// missing a required key is left out (validation refuses such a scene).
    pub fn boluses(&self) -> Vec<BolusSpec> {
        self.bolus_specs().collect()
    }

    /// [`Self::boluses`] one by one, without collecting them (an episode's start reads them).
    pub fn bolus_specs(&self) -> impl Iterator<Item = BolusSpec> + Clone + '_ {
        let shorthand = self.bolus.is_empty().then_some(BolusSpec {
            diameter: self.bolus_diameter,
            mass: self.bolus_mass,
            z0: self.bolus_z0,
            beads: 1,
            bond_k: 0.0,
            spacing: 0.5 * self.bolus_diameter,
        });
        shorthand.into_iter().chain(self.bolus.iter().filter_map(BolusTable::spec))
    }

    /// Physics time step, dt / substeps.
    pub fn physics_dt(&self) -> f64 {
        self.dt / f64::from(self.substeps)
    }
}
