//! The per-particle kernels of the integrators' passes over the membrane
//! (velocity Verlet's, the exact-tether split's, the pending half-kick), a
//! run of whole rings a call; the integrators ([`super::integrator`]) choose
//! the rings and call them.

use super::forces::Rotation;
use super::lanes::Lanes;

/// A velocity-Verlet step's first pass over the membrane, ring by ring and
/// all three axes in one loop: the previous step's second half-kick if it is
/// still pending, this step's first half-kick, the drift, and the tether
/// force at the new position. `(v + c f) + c f` rounds exactly as two
/// separate half-kicks do, so fusing them changes no result; each axis's
/// arithmetic is what a pass of its own would do.
///
/// The pass also measures what the step needs of the new offsets, so no
/// second pass reads the force columns again: each ring's largest squared
/// tether force times `inverse_sq` into `ring_sq` (one entry a ring of `n`
/// particles), and the largest squared axial force, returned. Maxima that
/// skip NaN and start at 0 (the squares are never -0.0) do not depend on the
/// order they are taken in: the values a pass over the stored squares with
/// [`LaneMax`](super::state::LaneMax) lanes gave.
///
/// Written in [`Lanes`] `V` (one vector of four particles, AVX2 or the
/// baseline's scalar lanes); a ring's particles beyond its whole chunks of
/// four take the same arithmetic one by one. Every column is its own
/// argument, for the no-alias guarantee (see `contact_pairs`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn kick_drift_tether<const PENDING: bool, V: Lanes>(
    x: &mut [f64],
    y: &mut [f64],
    z: &mut [f64],
    vx: &mut [f64],
    vy: &mut [f64],
    vz: &mut [f64],
    fx: &mut [f64],
    fy: &mut [f64],
    fz: &mut [f64],
    ax: &[f64],
    ay: &[f64],
    az: &[f64],
    ring_sq: &mut [f64],
    n: usize,
    c: f64,
    h: f64,
    k_s: f64,
    inverse_sq: f64,
) -> f64 {
    let n = n.max(1);
    let (cv, hv, kv) = (V::splat(c), V::splat(h), V::splat(k_s));
    if n == 24 {
        // The paper's ring: its six vectors a ring as one straight stretch of code.
        let columns = (x, y, z, vx, vy, vz, fx, fy, fz, ax, ay, az);
        return whole_rings::<PENDING, V>(columns, ring_sq, (cv, hv, kv), inverse_sq);
    }
    let axis = verlet_lanes::<PENDING, V>;
    let (mut axial, mut axial_rest) = (V::splat(0.0), 0.0f64);
    let rings = x.chunks_exact_mut(n).zip(y.chunks_exact_mut(n)).zip(z.chunks_exact_mut(n));
    let rings = rings.zip(vx.chunks_exact_mut(n)).zip(vy.chunks_exact_mut(n)).zip(vz.chunks_exact_mut(n));
    let rings = rings.zip(fx.chunks_exact_mut(n)).zip(fy.chunks_exact_mut(n)).zip(fz.chunks_exact_mut(n));
    let rings = rings.zip(ax.chunks_exact(n)).zip(ay.chunks_exact(n)).zip(az.chunks_exact(n));
    for ((((((((((((x, y), z), vx), vy), vz), fx), fy), fz), ax), ay), az), out) in rings.zip(ring_sq) {
        let (x, x_rest) = x.as_chunks_mut::<4>();
        let (y, y_rest) = y.as_chunks_mut::<4>();
        let (z, z_rest) = z.as_chunks_mut::<4>();
        let (vx, vx_rest) = vx.as_chunks_mut::<4>();
        let (vy, vy_rest) = vy.as_chunks_mut::<4>();
        let (vz, vz_rest) = vz.as_chunks_mut::<4>();
        let (fx, fx_rest) = fx.as_chunks_mut::<4>();
        let (fy, fy_rest) = fy.as_chunks_mut::<4>();
        let (fz, fz_rest) = fz.as_chunks_mut::<4>();
        let (ax, ax_rest) = ax.as_chunks::<4>();
        let (ay, ay_rest) = ay.as_chunks::<4>();
        let (az, az_rest) = az.as_chunks::<4>();
        let mut sq = V::splat(0.0);
        let chunks = x.iter_mut().zip(y.iter_mut()).zip(z.iter_mut());
        let chunks = chunks.zip(vx.iter_mut()).zip(vy.iter_mut()).zip(vz.iter_mut());
        let chunks = chunks.zip(fx.iter_mut()).zip(fy.iter_mut()).zip(fz.iter_mut());
        for ((((((((((x, y), z), vx), vy), vz), fx), fy), fz), ax), (ay, az)) in
            chunks.zip(ax).zip(ay.iter().zip(az))
        {
            let gx = axis(x, vx, fx, ax, cv, hv, kv);
            let gy = axis(y, vy, fy, ay, cv, hv, kv);
            let gz = axis(z, vz, fz, az, cv, hv, kv);
            let gz2 = gz.mul(gz);
            sq = gx.mul(gx).add(gy.mul(gy)).add(gz2).max_of(sq);
            axial = gz2.max_of(axial);
        }
        let mut sq_rest = 0.0f64;
        let one = |x: &mut f64, v: &mut f64, f: &mut f64, anchor: f64| {
            verlet_axis::<PENDING>(x, v, f, anchor, c, h, k_s)
        };
        for i in 0..x_rest.len() {
            let gx = one(&mut x_rest[i], &mut vx_rest[i], &mut fx_rest[i], ax_rest[i]);
            let gy = one(&mut y_rest[i], &mut vy_rest[i], &mut fy_rest[i], ay_rest[i]);
            let gz = one(&mut z_rest[i], &mut vz_rest[i], &mut fz_rest[i], az_rest[i]);
            let (s, a) = (gx * gx + gy * gy + gz * gz, gz * gz);
            sq_rest = if s > sq_rest { s } else { sq_rest };
            axial_rest = if a > axial_rest { a } else { axial_rest };
        }
        *out = lane_max(sq, sq_rest) * inverse_sq;
    }
    lane_max(axial, axial_rest)
}

/// The twelve columns of [`kick_drift_tether`], in its argument order.
type Columns<'a> = (
    &'a mut [f64],
    &'a mut [f64],
    &'a mut [f64],
    &'a mut [f64],
    &'a mut [f64],
    &'a mut [f64],
    &'a mut [f64],
    &'a mut [f64],
    &'a mut [f64],
    &'a [f64],
    &'a [f64],
    &'a [f64],
);

/// [`kick_drift_tether`] of rings of 24 particles (the paper's), a ring's six
/// vectors one straight stretch of code (no loop count and step a vector).
/// The same arithmetic in the same order, vector by vector, so the same bits.
#[inline(always)]
fn whole_rings<const PENDING: bool, V: Lanes>(
    (x, y, z, vx, vy, vz, fx, fy, fz, ax, ay, az): Columns<'_>,
    ring_sq: &mut [f64],
    (cv, hv, kv): (V, V, V),
    inverse_sq: f64,
) -> f64 {
    let axis = verlet_lanes::<PENDING, V>;
    let mut axial = V::splat(0.0);
    let (x, y, z) = (x.as_chunks_mut::<24>().0, y.as_chunks_mut::<24>().0, z.as_chunks_mut::<24>().0);
    let (vx, vy, vz) = (vx.as_chunks_mut::<24>().0, vy.as_chunks_mut::<24>().0, vz.as_chunks_mut::<24>().0);
    let (fx, fy, fz) = (fx.as_chunks_mut::<24>().0, fy.as_chunks_mut::<24>().0, fz.as_chunks_mut::<24>().0);
    let (ax, ay, az) = (ax.as_chunks::<24>().0, ay.as_chunks::<24>().0, az.as_chunks::<24>().0);
    let rings = x.iter_mut().zip(y.iter_mut()).zip(z.iter_mut());
    let rings = rings.zip(vx.iter_mut()).zip(vy.iter_mut()).zip(vz.iter_mut());
    let rings = rings.zip(fx.iter_mut()).zip(fy.iter_mut()).zip(fz.iter_mut());
    let rings = rings.zip(ax).zip(ay).zip(az);
    for ((((((((((((x, y), z), vx), vy), vz), fx), fy), fz), ax), ay), az), out) in rings.zip(ring_sq) {
        let (x, y, z) = (x.as_chunks_mut::<4>().0, y.as_chunks_mut::<4>().0, z.as_chunks_mut::<4>().0);
        let (vx, vy, vz) = (vx.as_chunks_mut::<4>().0, vy.as_chunks_mut::<4>().0, vz.as_chunks_mut::<4>().0);
        let (fx, fy, fz) = (fx.as_chunks_mut::<4>().0, fy.as_chunks_mut::<4>().0, fz.as_chunks_mut::<4>().0);
        let (ax, ay, az) = (ax.as_chunks::<4>().0, ay.as_chunks::<4>().0, az.as_chunks::<4>().0);
        let mut sq = V::splat(0.0);
        // Written out: the compiler keeps a loop over them, with its count and steps.
        macro_rules! vector {
            ($i:literal) => {
                let gx = axis(&mut x[$i], &mut vx[$i], &mut fx[$i], &ax[$i], cv, hv, kv);
                let gy = axis(&mut y[$i], &mut vy[$i], &mut fy[$i], &ay[$i], cv, hv, kv);
                let gz = axis(&mut z[$i], &mut vz[$i], &mut fz[$i], &az[$i], cv, hv, kv);
                let gz2 = gz.mul(gz);
                sq = gx.mul(gx).add(gy.mul(gy)).add(gz2).max_of(sq);
                axial = gz2.max_of(axial);
            };
        }
        vector!(0);
        vector!(1);
        vector!(2);
        vector!(3);
        vector!(4);
        vector!(5);
        // No particle past the vectors: the rest's maximum is 0, as in the general loop.
        *out = lane_max(sq, 0.0) * inverse_sq;
    }
    lane_max(axial, 0.0)
}

/// One axis of four particles in [`kick_drift_tether`]: the half-kicks, the
/// drift, and the tether force at the new position (returned). A function,
/// not a closure: both of the pass's loops inline it.
#[inline(always)]
fn verlet_lanes<const PENDING: bool, V: Lanes>(
    x: &mut [f64; 4],
    v: &mut [f64; 4],
    f: &mut [f64; 4],
    anchor: &[f64; 4],
    cv: V,
    hv: V,
    kv: V,
) -> V {
    let fc = V::load(f).mul(cv);
    let mut vi = V::load(v);
    if PENDING {
        vi = vi.add(fc);
    }
    vi = vi.add(fc);
    vi.store(v);
    let xi = V::load(x).add(vi.mul(hv));
    xi.store(x);
    let fi = V::load(anchor).sub(xi).mul(kv);
    fi.store(f);
    fi
}

/// The largest of the four lanes of `v` and of `rest`: running maxima from 0
/// that skipped NaN, so none is NaN or -0.0, and the largest is the one
/// [`LaneMax`](super::state::LaneMax) finds, whatever the order.
#[inline(always)]
fn lane_max<V: Lanes>(v: V, rest: f64) -> f64 {
    let lanes = v.max_lane();
    if rest > lanes {
        rest
    } else {
        lanes
    }
}

/// One axis of one particle in [`kick_drift_tether`]: the half-kicks, the
/// drift, and the tether force at the new position (returned).
#[inline(always)]
fn verlet_axis<const PENDING: bool>(
    x: &mut f64,
    v: &mut f64,
    f: &mut f64,
    anchor: f64,
    c: f64,
    h: f64,
    k_s: f64,
) -> f64 {
    let mut vi = *v;
    if PENDING {
        vi += *f * c;
    }
    vi += *f * c;
    *v = vi;
    let xi = *x + vi * h;
    *x = xi;
    let fi = (anchor - xi) * k_s;
    *f = fi;
    fi
}

/// The split step's pass over the membrane, all three axes in one loop: the
/// pending and the first half-kick of the non-tether forces `f`, then the
/// exact tether flow of the displacement from the anchor; `f` is cleared for
/// the next evaluation, `disp` keeps the new displacement and `sq` its
/// squared length. Columns as separate arguments, as [`kick_drift_tether`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn kick_rotate<const PENDING: bool>(
    x: &mut [f64],
    y: &mut [f64],
    z: &mut [f64],
    vx: &mut [f64],
    vy: &mut [f64],
    vz: &mut [f64],
    fx: &mut [f64],
    fy: &mut [f64],
    fz: &mut [f64],
    ax: &[f64],
    ay: &[f64],
    az: &[f64],
    dx: &mut [f64],
    dy: &mut [f64],
    dz: &mut [f64],
    sq: &mut [f64],
    c: f64,
    r: &Rotation,
) {
    let n = x.len();
    let (y, z, vx, vy, vz) = (&mut y[..n], &mut z[..n], &mut vx[..n], &mut vy[..n], &mut vz[..n]);
    let (fx, fy, fz, ax, ay, az) = (&mut fx[..n], &mut fy[..n], &mut fz[..n], &ax[..n], &ay[..n], &az[..n]);
    let (dx, dy, dz, sq) = (&mut dx[..n], &mut dy[..n], &mut dz[..n], &mut sq[..n]);
    let axis = |x: &mut f64, v: &mut f64, f: &mut f64, anchor: f64, disp: &mut f64| {
        let mut vi = *v;
        if PENDING {
            vi += *f * c;
        }
        vi += *f * c;
        let u = *x - anchor;
        let u_new = u * r.cos + vi * r.sin_over_omega;
        *v = vi * r.cos - u * r.omega_sin;
        *x = anchor + u_new;
        *disp = u_new;
        *f = 0.0;
        u_new
    };
    for i in 0..n {
        let ux = axis(&mut x[i], &mut vx[i], &mut fx[i], ax[i], &mut dx[i]);
        let uy = axis(&mut y[i], &mut vy[i], &mut fy[i], ay[i], &mut dy[i]);
        let uz = axis(&mut z[i], &mut vz[i], &mut fz[i], az[i], &mut dz[i]);
        sq[i] = ux * ux + uy * uy + uz * uz;
    }
}

/// v += c f, one component.
#[inline(always)]
pub(super) fn kick(v: &mut [f64], f: &[f64], c: f64) {
    for (v, f) in v.iter_mut().zip(f) {
        *v += f * c;
    }
}
