//! Why a plant could not be built, and why a run stopped.

use crate::stability::{StepEstimate, SAFETY, STEPS_PER_CONTACT};

/// Why a plant could not be built or stepped.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    /// A membrane particle has no balance point (its reason shown inline).
    #[error("static equilibrium: {0}")]
    Equilibrium(crate::equilibrium::EquilibriumError),
    /// The physics step is above the safe step and the scene says `unsafe_step = "refuse"`.
    #[error(
        "unsafe time step: dt / substeps = {step:.4e} is above the safe step {:.4e}, set by the {} \
         (stability limit {:.4e} x safety {SAFETY}; omega_tether = sqrt(k_s/m) = {:.4e}, \
         Hertz stiffness {:.4e} at the largest overlap {:.4e}, bolus omega {:.4e}; \
         contact duration {:.4e} / {STEPS_PER_CONTACT}); set `substeps` to at least {needed}, \
         or `unsafe_step = \"substep\"` to have it chosen (or \"allow\" to run it anyway){}",
        .estimate.safe_step,
        .estimate.limit,
        .estimate.critical_step,
        .estimate.omega_tether,
        .estimate.contact_stiffness,
        .estimate.max_overlap,
        .estimate.omega_bolus,
        .estimate.contact_duration,
        .stiffest.map_or_else(String::new, |ring| format!(
            "; omega_tether is the stiffest ring's, ring {ring} (the scene's k_s times its `faults` k_s factors): \
             a `k_s` fault that stiff needs the finer step, or a smaller factor"
        ))
    )]
    UnsafeStep {
        /// The physics step the scene asked for.
        step: f64,
        /// The step check's estimate, which names the limit.
        estimate: StepEstimate,
        /// The fewest substeps that make the step safe.
        needed: u64,
        /// With `k_s` faults that stiffen a ring, the stiffest ring (the
        /// estimate's tether frequency is its); `None` on a tube without.
        stiffest: Option<u32>,
    },
    /// `unsafe_step = "substep"`, but the safe step needs more substeps than it may choose.
    #[error(
        "unsafe time step: the safe step needs {needed} substeps per control period, more than the \
         {cap} that `unsafe_step = \"substep\"` may choose; lower `dt` to at most {largest_dt:.4e}, \
         or soften what sets the step (`k_n`, a light bolus), or `unsafe_step = \"allow\"` to run it anyway"
    )]
    SubstepsBeyondCap {
        /// The fewest substeps that make the step safe.
        needed: u64,
        /// The most substeps a scene may have.
        cap: u32,
        /// The longest control period the cap makes safe.
        largest_dt: f64,
    },
    #[error(transparent)]
    BlowUp(#[from] BlowUp),
    /// An open-loop step was given a ring set of another tube.
    #[error("contracting rings: a set of {given} rings given, the tube has {rings} rings")]
    RingCount { given: u32, rings: u32 },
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
    /// The bolus moves faster than the energy bound allows (its kinetic
    /// energy alone above it): checked every substep, since the bolus is one particle.
    BolusTooFast { speed: f64, bound: f64 },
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
            Cause::BolusTooFast { speed, bound } => write!(
                f,
                "the bolus moves at {speed:.4e}, faster than the energy bound allows ({bound:.4e})"
            ),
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
