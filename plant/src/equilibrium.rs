//! The static start: the tube relaxed around the bolus held at rest.
//!
//! Membrane particles do not interact with each other, so with the bolus
//! fixed each particle is its own problem. Its spring pulls it towards its
//! tether point `a`, the contact pushes it away from the bolus centre `b`;
//! both forces balance only on the ray from `b` through `a`, at
//! `x = b + s (a - b)` with `s >= 1`. Force balance along the ray,
//! `k_s (s - 1) r0 = F_hertz(r_sum - s r0)` with `r0 = |a - b|`, has one
//! root (left side rising, right side falling), found by bracketed Newton to
//! round-off. No relaxation run, so no motion is left to leak into the
//! episode.

use crate::contact::Hertz;
use nalgebra::Vector3;

pub(crate) fn relax(
    anchor: &[Vector3<f64>],
    bolus: Vector3<f64>,
    length: f64,
    k_s: f64,
    hertz: &Hertz,
) -> Result<Vec<Vector3<f64>>, String> {
    anchor
        .iter()
        .map(|a| {
            let mut d = a - bolus;
            d.z -= length * (d.z / length).round();
            let r0 = d.norm();
            if r0 >= hertz.r_sum || hertz.k_n == 0.0 {
                return Ok(*a);
            }
            if r0 == 0.0 {
                return Err("a tether point sits at the bolus centre; move bolus_z0".to_string());
            }
            let s = solve_ray(r0, k_s, hertz)?;
            Ok(a + d * (s - 1.0))
        })
        .collect()
}

/// The root in s of g(s) = F_hertz(r_sum - s r0) - k_s (s - 1) r0 on [1, r_sum / r0].
fn solve_ray(r0: f64, k_s: f64, hertz: &Hertz) -> Result<f64, String> {
    let g = |s: f64| hertz.elastic_force(hertz.r_sum - s * r0) - k_s * (s - 1.0) * r0;
    let (mut lo, mut hi) = (1.0, hertz.r_sum / r0);
    let mut s = 0.5 * (lo + hi);
    for _ in 0..200 {
        let gs = g(s);
        if gs > 0.0 {
            lo = s;
        } else {
            hi = s;
        }
        // Newton step, g'(s) = -1.5 c sqrt(delta) r0 - k_s r0.
        let delta = (hertz.r_sum - s * r0).max(0.0);
        let slope = -1.5 * hertz.elastic * delta.sqrt() * r0 - k_s * r0;
        let newton = s - gs / slope;
        let next = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if next == s || hi - lo <= 4.0 * f64::EPSILON * hi {
            return Ok(next);
        }
        s = next;
    }
    if s.is_finite() {
        Ok(s)
    } else {
        Err(format!("no balance point found for a particle at distance {r0} from the bolus"))
    }
}
