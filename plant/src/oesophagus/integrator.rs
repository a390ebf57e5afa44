//! The two time integrators of a physics substep: velocity Verlet, and the
//! exact-tether split (half-kicks of contact and contraction around the
//! tether spring's exact flow). Both leave the second half-kick pending and
//! fuse it into the next substep's first pass over the membrane.

use super::forces::{Rotation, Tethers};
use super::state::per_axis;
use super::Oesophagus;

/// One control period of physics: `substeps` steps. Compiled for AVX2 as
/// well as for baseline x86-64 and picked at run time; the arithmetic is the
/// same (no fused multiply-add), only the vector width differs, so results
/// are bit-identical on every machine (tested: the unit tests can force the
/// baseline build).
pub(super) fn advance(plant: &mut Oesophagus) {
    #[cfg(test)]
    if baseline::FORCED.with(std::cell::Cell::get) {
        return baseline::advance(plant);
    }
    advance_dispatched(plant)
}

#[multiversion::multiversion(targets("x86_64+avx2"))]
fn advance_dispatched(plant: &mut Oesophagus) {
    advance_kernel(plant)
}

/// The unit tests' way to run the baseline x86-64 build of [`advance`] on a
/// machine that would pick AVX2.
#[cfg(test)]
pub(super) mod baseline {
    use super::Oesophagus;
    thread_local! {
        pub static FORCED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    }

    /// Compiled without any target feature beyond the crate's (baseline x86-64).
    #[inline(never)]
    pub fn advance(plant: &mut Oesophagus) {
        super::advance_kernel(plant)
    }
}

/// The body of [`advance`], inlined into each build of it.
#[inline(always)]
fn advance_kernel(plant: &mut Oesophagus) {
    let h = plant.scene.physics_dt();
    match plant.tethers {
        // Rings of their own stiffness (`k_s` faults): the passes of their own, outside
        // this kernel, so a healthy tube runs the code it ran before there were any.
        _ if plant.stiffness.is_some() => advance_stiff(plant, h),
        Tethers::InForces => {
            for i in 0..plant.scene.substeps {
                if !plant.verlet::<false>(h) && plant.diagnose(i) {
                    return;
                }
            }
        }
        Tethers::Exact { rotation, .. } => {
            for i in 0..plant.scene.substeps {
                if !plant.split::<false>(h, &rotation) && plant.diagnose(i) {
                    return;
                }
            }
        }
    }
}

/// [`advance_kernel`] of a tube with `k_s` faults: the passes run a piece of
/// rings of one stiffness at a time, each with its tethers' k_s (Verlet) or
/// flow (the split). The same arithmetic per particle as a healthy tube's.
#[inline(never)]
fn advance_stiff(plant: &mut Oesophagus, h: f64) {
    match plant.tethers {
        Tethers::InForces => {
            for i in 0..plant.scene.substeps {
                if !plant.verlet::<true>(h) && plant.diagnose(i) {
                    return;
                }
            }
        }
        Tethers::Exact { rotation, .. } => {
            for i in 0..plant.scene.substeps {
                if !plant.split::<true>(h, &rotation) && plant.diagnose(i) {
                    return;
                }
            }
        }
    }
}

/// A velocity-Verlet step's first pass over the membrane, all three axes in
/// one loop: the previous step's second half-kick if it is still pending,
/// this step's first half-kick, the drift, the tether force at the new
/// position, and its squared length in `sq` (for the offsets the step
/// measures, without a second pass over the force columns). `(v + c f) + c f`
/// rounds exactly as two separate half-kicks do, so fusing them changes no
/// result; each axis's arithmetic is what a pass of its own would do.
///
/// Every column is its own argument, for the no-alias guarantee (see
/// `contact_ring`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn kick_drift_tether<const PENDING: bool>(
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
    sq: &mut [f64],
    c: f64,
    h: f64,
    k_s: f64,
) {
    let n = x.len();
    let (y, z, vx, vy, vz) = (&mut y[..n], &mut z[..n], &mut vx[..n], &mut vy[..n], &mut vz[..n]);
    let (fx, fy, fz, ax, ay, az) = (&mut fx[..n], &mut fy[..n], &mut fz[..n], &ax[..n], &ay[..n], &az[..n]);
    let sq = &mut sq[..n];
    let axis = |x: &mut f64, v: &mut f64, f: &mut f64, anchor: f64| {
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
    };
    for i in 0..n {
        let gx = axis(&mut x[i], &mut vx[i], &mut fx[i], ax[i]);
        let gy = axis(&mut y[i], &mut vy[i], &mut fy[i], ay[i]);
        let gz = axis(&mut z[i], &mut vz[i], &mut fz[i], az[i]);
        sq[i] = gx * gx + gy * gy + gz * gz;
    }
}

/// The split step's pass over the membrane, all three axes in one loop: the
/// pending and the first half-kick of the non-tether forces `f`, then the
/// exact tether flow of the displacement from the anchor; `f` is cleared for
/// the next evaluation, `disp` keeps the new displacement and `sq` its
/// squared length. Columns as separate arguments, as [`kick_drift_tether`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn kick_rotate<const PENDING: bool>(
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
fn kick(v: &mut [f64], f: &[f64], c: f64) {
    for (v, f) in v.iter_mut().zip(f) {
        *v += f * c;
    }
}

impl Oesophagus {
    /// One velocity-Verlet step of length `h`. The second half-kick is left
    /// pending and done in the next step's first pass over the membrane
    /// (or by [`Self::finish_kick`] when something needs the velocities).
    /// `STIFF`: the rings' tethers have their own stiffness (`k_s` faults,
    /// `self.stiffness`), each piece of a run of one stiffness its own call.
    #[inline(always)]
    fn verlet<const STIFF: bool>(&mut self, h: f64) -> bool {
        let c = 0.5 * h / self.scene.particle_mass;
        let k_s = self.scene.k_s;
        let n = self.scene.particles_per_ring as usize;
        let (x, v, f, a, sq) = (&mut self.x, &mut self.v, &mut self.f, &self.anchor, &mut self.offset_sq);
        // The awake rings only (rest.rs), one pass a run of them; one call a
        // variant, each with its own loop (no branch inside it). With `k_s`
        // faults, one pass a piece of the run whose rings have one stiffness.
        for run in self.awake.runs() {
            macro_rules! pass {
                ($pending:literal, $p:expr, $k_s:expr) => {{
                    let (p, k_s) = ($p, $k_s);
                    kick_drift_tether::<$pending>(
                        &mut x.x[p.clone()],
                        &mut x.y[p.clone()],
                        &mut x.z[p.clone()],
                        &mut v.x[p.clone()],
                        &mut v.y[p.clone()],
                        &mut v.z[p.clone()],
                        &mut f.x[p.clone()],
                        &mut f.y[p.clone()],
                        &mut f.z[p.clone()],
                        &a.x[p.clone()],
                        &a.y[p.clone()],
                        &a.z[p.clone()],
                        &mut sq[p.clone()],
                        c,
                        h,
                        k_s,
                    )
                }};
            }
            if !STIFF {
                let p = run.start as usize * n..run.end as usize * n;
                if self.kick_pending {
                    pass!(true, p, k_s);
                } else {
                    pass!(false, p, k_s);
                }
            } else if let Some(per_ring) = self.stiffness.as_deref() {
                for (p, k_s) in super::same_stiffness(per_ring, run, n) {
                    if self.kick_pending {
                        pass!(true, p, k_s);
                    } else {
                        pass!(false, p, k_s);
                    }
                }
            }
        }
        self.finish_step::<STIFF>(h)
    }

    /// One exact-tether split step of length `h`: half-kick with the
    /// non-tether forces, the exact tether flow (the bolus drifts), the
    /// non-tether forces at the new positions, and their second half-kick
    /// left pending as in [`Self::verlet`].
    /// `STIFF`: each ring's own flow (`k_s` faults), a piece of rings of one
    /// stiffness at a time.
    #[inline(always)]
    fn split<const STIFF: bool>(&mut self, h: f64, rotation: &Rotation) -> bool {
        let c = 0.5 * h / self.scene.particle_mass;
        let (x, v, f, a, sq) = (&mut self.x, &mut self.v, &mut self.f, &self.anchor, &mut self.offset_sq);
        if let Tethers::Exact { disp: d, per_ring, .. } = &mut self.tethers {
            macro_rules! pass {
                ($pending:literal) => {
                    kick_rotate::<$pending>(
                        &mut x.x, &mut x.y, &mut x.z, &mut v.x, &mut v.y, &mut v.z, &mut f.x, &mut f.y,
                        &mut f.z, &a.x, &a.y, &a.z, &mut d.x, &mut d.y, &mut d.z, sq, c, rotation,
                    )
                };
                // With `k_s` faults: the pieces of rings of one stiffness, each with its ring's flow.
                ($pending:literal, $p:expr, $rotation:expr) => {{
                    let p = $p;
                    kick_rotate::<$pending>(
                        &mut x.x[p.clone()],
                        &mut x.y[p.clone()],
                        &mut x.z[p.clone()],
                        &mut v.x[p.clone()],
                        &mut v.y[p.clone()],
                        &mut v.z[p.clone()],
                        &mut f.x[p.clone()],
                        &mut f.y[p.clone()],
                        &mut f.z[p.clone()],
                        &a.x[p.clone()],
                        &a.y[p.clone()],
                        &a.z[p.clone()],
                        &mut d.x[p.clone()],
                        &mut d.y[p.clone()],
                        &mut d.z[p.clone()],
                        &mut sq[p.clone()],
                        c,
                        $rotation,
                    )
                }};
            }
            if !STIFF {
                if self.kick_pending {
                    pass!(true);
                } else {
                    pass!(false);
                }
            } else if let (Some(flows), Some(stiffness)) = (per_ring.as_deref(), self.stiffness.as_deref()) {
                let n = self.scene.particles_per_ring as usize;
                for (p, _) in super::same_stiffness(stiffness, 0..self.scene.rings, n) {
                    let Some(flow) = flows.get(p.start / n.max(1)) else { continue };
                    if self.kick_pending {
                        pass!(true, p, flow);
                    } else {
                        pass!(false, p, flow);
                    }
                }
            }
        }
        // The split's offsets are its displacements, whatever the stiffness.
        self.finish_step::<false>(h)
    }

    /// What both integrators do after their pass over the membrane: each
    /// bead's (pending and first) half-kicks and drift, then the forces at
    /// the new positions, their second half-kick left pending. Returns
    /// whether the cheap blow-up checks passed. `STIFF`: Verlet's tether
    /// forces of rings of their own stiffness, measured piece by piece.
    #[inline(always)]
    fn finish_step<const STIFF: bool>(&mut self, h: f64) -> bool {
        for bead in &mut self.bodies.beads {
            let cb = 0.5 * h / bead.mass;
            let b = &mut bead.body;
            if self.kick_pending {
                b.v += b.f * cb;
            }
            b.v += b.f * cb;
            b.x += b.v * h;
        }
        self.kick_pending = true;
        let worst = if STIFF { self.measure_stiff_offsets() } else { self.measure_uniform_offsets() };
        self.add_active_forces();
        let guards = &self.guards;
        guards.offsets_pass(worst) && self.bodies.beads.iter().all(|b| guards.pass(b.body.x, b.body.v))
    }

    /// The pending second half-kick, now (before forces change under it).
    pub(super) fn finish_kick(&mut self) {
        if self.kick_pending {
            let h = self.scene.physics_dt();
            let c = 0.5 * h / self.scene.particle_mass;
            let n = self.scene.particles_per_ring as usize;
            let (v, f) = (&mut self.v, &self.f);
            // A resting ring's v and f are +0.0: its kick would change no bit (rest.rs).
            for run in self.awake.runs() {
                let p = run.start as usize * n..run.end as usize * n;
                per_axis(|i| kick(&mut v[i][p.clone()], &f[i][p.clone()], c));
            }
            for bead in &mut self.bodies.beads {
                bead.body.v += bead.body.f * (0.5 * h / bead.mass);
            }
            self.kick_pending = false;
        }
    }

    /// The factor of the pending half-kick, v(t) = v + c f, for mass `m`
    /// (0 when no kick is pending).
    pub(super) fn pending_kick(&self, m: f64) -> f64 {
        if self.kick_pending {
            0.5 * self.scene.physics_dt() / m
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::Oesophagus;
    use crate::Scene;
    use controller::Window;

    /// The AVX2 and the baseline build of the step give the same state, bit
    /// for bit, over an episode (on a machine without AVX2 both runs are the
    /// baseline build and the test shows nothing more).
    #[test]
    fn avx2_and_baseline_builds_are_bit_identical() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("no AVX2 on this machine: both runs use the baseline build");
        }
        for integrator in ["verlet", "tether_exact"] {
            let scene = Scene::default().with_override(&format!("integrator={integrator}")).unwrap();
            let run = |forced: bool| {
                super::baseline::FORCED.with(|f| f.set(forced));
                let mut plant = Oesophagus::new(&scene).unwrap();
                let mut sensor = plant.sense();
                for _ in 0..scene.steps {
                    sensor = plant.step(Window::HUMAN.actuate(sensor, scene.rings)).unwrap().sensor;
                }
                super::baseline::FORCED.with(|f| f.set(false));
                let bits = |v: Vec<nalgebra::Vector3<f64>>| {
                    v.iter()
                        .flat_map(|p| p.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
                        .collect::<Vec<_>>()
                };
                let b = plant.bodies.beads[0].body.x;
                (
                    bits(plant.membrane_positions()),
                    bits(plant.membrane_velocities()),
                    [b.x, b.y, b.z].map(f64::to_bits),
                )
            };
            assert!(run(false) == run(true), "{integrator}: AVX2 and baseline results differ");
        }
    }

    #[test]
    fn the_exact_tether_split_matches_verlet_as_the_step_shrinks() {
        let z = |integrator: &str, substeps: u32| {
            let scene = Scene::default()
                .with_override(&format!("integrator={integrator}"))
                .unwrap()
                .with_override(&format!("substeps={substeps}"))
                .unwrap()
                .with_override("steps=80")
                .unwrap();
            let mut plant = Oesophagus::new(&scene).unwrap();
            let mut sensor = plant.sense();
            for _ in 0..scene.steps {
                sensor = plant.step(Window::HUMAN.actuate(sensor, scene.rings)).unwrap().sensor;
            }
            plant.bolus_position().z
        };
        let reference = z("verlet", 64);
        let coarse = (z("tether_exact", 2) - reference).abs();
        let fine = (z("tether_exact", 16) - reference).abs();
        assert!(fine < 1e-4 && fine < coarse, "coarse {coarse:e}, fine {fine:e}");
        // Its start is the same static equilibrium (residual forces near round-off).
        let scene = Scene::default().with_override("integrator=tether_exact").unwrap();
        let (membrane, bolus) = Oesophagus::new(&scene).unwrap().residual_forces();
        assert!(membrane < 1e-9 && bolus < 1e-9, "{membrane:e} {bolus:e}");
    }
}
