//! The scene: every physical and numerical parameter of one oesophagus model.
//!
//! Loaded from TOML (keys exactly as the field names), with the paper's
//! Table 1 as the default. Every way in goes through [`Scene::validate`], so a
//! `Scene` a caller holds is always one the plant can run.

use controller::rand_core::RngCore;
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

/// The keys a scene file may hold, in file order.
pub const SCENE_KEYS: [&str; 19] = [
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
];

/// The keys whose values are words (TOML strings), not numbers.
const WORD_KEYS: [&str; 2] = ["integrator", "unsafe_step"];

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
        let text = std::fs::read_to_string(path)
            .map_err(|e| SceneError::File { path: path.display().to_string(), reason: e.to_string() })?;
        Scene::from_toml_str(&text)
            .map_err(|e| SceneError::File { path: path.display().to_string(), reason: e.to_string() })
    }

    /// Applies one `key=value` override (the CLI's `--set`).
    pub fn with_override(&self, assignment: &str) -> Result<Scene, SceneError> {
        let (key, value) = assignment
            .split_once('=')
            .map(|(k, v)| (k.trim(), v.trim()))
            .ok_or_else(|| SceneError::BadOverride(assignment.to_string()))?;
        if !SCENE_KEYS.contains(&key) {
            return Err(SceneError::UnknownKey(key.to_string()));
        }
        // Word keys may be given bare on a command line: `--set integrator=verlet`.
        let quoted = if WORD_KEYS.contains(&key) && !value.starts_with('"') {
            format!("{value:?}")
        } else {
            value.to_string()
        };
        let parsed: toml::Table = format!("{key} = {quoted}").parse().map_err(|_| SceneError::BadValue {
            key: key.to_string(),
            value: value.to_string(),
            reason: if WORD_KEYS.contains(&key) {
                "not a word".to_string()
            } else {
                "not a number".to_string()
            },
        })?;
        self.with_table(parsed)
    }

    /// This scene with the keys of `table` replaced, then validated.
    fn with_table(&self, table: toml::Table) -> Result<Scene, SceneError> {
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
            if !(v.is_finite() && v > 0.0) {
                return Err(out(key, v, "a finite number > 0"));
            }
        }
        let non_negative = [
            ("k_n", self.k_n),
            ("gamma_n", self.gamma_n),
            ("f_c", self.f_c),
            ("sensor_threshold", self.sensor_threshold),
        ];
        for (key, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(out(key, v, "a finite number >= 0"));
            }
        }
        let max_rings = controller::MAX_RINGS;
        let min_rings = controller::WINDOW_LEN;
        if !(min_rings..=max_rings).contains(&self.rings) {
            return Err(out(
                "rings",
                self.rings,
                format!("{min_rings} to {max_rings} (a window spans {min_rings} rings; the sensor word has {max_rings} bits)"),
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

/// The name of the table of ranges in a scene file.
pub const FAMILY_TABLE: &str = "family";

/// The keys a family may vary: the real-valued ones (counts and words stay fixed).
pub const FAMILY_KEYS: [&str; 13] = [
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
    "sensor_threshold",
];

/// The most ranges a family holds (one per key), so checking every corner stays cheap.
const MAX_RANGES: usize = FAMILY_KEYS.len();

impl Scene {
    /// The real-valued field named `key` (one of [`FAMILY_KEYS`]).
    fn float_mut(&mut self, key: &str) -> Option<&mut f64> {
        Some(match key {
            "length" => &mut self.length,
            "radius" => &mut self.radius,
            "thickness" => &mut self.thickness,
            "particle_mass" => &mut self.particle_mass,
            "k_s" => &mut self.k_s,
            "bolus_diameter" => &mut self.bolus_diameter,
            "bolus_mass" => &mut self.bolus_mass,
            "bolus_z0" => &mut self.bolus_z0,
            "k_n" => &mut self.k_n,
            "gamma_n" => &mut self.gamma_n,
            "f_c" => &mut self.f_c,
            "dt" => &mut self.dt,
            "sensor_threshold" => &mut self.sensor_threshold,
            _ => return None,
        })
    }
}

/// One key of a [`Family`], drawn uniformly from `lo ..= hi`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeyRange {
    /// The scene key (one of [`FAMILY_KEYS`]).
    pub key: &'static str,
    /// Lower end.
    pub lo: f64,
    /// Upper end (`lo == hi` fixes the key).
    pub hi: f64,
}

/// A distribution of scenes: a base scene and uniform ranges for some of its keys.
///
/// Training draws one scene per episode; a test set draws its own from
/// another seed. The scene file spells it as the base keys plus a table:
///
/// ```toml
/// k_n = 1000
/// [family]
/// bolus_z0 = [0.0, 8.0]
/// k_s = [60.0, 150.0]
/// ```
///
/// The tube is periodic, so `bolus_z0` may range up to `length` itself: a
/// draw at `length` is the start at 0. Every range is checked at all its
/// corners (each key at either end, the others at theirs), and every scene
/// constraint is monotone in each key, so every draw is a valid scene; with
/// `unsafe_step = "refuse"` each corner must also pass the step check.
#[derive(Clone, Debug, PartialEq)]
pub struct Family {
    base: Scene,
    ranges: Vec<KeyRange>,
}

impl Family {
    /// A family of one scene (no ranges).
    pub fn fixed(base: Scene) -> Family {
        Family { base, ranges: Vec::new() }
    }

    /// `base` with the bolus starting anywhere on the tube: `bolus_z0` over `[0, length]`.
    pub fn random_start(base: Scene) -> Family {
        let length = base.length;
        let ranges = vec![KeyRange { key: "bolus_z0", lo: 0.0, hi: length }];
        Family { base, ranges }
    }

    /// `base` with `ranges` (key, lo, hi), checked as the file's are. A key
    /// given twice keeps its last range.
    pub fn new(base: Scene, ranges: &[(&str, f64, f64)]) -> Result<Family, SceneError> {
        base.validate()?;
        let mut kept: Vec<KeyRange> = Vec::new();
        for &(name, lo, hi) in ranges {
            let range = KeyRange::checked(name, lo, hi)?;
            kept.retain(|r| r.key != range.key);
            kept.push(range);
        }
        // File order, so a family's draws do not depend on how its ranges were listed.
        kept.sort_by_key(|r| FAMILY_KEYS.iter().position(|k| *k == r.key));
        let family = Family { base, ranges: kept };
        family.check_corners()?;
        Ok(family)
    }

    /// Parses a scene file with an optional `[family]` table (without one,
    /// the family of that single scene).
    pub fn from_toml_str(text: &str) -> Result<Family, SceneError> {
        let mut table: toml::Table =
            text.parse().map_err(|e: toml::de::Error| SceneError::Toml(e.message().to_string()))?;
        let ranges = match table.remove(FAMILY_TABLE) {
            None => toml::Table::new(),
            Some(toml::Value::Table(t)) => t,
            Some(other) => {
                return Err(SceneError::Family {
                    key: FAMILY_TABLE.to_string(),
                    reason: format!("must be a table of key = [lo, hi], got {other}"),
                })
            }
        };
        let base = Scene::default().with_table(table)?;
        let mut parsed = Vec::with_capacity(ranges.len());
        for (key, value) in &ranges {
            let bad = |reason: String| SceneError::Family { key: key.clone(), reason };
            let ends = match value {
                toml::Value::Array(a) if a.len() == 2 => {
                    a.iter().map(number).collect::<Option<Vec<f64>>>().ok_or_else(|| {
                        bad(format!("`{value}`: both ends must be numbers, as in {key} = [lo, hi]"))
                    })?
                }
                _ => return Err(bad(format!("`{value}`: must be a range [lo, hi]"))),
            };
            if let [lo, hi] = ends[..] {
                parsed.push((key.as_str(), lo, hi));
            }
        }
        Family::new(base, &parsed)
    }

    /// Reads a scene file with an optional `[family]` table.
    pub fn from_file(path: &Path) -> Result<Family, SceneError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SceneError::File { path: path.display().to_string(), reason: e.to_string() })?;
        Family::from_toml_str(&text)
            .map_err(|e| SceneError::File { path: path.display().to_string(), reason: e.to_string() })
    }

    /// The scene every draw starts from (its keys outside the ranges are every draw's).
    pub fn base(&self) -> &Scene {
        &self.base
    }

    /// The ranges, in file order.
    pub fn ranges(&self) -> &[KeyRange] {
        &self.ranges
    }

    /// Whether every draw is the base scene.
    pub fn is_fixed(&self) -> bool {
        self.ranges.iter().all(|r| r.lo == r.hi)
    }

    /// One scene: each range in file order takes one `u64` from `rng`, so
    /// the draws are determined by the RNG's seed.
    pub fn draw<R: RngCore + ?Sized>(&self, rng: &mut R) -> Scene {
        let mut scene = self.base.clone();
        for range in &self.ranges {
            // 53 random bits: u uniform in [0, 1).
            let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
            let v = (range.lo + u * (range.hi - range.lo)).clamp(range.lo, range.hi);
            if let Some(field) = scene.float_mut(range.key) {
                *field = v;
            }
        }
        scene.bolus_z0 = wrap_start(scene.bolus_z0, scene.length);
        scene
    }

    /// The family as a scene file: every base key, then the `[family]` table.
    pub fn to_toml(&self) -> String {
        let mut text = self.base.to_toml();
        if !self.ranges.is_empty() {
            text.push_str(&format!("\n[{FAMILY_TABLE}]\n"));
            for r in &self.ranges {
                text.push_str(&format!("{} = [{:?}, {:?}]\n", r.key, r.lo, r.hi));
            }
        }
        text
    }

    /// Every corner of the ranges is a valid scene (see the type's doc).
    fn check_corners(&self) -> Result<(), SceneError> {
        let n = self.ranges.len().min(MAX_RANGES);
        for corner in 0u32..(1 << n) {
            let mut scene = self.base.clone();
            for (i, r) in self.ranges.iter().enumerate() {
                if let Some(field) = scene.float_mut(r.key) {
                    *field = if corner >> i & 1 == 1 { r.hi } else { r.lo };
                }
            }
            let at = || {
                self.ranges
                    .iter()
                    .enumerate()
                    .map(|(i, r)| format!("{} = {}", r.key, if corner >> i & 1 == 1 { r.hi } else { r.lo }))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            if scene.bolus_z0 > scene.length {
                return Err(SceneError::Family {
                    key: "bolus_z0".to_string(),
                    reason: format!("must stay in [0, length] (the tube is periodic); at {}", at()),
                });
            }
            let mut check = scene.clone();
            check.bolus_z0 = wrap_start(check.bolus_z0, check.length);
            if let Err(e) = check.validate() {
                let key = match &e {
                    SceneError::OutOfRange { key, .. } => key.to_string(),
                    _ => "family".to_string(),
                };
                return Err(SceneError::Family { key, reason: format!("{e}, at the range ends {}", at()) });
            }
            if check.unsafe_step == UnsafeStep::Refuse {
                let estimate = crate::stability::StepEstimate::of(&check);
                if estimate.substeps_needed(check.dt) > u64::from(check.substeps) {
                    return Err(SceneError::Family {
                        key: "family".to_string(),
                        reason: format!(
                            "at the range ends {} the physics step {} is above the safe step {} \
                             (raise substeps, or set unsafe_step = \"substep\")",
                            at(),
                            check.physics_dt(),
                            estimate.safe_step
                        ),
                    });
                }
            }
        }
        Ok(())
    }
}

impl KeyRange {
    /// A range of a known key with finite ends, `lo <= hi`.
    fn checked(name: &str, lo: f64, hi: f64) -> Result<KeyRange, SceneError> {
        let bad = |reason: String| SceneError::Family { key: name.to_string(), reason };
        let key = FAMILY_KEYS.iter().find(|k| **k == name).copied().ok_or_else(|| {
            if SCENE_KEYS.contains(&name) {
                bad(format!("cannot vary in a family; the keys that can: {}", FAMILY_KEYS.join(", ")))
            } else {
                bad(format!("unknown; the keys that can vary: {}", FAMILY_KEYS.join(", ")))
            }
        })?;
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(bad(format!("[{lo}, {hi}]: both ends must be finite")));
        }
        if lo > hi {
            return Err(bad(format!("[{lo}, {hi}]: needs lo <= hi")));
        }
        Ok(KeyRange { key, lo, hi })
    }
}

/// A start on the periodic tube: `length` itself is 0.
fn wrap_start(z: f64, length: f64) -> f64 {
    if z >= length {
        z - length
    } else {
        z
    }
}

/// A TOML number as f64 (integers too: `k_s = [60, 150]`).
fn number(value: &toml::Value) -> Option<f64> {
    match value {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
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
    }
}
