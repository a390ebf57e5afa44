//! The automatic step check: the critical time step estimated from the scene.
//!
//! An explicit integrator is stable while omega h stays below a bound
//! (2 for velocity Verlet on an undamped oscillator), where omega is the
//! highest frequency the scene can reach. These things set it:
//!
//! - tether springs: omega_t = sqrt(k_s / m);
//! - Hertz contact: its stiffness dF/d delta = 1.5 k_n sqrt(R_eff) sqrt(delta)
//!   grows with the overlap, so it is taken at the largest overlap the scene
//!   can reach: each ring's static balance with the bolus centred on it, the
//!   contraction's push doubled (a step force overshoots its balance by its
//!   own size). A membrane particle feels k_s + k_c; the bolus feels the
//!   contacts of all rings in reach, and the highest mode of the pair is
//!   bounded by the sum of the two;
//! - the bolus's stiffness K_b (and the same sums of the dashpots
//!   c_k = m_eff gamma_n sqrt(R_eff delta_k) its damping) is the larger of
//!   two directions: across the axis (n/2) sum_k k_c(delta_k) (each contact
//!   counted whole, an upper bound), and along the axis, where every
//!   particle of ring k pushes along the contact normal, whose axial share
//!   is dz_k / r_k (r_k^2 = R^2 + dz_k^2, dz_k the ring's distance from the
//!   bolus centre): n sum_k k_c(delta_k) dz_k^2 / r_k^2. Then
//!   omega_b = sqrt(K_b / M). The axial sum is the larger only for a bolus
//!   several tube radii long, whose contacts lie mostly off its ring plane
//!   (dz_k > R: up to twice the transverse sum, omega_b up to sqrt 2
//!   higher; issue 25 item 8: boluses of diameter 17 to 47 in a tube of
//!   radius 1, heavily damped, needed 10 to 25% more substeps than the
//!   transverse sum alone chose). For the paper's bolus the largest
//!   overlaps are near the ring plane and the axial sum is at most 0.54 of
//!   the transverse one over every shipped scene and family, so their
//!   steps do not change;
//! - contact damping shrinks the bound to 2 (sqrt(1 + zeta^2) - zeta);
//! - the Hertz contact duration t_c = 3.21 (m_eff / K)^(2/5) v^(-1/5) for an
//!   approach speed v (the contraction's, 2 F / sqrt(k_s m)) must span
//!   [`STEPS_PER_CONTACT`] steps, or the contact is not resolved.
//!
//! The safe step is [`SAFETY`] times the stability bound, and at most
//! t_c / [`STEPS_PER_CONTACT`]. With [`Integrator::TetherExact`] the tether
//! is integrated exactly and drops out of the frequency bound, but a split
//! (impulse) step resonates at omega_t h = pi, which bounds its step instead.
//!
//! With `[[bolus]]` tables each bolus is estimated as the shorthand's bolus
//! would be with its bead's diameter and mass, and a bonded bead's bonds add
//! 4 k_b / m_bead to its squared frequency (the highest mode of a chain);
//! the smallest safe step wins. Bead-bead contact is not in the estimate
//! (beads touch with overlaps far below the membrane's).

use crate::contact::Hertz;
use crate::scene::{Integrator, Scene};

/// The safe step is this share of the estimated stability limit: the limit
/// is a linear estimate and Hertz contact stiffens past it.
pub const SAFETY: f64 = 0.7;
/// A contact must last at least this many physics steps.
pub const STEPS_PER_CONTACT: f64 = 10.0;

/// Which term sets the safe step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Limit {
    /// Nothing limits the step (no contact, exact tethers).
    None,
    /// The membrane particles: tether springs (plus the contact on them).
    Membrane,
    /// The bolus against all the contacts it can have at once.
    Bolus,
    /// The Hertz contact duration.
    ContactDuration,
    /// Exact tethers with split kicks resonate at omega_t h = pi.
    TetherResonance,
}

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Limit::None => "nothing",
            Limit::Membrane => "membrane particle frequency sqrt((k_s + k_c) / m)",
            Limit::Bolus => "bolus frequency against its contacts",
            Limit::ContactDuration => "Hertz contact duration",
            Limit::TetherResonance => "tether resonance of the split step, omega_t h < pi",
        })
    }
}

/// The step estimate of one scene (all in the scene's reduced units).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StepEstimate {
    /// sqrt(k_s / m).
    pub omega_tether: f64,
    /// The largest overlap a membrane particle can reach (0: no contact).
    pub max_overlap: f64,
    /// Hertz stiffness dF/d delta at that overlap.
    pub contact_stiffness: f64,
    /// Highest frequency of a membrane particle (tether and contact; contact only with exact tethers).
    pub omega_membrane: f64,
    /// Highest frequency of the bolus against the membrane.
    pub omega_bolus: f64,
    /// Damping ratio of the fastest mode.
    pub damping_ratio: f64,
    /// The stability limit of the physics step.
    pub critical_step: f64,
    /// The Hertz contact duration (infinite without contact or contraction).
    pub contact_duration: f64,
    /// min(SAFETY * critical_step, contact_duration / STEPS_PER_CONTACT).
    pub safe_step: f64,
    /// What sets `safe_step`.
    pub limit: Limit,
}

/// With `k_s` faults that make a ring stiffer than the scene's `k_s`: the
/// stiffest ring (the first of equals).
pub fn stiffest_ring(scene: &Scene) -> Option<u32> {
    let per_ring = crate::scene::tether_stiffness(scene)?;
    let k = per_ring.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let ring = per_ring.iter().position(|&r| r == k)?;
    (k > scene.k_s).then_some(ring as u32)
}

impl StepEstimate {
    /// The estimate for `scene` (assumed valid): the shorthand's one bolus,
    /// or the most restrictive of the `[[bolus]]` tables' (module doc); with
    /// `k_s` faults, the more restrictive of the stiffest and the softest
    /// ring's k_s (module doc).
    pub fn of(scene: &Scene) -> StepEstimate {
        if !scene.faults.iter().any(|f| f.k_s.is_some()) {
            return Self::of_tube(scene);
        }
        let (softest, stiffest) = crate::scene::stiffness_range(scene);
        let at = |k_s: f64| Self::of_tube(&Scene { k_s, faults: Vec::new(), ..scene.clone() });
        let (stiff, soft) = (at(stiffest), at(softest));
        if soft.safe_step < stiff.safe_step {
            soft
        } else {
            stiff
        }
    }

    /// The estimate for `scene` with one k_s on every ring.
    fn of_tube(scene: &Scene) -> StepEstimate {
        if scene.bolus.is_empty() {
            return Self::of_one(scene);
        }
        let each = scene.boluses().into_iter().map(|b| {
            let m = b.bead_mass();
            let one = Scene { bolus_diameter: b.diameter, bolus_mass: m, bolus: Vec::new(), ..scene.clone() };
            let mut e = Self::of_one(&one);
            if b.beads > 1 && b.bond_k > 0.0 {
                let omega = (e.omega_bolus * e.omega_bolus + 4.0 * b.bond_k / m).sqrt();
                let critical = 2.0 / (omega * omega + e.omega_membrane * e.omega_membrane).sqrt();
                if SAFETY * critical < e.safe_step {
                    (e.safe_step, e.limit) = (SAFETY * critical, Limit::Bolus);
                }
                (e.omega_bolus, e.critical_step) = (omega, e.critical_step.min(critical));
            }
            e
        });
        each.min_by(|a, b| a.safe_step.total_cmp(&b.safe_step)).unwrap_or_else(|| Self::of_one(scene))
    }

    /// The estimate for the shorthand's one bolus of `scene`.
    fn of_one(scene: &Scene) -> StepEstimate {
        let m = scene.particle_mass;
        let n = f64::from(scene.particles_per_ring);
        let k_s = scene.k_s;
        let hertz = Hertz::of(scene);
        let force = scene.f_c / n;
        let push = 2.0 * force / k_s;
        // Overlap of a particle whose tether point is r0 from the bolus centre.
        let overlap = |r0: f64| -> f64 {
            let free = hertz.r_sum - r0 + push;
            if scene.k_n == 0.0 || free <= 0.0 {
                return 0.0;
            }
            // F_hertz(d) = k_s (free - d): left rising, right falling, one root in (0, free).
            let (mut lo, mut hi) = (0.0, free);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if hertz.elastic_force(mid) > k_s * (free - mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            hi
        };
        let stiffness = |d: f64| if d > 0.0 { 1.5 * hertz.elastic * d.sqrt() } else { 0.0 };
        let damping = |d: f64| if d > 0.0 { hertz.damping * (hertz.r_eff * d).sqrt() } else { 0.0 };
        let radius = scene.radius;
        let max_overlap = overlap(radius);
        let k_c = stiffness(max_overlap);
        // The bolus centred on a ring, and halfway between two: the larger sum.
        let spacing = scene.ring_spacing();
        let reach = hertz.r_sum + push;
        let rings = i64::from(scene.rings);
        let (mut k_bolus, mut c_bolus) = (0.0f64, 0.0f64);
        for shift in [0.0, 0.5] {
            let (mut k, mut c) = (0.0, 0.0);
            let (mut k_axial, mut c_axial) = (0.0, 0.0);
            let half = (reach / spacing).ceil() as i64 + 1;
            let mut counted = 0;
            for i in -half..=half {
                if counted >= rings {
                    break;
                }
                let dz = (i as f64 + shift) * spacing;
                if dz.abs() > reach {
                    continue;
                }
                counted += 1;
                let r0_sq = radius * radius + dz * dz;
                let d = overlap(r0_sq.sqrt());
                k += 0.5 * n * stiffness(d);
                c += 0.5 * n * damping(d);
                // Along the axis every particle of the ring pushes with the normal's share dz / r0.
                let axial = dz * dz / r0_sq;
                k_axial += n * axial * stiffness(d);
                c_axial += n * axial * damping(d);
            }
            k_bolus = k_bolus.max(k).max(k_axial);
            c_bolus = c_bolus.max(c).max(c_axial);
        }
        let tether = match scene.integrator {
            Integrator::Verlet => k_s,
            Integrator::TetherExact => 0.0,
        };
        let omega_membrane = ((tether + k_c) / m).sqrt();
        let omega_bolus = (k_bolus / scene.bolus_mass).sqrt();
        let omega = (omega_membrane * omega_membrane + omega_bolus * omega_bolus).sqrt();
        let rate = (damping(max_overlap) / m).max(c_bolus / scene.bolus_mass);
        let damping_ratio = if omega > 0.0 { rate / (2.0 * omega) } else { 0.0 };
        let critical_step = if omega > 0.0 {
            2.0 / omega * ((1.0 + damping_ratio * damping_ratio).sqrt() - damping_ratio)
        } else if rate > 0.0 {
            2.0 / rate
        } else {
            f64::INFINITY
        };
        let speed = 2.0 * force / (k_s * m).sqrt();
        let m_eff = scene.bolus_mass * m / (scene.bolus_mass + m);
        let contact_duration = if scene.k_n > 0.0 && speed > 0.0 && max_overlap > 0.0 {
            3.21 * (m_eff / hertz.elastic).powf(0.4) * speed.powf(-0.2)
        } else {
            f64::INFINITY
        };
        // Impulse (split) methods resonate where omega_t h is a multiple of pi.
        let resonance = match scene.integrator {
            Integrator::Verlet => f64::INFINITY,
            Integrator::TetherExact => std::f64::consts::PI / (k_s / m).sqrt(),
        };
        let critical_step = critical_step.min(resonance);
        let stable = SAFETY * critical_step;
        let resolved = contact_duration / STEPS_PER_CONTACT;
        let (safe_step, limit) = if !stable.is_finite() && !resolved.is_finite() {
            (f64::INFINITY, Limit::None)
        } else if resolved < stable {
            (resolved, Limit::ContactDuration)
        } else if critical_step == resonance {
            (stable, Limit::TetherResonance)
        } else if omega_bolus > omega_membrane {
            (stable, Limit::Bolus)
        } else {
            (stable, Limit::Membrane)
        };
        StepEstimate {
            omega_tether: (k_s / m).sqrt(),
            max_overlap,
            contact_stiffness: k_c,
            omega_membrane,
            omega_bolus,
            damping_ratio,
            critical_step,
            contact_duration,
            safe_step,
            limit,
        }
    }

    /// The fewest substeps per control period that make the step safe.
    pub fn substeps_needed(&self, dt: f64) -> u64 {
        if self.safe_step.is_finite() {
            (dt / self.safe_step).ceil().max(1.0) as u64
        } else {
            1
        }
    }
}

/// What the step check decided for a plant.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StepCheck {
    /// The estimate.
    pub estimate: StepEstimate,
    /// Substeps the scene asked for.
    pub requested_substeps: u32,
    /// Substeps the plant runs (more than requested with `unsafe_step = "substep"`).
    pub substeps: u32,
    /// The physics step the plant runs.
    pub step: f64,
    /// Whether that step is at most the safe step.
    pub safe: bool,
}

impl std::fmt::Display for StepCheck {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let e = &self.estimate;
        write!(
            f,
            "physics step {:.4e} ({} substeps{}), safe step {:.4e} (set by the {}; stability limit {:.4e}, contact duration {:.4e}), {}",
            self.step,
            self.substeps,
            if self.substeps != self.requested_substeps {
                format!(", raised from {} by unsafe_step = \"substep\"", self.requested_substeps)
            } else {
                String::new()
            },
            e.safe_step,
            e.limit,
            e.critical_step,
            e.contact_duration,
            if self.safe { "safe" } else { "UNSAFE (unsafe_step = \"allow\")" }
        )
    }
}
