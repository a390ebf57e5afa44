//! The scene's `faults` as the step applies them, compiled at each
//! episode's start (a family may draw them per episode). A healthy tube
//! has none of it: no pinned readings, no per-ring muscle shares or tether
//! stiffnesses (those of `k_s` faults, [`crate::scene::tether_stiffness`],
//! compiled by the start), and the sensing, contraction and tethers run as
//! without faults.

#[cfg(test)]
use crate::scene::{stiffness_range, tether_stiffness};
use crate::scene::{Neuron, Scene};

/// The rings whose neuron is faulty. A fault pins the neuron's reading
/// before the sensing rule reads it: a silent neuron reads `-inf` (it never
/// fires, and as a neighbour it decides no side or peak), a stuck one
/// `+inf` (it fires every step, and under `"max"` sensing it is the one
/// that fires). One rule for the native plant, the LAMMPS plant and the
/// window driver.
#[derive(Debug, Default, PartialEq, Eq)]
pub struct NeuronFaults {
    silent: Vec<u32>,
    stuck: Vec<u32>,
}

clone_by_field!(NeuronFaults { silent, stuck });

impl NeuronFaults {
    /// A tube whose neurons are all healthy.
    pub const NONE: NeuronFaults = NeuronFaults { silent: Vec::new(), stuck: Vec::new() };

    /// Silent and stuck rings (sorted and deduplicated here).
    pub fn new(mut silent: Vec<u32>, mut stuck: Vec<u32>) -> NeuronFaults {
        for rings in [&mut silent, &mut stuck] {
            rings.sort_unstable();
            rings.dedup();
        }
        NeuronFaults { silent, stuck }
    }

    /// The neuron faults of `scene`'s `faults`.
    pub fn of(scene: &Scene) -> NeuronFaults {
        let mut faults = NeuronFaults::NONE;
        faults.set_of(scene);
        faults
    }

    /// Becomes [`Self::of`] `scene`, in its own buffers (an episode's start).
    pub fn set_of(&mut self, scene: &Scene) {
        for (rings, kind) in [(&mut self.silent, Neuron::Silent), (&mut self.stuck, Neuron::Stuck)] {
            rings.clear();
            rings.extend(scene.faults.iter().filter(|f| f.neuron == Some(kind)).map(|f| f.ring));
            rings.sort_unstable();
            rings.dedup();
        }
    }

    /// No neuron is faulty.
    pub fn is_empty(&self) -> bool {
        self.silent.is_empty() && self.stuck.is_empty()
    }

    /// The silent rings, in increasing order.
    pub fn silent(&self) -> &[u32] {
        &self.silent
    }

    /// The stuck rings, in increasing order.
    pub fn stuck(&self) -> &[u32] {
        &self.stuck
    }

    /// Ring `ring`'s pinned reading, if its neuron is faulty (stuck wins over silent, as in
    /// [`Self::pin`]).
    #[inline]
    pub fn pinned(&self, ring: u32) -> Option<f64> {
        if self.stuck.contains(&ring) {
            Some(f64::INFINITY)
        } else if self.silent.contains(&ring) {
            Some(f64::NEG_INFINITY)
        } else {
            None
        }
    }

    /// Every ring's reading from ring 0 on, of a tube of `rings` rings: its pinned one (as
    /// [`Self::pinned`]) or `measure(k)` for ring k; one walk along the sorted faults.
    pub fn readings<'a>(
        &'a self,
        rings: usize,
        measure: impl Fn(usize) -> f64 + 'a,
    ) -> impl Iterator<Item = f64> + 'a {
        let (mut silent, mut stuck) = (self.silent.iter().peekable(), self.stuck.iter().peekable());
        (0..rings).map(move |k| {
            let ring = k as u32;
            // Whether `ring` is in a list, each list's walk left at its first ring from `ring` on.
            let on = |list: &mut std::iter::Peekable<std::slice::Iter<'a, u32>>| {
                while list.next_if(|&&r| r < ring).is_some() {}
                list.peek() == Some(&&ring)
            };
            if on(&mut stuck) {
                f64::INFINITY
            } else if on(&mut silent) {
                f64::NEG_INFINITY
            } else {
                measure(k)
            }
        })
    }

    /// Pins the faulty neurons' readings in `displacements` (ring k's at index k).
    pub fn pin(&self, displacements: &mut [f64]) {
        let pinned = self.silent.iter().map(|&k| (k, f64::NEG_INFINITY));
        for (k, reading) in pinned.chain(self.stuck.iter().map(|&k| (k, f64::INFINITY))) {
            if let Some(d) = displacements.get_mut(k as usize) {
                *d = reading;
            }
        }
    }
}

/// Per ring, its muscle's share of `f_c` (muscle faults of one ring
/// multiply); `None` when every muscle is healthy.
pub(crate) fn muscle_shares(scene: &Scene) -> Option<Vec<f64>> {
    let mut shares = None;
    set_muscle_shares(scene, &mut shares);
    shares
}

/// [`muscle_shares`] of `scene` into `shares`, in its buffer when it has one (an episode's start).
pub(crate) fn set_muscle_shares(scene: &Scene, shares: &mut Option<Vec<f64>>) {
    let mut faults = scene.faults.iter().filter_map(|f| Some((f.ring, f.muscle?))).peekable();
    if faults.peek().is_none() {
        *shares = None;
        return;
    }
    let all = shares.get_or_insert_with(Vec::new);
    all.clear();
    all.resize(scene.rings as usize, 1.0);
    for (ring, share) in faults {
        if let Some(ring) = all.get_mut(ring as usize) {
            *ring *= share;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::state::Axis;
    use super::*;

    #[test]
    fn faults_pin_readings_and_shares_multiply() {
        let scene = Scene::default()
            .with_override(
                r#"faults=[{ ring = 3, neuron = "silent" }, { ring = 5, neuron = "stuck" }, { ring = 2, muscle = 0.5 }, { ring = 2, muscle = 0.5 }]"#,
            )
            .unwrap();
        let neurons = NeuronFaults::of(&scene);
        assert_eq!((neurons.silent(), neurons.stuck()), (&[3][..], &[5][..]));
        let mut d = vec![0.1; 8];
        neurons.pin(&mut d);
        assert_eq!(d[3], f64::NEG_INFINITY);
        assert_eq!(d[5], f64::INFINITY);
        assert_eq!(d[4], 0.1);
        // Ring by ring, as pinned in place; a ring both silent and stuck reads as stuck.
        let both = NeuronFaults::new(vec![1, 3, 6, 7], vec![0, 3, 7]);
        let measured = [0.5, 0.1, 0.2, 0.3, 0.4, 0.6, 0.7, 0.8, 0.9];
        let mut pinned = measured.to_vec();
        both.pin(&mut pinned);
        let read: Vec<f64> = both.readings(measured.len(), |k| measured[k]).collect();
        assert_eq!(read, pinned);
        assert!((0..9).all(|k| both.pinned(k).unwrap_or(measured[k as usize]) == pinned[k as usize]));
        let shares = muscle_shares(&scene).unwrap();
        assert_eq!(shares[2], 0.25);
        assert!(shares.iter().enumerate().all(|(k, &s)| k == 2 || s == 1.0));
        assert!(muscle_shares(&Scene::default()).is_none());
        assert!(NeuronFaults::of(&Scene::default()).is_empty());
    }

    /// The plant of `overrides` (no contact, no contraction, one substep)
    /// with every particle offset from its tether point by the same `d`,
    /// at rest, after one step: its force columns hold the tether forces at
    /// that offset (Verlet), and the step measured the offsets.
    fn offset_by(overrides: &[&str], d: [f64; 3]) -> super::super::Oesophagus {
        let scene = Scene::default()
            .with_overrides(&[&["k_n=0", "f_c=0", "substeps=1"][..], overrides].concat())
            .unwrap();
        let mut plant = super::super::Oesophagus::new(&scene).unwrap();
        for (c, axis) in [Axis::X, Axis::Y, Axis::Z].into_iter().enumerate() {
            let (x, a) = (&mut plant.x[axis], &plant.anchor[axis]);
            for (x, a) in x.iter_mut().zip(a) {
                *x = a + d[c];
            }
            plant.v[axis].fill(0.0);
            plant.f[axis].fill(0.0);
        }
        plant.kick_pending = false;
        plant.awake = super::super::RingSet::all(scene.rings);
        super::super::integrator::advance(&mut plant);
        plant
    }

    /// A `k_s = 3` fault on ring 12: its particles' tether forces are three
    /// times the healthy tube's at the same offset, every other ring's are
    /// the healthy ones bit for bit; the offsets measured for sensing are
    /// the same on every ring (the force is stiffer, the offset is not); the
    /// tether energy counts ring 12 three times. The exact-tether split's
    /// total force too.
    #[test]
    fn a_stiff_ring_pulls_with_its_factor_and_the_others_are_unchanged() {
        let d = [0.01, -0.02, 0.03];
        let stiff = ["faults=[{ ring = 12, k_s = 3.0 }]"];
        let (healthy, faulty) = (offset_by(&[], d), offset_by(&stiff, d));
        let n = healthy.scene.particles_per_ring as usize;
        for i in 0..healthy.f.len() {
            let (h, f) = (healthy.f.get(i), faulty.f.get(i));
            if i / n == 12 {
                assert!((f - 3.0 * h).norm() <= 1e-13 * h.norm(), "particle {i}: {f:?} vs 3 x {h:?}");
                assert!(h.norm() > 1.0, "a real force: {h:?}");
            } else {
                assert_eq!(f.map(f64::to_bits), h.map(f64::to_bits), "particle {i}");
            }
        }
        let (ho, fo) = (&healthy.ring_offset_sq, &faulty.ring_offset_sq);
        let d_sq = d.iter().map(|c| c * c).sum::<f64>();
        for (k, (&h, &f)) in ho.iter().zip(fo).enumerate() {
            assert!((f - d_sq).abs() <= 1e-9 * d_sq && (h - d_sq).abs() <= 1e-9 * d_sq, "ring {k}: {f} {h}");
        }
        assert!((faulty.max_axial_offset - healthy.max_axial_offset).abs() <= 1e-12);
        let (he, fe) = (healthy.energy().springs, faulty.energy().springs);
        let expected = he * (19.0 + 3.0) / 20.0;
        assert!((fe - expected).abs() <= 1e-12 * expected, "{fe} vs {expected}");
        // The split: the tether is the rotation's, and the total force its ring's k_s.
        let exact = |o: &[&str]| {
            let scene =
                Scene::default().with_overrides(&[&["integrator=tether_exact"][..], o].concat()).unwrap();
            super::super::Oesophagus::new(&scene).unwrap()
        };
        let mut plant = exact(&stiff);
        let offset = nalgebra::Vector3::from(d);
        for i in [0, 12 * n + 5] {
            let a = plant.anchor.get(i);
            for (c, axis) in [Axis::X, Axis::Y, Axis::Z].into_iter().enumerate() {
                plant.x[axis][i] = a[c] + d[c];
                plant.f[axis][i] = 0.0;
            }
            let k = if i / n == 12 { 300.0 } else { 100.0 };
            assert!((plant.total_force(i) + offset * k).norm() <= 1e-12, "particle {i}");
        }
        // Its flows: ring 12's is the stiffer tether's.
        if let super::super::forces::Tethers::Exact { per_ring: Some(flows), rotation, .. } = &plant.tethers {
            assert_eq!(flows[0].cos.to_bits(), rotation.cos.to_bits());
            let h = plant.scene.physics_dt();
            assert_eq!(flows[12].cos.to_bits(), (300.0f64.sqrt() * h).cos().to_bits());
        } else {
            panic!("exact tethers with per-ring flows");
        }
        assert!(matches!(exact(&[]).tethers, super::super::forces::Tethers::Exact { per_ring: None, .. }));
        assert!(healthy.stiffness.is_none() && faulty.stiffness.is_some());
    }

    #[test]
    fn stiffness_factors_multiply_per_ring() {
        let scene = Scene::default()
            .with_override(
                "faults=[{ ring = 12, k_s = 3.0 }, { ring = 12, k_s = 2.0 }, { ring = 4, k_s = 0.5 }]",
            )
            .unwrap();
        let k = tether_stiffness(&scene).unwrap();
        assert_eq!((k[12], k[4], k[0]), (600.0, 50.0, 100.0));
        assert_eq!(stiffness_range(&scene), (50.0, 600.0));
        assert!(tether_stiffness(&Scene::default()).is_none());
        assert_eq!(stiffness_range(&Scene::default()), (100.0, 100.0));
        // Muscle and neuron faults leave the tethers alone.
        let muscle = Scene::default().with_override("faults=[{ ring = 2, muscle = 0.5 }]").unwrap();
        assert!(tether_stiffness(&muscle).is_none());
    }
}
