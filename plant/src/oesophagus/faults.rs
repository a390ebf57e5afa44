//! The scene's `faults` as the step applies them, compiled at each
//! episode's start (a family may draw them per episode). A healthy tube
//! has none of it: no pinned readings, no per-ring muscle shares, and the
//! sensing and contraction run as without faults.

use crate::scene::{Neuron, Scene};

/// The rings whose neuron is faulty. A fault pins the neuron's reading
/// before the sensing rule reads it: a silent neuron reads `-inf` (it never
/// fires, and as a neighbour it decides no side or peak), a stuck one
/// `+inf` (it fires every step, and under `"max"` sensing it is the one
/// that fires). One rule for the native plant, the LAMMPS plant and the
/// window driver.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct NeuronFaults {
    silent: Vec<u32>,
    stuck: Vec<u32>,
}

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
        let rings = |kind| scene.faults.iter().filter(|f| f.neuron == Some(kind)).map(|f| f.ring).collect();
        NeuronFaults::new(rings(Neuron::Silent), rings(Neuron::Stuck))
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
    let mut shares: Option<Vec<f64>> = None;
    for fault in &scene.faults {
        if let Some(share) = fault.muscle {
            let all = shares.get_or_insert_with(|| vec![1.0; scene.rings as usize]);
            if let Some(ring) = all.get_mut(fault.ring as usize) {
                *ring *= share;
            }
        }
    }
    shares
}

#[cfg(test)]
mod tests {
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
        let shares = muscle_shares(&scene).unwrap();
        assert_eq!(shares[2], 0.25);
        assert!(shares.iter().enumerate().all(|(k, &s)| k == 2 || s == 1.0));
        assert!(muscle_shares(&Scene::default()).is_none());
        assert!(NeuronFaults::of(&Scene::default()).is_empty());
    }
}
