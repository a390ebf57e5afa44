//! The two time integrators of a physics substep: velocity Verlet, and the
//! exact-tether split (half-kicks of contact and contraction around the
//! tether spring's exact flow). Both leave the second half-kick pending and
//! fuse it into the next substep's first pass over the membrane.

use super::forces::{Rotation, Tethers};
use super::lanes::{Lanes, Scalar};
use super::membrane::{kick, kick_drift_tether, kick_rotate};
use super::rings::set_bits;
use super::state::{largest, per_axis};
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
    multiversion::target::match_target! {
        "x86_64+avx2" => advance_kernel::<super::lanes::Avx2>(plant),
        _ => advance_kernel::<Scalar>(plant),
    }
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
        super::advance_kernel::<super::Scalar>(plant)
    }
}

/// The body of [`advance`], inlined into each build of it with that build's
/// [`Lanes`].
#[inline(always)]
fn advance_kernel<V: Lanes>(plant: &mut Oesophagus) {
    let h = plant.scene.physics_dt();
    match plant.tethers {
        // Rings of their own stiffness (`k_s` faults): the passes of their own, outside
        // this kernel, so a healthy tube runs the code it ran before there were any.
        _ if plant.stiffness.is_some() => advance_stiff::<V>(plant, h),
        Tethers::InForces => {
            for i in 0..plant.scene.substeps {
                if !plant.verlet::<false, V>(h) && plant.diagnose(i) {
                    return;
                }
            }
        }
        Tethers::Exact { rotation, .. } => {
            for i in 0..plant.scene.substeps {
                if !plant.split::<false, V>(h, &rotation) && plant.diagnose(i) {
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
fn advance_stiff<V: Lanes>(plant: &mut Oesophagus, h: f64) {
    match plant.tethers {
        Tethers::InForces => {
            for i in 0..plant.scene.substeps {
                if !plant.verlet::<true, V>(h) && plant.diagnose(i) {
                    return;
                }
            }
        }
        Tethers::Exact { rotation, .. } => {
            for i in 0..plant.scene.substeps {
                if !plant.split::<true, V>(h, &rotation) && plant.diagnose(i) {
                    return;
                }
            }
        }
    }
}

impl Oesophagus {
    /// One velocity-Verlet step of length `h`. The second half-kick is left
    /// pending and done in the next step's first pass over the membrane
    /// (or by [`Self::finish_kick`] when something needs the velocities).
    /// `STIFF`: the rings' tethers have their own stiffness (`k_s` faults,
    /// `self.stiffness`), each piece of a run of one stiffness its own call.
    /// The pass measures the offsets ([`kick_drift_tether`]) as
    /// [`Self::measure_offsets`] would from the stored squares.
    #[inline(always)]
    fn verlet<const STIFF: bool, V: Lanes>(&mut self, h: f64) -> bool {
        let c = 0.5 * h / self.scene.particle_mass;
        let k_s = self.scene.k_s;
        let n = self.scene.particles_per_ring as usize;
        let (x, v, f, a) = (&mut self.x, &mut self.v, &mut self.f, &self.anchor);
        // Rounded up a little: these are bounds, never underestimates.
        let bound = |k_s: f64| (1.0 + 1e-12) / (k_s * k_s);
        let inverse_sq = bound(k_s);
        // The largest squared axial force (a healthy tube), or scaled offset (`k_s` faults).
        let mut axial_sq = 0.0f64;
        let partly_kicked = !STIFF && !self.kicked.is_empty();
        // The awake rings only (rest.rs), one pass a run of them; one call a
        // variant, each with its own loop (no branch inside it). With `k_s`
        // faults, one pass a piece of the run whose rings have one stiffness.
        for run in self.awake.runs() {
            macro_rules! pass {
                ($pending:literal, $p:expr, $k_s:expr, $inverse_sq:expr) => {{
                    let (p, k_s) = ($p, $k_s);
                    let Some(ring_sq) = self.ring_offset_sq.get_mut(p.start / n.max(1)..p.end / n.max(1))
                    else {
                        continue;
                    };
                    kick_drift_tether::<$pending, V>(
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
                        ring_sq,
                        n,
                        c,
                        h,
                        k_s,
                        $inverse_sq,
                    )
                }};
            }
            if !STIFF && !partly_kicked {
                let p = run.start as usize * n..run.end as usize * n;
                let run_axial = if self.kick_pending {
                    pass!(true, p, k_s, inverse_sq)
                } else {
                    pass!(false, p, k_s, inverse_sq)
                };
                axial_sq = if run_axial > axial_sq { run_axial } else { axial_sq };
            } else if !STIFF {
                // The pieces of the run whose pending kick is done already or not
                // (a loop of its own: the common step's above stays as it was).
                let mut from = run.start;
                while from < run.end {
                    let kicked = self.kicked.contains(from);
                    let to = self.kicked.next_from(from, kicked).map_or(run.end, |e| e.min(run.end));
                    let p = from as usize * n..to as usize * n;
                    let run_axial = if self.kick_pending && !kicked {
                        pass!(true, p, k_s, inverse_sq)
                    } else {
                        pass!(false, p, k_s, inverse_sq)
                    };
                    axial_sq = if run_axial > axial_sq { run_axial } else { axial_sq };
                    from = to;
                }
            } else if let Some(per_ring) = self.stiffness.as_deref() {
                for (p, k_s) in super::same_stiffness(per_ring, run, n) {
                    let inverse_sq = bound(k_s);
                    let piece = if self.kick_pending {
                        pass!(true, p, k_s, inverse_sq)
                    } else {
                        pass!(false, p, k_s, inverse_sq)
                    } * inverse_sq;
                    axial_sq = if piece > axial_sq { piece } else { axial_sq };
                }
            }
        }
        if partly_kicked {
            self.kicked.clear();
        }
        let axial_bound = if STIFF { axial_sq } else { axial_sq * inverse_sq };
        self.max_axial_offset = axial_bound.sqrt() * (1.0 + 1e-12);
        let worst = largest(&self.ring_offset_sq);
        self.finish_step::<V>(h, worst)
    }

    /// One exact-tether split step of length `h`: half-kick with the
    /// non-tether forces, the exact tether flow (the bolus drifts), the
    /// non-tether forces at the new positions, and their second half-kick
    /// left pending as in [`Self::verlet`].
    /// `STIFF`: each ring's own flow (`k_s` faults), a piece of rings of one
    /// stiffness at a time.
    #[inline(always)]
    fn split<const STIFF: bool, V: Lanes>(&mut self, h: f64, rotation: &Rotation) -> bool {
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
        let worst = self.measure_uniform_offsets();
        self.finish_step::<V>(h, worst)
    }

    /// What both integrators do after their pass over the membrane and its
    /// offsets' measure (`worst`, the largest squared ring offset): each
    /// bead's (pending and first) half-kicks and drift, then the forces at
    /// the new positions, their second half-kick left pending. Returns
    /// whether the cheap blow-up checks passed.
    #[inline(always)]
    fn finish_step<V: Lanes>(&mut self, h: f64, worst: f64) -> bool {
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
        self.add_active_forces::<V>();
        let guards = &self.guards;
        guards.offsets_pass(worst) && self.bodies.beads.iter().all(|b| guards.pass(b.body.x, b.body.v))
    }

    /// Before the contraction of the rings that `new` (their 64-ring words)
    /// turns on or off changes their forces: the pending half-kick of those
    /// rings only, when the Verlet pass of a healthy tube (`kicked`) can leave
    /// out theirs and do the others' as it does every step (`(v + c f) + c f`,
    /// the same bits as a kick now and one in the pass); else of every
    /// particle ([`Self::finish_kick`]). Without contraction no force changes.
    pub(super) fn kick_changing(&mut self, new: impl Fn(usize) -> u64) {
        if !(self.kick_pending && matches!(self.tethers, Tethers::InForces) && self.stiffness.is_none()) {
            return self.finish_kick();
        }
        let contracts = self.scene.f_c > 0.0;
        if !contracts {
            return;
        }
        let c = 0.5 * self.scene.physics_dt() / self.scene.particle_mass;
        let n = self.scene.particles_per_ring as usize;
        let (v, f) = (&mut self.v, &self.f);
        for (word, kicked) in self.kicked.words_mut().iter_mut().enumerate() {
            let changed = new(word) ^ self.contracting.words().get(word).copied().unwrap_or(0);
            for bit in set_bits(changed & !*kicked) {
                let p = (word * 64 + bit as usize) * n..(word * 64 + bit as usize + 1) * n;
                per_axis(|i| kick(&mut v[i][p.clone()], &f[i][p.clone()], c));
            }
            *kicked |= changed;
        }
    }

    /// The pending second half-kick, now (before forces change under it).
    pub(super) fn finish_kick(&mut self) {
        if self.kick_pending {
            let h = self.scene.physics_dt();
            let c = 0.5 * h / self.scene.particle_mass;
            let n = self.scene.particles_per_ring as usize;
            let (v, f) = (&mut self.v, &self.f);
            // A resting ring's v and f are +0.0: its kick would change no bit (rest.rs);
            // nor is a ring kicked twice (`kicked`).
            for run in self.awake.runs() {
                let mut from = run.start;
                while from < run.end {
                    let kicked = self.kicked.contains(from);
                    let to = self.kicked.next_from(from, kicked).map_or(run.end, |e| e.min(run.end));
                    let p = from as usize * n..to as usize * n;
                    if !kicked {
                        per_axis(|i| kick(&mut v[i][p.clone()], &f[i][p.clone()], c));
                    }
                    from = to;
                }
            }
            self.kicked.clear();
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
