//! The neuron layer on the plant side: each ring's mean outward radial
//! displacement, and the sensor word of the rings that fire (by the scene's
//! `sensing`), each with the side of its bulging neighbour for a scene with
//! `sensor = "side"`. Faulty neurons ([`NeuronFaults`]) have their
//! readings pinned before the rule reads them.

use super::{NeuronFaults, Oesophagus};
use crate::scene::{Sensing, Sensor};
use controller::{SensorWord, Side};

/// The ring with the largest mean outward displacement fires, if that
/// displacement is above `threshold`; otherwise no neuron fires. Ties go to
/// the lowest ring index.
pub fn firing_ring(displacements: impl IntoIterator<Item = f64>, threshold: f64) -> SensorWord {
    let mut firing = Firing::new(threshold);
    for (k, d) in displacements.into_iter().enumerate() {
        firing.offer(k, d);
    }
    firing.word()
}

/// The rule of [`firing_ring`] as a running choice, for a caller that
/// offers only some rings (in increasing ring order).
#[derive(Clone, Copy, Debug)]
struct Firing {
    threshold: f64,
    best: Option<(usize, f64)>,
}

impl Firing {
    fn new(threshold: f64) -> Firing {
        Firing { threshold, best: None }
    }

    /// Ring `k` has mean displacement `d`.
    #[inline(always)]
    fn offer(&mut self, k: usize, d: f64) {
        if d > self.threshold && self.best.is_none_or(|(_, b)| d > b) {
            self.best = Some((k, d));
        }
    }

    fn word(self) -> SensorWord {
        self.best.and_then(|(k, _)| SensorWord::firing(k as u32)).unwrap_or(SensorWord::NONE)
    }
}

/// The side-aware word of firing ring `ring` on a tube of `rings` rings,
/// from the mean displacement of ring `k` (`displacement(k)`): ahead when ring
/// `ring + 1` bulges more than ring `ring - 1` (mod `rings`), behind when it
/// bulges at most as much. The one rule of every plant's side sensor.
pub fn side_word(ring: usize, rings: u32, displacement: impl Fn(usize) -> f64) -> SensorWord {
    let side = side_of(ring, rings, displacement);
    SensorWord::firing_side(ring as u32, side, rings).unwrap_or(SensorWord::NONE)
}

/// The side of firing ring `ring` ([`side_word`]'s rule).
fn side_of(ring: usize, rings: u32, displacement: impl Fn(usize) -> f64) -> Side {
    let n = (rings as usize).max(1);
    let (behind, ahead) = (displacement((ring + n - 1) % n), displacement((ring + 1) % n));
    if ahead > behind {
        Side::Ahead
    } else {
        Side::Behind
    }
}

/// Whether ring `k`, displaced by `d`, fires under `"peaks"` or
/// `"threshold"` sensing with neighbours displaced `behind` (ring k - 1) and
/// `ahead` (k + 1). A peak is more displaced than the ring behind and at
/// least as much as the ring ahead, so a plateau of equal rings fires its
/// first ring only (ties to the lowest ring, as `"max"`). A neighbour within
/// the threshold may be passed as `-inf`: it cannot decide the comparison.
#[inline(always)]
fn fires(sensing: Sensing, behind: f64, d: f64, ahead: f64, threshold: f64) -> bool {
    d > threshold && (sensing != Sensing::Peaks || (d > behind && d >= ahead))
}

/// The sensor word of `sensor` kind and `sensing` rule from every ring's
/// mean displacement (a plant that measures them all, as the LAMMPS plant
/// does), the readings of the faulty `neurons` pinned first.
pub fn sensor_word(
    displacements: &[f64],
    threshold: f64,
    sensor: Sensor,
    sensing: Sensing,
    neurons: &NeuronFaults,
) -> SensorWord {
    let measured = |k: usize| displacements.get(k).copied().unwrap_or(0.0);
    word_of(displacements.len(), measured, neurons, threshold, sensor, sensing)
}

/// [`sensor_word`] of a tube of `rings` rings whose ring `k` measures `measure(k)`, the faulty
/// `neurons` pinned: each reading taken when the rule needs it (once a ring for `"max"` and
/// `"threshold"`, the neighbours' too for `"peaks"`, the firing ring's neighbours for a side
/// sensor).
fn word_of(
    rings: usize,
    measure: impl Fn(usize) -> f64,
    neurons: &NeuronFaults,
    threshold: f64,
    sensor: Sensor,
    sensing: Sensing,
) -> SensorWord {
    let at = |k: usize| neurons.pinned(k as u32).unwrap_or_else(|| measure(k));
    let n = rings;
    let rings = n as u32;
    if sensing == Sensing::Max {
        let word = firing_ring(neurons.readings(n, &measure), threshold);
        return match (sensor, word.ring()) {
            (Sensor::Side, Some(ring)) => side_word(ring as usize, rings, at),
            _ => word,
        };
    }
    let mut word = SensorWord::NONE;
    for (k, d) in neurons.readings(n, &measure).enumerate() {
        // Only peaks read the neighbours (`fires`).
        let (behind, ahead) = match sensing {
            Sensing::Peaks => (at((k + n - 1) % n), at((k + 1) % n)),
            _ => (0.0, 0.0),
        };
        if fires(sensing, behind, d, ahead, threshold) {
            let side = match sensor {
                Sensor::Side if rings >= 3 => side_of(k, rings, at),
                _ => Side::Behind,
            };
            word.set(k as u32, side);
        }
    }
    word
}

impl Oesophagus {
    /// The firing ring at the current state (what the neuron layer reports).
    ///
    /// A particle's outward radial displacement is at most its distance from
    /// its tether point, so a ring's mean displacement is at most the square
    /// root of its largest squared offset (kept by the tether pass; rounded
    /// up). A ring whose bound is within the threshold cannot fire, and once
    /// the ring with the largest bound is measured, a ring whose bound
    /// (plus a margin far above round-off) is below that displacement can
    /// neither win nor tie: neither is measured, and the firing ring is the
    /// one measuring every ring would find.
    pub fn sense(&self) -> SensorWord {
        let mut word = SensorWord::NONE;
        self.sense_into(&mut word);
        word
    }

    /// [`Self::sense`] into `word` in place: only its words in use are cleared and rewritten.
    pub fn sense_into(&self, word: &mut SensorWord) {
        if !self.neurons.is_empty() {
            // A faulty tube measures every ring: a pinned reading breaks the bounds' pruning.
            let (threshold, sensor, sensing) =
                (self.scene.sensor_threshold, self.scene.sensor, self.scene.sensing);
            let n = self.scene.particles_per_ring as usize;
            let measure = |k: usize| self.mean_radial_displacement(k * n..(k + 1) * n);
            *word = word_of(self.scene.rings as usize, measure, &self.neurons, threshold, sensor, sensing);
            return;
        }
        word.clear();
        match self.scene.sensing {
            Sensing::Max => self.sense_max(word),
            sensing => self.sense_each(sensing, word),
        }
    }

    /// `"max"` sensing: the pruned search for the one firing ring ([`Self::sense`]).
    fn sense_max(&self, word: &mut SensorWord) {
        let threshold = self.scene.sensor_threshold;
        let floor = threshold * threshold;
        // One plain pass over the rings' bounds (no iterator chain: this runs
        // every control step): the widest ring (the first of the largest
        // bounds above the floor), and the largest bound of the others.
        let (mut widest, mut best, mut second) = (None, floor, floor);
        for (k, &offset_sq) in self.ring_offset_sq.iter().enumerate() {
            if offset_sq > best {
                (widest, best, second) = (Some(k), offset_sq, best);
            } else if offset_sq > second {
                second = offset_sq;
            }
        }
        let Some(widest) = widest else {
            return;
        };
        let n = self.scene.particles_per_ring as usize;
        let ring = |k: usize| k * n..(k + 1) * n;
        let to_beat = self.mean_radial_displacement(ring(widest));
        // A ring not measured is offered as displacement 0: its bound says it
        // can neither pass the threshold nor beat the widest ring.
        let mut firing = Firing::new(threshold);
        // The test below is monotone in the bound: when the second largest
        // fails it, every other ring does, and only the widest is offered
        // (the others' 0 is within the threshold, which is not negative).
        if second > floor && second.sqrt() + 1e-9 >= to_beat {
            for (k, &offset_sq) in self.ring_offset_sq.iter().enumerate() {
                if k == widest {
                    firing.offer(k, to_beat);
                } else if offset_sq > floor && offset_sq.sqrt() + 1e-9 >= to_beat {
                    firing.offer(k, self.mean_radial_displacement(ring(k)));
                } else {
                    firing.offer(k, 0.0);
                }
            }
        } else {
            firing.offer(widest, to_beat);
        }
        // The word is built in place (it is a few hundred bytes: no copies on this path).
        if let Some((ring, _)) = firing.best {
            let side = match self.scene.sensor {
                Sensor::Side => self.side(ring),
                Sensor::Firing => Some(Side::Behind),
            };
            if let Some(side) = side {
                word.set(ring as u32, side);
            }
        }
    }

    /// `"peaks"` and `"threshold"` sensing, pruned as `"max"` is: a ring
    /// whose bound is within the threshold cannot fire, and as a neighbour it
    /// is less displaced than any ring that can, so only the rings above the
    /// threshold by their bound are measured (and, for a side sensor, the
    /// neighbours of the firing ones): the rule [`sensor_word`] applies to every ring.
    fn sense_each(&self, sensing: Sensing, word: &mut SensorWord) {
        let threshold = self.scene.sensor_threshold;
        let floor = threshold * threshold;
        let n = self.ring_offset_sq.len();
        let particles = self.scene.particles_per_ring as usize;
        let exact = |k: usize| self.mean_radial_displacement(k * particles..(k + 1) * particles);
        let bounded = |k: usize| {
            if self.ring_offset_sq.get(k).is_some_and(|&b| b > floor) {
                exact(k)
            } else {
                f64::NEG_INFINITY
            }
        };
        for (k, &offset_sq) in self.ring_offset_sq.iter().enumerate() {
            if offset_sq <= floor {
                continue;
            }
            let (behind, ahead) = ((k + n - 1) % n, (k + 1) % n);
            let fired = match sensing {
                Sensing::Peaks => fires(sensing, bounded(behind), exact(k), bounded(ahead), threshold),
                _ => fires(sensing, 0.0, exact(k), 0.0, threshold),
            };
            if fired {
                let side = match self.scene.sensor {
                    Sensor::Side if n >= 3 => side_of(k, self.scene.rings, exact),
                    _ => Side::Behind,
                };
                word.set(k as u32, side);
            }
        }
    }

    /// The side of firing ring `ring` ([`side_word`]'s rule): ahead when
    /// ring `ring + 1` bulges more than ring `ring - 1` (mod the ring count),
    /// behind when it bulges at most as much (as when measured exactly
    /// symmetric); `None` on a tube too short for sides, where a side
    /// sensor's word says nothing ([`SensorWord::firing_side`]).
    fn side(&self, ring: usize) -> Option<Side> {
        let n = self.scene.particles_per_ring as usize;
        (self.scene.rings >= 3)
            .then(|| side_of(ring, self.scene.rings, |k| self.mean_radial_displacement(k * n..(k + 1) * n)))
    }

    /// Mean outward radial displacement of each ring's particles.
    pub fn ring_displacements(&self) -> Vec<f64> {
        self.rings().map(|ring| self.mean_radial_displacement(ring)).collect()
    }

    /// The mean of the particles' radial displacements, summed one after
    /// the other in particle order, exactly as `Iterator::sum` does (from
    /// -0.0): lanes would change the round-off. Only the displacements
    /// themselves are computed a block at a time, where the square roots
    /// vectorize.
    fn mean_radial_displacement(&self, ring: std::ops::Range<usize>) -> f64 {
        const BLOCK: usize = 8;
        let radius = self.scene.radius;
        let (x, y) = (&self.x.x[ring.clone()], &self.x.y[ring.clone()]);
        let radial = |x: f64, y: f64| (x * x + y * y).sqrt() - radius;
        let (blocks_x, blocks_y) = (x.chunks_exact(BLOCK), y.chunks_exact(BLOCK));
        let (rest_x, rest_y) = (blocks_x.remainder(), blocks_y.remainder());
        let mut sum = -0.0;
        for (bx, by) in blocks_x.zip(blocks_y) {
            let d: [f64; BLOCK] = std::array::from_fn(|i| radial(bx[i], by[i]));
            for d in d {
                sum += d;
            }
        }
        for (&x, &y) in rest_x.iter().zip(rest_y) {
            sum += radial(x, y);
        }
        sum / ring.len() as f64
    }

    /// Index ranges of the rings' particles, ring 0 first.
    fn rings(&self) -> impl Iterator<Item = std::ops::Range<usize>> + use<> {
        let n = self.scene.particles_per_ring as usize;
        (0..self.scene.rings as usize).map(move |k| k * n..(k + 1) * n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_largest_displacement_above_threshold_fires() {
        assert_eq!(firing_ring([0.0, 0.2, 0.3, 0.1], 0.05).ring(), Some(2));
        assert_eq!(firing_ring([0.0, 0.04, 0.01], 0.05), SensorWord::NONE);
        assert_eq!(firing_ring([0.2, 0.2], 0.05).ring(), Some(0));
        assert_eq!(firing_ring([], 0.0), SensorWord::NONE);
    }

    /// Sensing with pruned rings fires the ring that measuring every ring
    /// would (the largest mean displacement above the threshold, ties to the
    /// lowest ring), at every step of episodes with and without contraction.
    #[test]
    fn pruned_sensing_fires_as_measuring_every_ring() {
        for overrides in [&[][..], &["f_c=0"][..], &["sensor_threshold=0.001"][..]] {
            let scene = overrides.iter().fold(crate::Scene::default(), |s, o| s.with_override(o).unwrap());
            let mut plant = Oesophagus::new(&scene).unwrap();
            let mut fired = 0;
            for _ in 0..scene.steps {
                let sensor = plant.sense();
                let every = firing_ring(plant.ring_displacements(), scene.sensor_threshold);
                assert_eq!(sensor, every, "{overrides:?} at step {}", plant.steps_done());
                fired += usize::from(sensor != SensorWord::NONE);
                plant.step(controller::Window::HUMAN.actuate(sensor, scene.rings)).unwrap();
            }
            assert!(fired > 0, "{overrides:?}: no ring ever fired");
        }
    }

    /// `"peaks"` and `"threshold"` sensing, pruned, fire the rings (with
    /// their sides) that the rule over every ring's displacement fires
    /// ([`sensor_word`], the LAMMPS plant's), at every step of episodes with
    /// and without contraction, of one- and side sensors; `"threshold"` fires
    /// several neighbours at once, `"peaks"` one per bulge.
    #[test]
    fn pruned_peaks_and_threshold_fire_as_measuring_every_ring() {
        for sensing in ["peaks", "threshold"] {
            let (mut most, mut most_default) = (0, 0);
            for overrides in
                [&[][..], &["f_c=0"], &["sensor_threshold=0.001"], &["sensor=side", "bolus_diameter=3"]]
            {
                let scene = overrides
                    .iter()
                    .chain(&[&*format!("sensing={sensing}")])
                    .fold(crate::Scene::default(), |s, o| s.with_override(o).unwrap());
                let mut plant = Oesophagus::new(&scene).unwrap();
                for _ in 0..scene.steps {
                    let sensor = plant.sense();
                    let d = plant.ring_displacements();
                    let every = sensor_word(
                        &d,
                        scene.sensor_threshold,
                        scene.sensor,
                        scene.sensing,
                        &NeuronFaults::NONE,
                    );
                    assert_eq!(sensor, every, "{sensing} {overrides:?} at step {}", plant.steps_done());
                    for ring in sensor.rings() {
                        assert!(d[ring as usize] > scene.sensor_threshold);
                    }
                    most = most.max(sensor.count());
                    if overrides.is_empty() {
                        most_default = most_default.max(sensor.count());
                    }
                    plant.step(controller::Window::HUMAN.actuate(sensor, scene.rings)).unwrap();
                }
            }
            let want = if sensing == "threshold" { 3 } else { 1 };
            assert!(most >= want, "{sensing}: at most {most} neurons fired at once");
            // (Under the human window around every firing ring, released rings of the
            // undamped membrane swing out past the threshold too: "peaks" then fires
            // up to 6 at once on the paper's scene, not just the bolus's ring.)
            assert!(most_default >= want, "{sensing}: {most_default} on the paper's scene");
        }
        // Every rule on hand-made displacements: a plateau fires its first ring, peaks wrap round.
        let d = [0.3, 0.0, 0.2, 0.2, 0.1, 0.0, 0.4];
        let fired = |sensing| {
            sensor_word(&d, 0.05, Sensor::Firing, sensing, &NeuronFaults::NONE).rings().collect::<Vec<_>>()
        };
        assert_eq!(fired(Sensing::Max), [6]);
        assert_eq!(fired(Sensing::Peaks), [2, 6]);
        assert_eq!(fired(Sensing::Threshold), [0, 2, 3, 4, 6]);
        let sides = sensor_word(&d, 0.05, Sensor::Side, Sensing::Threshold, &NeuronFaults::NONE);
        assert_eq!(sides.side_of(0), Some(Side::Behind), "ring 6 behind bulges more than ring 1 ahead");
        assert_eq!(sides.side_of(2), Some(Side::Ahead));
        assert_eq!(sides.side_of(3), Some(Side::Behind));
    }

    /// A side sensor reports the firing ring of the one-bit sensor, with the
    /// next ring's bit exactly when that ring bulges more than the previous
    /// one; over an episode both sides occur and the bolus travels as with
    /// the one-bit sensor (the window is placed by the firing ring alone).
    #[test]
    fn side_sensing_adds_the_bulging_neighbour() {
        let firing = crate::Scene::default();
        let side = firing.with_override("sensor=side").unwrap();
        let (mut a, mut b) = (Oesophagus::new(&firing).unwrap(), Oesophagus::new(&side).unwrap());
        let mut ahead = 0;
        for _ in 0..firing.steps {
            let (one, two) = (a.sense(), b.sense());
            assert_eq!(one.ring(), two.ring(), "at step {}", a.steps_done());
            let d = b.ring_displacements();
            let ring = two.ring().unwrap() as usize;
            let rings = d.len();
            let want_ahead = d[(ring + 1) % rings] > d[(ring + rings - 1) % rings];
            assert_eq!(two.side() == Some(Side::Ahead), want_ahead, "at step {}", a.steps_done());
            assert!(two.fits(side.rings));
            ahead += usize::from(want_ahead);
            let za = a.step(controller::Window::HUMAN.actuate(one, firing.rings)).unwrap().dz;
            let zb = b.step(controller::Window::HUMAN.actuate(two, side.rings)).unwrap().dz;
            assert_eq!(za.to_bits(), zb.to_bits());
        }
        assert!(ahead > 20 && ahead < firing.steps as usize - 20, "ahead in {ahead} steps");
    }

    /// The blocked displacement sum rounds exactly as the plain sequential
    /// sum (bit for bit), for ring sizes below, at and above the block.
    #[test]
    fn ring_displacements_are_the_sequential_mean() {
        for n in [3, 8, 24, 27] {
            let scene = crate::Scene::default().with_override(&format!("particles_per_ring={n}")).unwrap();
            let mut plant = Oesophagus::new(&scene).unwrap();
            let mut sensor = plant.sense();
            for _ in 0..30 {
                sensor = plant.step(controller::Window::HUMAN.actuate(sensor, scene.rings)).unwrap().sensor;
            }
            let x = plant.membrane_positions();
            let plain: Vec<f64> = x
                .chunks(n as usize)
                .map(|ring| {
                    ring.iter().map(|p| (p.x * p.x + p.y * p.y).sqrt() - scene.radius).sum::<f64>() / n as f64
                })
                .collect();
            let blocked = plant.ring_displacements();
            assert!(plain.iter().zip(&blocked).all(|(a, b)| a.to_bits() == b.to_bits()), "n = {n}");
        }
    }
}
