//! The two time integrators of a physics substep: velocity Verlet, and the
//! exact-tether split (half-kicks of contact and contraction around the
//! tether spring's exact flow). Both leave the second half-kick pending and
//! fuse it into the next substep's first pass over the membrane.

use super::forces::{Rotation, Tethers};
use super::state::{per_axis, Columns};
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
        Tethers::InForces => {
            for i in 0..plant.scene.substeps {
                if !plant.verlet(h) && plant.diagnose(i) {
                    return;
                }
            }
        }
        Tethers::Exact { rotation, .. } => {
            for i in 0..plant.scene.substeps {
                if !plant.split(h, &rotation) && plant.diagnose(i) {
                    return;
                }
            }
        }
    }
}

/// One component of a velocity-Verlet step's first pass over the membrane:
/// the previous step's second half-kick if it is still pending, this step's
/// first half-kick, the drift, and the tether force at the new position.
/// `(v + c f) + c f` rounds exactly as two separate half-kicks do, so fusing
/// them changes no result.
#[inline(always)]
fn kick_drift_tether<const PENDING: bool>(
    x: &mut [f64],
    v: &mut [f64],
    f: &mut [f64],
    anchor: &[f64],
    c: f64,
    h: f64,
    k_s: f64,
) {
    let n = x.len();
    let (v, f, anchor) = (&mut v[..n], &mut f[..n], &anchor[..n]);
    for i in 0..n {
        let mut vi = v[i];
        if PENDING {
            vi += f[i] * c;
        }
        vi += f[i] * c;
        v[i] = vi;
        let xi = x[i] + vi * h;
        x[i] = xi;
        f[i] = (anchor[i] - xi) * k_s;
    }
}

/// One component of the split step's pass over the membrane: the pending
/// and the first half-kick of the non-tether forces `f`, then the exact
/// tether flow of the displacement from the anchor; `f` is cleared for the
/// next evaluation and `disp` keeps the new displacement.
#[inline(always)]
fn kick_rotate<const PENDING: bool>(
    x: &mut [f64],
    v: &mut [f64],
    f: &mut [f64],
    anchor: &[f64],
    disp: &mut [f64],
    c: f64,
    r: &Rotation,
) {
    let n = x.len();
    let (v, f, anchor, disp) = (&mut v[..n], &mut f[..n], &anchor[..n], &mut disp[..n]);
    for i in 0..n {
        let mut vi = v[i];
        if PENDING {
            vi += f[i] * c;
        }
        vi += f[i] * c;
        let u = x[i] - anchor[i];
        let u_new = u * r.cos + vi * r.sin_over_omega;
        v[i] = vi * r.cos - u * r.omega_sin;
        x[i] = anchor[i] + u_new;
        disp[i] = u_new;
        f[i] = 0.0;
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
    #[inline(always)]
    fn verlet(&mut self, h: f64) -> bool {
        let c = 0.5 * h / self.scene.particle_mass;
        let k_s = self.scene.k_s;
        let (x, v, f, a) = (&mut self.x, &mut self.v, &mut self.f, &self.anchor);
        if self.kick_pending {
            per_axis(|i| kick_drift_tether::<true>(&mut x[i], &mut v[i], &mut f[i], &a[i], c, h, k_s));
        } else {
            per_axis(|i| kick_drift_tether::<false>(&mut x[i], &mut v[i], &mut f[i], &a[i], c, h, k_s));
        }
        self.finish_step(h)
    }

    /// One exact-tether split step of length `h`: half-kick with the
    /// non-tether forces, the exact tether flow (the bolus drifts), the
    /// non-tether forces at the new positions, and their second half-kick
    /// left pending as in [`Self::verlet`].
    #[inline(always)]
    fn split(&mut self, h: f64, rotation: &Rotation) -> bool {
        let c = 0.5 * h / self.scene.particle_mass;
        let (x, v, f, a) = (&mut self.x, &mut self.v, &mut self.f, &self.anchor);
        if let Tethers::Exact { disp, .. } = &mut self.tethers {
            let d: &mut Columns = disp;
            if self.kick_pending {
                per_axis(|i| {
                    kick_rotate::<true>(&mut x[i], &mut v[i], &mut f[i], &a[i], &mut d[i], c, rotation)
                });
            } else {
                per_axis(|i| {
                    kick_rotate::<false>(&mut x[i], &mut v[i], &mut f[i], &a[i], &mut d[i], c, rotation)
                });
            }
        }
        self.finish_step(h)
    }

    /// What both integrators do after their pass over the membrane: the
    /// bolus's (pending and first) half-kicks and drift, then the forces at
    /// the new positions, their second half-kick left pending. Returns
    /// whether the cheap blow-up checks passed.
    #[inline(always)]
    fn finish_step(&mut self, h: f64) -> bool {
        let cb = 0.5 * h / self.scene.bolus_mass;
        if self.kick_pending {
            self.bolus.v += self.bolus.f * cb;
        }
        self.bolus.v += self.bolus.f * cb;
        self.bolus.x += self.bolus.v * h;
        self.kick_pending = true;
        let worst = self.measure_offsets();
        self.add_active_forces();
        self.guards.pass(worst, self.bolus.x, self.bolus.v)
    }

    /// The pending second half-kick, now (before forces change under it).
    pub(super) fn finish_kick(&mut self) {
        if self.kick_pending {
            let h = self.scene.physics_dt();
            let c = 0.5 * h / self.scene.particle_mass;
            let (v, f) = (&mut self.v, &self.f);
            per_axis(|i| kick(&mut v[i], &f[i], c));
            self.bolus.v += self.bolus.f * (0.5 * h / self.scene.bolus_mass);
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
                let b = plant.bolus_position();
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
