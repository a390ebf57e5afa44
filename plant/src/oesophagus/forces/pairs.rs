//! The contact pair kernel: the Hertz force ([`crate::contact::Hertz`]) of
//! one bead on a run of whole rings, four particles a vector ([`Lanes`]), and
//! the bead's share summed ring by ring. [`super::contact`] finds the rings.

use super::super::lanes::Lanes;
use super::super::state::{LaneSum, LANES};
use crate::contact::Hertz;
use nalgebra::Vector3;

/// Contact forces of the bolus on a run of rings of `n` particles, added to
/// `f` (x, y, z), at positions `x` and velocities `v`, seen through the
/// periodic image shifted by `image` along z (`IMAGED`: else the caller
/// knows leaving the shift out changes no bit); the bolus feels the sum of the
/// opposite forces, added to `fb` a ring at a time. A ring's sum is taken in
/// [`LaneSum`] lanes (particle j in lane j % LANES of its chunk, the rest of
/// the ring in lane 0) as the pair forces come, so the forces are never
/// stored for a second pass.
///
/// Written in [`Lanes`] `V`, four particles a vector; a ring's particles
/// beyond its whole chunks take the scalar [`Hertz::scale`], the same
/// arithmetic. Every column is its own argument: only a reference passed as
/// a function argument carries the no-alias guarantee into the inlined loop.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn contact_pairs<const DAMPED: bool, const IMAGED: bool, V: Lanes>(
    hertz: &Hertz,
    fx: &mut [f64],
    fy: &mut [f64],
    fz: &mut [f64],
    x: &[f64],
    y: &[f64],
    z: &[f64],
    vx: &[f64],
    vy: &[f64],
    vz: &[f64],
    xb: Vector3<f64>,
    vb: Vector3<f64>,
    image: f64,
    n: usize,
    fb: &mut Vector3<f64>,
) {
    let n = n.max(1);
    let law = LanesHertz::<V>::of(hertz);
    let (xbv, ybv, zbv) = (V::splat(xb.x), V::splat(xb.y), V::splat(xb.z));
    let (vxb, vyb, vzb) = (V::splat(vb.x), V::splat(vb.y), V::splat(vb.z));
    let imagev = V::splat(image);
    let rings = fx.chunks_exact_mut(n).zip(fy.chunks_exact_mut(n)).zip(fz.chunks_exact_mut(n));
    let rings = rings.zip(x.chunks_exact(n)).zip(y.chunks_exact(n)).zip(z.chunks_exact(n));
    let rings = rings.zip(vx.chunks_exact(n)).zip(vy.chunks_exact(n)).zip(vz.chunks_exact(n));
    for ((((((((fx, fy), fz), x), y), z), vx), vy), vz) in rings {
        let (fx, fx_rest) = fx.as_chunks_mut::<LANES>();
        let (fy, fy_rest) = fy.as_chunks_mut::<LANES>();
        let (fz, fz_rest) = fz.as_chunks_mut::<LANES>();
        let (x, x_rest) = x.as_chunks::<LANES>();
        let (y, y_rest) = y.as_chunks::<LANES>();
        let (z, z_rest) = z.as_chunks::<LANES>();
        let (vx, vx_rest) = vx.as_chunks::<LANES>();
        let (vy, vy_rest) = vy.as_chunks::<LANES>();
        let (vz, vz_rest) = vz.as_chunks::<LANES>();
        let (mut sx, mut sy, mut sz) = (V::splat(0.0), V::splat(0.0), V::splat(0.0));
        let chunks = fx.iter_mut().zip(fy.iter_mut()).zip(fz.iter_mut()).zip(x).zip(y).zip(z);
        for ((((((fx, fy), fz), x), y), z), ((vx, vy), vz)) in chunks.zip(vx.iter().zip(vy).zip(vz)) {
            let (dx, dy) = (V::load(x).sub(xbv), V::load(y).sub(ybv));
            let dz = if IMAGED { V::load(z).add(imagev) } else { V::load(z) }.sub(zbv);
            let r2 = dx.mul(dx).add(dy.mul(dy)).add(dz.mul(dz));
            let dv_dot_d = if DAMPED {
                let (ux, uy, uz) = (V::load(vx).sub(vxb), V::load(vy).sub(vyb), V::load(vz).sub(vzb));
                ux.mul(dx).add(uy.mul(dy)).add(uz.mul(dz))
            } else {
                V::splat(0.0)
            };
            let s = law.scale::<DAMPED>(r2, dv_dot_d);
            let (gx, gy, gz) = (s.mul(dx), s.mul(dy), s.mul(dz));
            V::load(fx).add(gx).store(fx);
            V::load(fy).add(gy).store(fy);
            V::load(fz).add(gz).store(fz);
            (sx, sy, sz) = (sx.sub(gx), sy.sub(gy), sz.sub(gz));
        }
        let (mut lx, mut ly, mut lz) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
        sx.store(&mut lx);
        sy.store(&mut ly);
        sz.store(&mut lz);
        for i in 0..x_rest.len() {
            let (dx, dy, dz) = (x_rest[i] - xb.x, y_rest[i] - xb.y, (z_rest[i] + image) - xb.z);
            let r2 = dx * dx + dy * dy + dz * dz;
            let dv_dot_d = if DAMPED {
                (vx_rest[i] - vb.x) * dx + (vy_rest[i] - vb.y) * dy + (vz_rest[i] - vb.z) * dz
            } else {
                0.0
            };
            let s = hertz.scale::<DAMPED>(r2, dv_dot_d);
            let (gx, gy, gz) = (s * dx, s * dy, s * dz);
            fx_rest[i] += gx;
            fy_rest[i] += gy;
            fz_rest[i] += gz;
            (lx[0], ly[0], lz[0]) = (lx[0] - gx, ly[0] - gy, lz[0] - gz);
        }
        *fb += Vector3::new(LaneSum::of(lx).value(), LaneSum::of(ly).value(), LaneSum::of(lz).value());
    }
}

/// The constants of [`Hertz`] in lanes, for [`LanesHertz::scale`].
#[derive(Clone, Copy)]
struct LanesHertz<V> {
    r_sum: V,
    r_sum_sq: V,
    r_eff: V,
    k_n: V,
    damping: V,
    zero: V,
    one: V,
}

impl<V: Lanes> LanesHertz<V> {
    #[inline(always)]
    fn of(h: &Hertz) -> Self {
        LanesHertz {
            r_sum: V::splat(h.r_sum),
            r_sum_sq: V::splat(h.r_sum * h.r_sum),
            r_eff: V::splat(h.r_eff),
            k_n: V::splat(h.k_n),
            damping: V::splat(h.damping),
            zero: V::splat(0.0),
            one: V::splat(1.0),
        }
    }

    /// [`Hertz::scale`] lane by lane: the same operations in the same
    /// order, so a touching lane gets its bits; the others +0.0, as there.
    #[inline(always)]
    fn scale<const DAMPED: bool>(&self, r2: V, dv_dot_d: V) -> V {
        let touching = r2.lt(self.r_sum_sq).and(self.zero.lt(r2));
        // Out of contact the lane's value is masked to +0.0, so r need not be r_sum there.
        let r = r2.sqrt();
        let inv_r = self.one.div(r);
        let delta = self.r_sum.sub(r);
        let mut normal = self.k_n.mul(delta).mul(inv_r);
        if DAMPED {
            normal = normal.sub(self.damping.mul(dv_dot_d).mul(inv_r.mul(inv_r)));
        }
        delta.mul(self.r_eff).sqrt().mul(normal).and(touching)
    }
}
