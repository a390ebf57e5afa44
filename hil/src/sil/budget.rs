//! The work budget: a run is refused before it starts when its particle
//! substeps (episodes x steps x substeps x particles) exceed
//! [`BUDGET`], unless the user says `--force`; long runs get an estimate of
//! their time first. `--set steps=100000000 --set substeps=100000` would
//! otherwise be accepted and run for years.

use plant::Scene;

/// Particle substeps a run may take without `--force`: about 7 minutes of
/// plant at the measured ~4 ns per particle substep on one core.
pub const BUDGET: f64 = 1e11;
/// Above this many particle substeps a run prints its estimated time.
pub const ANNOUNCE: f64 = 2.5e9;
/// Seconds per particle substep of the default scene, measured
/// (`cargo bench -p hil --bench plant_step`: 0.80 ms for 400 x 481).
pub const SECONDS_PER_PARTICLE_SUBSTEP: f64 = 0.80e-3 / (400.0 * 481.0);

/// Why a run was refused.
#[derive(Debug, thiserror::Error)]
#[error(
    "{what}: {work:.3e} particle substeps ({episodes} episodes x {steps} steps x {substeps} substeps x \
     {particles} particles, about {hours:.1} hours on one core) is above the budget of {BUDGET:.0e}; \
     pass --force to run it anyway"
)]
pub struct OverBudget {
    what: &'static str,
    work: f64,
    episodes: f64,
    steps: u32,
    substeps: u32,
    particles: u64,
    hours: f64,
}

/// The particle substeps of `episodes` episodes of `scene` (after any
/// substepping the plant chose: pass the plant's own scene).
pub fn work(scene: &Scene, episodes: f64) -> f64 {
    let particles = f64::from(scene.rings) * f64::from(scene.particles_per_ring) + 1.0;
    episodes * f64::from(scene.steps) * f64::from(scene.substeps) * particles
}

/// Checks `episodes` episodes of `scene` against the budget; returns the
/// estimated seconds when the run is long enough to announce.
pub fn check(
    what: &'static str,
    scene: &Scene,
    episodes: f64,
    force: bool,
) -> Result<Option<f64>, OverBudget> {
    let w = work(scene, episodes);
    let seconds = w * SECONDS_PER_PARTICLE_SUBSTEP;
    if w > BUDGET && !force {
        return Err(OverBudget {
            what,
            work: w,
            episodes,
            steps: scene.steps,
            substeps: scene.substeps,
            particles: u64::from(scene.rings) * u64::from(scene.particles_per_ring) + 1,
            hours: seconds / 3600.0,
        });
    }
    Ok((w > ANNOUNCE).then_some(seconds))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_train_is_inside_and_the_issues_run_outside() {
        let scene = Scene::default();
        assert!(check("train", &scene, 10_000.0, false).is_ok());
        let huge = scene.with_overrides(&["steps=100000000", "substeps=100000"]).unwrap();
        let e = check("simulate", &huge, 1.0, false).unwrap_err().to_string();
        assert!(e.contains("--force") && e.contains("budget"), "{e}");
        assert!(check("simulate", &huge, 1.0, true).is_ok());
    }
}
