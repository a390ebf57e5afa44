//! The scene: every physical and numerical parameter of one oesophagus model.
//!
//! Loaded from TOML (keys exactly as the field names), with the paper's
//! Table 1 as the default. Every way in goes through [`Scene::validate`], so a
//! `Scene` a caller holds is always one the plant can run.

use crate::family::FAMILY_TABLE;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// All parameters of MODEL.md's table, in the paper's reduced units.
///
/// `dt` is the control period: one sensor word in, one actuator word out.
/// The physics advances `substeps` velocity-Verlet steps of `dt / substeps`
/// inside it. An episode is `steps` control periods.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Rings along the tube, N (each ring is one neuron and one muscle).
    pub rings: u32,
    /// Membrane particles per ring, n.
    pub particles_per_ring: u32,
    /// Tube length L; the tube is periodic in z with this period.
    pub length: f64,
    /// Ring radius R of the particle centres at rest.
    pub radius: f64,
    /// Membrane thickness h = membrane particle diameter.
    pub thickness: f64,
    /// Mass m of one membrane particle.
    pub particle_mass: f64,
    /// Tether spring stiffness k_s.
    pub k_s: f64,
    /// Bolus diameter D.
    pub bolus_diameter: f64,
    /// Bolus mass M.
    pub bolus_mass: f64,
    /// Initial axial position of the bolus centre, in [0, L).
    pub bolus_z0: f64,
    /// Hertz contact stiffness k_n.
    pub k_n: f64,
    /// Hertz contact damping gamma_n.
    pub gamma_n: f64,
    /// Contraction force of one ring f_c, spread equally over its particles.
    pub f_c: f64,
    /// Control period dt.
    pub dt: f64,
    /// Velocity-Verlet substeps per control period.
    pub substeps: u32,
    /// Control steps per episode, N_t.
    pub steps: u32,
    /// Mean outward radial displacement above which a ring's neuron may fire.
    pub sensor_threshold: f64,
    /// The time integrator of the physics substeps (see [`Integrator`]).
    pub integrator: Integrator,
    /// What to do when the physics step is above the scene's safe step (see [`UnsafeStep`]).
    pub unsafe_step: UnsafeStep,
    /// What the sensor word tells (see [`Sensor`]). Left out of a scene's
    /// TOML when it is the paper's `firing`, so older files and outputs read
    /// and print as before.
    #[serde(default, skip_serializing_if = "Sensor::is_firing")]
    pub sensor: Sensor,
}

/// What the neuron layer puts in the sensor word.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sensor {
    /// The paper's: the firing ring's bit alone (the default).
    #[default]
    Firing,
    /// The firing ring's bit, plus the next ring's bit when that ring bulges
    /// more than the previous one (the bolus is ahead of the firing ring's
    /// centre): [`controller::SensorWord::firing_side`].
    Side,
}

/// How the physics advances one substep.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Velocity Verlet (the paper's and LAMMPS's `fix nve`): second order,
    /// stable for omega h < 2 with omega the highest frequency of tethers
    /// plus contact. The default.
    #[default]
    Verlet,
    /// Strang splitting: the linear tether spring of each particle is solved
    /// exactly (a rotation in phase space), contact and contraction are
    /// half-kicks around it. Second order; the tether stiffness k_s no
    /// longer limits the step, only the contact does.
    TetherExact,
}

/// What [`crate::Oesophagus::new`] does when the scene's physics step
/// `dt / substeps` is above the safe step estimated from the scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UnsafeStep {
    /// Refuse the scene with an error naming the limit (the default).
    #[default]
    Refuse,
    /// Raise `substeps` to the fewest that make the step safe, and say so.
    Substep,
    /// Run it anyway (to study instability); blow-up is still detected.
    Allow,
}

impl Integrator {
    /// The spellings a scene file accepts.
    pub const NAMES: &'static str = "\"verlet\" | \"tether_exact\"";
}

impl UnsafeStep {
    /// The spellings a scene file accepts.
    pub const NAMES: &'static str = "\"refuse\" | \"substep\" | \"allow\"";
}

impl Sensor {
    /// The spellings a scene file accepts.
    pub const NAMES: &'static str = "\"firing\" | \"side\"";

    /// Whether this is the paper's one-bit sensor.
    pub fn is_firing(&self) -> bool {
        *self == Sensor::Firing
    }
}

/// The keys a scene file may hold, in file order.
pub const SCENE_KEYS: [&str; 20] = [
    "rings",
    "particles_per_ring",
    "length",
    "radius",
    "thickness",
    "particle_mass",
    "k_s",
    "bolus_diameter",
    "bolus_mass",
    "bolus_z0",
    "k_n",
    "gamma_n",
    "f_c",
    "dt",
    "substeps",
    "steps",
    "sensor_threshold",
    "integrator",
    "unsafe_step",
    "sensor",
];

/// The range of every positive real key (and the top of the non-negative
/// ones), in the paper's reduced units, where its scenes live near 1: far
/// outside it the sums of the step lose every digit of the physics.
/// The most rings of a plant driven open loop (without the bus): a tube
/// far longer than any bench, small enough that a mistaken value is caught.
pub const MAX_OPEN_LOOP_RINGS: u32 = 65_536;

const MAGNITUDE: (f64, f64) = (1e-9, 1e9);

/// The thinnest membrane, as a share of the radius: thinner particles make a
/// Hertz contact too soft to stop the bolus (R_eff -> 0).
const MIN_THICKNESS: f64 = 0.01;

/// The largest scene file read (a scene is a few hundred bytes).
const MAX_FILE_BYTES: u64 = 1 << 20;

/// The keys whose values are words (TOML strings), not numbers.
const WORD_KEYS: [&str; 3] = ["integrator", "unsafe_step", "sensor"];

/// Why a scene was refused. Every variant names the key at fault.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("scene key `{key}` = {value}: must be {allowed}")]
    OutOfRange { key: &'static str, value: String, allowed: String },
    #[error("unknown scene key `{0}`; the keys are: {keys}", keys = SCENE_KEYS.join(", "))]
    UnknownKey(String),
    #[error("--set expects key=value, got `{0}`")]
    BadOverride(String),
    #[error("scene key `{key}`: cannot read `{value}`: {reason}")]
    BadValue { key: String, value: String, reason: String },
    #[error("scene file {path}: {reason}")]
    File { path: String, reason: String },
    #[error("scene: {0}")]
    Toml(String),
    #[error("family key `{key}`: {reason}")]
    Family { key: String, reason: String },
}

impl Default for Scene {
    /// The paper's Table 1, with the bolus at rest on the centre of ring N/2.
    fn default() -> Self {
        let rings = 20;
        let length = 8.0;
        Scene {
            rings,
            particles_per_ring: 24,
            length,
            radius: 1.0,
            thickness: 0.4,
            particle_mass: 1.0,
            k_s: 100.0,
            bolus_diameter: 2.5,
            bolus_mass: 12.0,
            bolus_z0: (f64::from(rings / 2) + 0.5) * length / f64::from(rings),
            k_n: 1000.0,
            gamma_n: 1.0,
            f_c: 20.0,
            dt: 0.025,
            substeps: 1,
            steps: 400,
            sensor_threshold: 0.05,
            integrator: Integrator::Verlet,
            unsafe_step: UnsafeStep::Refuse,
            sensor: Sensor::Firing,
        }
    }
}

impl Scene {
    /// Parses and validates a scene from TOML text. Missing keys take the
    /// default scene's value, so a file only needs what it changes.
    pub fn from_toml_str(text: &str) -> Result<Scene, SceneError> {
        let table: toml::Table =
            text.parse().map_err(|e: toml::de::Error| SceneError::Toml(e.message().to_string()))?;
        if table.contains_key(FAMILY_TABLE) {
            return Err(SceneError::Toml(format!(
                "the file has a [{FAMILY_TABLE}] table, so it describes a family of scenes: read it with Family"
            )));
        }
        Scene::default().with_table(table)
    }

    /// Reads a scene file (see [`Scene::from_toml_str`]).
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let text = read_capped(path)?;
        Scene::from_toml_str(&text)
            .map_err(|e| SceneError::File { path: path.display().to_string(), reason: e.to_string() })
    }

    /// Applies one `key=value` override (the CLI's `--set`).
    pub fn with_override(&self, assignment: &str) -> Result<Scene, SceneError> {
        self.with_overrides(&[assignment])
    }

    /// Applies `key=value` overrides (the CLI's `--set`, in order; a later
    /// one of the same key wins), then validates the result once, so the
    /// order of keys that constrain each other does not matter. Each value
    /// is exactly one TOML value: a line break cannot smuggle in other keys.
    pub fn with_overrides<S: AsRef<str>>(&self, assignments: &[S]) -> Result<Scene, SceneError> {
        let mut table = toml::Table::new();
        for assignment in assignments {
            let (key, value) = override_value(assignment.as_ref())?;
            table.insert(key, value);
        }
        self.with_table(table)
    }

    /// This scene with the keys of `table` replaced, then validated.
    pub(crate) fn with_table(&self, table: toml::Table) -> Result<Scene, SceneError> {
        if let Some(bad) = table.keys().find(|k| !SCENE_KEYS.contains(&k.as_str())) {
            return Err(SceneError::UnknownKey(bad.clone()));
        }
        let mut merged = toml::Table::try_from(self).map_err(|e| SceneError::Toml(e.to_string()))?;
        for (key, value) in table {
            // Integers are fine where a float is expected (`k_s = 100`).
            let value = match (merged.get(&key), value) {
                (Some(toml::Value::Float(_)), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
                (_, v) => v,
            };
            let check = value.clone();
            merged.insert(key.clone(), value);
            if let Err(e) = toml::Value::Table(merged.clone()).try_into::<Scene>() {
                return Err(SceneError::BadValue {
                    key,
                    value: check.to_string(),
                    reason: e.message().to_string(),
                });
            }
        }
        let scene: Scene = toml::Value::Table(merged)
            .try_into()
            .map_err(|e: toml::de::Error| SceneError::Toml(e.message().to_string()))?;
        scene.validate()?;
        Ok(scene)
    }

    /// The scene as TOML, every key, in file order (what `peristalsis scene` prints).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Checks every key against its allowed range, and the keys against each other.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.validate_up_to(controller::MAX_RINGS, "the sensor word has 32 bits")
    }

    /// [`Self::validate`] for a plant driven open loop (no bus, see
    /// [`crate::Oesophagus::open_loop`]): rings up to [`MAX_OPEN_LOOP_RINGS`].
    pub fn validate_open_loop(&self) -> Result<(), SceneError> {
        self.validate_up_to(MAX_OPEN_LOOP_RINGS, "the open-loop plant takes up to 65536")
    }

    /// The checks, with the largest ring count allowed and why (for the message).
    fn validate_up_to(&self, max_rings: u32, why_max: &str) -> Result<(), SceneError> {
        fn out(key: &'static str, value: impl ToString, allowed: impl ToString) -> SceneError {
            SceneError::OutOfRange { key, value: value.to_string(), allowed: allowed.to_string() }
        }
        let positive = [
            ("length", self.length),
            ("radius", self.radius),
            ("thickness", self.thickness),
            ("particle_mass", self.particle_mass),
            ("k_s", self.k_s),
            ("bolus_diameter", self.bolus_diameter),
            ("bolus_mass", self.bolus_mass),
            ("dt", self.dt),
        ];
        for (key, v) in positive {
            if !(v.is_finite() && (MAGNITUDE.0..=MAGNITUDE.1).contains(&v)) {
                return Err(out(key, v, format!("{:e} to {:e} (reduced units)", MAGNITUDE.0, MAGNITUDE.1)));
            }
        }
        let non_negative = [
            ("k_n", self.k_n),
            ("gamma_n", self.gamma_n),
            ("f_c", self.f_c),
            ("sensor_threshold", self.sensor_threshold),
        ];
        for (key, v) in non_negative {
            if !(v.is_finite() && (0.0..=MAGNITUDE.1).contains(&v)) {
                return Err(out(key, v, format!("0 to {:e} (reduced units)", MAGNITUDE.1)));
            }
        }
        let min_rings = controller::WINDOW_LEN;
        if !(min_rings..=max_rings).contains(&self.rings) {
            return Err(out(
                "rings",
                self.rings,
                format!("{min_rings} to {max_rings} (a window spans {min_rings} rings; {why_max})"),
            ));
        }
        if !(3..=4096).contains(&self.particles_per_ring) {
            return Err(out("particles_per_ring", self.particles_per_ring, "3 to 4096"));
        }
        if !(1..=100_000).contains(&self.substeps) {
            return Err(out("substeps", self.substeps, "1 to 100000"));
        }
        if !(1..=100_000_000).contains(&self.steps) {
            return Err(out("steps", self.steps, "1 to 100000000"));
        }
        if self.thickness < MIN_THICKNESS * self.radius {
            return Err(out(
                "thickness",
                self.thickness,
                format!(
                    ">= {MIN_THICKNESS} x radius ({}), so the contact can hold the bolus",
                    MIN_THICKNESS * self.radius
                ),
            ));
        }
        if self.thickness >= self.radius {
            return Err(out(
                "thickness",
                self.thickness,
                format!("< radius ({}), so the membrane has an inside", self.radius),
            ));
        }
        let reach = self.bolus_diameter + self.thickness;
        if reach >= self.length {
            return Err(out(
                "bolus_diameter",
                self.bolus_diameter,
                format!(
                    "< length - thickness ({}), so the bolus cannot touch a ring and its periodic image at once",
                    self.length - self.thickness
                ),
            ));
        }
        if !(self.bolus_z0.is_finite() && (0.0..self.length).contains(&self.bolus_z0)) {
            return Err(out("bolus_z0", self.bolus_z0, format!("in [0, length) = [0, {})", self.length)));
        }
        Ok(())
    }

    /// Axial distance between neighbouring rings, L / N.
    pub fn ring_spacing(&self) -> f64 {
        self.length / f64::from(self.rings)
    }

    /// Axial position of ring `k`'s centre, (k + 1/2) L / N.
    pub fn ring_z(&self, k: u32) -> f64 {
        (f64::from(k) + 0.5) * self.ring_spacing()
    }

    /// Physics time step, dt / substeps.
    pub fn physics_dt(&self) -> f64 {
        self.dt / f64::from(self.substeps)
    }
}

/// One `--set key=value`: a known key and one TOML value of one line.
fn override_value(assignment: &str) -> Result<(String, toml::Value), SceneError> {
    let (key, value) = assignment
        .split_once('=')
        .map(|(k, v)| (k.trim(), v.trim()))
        .ok_or_else(|| SceneError::BadOverride(assignment.to_string()))?;
    if !SCENE_KEYS.contains(&key) {
        return Err(SceneError::UnknownKey(key.to_string()));
    }
    let is_word = WORD_KEYS.contains(&key);
    let bad = |reason: &str| SceneError::BadValue {
        key: key.to_string(),
        value: value.to_string(),
        reason: reason.to_string(),
    };
    if value.contains(['\n', '\r']) {
        return Err(bad("must be one value on one line"));
    }
    // Word keys may be given bare on a command line: `--set integrator=verlet`.
    let quoted = if is_word && !value.starts_with('"') { format!("{value:?}") } else { value.to_string() };
    let kind = if is_word { "not a word" } else { "not a number" };
    let mut parsed: toml::Table = format!("{key} = {quoted}").parse().map_err(|_| bad(kind))?;
    match (parsed.len(), parsed.remove(key)) {
        (1, Some(v)) => Ok((key.to_string(), v)),
        _ => Err(bad(kind)),
    }
}

/// A scene (or family) file's text, refusing files over [`MAX_FILE_BYTES`]
/// (`--scene /dev/zero` must not read forever).
pub(crate) fn read_capped(path: &Path) -> Result<String, SceneError> {
    use std::io::Read;
    let fail = |reason: String| SceneError::File { path: path.display().to_string(), reason };
    let file = std::fs::File::open(path).map_err(|e| fail(e.to_string()))?;
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes).map_err(|e| fail(e.to_string()))?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(fail(format!("larger than {MAX_FILE_BYTES} bytes: not a scene file")));
    }
    String::from_utf8(bytes).map_err(|_| fail("not UTF-8 text".to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_the_papers_table_and_valid() {
        let s = Scene::default();
        s.validate().unwrap();
        assert_eq!((s.rings, s.particles_per_ring, s.steps), (20, 24, 400));
        assert!((s.bolus_z0 - 4.2).abs() < 1e-12);
        assert!((s.ring_z(10) - s.bolus_z0).abs() < 1e-12);
    }

    #[test]
    fn toml_round_trips_and_partial_files_fill_defaults() {
        let s = Scene::default();
        assert_eq!(Scene::from_toml_str(&s.to_toml()).unwrap(), s);
        let t = Scene::from_toml_str("k_s = 200\nsubsteps = 4").unwrap();
        assert_eq!((t.k_s, t.substeps, t.rings), (200.0, 4, 20));
    }

    fn err(r: Result<Scene, SceneError>) -> String {
        r.unwrap_err().to_string()
    }

    #[test]
    fn bad_scenes_name_the_key_and_range() {
        let s = Scene::default();
        assert!(err(s.with_override("particle_mass=-1")).contains("`particle_mass`"));
        assert!(err(s.with_override("rings=40")).contains("5 to 32"));
        let long = Scene { rings: 40, ..s.clone() };
        assert!(long.validate_open_loop().is_ok());
        let too_long = Scene { rings: MAX_OPEN_LOOP_RINGS + 1, ..s.clone() };
        assert!(too_long.validate_open_loop().unwrap_err().to_string().contains("5 to 65536"));
        assert!(err(s.with_override("bolus_diameter=7.8")).contains("`bolus_diameter`"));
        assert!(err(s.with_override("bolus_z0=8")).contains("[0, length)"));
        assert!(err(s.with_override("k_n=nan")).contains("`k_n`"));
        assert!(err(s.with_override("dt=inf")).contains("`dt`"));
        assert!(err(s.with_override("thickness=1.5")).contains("`thickness`"));
        assert!(err(s.with_override("rings=2.5")).contains("`rings`"));
        assert!(err(s.with_override("rings=-3")).contains("`rings`"));
        assert!(err(s.with_override("springs=3")).contains("unknown scene key `springs`"));
        assert!(err(s.with_override("k_s")).contains("key=value"));
        assert!(err(s.with_override("k_s=abc")).contains("`k_s`"));
        assert!(err(Scene::from_toml_str("k_s = [")).starts_with("scene:"));
        assert!(err(Scene::from_toml_str("mass = 3")).contains("unknown scene key `mass`"));
        assert!(err(Scene::from_toml_str("k_s = \"stiff\"")).contains("`k_s`"));
        assert!(err(s.with_override("k_s=200\nunsafe_step=\"allow\"")).contains("one line"));
        assert!(err(s.with_override("k_s=200 unsafe_step=3")).contains("`k_s`"));
        assert!(err(s.with_override("length=1e308")).contains("`length`"));
        assert!(err(s.with_override("radius=1e308")).contains("`radius`"));
        assert!(err(s.with_override("thickness=1e-300")).contains("`thickness`"));
        assert!(err(s.with_override("particle_mass=1e308")).contains("`particle_mass`"));
    }

    #[test]
    fn overrides_are_validated_together_in_any_order() {
        let s = Scene::default();
        // length 4 alone is too short for the default start (4.2); with the start moved it is fine.
        assert!(s.with_overrides(&["length=4"]).is_err());
        let a = s.with_overrides(&["length=4", "bolus_z0=2"]).unwrap();
        let b = s.with_overrides(&["bolus_z0=2", "length=4"]).unwrap();
        assert_eq!(a, b);
        assert_eq!((a.length, a.bolus_z0), (4.0, 2.0));
        // A later value of the same key wins.
        assert_eq!(s.with_overrides(&["k_s=50", "k_s=60"]).unwrap().k_s, 60.0);
    }

    #[test]
    fn the_sensor_key_is_optional_and_named_when_bad() {
        let s = Scene::default();
        assert!(!s.to_toml().contains("sensor ="), "the default scene prints as before");
        let side = s.with_override("sensor=side").unwrap();
        assert_eq!(side.sensor, Sensor::Side);
        assert!(side.to_toml().contains("sensor = \"side\""));
        assert_eq!(Scene::from_toml_str(&side.to_toml()).unwrap(), side);
        assert_eq!(Scene::from_toml_str("sensor = \"firing\"").unwrap(), s);
        assert!(err(s.with_override("sensor=mask")).contains("`sensor`"));
    }

    #[test]
    fn scene_files_are_read_with_a_size_cap() {
        let e = Scene::from_file(Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(e.contains("larger than"), "{e}");
    }
}
