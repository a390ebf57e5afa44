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

/// Why a membrane particle has no balance point around the bolus.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum EquilibriumError {
    /// The ray from the bolus through the anchor has no direction.
    #[error("a tether point sits at the bolus centre; move bolus_z0")]
    AnchorAtBolusCentre,
    /// The balance along the ray did not converge.
    #[error("no balance point found for a particle at distance {distance} from the bolus")]
    NoBalancePoint { distance: f64 },
}

/// The membrane's balance around the bolus held at one position: where
/// each particle rests, one particle at a time (so a caller can write the
/// start into buffers it already has).
///
/// The root depends on a particle's distance r0 from the bolus alone, and
/// the particles of a ring are at the same distance up to round-off, most
/// often exactly: a particle whose r0 is, bit for bit, one of the last
/// [`REMEMBERED`] solved takes that root (the root the solver would find
/// again), so a ring costs one or two solves instead of one a particle.
pub(crate) struct Balance<'a> {
    bolus: Vector3<f64>,
    length: f64,
    k_s: f64,
    hertz: &'a Hertz,
    /// The last rays solved: (r0's bits, root), oldest overwritten first.
    solved: [(u64, f64); REMEMBERED],
    next: usize,
}

/// Rays a [`Balance`] remembers.
const REMEMBERED: usize = 4;

impl<'a> Balance<'a> {
    /// The balance around the bolus at `bolus` on a tube of period `length`.
    pub fn new(bolus: Vector3<f64>, length: f64, k_s: f64, hertz: &'a Hertz) -> Balance<'a> {
        // NaN bits: no r0 (a finite distance) matches an empty slot.
        Balance { bolus, length, k_s, hertz, solved: [(f64::NAN.to_bits(), 0.0); REMEMBERED], next: 0 }
    }

    /// Where the particle tethered at `anchor` rests (the anchor's periodic
    /// image nearest the bolus): on the ray from the bolus through the
    /// anchor, or the anchor itself out of contact.
    #[inline]
    pub fn rest_position(&mut self, anchor: Vector3<f64>) -> Result<Vector3<f64>, EquilibriumError> {
        let hertz = self.hertz;
        let mut d = anchor - self.bolus;
        d.z -= self.length * (d.z / self.length).round();
        let r0 = d.norm();
        if r0 >= hertz.r_sum || hertz.k_n == 0.0 {
            return Ok(anchor);
        }
        if r0 == 0.0 {
            return Err(EquilibriumError::AnchorAtBolusCentre);
        }
        let s = match self.solved.iter().find(|(bits, _)| *bits == r0.to_bits()) {
            Some(&(_, s)) => s,
            None => {
                let s = solve_ray(r0, self.k_s, hertz)?;
                if let Some(slot) = self.solved.get_mut(self.next) {
                    *slot = (r0.to_bits(), s);
                }
                self.next = (self.next + 1) % REMEMBERED;
                s
            }
        };
        Ok(anchor + d * (s - 1.0))
    }
}

/// The root in s of g(s) = F_hertz(r_sum - s r0) - k_s (s - 1) r0 on [1, r_sum / r0].
fn solve_ray(r0: f64, k_s: f64, hertz: &Hertz) -> Result<f64, EquilibriumError> {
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
        Err(EquilibriumError::NoBalancePoint { distance: r0 })
    }
}

/// Where the particle tethered at `anchor` rests among several beads held
/// at `beads` (centre, contact constants), each seen through the particle's
/// periodic image nearest it: the point where the tether balances the sum
/// of the contacts, k_s (x - a) = sum_b F_b(x) n_b. With several beads in
/// contact the balance is no longer on one ray, so it is found by Newton's
/// method on the energy k_s |x - a|^2 / 2 + sum_b E_b(x) (backtracking while
/// it does not fall), started from the single-ray root of the bead that
/// overlaps most, to a residual force near round-off. A particle out of
/// every bead's reach rests on its anchor, exactly.
pub(crate) fn rest_among(
    anchor: Vector3<f64>,
    beads: &[(Vector3<f64>, Hertz)],
    length: f64,
    k_s: f64,
) -> Result<Vector3<f64>, EquilibriumError> {
    let image = |x: Vector3<f64>, b: Vector3<f64>| {
        let mut d = x - b;
        d.z -= length * (d.z / length).round();
        d
    };
    let touching = |x: Vector3<f64>| beads.iter().filter(|(b, h)| image(x, *b).norm() < h.r_sum).count();
    let deepest = beads
        .iter()
        .map(|(b, h)| (h.r_sum - image(anchor, *b).norm(), b, h))
        .filter(|(overlap, _, h)| *overlap > 0.0 && h.k_n > 0.0)
        .max_by(|a, b| a.0.total_cmp(&b.0));
    let Some((_, &centre, hertz)) = deepest else {
        return Ok(anchor);
    };
    let mut x = Balance::new(centre, length, k_s, hertz).rest_position(anchor)?;
    if touching(x) <= 1 {
        return Ok(x);
    }
    // Energy, gradient and Hessian of the particle at `x`.
    let terms = |x: Vector3<f64>| {
        let u = x - anchor;
        let (mut e, mut g, mut h) =
            (0.5 * k_s * u.norm_squared(), u * k_s, nalgebra::Matrix3::identity() * k_s);
        for (b, hz) in beads {
            let d = image(x, *b);
            let r = d.norm();
            let delta = hz.r_sum - r;
            if delta <= 0.0 || r == 0.0 {
                continue;
            }
            let n = d / r;
            let force = hz.elastic_force(delta);
            let stiffness = 1.5 * hz.elastic * delta.sqrt();
            e += hz.energy(delta);
            g -= n * force;
            h += n * n.transpose() * stiffness
                - (nalgebra::Matrix3::identity() - n * n.transpose()) * (force / r);
        }
        (e, g, h)
    };
    let scale = k_s * (1.0 + anchor.norm());
    for _ in 0..200 {
        let (e, g, h) = terms(x);
        if g.norm() <= 1e-14 * scale {
            return Ok(x);
        }
        let step = match h.cholesky() {
            Some(c) => -c.solve(&g),
            None => -g / (k_s + h.norm()),
        };
        // The full step when it lowers the residual (near the root, where
        // the energy's changes are below its round-off), else halved while
        // the energy rises.
        let mut t = 1.0;
        let mut next = x + step;
        if terms(next).1.norm() >= g.norm() {
            while terms(next).0 > e && t > 1e-12 {
                t *= 0.5;
                next = x + step * t;
            }
        }
        if next == x {
            return Ok(x);
        }
        x = next;
    }
    if x.iter().all(|c| c.is_finite()) {
        Ok(x)
    } else {
        Err(EquilibriumError::NoBalancePoint { distance: (x - anchor).norm() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scene;

    /// A remembered ray gives the root solving it again gives, bit for bit,
    /// for every particle of the default tube from several starts; and it
    /// is remembered: a ring's particles share one or two distances.
    #[test]
    fn a_remembered_ray_is_the_root_solved_again() {
        let scene = Scene::default();
        let hertz = Hertz::of(&scene);
        let n = scene.particles_per_ring;
        for z0 in [4.2, 4.05, 0.0, 1.2345, 7.99] {
            let bolus = Vector3::new(0.0, 0.0, z0);
            let mut balance = Balance::new(bolus, scene.length, scene.k_s, &hertz);
            let (mut touching, mut distances) = (0, std::collections::BTreeSet::new());
            for k in 0..scene.rings {
                for j in 0..n {
                    let phi = 2.0 * std::f64::consts::PI * f64::from(j) / f64::from(n);
                    let a = Vector3::new(scene.radius * phi.cos(), scene.radius * phi.sin(), scene.ring_z(k));
                    let once = Balance::new(bolus, scene.length, scene.k_s, &hertz).rest_position(a).unwrap();
                    let kept = balance.rest_position(a).unwrap();
                    assert_eq!(
                        once.map(f64::to_bits),
                        kept.map(f64::to_bits),
                        "z0 {z0}, ring {k}, particle {j}"
                    );
                    if once != a {
                        touching += 1;
                        let mut d = a - bolus;
                        d.z -= scene.length * (d.z / scene.length).round();
                        distances.insert(d.norm().to_bits());
                    }
                }
            }
            assert!(touching >= 96 && distances.len() * 8 <= touching, "{touching} touching, {distances:?}");
        }
    }
}
