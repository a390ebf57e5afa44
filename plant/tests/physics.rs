//! Analytic and symmetry checks of the plant. Each compares against a
//! number the physics fixes, not against a recorded run.

use controller::{ActuatorWord, SensorWord, Window};
use plant::{Oesophagus, Scene};

mod common;

fn scene(overrides: &[&str]) -> Scene {
    overrides.iter().fold(Scene::default(), |s, o| s.with_override(o).unwrap())
}

/// Per-step bolus dz under a window policy, over a whole episode.
fn window_episode(scene: &Scene, window: Window) -> Vec<f64> {
    let mut plant = Oesophagus::new(scene).unwrap();
    let mut sensor = plant.sense();
    (0..scene.steps)
        .map(|_| {
            let o = plant.step(window.actuate(sensor, scene.rings)).unwrap();
            sensor = o.sensor;
            o.dz
        })
        .collect()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn start_is_a_converged_static_equilibrium() {
    let plant = Oesophagus::new(&Scene::default()).unwrap();
    let (membrane, bolus) = plant.residual_forces();
    assert!(membrane < 1e-9 && bolus < 1e-9, "residual forces {membrane:e}, {bolus:e}");
    // The tube bulges round the bolus, symmetrically about its ring.
    let d = plant.ring_displacements();
    assert!(d[10] > 0.2, "bulge {}", d[10]);
    for k in 1..5 {
        assert!((d[10 - k] - d[10 + k]).abs() < 1e-12, "asymmetric bulge at ±{k}");
    }
    assert_eq!(plant.sense().ring(), Some(10));
}

/// A contracting ring with no bolus in reach is a linear oscillator under a
/// constant force: each particle moves radially, r - R = -(F/k)(1 - cos),
/// with F = f_c / n. Velocity Verlet reproduces the discrete solution
/// exactly, cos(n theta) with cos(theta) = 1 - (omega h)^2 / 2, and the
/// continuous one cos(omega t) to O(h^2).
#[test]
fn a_free_tethered_ring_oscillates_at_sqrt_ks_over_m() {
    for substeps in [1u32, 20] {
        let s =
            scene(&["bolus_diameter=0.5", "k_s=150", "particle_mass=1.5", &format!("substeps={substeps}")]);
        let mut plant = Oesophagus::new(&s).unwrap();
        let ring = 3usize;
        let word = ActuatorWord::RELAXED.with(ring as u32);
        let amplitude = s.f_c / f64::from(s.particles_per_ring) / s.k_s;
        let omega = (s.k_s / s.particle_mass).sqrt();
        let h = s.physics_dt();
        let theta = (1.0 - 0.5 * (omega * h).powi(2)).acos();
        let mut worst_discrete: f64 = 0.0;
        let mut worst_continuous: f64 = 0.0;
        for step in 1..=200u32 {
            plant.step(word).unwrap();
            let r = plant.ring_displacements()[ring];
            let n = f64::from(step * substeps);
            worst_discrete = worst_discrete.max((r + amplitude * (1.0 - (n * theta).cos())).abs());
            worst_continuous =
                worst_continuous.max((r + amplitude * (1.0 - (omega * plant.time()).cos())).abs());
        }
        eprintln!("substeps {substeps}: worst error against the discrete solution {worst_discrete:e}, against cos(omega t) {worst_continuous:e} (amplitude {amplitude:e})");
        assert!(
            worst_discrete < 1e-12 * amplitude.max(1.0),
            "substeps {substeps}: discrete error {worst_discrete:e}"
        );
        // Phase error after t = 5: omega^3 h^2 t / 24 relative.
        let bound = 2.0 * amplitude * omega.powi(3) * h * h * 5.0 / 24.0;
        assert!(worst_continuous < bound, "substeps {substeps}: {worst_continuous:e} >= {bound:e}");
        if substeps == 20 {
            assert!(worst_continuous < 1e-3 * amplitude);
        }
        // The other rings never moved.
        assert!(plant.ring_displacements()[ring + 2].abs() < 1e-15);
    }
}

/// Without damping or contraction the mechanical energy is conserved: the
/// human window sets the tube and bolus moving, then everything is released.
#[test]
fn energy_is_conserved_with_contact_and_no_damping() {
    let s = scene(&["gamma_n=0", "substeps=4"]);
    let mut plant = Oesophagus::new(&s).unwrap();
    let (spread, e0) = common::released_energy_spread(&mut plant, 100, 300);
    assert!(e0.kinetic > 1.0, "nothing moves: {e0:?}");
    eprintln!("energy spread {spread:e} of {} over 300 released steps", e0.total());
    // Verlet's energy error oscillates with amplitude O(h^2); it does not grow.
    assert!(spread < 2e-4, "energy spread {spread:e} of {}", e0.total());
}

/// A bolus at rest on a ring centre is an unstable equilibrium: only
/// round-off moves it (the ring's forces cancel to ~1e-13), and the
/// instability amplifies that over the episode. Measured: a few 1e-8 over
/// t = 10 (LAMMPS, summing in another order, drifts by the same order), so
/// the bound is 1e-6, far below one step of a moving bolus (~1e-2).
#[test]
fn without_contraction_the_bolus_stays_at_rest() {
    let dz: f64 = window_episode(&Scene::default(), Window::from_index(0).unwrap()).iter().sum();
    eprintln!("bolus drift without contraction: {dz:e}");
    assert!(dz.abs() < 1e-6, "bolus drifted {dz:e}");
}

#[test]
fn the_human_window_pushes_forward_and_its_mirror_backward_equally() {
    let s = Scene::default();
    let forward: f64 = window_episode(&s, Window::HUMAN).iter().sum();
    let backward: f64 = window_episode(&s, Window::parse("00011").unwrap()).iter().sum();
    assert!(forward > 5.0, "human window moved the bolus only {forward}");
    assert!((forward + backward).abs() < 1e-9 * forward, "{forward} vs {backward}");
}

#[test]
fn translating_the_start_by_one_ring_shifts_the_trajectory() {
    let s = Scene::default();
    let shifted = scene(&[&format!("bolus_z0={}", s.bolus_z0 + s.ring_spacing())]);
    let a = window_episode(&s, Window::HUMAN);
    let b = window_episode(&shifted, Window::HUMAN);
    assert!(max_abs_diff(&a, &b) < 1e-10, "per-step dz differs by {:e}", max_abs_diff(&a, &b));
    let mut p = Oesophagus::new(&shifted).unwrap();
    assert_eq!(p.sense(), SensorWord::firing(11).unwrap());
    p.step(ActuatorWord::RELAXED).unwrap();
}

#[test]
fn crossing_the_periodic_boundary_changes_nothing() {
    // Starting on ring 19, the contact zone straddles z = L at once, and the
    // bolus then crosses the boundary again during the episode.
    let s = Scene::default();
    let at_edge = scene(&[&format!("bolus_z0={}", s.ring_z(19))]);
    let at_zero = scene(&[&format!("bolus_z0={}", s.ring_z(0))]);
    let reference = window_episode(&s, Window::HUMAN);
    for other in [at_edge, at_zero] {
        let d = max_abs_diff(&reference, &window_episode(&other, Window::HUMAN));
        assert!(d < 1e-10, "bolus_z0 {}: per-step dz differs by {d:e}", other.bolus_z0);
    }
    assert!(reference.iter().sum::<f64>() > s.length, "the bolus should go round the tube once");
}

#[test]
fn a_bolus_narrower_than_the_lumen_fires_no_neuron() {
    let s = scene(&["bolus_diameter=1.2"]);
    let mut plant = Oesophagus::new(&s).unwrap();
    assert_eq!(plant.sense(), SensorWord::NONE);
    assert_eq!(plant.step(ActuatorWord::RELAXED).unwrap().sensor, SensorWord::NONE);
}
