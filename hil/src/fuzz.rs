//! The scene fuzz: random scenes, each under every `unsafe_step` mode, run
//! for one episode under the human window the way `simulate` runs them, and
//! every control step checked against an oracle of its own (not the plant's
//! guards): all of the state finite, the bolus inside the tube, its speed and
//! the kinetic + spring energy within the bound that the start's energy and
//! the muscles' work allow. A run that ends without an error (`simulate`
//! would exit 0) but fails the oracle is a violation; the goal is none.
//!
//! `cargo run --release -p hil --example fuzz_scenes` runs the long fuzz;
//! the test suite runs a small one.

use crate::sil::policy::FixedPolicy;
use controller::rand_core::{RngCore as _, SeedableRng as _};
use controller::Window;
use plant::{Fuzz, Oesophagus, PlantError, Scene, Value, KEYS};
use std::collections::BTreeMap;

/// The `unsafe_step` modes, as a scene spells them: every scene runs under each
/// (the key the declarations mark [`Fuzz::EachRun`]).
pub const MODES: &[&str] = plant::UnsafeStep::SPELLINGS;

/// The keys the coherent geometry of [`random_overrides`] draws (the ones
/// declared [`Fuzz::Geometry`]), in the order it writes them.
const GEOMETRY: [&str; 5] = ["radius", "thickness", "length", "bolus_diameter", "bolus_z0"];

/// The oracle's energy bound: this times (the start's energy plus every
/// particle moved a ring radius against its tether and its share of the
/// contraction), as the plant's model states it (docs/reliability.md).
const ENERGY_MARGIN: f64 = 10.0;

/// What one scene under one mode did.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Outcome {
    /// The scene does not validate: a value out of its range, the key named.
    Invalid(String),
    /// `unsafe_step = "refuse"` and the step is above the safe step.
    Refused,
    /// The start is not a static equilibrium, or another refusal of the plant.
    NoStart,
    /// Its work is above the fuzz's cap (not run).
    TooBig,
    /// Ran to the end within the oracle; `raised`: substeps raised by
    /// `"substep"`; `safe`: the step check found the step safe.
    Completed { raised: bool, safe: bool },
    /// Stopped by the plant's blow-up detection with this cause.
    Stopped(String),
    /// Ended without an error but failed the oracle: a bug.
    Violation(String),
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Outcome::Invalid(key) => write!(f, "invalid scene: `{key}` (error, exit 2)"),
            Outcome::Refused => f.write_str("refused: unsafe step (error, exit 2)"),
            Outcome::NoStart => f.write_str("refused: no start (error, exit 2)"),
            Outcome::TooBig => f.write_str("not run: above the fuzz's work cap"),
            Outcome::Completed { raised: true, .. } => f.write_str("ran to the end, substeps raised"),
            Outcome::Completed { safe: true, .. } => f.write_str("ran to the end, safe step"),
            Outcome::Completed { .. } => f.write_str("ran to the end, unsafe step allowed"),
            Outcome::Stopped(cause) => write!(f, "stopped: {cause} (error, exit 2)"),
            Outcome::Violation(_) => f.write_str("VIOLATION: exit 0 with a non-physical result"),
        }
    }
}

/// Counts per mode and outcome, and the violations with their scenes.
#[derive(Clone, Debug, Default)]
pub struct Tally {
    /// mode -> outcome (as text) -> scenes.
    pub counts: BTreeMap<String, BTreeMap<String, u64>>,
    /// Each violation: its mode, its overrides and what the oracle saw.
    pub violations: Vec<(String, Vec<String>, String)>,
}

/// Random overrides of the default scene: each key with a chance, mostly
/// within a decade or two of its default and with the geometry kept
/// coherent (so that most scenes are valid and reach the plant), and with
/// a small chance far out of range (0, -1, 1e300, 1e-300, NaN). Episodes
/// are short: the fuzz is for the step and the guards, not for long runs.
pub fn random_overrides(rng: &mut rand_pcg::Pcg32) -> Vec<String> {
    let mut unit = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let base = Scene::default();
    let mut out = Vec::new();
    let decades = |unit: &mut dyn FnMut() -> f64, default: f64, spread: f64| {
        default * 10f64.powf(spread * (2.0 * unit() - 1.0))
    };
    // Geometry: the radius, the thickness as a share of it, the length, the
    // bolus as a share of what the length leaves, its start within the tube.
    let radius = if unit() < 0.4 { decades(&mut unit, base.radius, 1.0) } else { base.radius };
    let thickness = if radius != base.radius || unit() < 0.4 {
        radius * 10f64.powf(-2.0 * unit()).min(0.95)
    } else {
        base.thickness
    };
    let length = if unit() < 0.4 { decades(&mut unit, base.length, 1.0) } else { base.length };
    let bolus = if length != base.length || unit() < 0.4 {
        (length - thickness) * (0.05 + 0.9 * unit())
    } else {
        base.bolus_diameter
    };
    let z0 = if length != base.length || unit() < 0.4 { length * unit() } else { base.bolus_z0 };
    for (key, value) in GEOMETRY.into_iter().zip([radius, thickness, length, bolus, z0]) {
        out.push(format!("{key}={value:e}"));
    }
    // The other keys as declared, one kind of draw after the other, each in file order.
    for key in KEYS {
        if let (Fuzz::Decades(spread), Some(Value::Real(default))) = (key.fuzz, base.value(key.name)) {
            if unit() < 0.5 {
                let value = decades(&mut unit, default, spread);
                out.push(format!("{}={value:e}", key.name));
            }
        }
    }
    for key in KEYS {
        if let Fuzz::Count(lo, hi) = key.fuzz {
            if unit() < 0.5 {
                let (lo, hi) = (f64::from(lo), f64::from(hi));
                out.push(format!("{}={}", key.name, (lo + unit() * (hi - lo + 1.0)).floor()));
            }
        }
    }
    for key in KEYS {
        if let Fuzz::Short(most) = key.fuzz {
            out.push(format!("{}={}", key.name, 1 + (unit() * f64::from(most)) as u32));
        }
    }
    for key in KEYS {
        if let Fuzz::Word(word) = key.fuzz {
            if unit() < 0.2 {
                out.push(format!("{}=\"{word}\"", key.name));
            }
        }
    }
    // Now and then one key far out of its range.
    if unit() < 0.1 {
        let keys = plant::SCENE_KEYS;
        let key = keys[(unit() * keys.len() as f64) as usize % keys.len()];
        let value = ["0", "-1", "1e300", "1e-300", "nan"][(unit() * 5.0) as usize % 5];
        out.push(format!("{key}={value}"));
    }
    out
}

/// The oracle at one moment: `None` when the state is physical.
struct Oracle {
    bound: f64,
    speed_sq_limit: f64,
    tube_sq: f64,
}

impl Oracle {
    fn of(start: &Oesophagus) -> Oracle {
        let s = start.scene();
        let n = f64::from(s.particles_per_ring);
        let count = f64::from(s.rings) * n;
        let per_particle = 0.5 * s.k_s * s.radius * s.radius + s.f_c / n * s.radius;
        let bound = ENERGY_MARGIN * (start.energy().total() + count * per_particle);
        Oracle {
            bound,
            speed_sq_limit: 2.0 * bound / s.bolus_mass,
            tube_sq: (s.radius + 0.5 * s.bolus_diameter).powi(2),
        }
    }

    fn check(&self, plant: &Oesophagus, reward: f64) -> Option<String> {
        let (b, v) = (plant.bolus_position(), plant.bolus_velocity());
        let step = plant.steps_done();
        if !(b.iter().chain(v.iter()).all(|c| c.is_finite()) && reward.is_finite()) {
            return Some(format!("step {step}: bolus not finite ({b:?}, {v:?}, reward {reward})"));
        }
        let (x, u) = (plant.membrane_positions(), plant.membrane_velocities());
        if !x.iter().chain(&u).all(|p| p.iter().all(|c| c.is_finite())) {
            return Some(format!("step {step}: membrane not finite"));
        }
        if b.x * b.x + b.y * b.y >= self.tube_sq {
            return Some(format!("step {step}: bolus left the tube (radial {})", b.x.hypot(b.y)));
        }
        if v.norm_squared() > self.speed_sq_limit {
            return Some(format!(
                "step {step}: bolus speed {:e} above the bound {:e}",
                v.norm(),
                self.speed_sq_limit.sqrt()
            ));
        }
        let e = plant.energy();
        let energy = e.kinetic + e.springs;
        if energy.is_nan() || energy > self.bound {
            return Some(format!("step {step}: energy {energy:e} above the bound {:e}", self.bound));
        }
        None
    }
}

/// The first key an error names (in backquotes).
fn named_key(message: &str) -> String {
    message.split('`').nth(1).unwrap_or("?").to_string()
}

/// The name of a blow-up's cause (its variant).
fn cause_name(blow_up: &plant::BlowUp) -> String {
    let text = format!("{:?}", blow_up.cause);
    text.split([' ', '{', '(']).next().unwrap_or_default().to_string()
}

/// Runs the scene of `overrides` under `mode`, as `simulate` would, when
/// its work (particle substeps) is at most `max_work`.
pub fn run_scene(overrides: &[String], mode: &str, max_work: f64) -> Outcome {
    run_with(overrides, mode, max_work).0
}

/// The scene of `overrides` under `"substep"` (`substeps: None`: the step
/// check chooses them) or with exactly `substeps` under `"allow"`: the
/// outcome, the substeps run and the control step the run ended at. `None`
/// if it did not reach the plant or is above `max_work`.
pub fn run_scene_with_substeps(
    overrides: &[String],
    substeps: Option<u32>,
    max_work: f64,
) -> Option<(Outcome, u32, u64)> {
    let mut overrides = overrides.to_vec();
    let mode = match substeps {
        Some(n) => {
            overrides.push(format!("substeps={n}"));
            "allow"
        }
        None => "substep",
    };
    match run_with(&overrides, mode, max_work) {
        (outcome @ (Outcome::Stopped(_) | Outcome::Completed { .. } | Outcome::Violation(_)), Some(ran)) => {
            Some((outcome, ran.0, ran.1))
        }
        _ => None,
    }
}

/// [`run_scene`], with the substeps run and the control step it ended at.
fn run_with(overrides: &[String], mode: &str, max_work: f64) -> (Outcome, Option<(u32, u64)>) {
    let mut assignments = overrides.to_vec();
    assignments.push(format!("unsafe_step=\"{mode}\""));
    let scene = match Scene::default().with_overrides(&assignments) {
        Ok(scene) => scene,
        Err(e) => return (Outcome::Invalid(named_key(&e.to_string())), None),
    };
    let start = match Oesophagus::new(&scene) {
        Ok(p) => p,
        Err(PlantError::UnsafeStep { .. } | PlantError::SubstepsBeyondCap { .. }) => {
            return (Outcome::Refused, None)
        }
        Err(PlantError::Scene(e)) => return (Outcome::Invalid(named_key(&e.to_string())), None),
        Err(_) => return (Outcome::NoStart, None),
    };
    let run = start.scene().clone();
    let work = f64::from(run.steps)
        * f64::from(run.substeps)
        * (f64::from(run.rings * run.particles_per_ring) + 1.0);
    if work > max_work {
        return (Outcome::TooBig, None);
    }
    let check = *start.step_check();
    let oracle = Oracle::of(&start);
    let mut plant = start;
    let mut seen = None;
    let mut controller = FixedPolicy::Window(Window::HUMAN).on(run.rings);
    let ended = crate::run_episode(&mut plant, &mut controller, |moment| {
        if seen.is_none() {
            seen = oracle.check(moment.plant, moment.reward);
        }
    });
    let ran = Some((check.substeps, plant.steps_done()));
    let outcome = match (ended, seen) {
        (Err(blow_up), _) => Outcome::Stopped(cause_name(&blow_up)),
        (Ok(summary), None) if summary.final_dz.is_finite() && summary.mean_reward.is_finite() => {
            Outcome::Completed { raised: check.substeps > check.requested_substeps, safe: check.safe }
        }
        (Ok(summary), None) => Outcome::Violation(format!("final_dz {}", summary.final_dz)),
        (Ok(_), Some(why)) => Outcome::Violation(why),
    };
    (outcome, ran)
}

/// Draws `scenes` random scenes from `seed` and runs each under every mode.
/// `progress` sees the number of scenes done.
pub fn fuzz(scenes: u64, seed: u64, max_work: f64, mut progress: impl FnMut(u64)) -> Tally {
    let mut rng = rand_pcg::Pcg32::seed_from_u64(seed);
    let mut tally = Tally::default();
    for done in 0..scenes {
        let overrides = random_overrides(&mut rng);
        for mode in MODES {
            let outcome = run_scene(&overrides, mode, max_work);
            if let Outcome::Violation(why) = &outcome {
                tally.violations.push((mode.to_string(), overrides.clone(), why.clone()));
            }
            *tally.counts.entry(mode.to_string()).or_default().entry(outcome.to_string()).or_default() += 1;
        }
        progress(done + 1);
    }
    tally
}

impl Tally {
    /// The counts as a Markdown table, one column per mode.
    pub fn markdown(&self) -> String {
        let mut outcomes: Vec<&String> = self.counts.values().flat_map(|m| m.keys()).collect();
        outcomes.sort();
        outcomes.dedup();
        let mut md = format!("| outcome | {} |\n|---|{}\n", MODES.join(" | "), "---:|".repeat(MODES.len()));
        for outcome in outcomes {
            let cells: Vec<String> = MODES
                .iter()
                .map(|m| self.counts.get(*m).and_then(|c| c.get(outcome)).copied().unwrap_or(0).to_string())
                .collect();
            md += &format!("| {outcome} | {} |\n", cells.join(" | "));
        }
        md
    }

    /// Scenes that ran (to the end or stopped) in `mode`.
    pub fn ran(&self, mode: &str) -> u64 {
        self.counts.get(mode).map_or(0, |c| {
            c.iter().filter(|(k, _)| k.starts_with("ran") || k.starts_with("stopped")).map(|(_, n)| n).sum()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_scene_completes_and_an_unsafe_step_is_refused_or_raised() {
        assert_eq!(
            run_scene(&["steps=5".into()], "refuse", 1e9),
            Outcome::Completed { raised: false, safe: true }
        );
        let stiff = ["steps=5".to_string(), "k_n=1e7".into()];
        assert_eq!(run_scene(&stiff, "refuse", 1e9), Outcome::Refused);
        assert!(matches!(run_scene(&stiff, "substep", 1e9), Outcome::Completed { raised: true, .. }));
        assert_eq!(run_scene(&["rings=0".into()], "allow", 1e9), Outcome::Invalid("rings".into()));
    }

    #[test]
    fn the_geometry_drawn_is_the_geometry_declared_and_the_modes_are_unsafe_steps() {
        let declared: Vec<&str> = KEYS.iter().filter(|k| k.fuzz == Fuzz::Geometry).map(|k| k.name).collect();
        let mut drawn = GEOMETRY.to_vec();
        drawn.sort_by_key(|name| KEYS.iter().position(|k| k.name == *name));
        assert_eq!(drawn, declared);
        let each: Vec<&str> = KEYS.iter().filter(|k| k.fuzz == Fuzz::EachRun).map(|k| k.name).collect();
        assert_eq!(each, ["unsafe_step"]);
    }

    #[test]
    fn the_oracle_flags_a_bolus_beyond_the_bound() {
        let plant = Oesophagus::new(&Scene::default()).unwrap();
        let oracle = Oracle::of(&plant);
        assert_eq!(oracle.check(&plant, 0.0), None);
        assert!(oracle.check(&plant, f64::NAN).is_some());
        let tight = Oracle { speed_sq_limit: -1.0, ..oracle };
        assert!(tight.check(&plant, 0.0).unwrap().contains("bolus speed"));
    }
}
