//! Helpers shared by the plant's integration tests (`mod common;` in each).

use controller::{ActuatorWord, Window};
use plant::{Energy, Oesophagus};

/// Drives `plant` with the human window for `drive` steps, then releases every
/// ring for `release` steps, and returns the spread of the total energy over the
/// released steps ((max - min) / E0) and the energy E0 at the release. Without
/// damping Verlet keeps the spread at O(h^2): the energy tests bound it.
pub fn released_energy_spread(plant: &mut Oesophagus, drive: usize, release: usize) -> (f64, Energy) {
    let rings = plant.scene().rings;
    let mut sensor = plant.sense();
    for _ in 0..drive {
        sensor = plant.step(Window::HUMAN.actuate(sensor, rings)).unwrap().sensor;
    }
    let e0 = plant.energy();
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for _ in 0..release {
        plant.step(ActuatorWord::RELAXED).unwrap();
        let e = plant.energy().total();
        lo = lo.min(e);
        hi = hi.max(e);
    }
    ((hi - lo) / e0.total(), e0)
}
