//! The force terms on the membrane and the bolus, one file a term (as LAMMPS
//! keeps one class a pair style or fix): adding a force never touches the
//! integrators, which only call [`Oesophagus::add_active_forces`].

mod contact;
mod contraction;
mod pairs;
mod tether;

pub(super) use tether::{Rotation, Tethers};

use super::Oesophagus;
use nalgebra::Vector3;

impl Oesophagus {
    /// Contraction of the rings in the actuator word and contact, added to
    /// the force columns (which hold the tether forces or nothing, see
    /// [`Tethers`]); each term only where the scene has it.
    /// `V`: the lanes of the step's build ([`super::lanes`]).
    #[inline(always)]
    pub(super) fn add_active_forces<V: super::lanes::Lanes>(&mut self) {
        for bead in &mut self.bodies.beads {
            bead.body.f = Vector3::zeros();
        }
        if self.scene.f_c > 0.0 {
            self.add_held_contraction::<V>();
        }
        if self.scene.k_n > 0.0 {
            // Every bead's damping is m_eff gamma_n: zero for all or for none.
            if self.bodies.beads[0].hertz.damping > 0.0 {
                self.add_contact::<true, V>();
            } else {
                self.add_contact::<false, V>();
            }
        }
        if self.bodies.interact() {
            if self.scene.gamma_n > 0.0 {
                self.bodies.add_forces::<true>(self.scene.length);
            } else {
                self.bodies.add_forces::<false>(self.scene.length);
            }
        }
    }
}

/// Counters of force-kernel invocations, for the test that a scene pays
/// only for the terms it has (compiled only into the crate's unit tests).
#[cfg(test)]
pub(super) mod counters {
    use std::cell::Cell;
    thread_local! {
        pub static CONTRACTION: Cell<u64> = const { Cell::new(0) };
        pub static CONTACT_DAMPED: Cell<u64> = const { Cell::new(0) };
        pub static CONTACT_UNDAMPED: Cell<u64> = const { Cell::new(0) };
    }
    pub fn bump(c: &'static std::thread::LocalKey<Cell<u64>>) {
        c.with(|c| c.set(c.get() + 1));
    }
    pub fn read() -> (u64, u64, u64) {
        (CONTRACTION.with(Cell::get), CONTACT_DAMPED.with(Cell::get), CONTACT_UNDAMPED.with(Cell::get))
    }
}

#[cfg(test)]
mod tests {
    use super::super::Oesophagus;
    use super::counters;
    use crate::Scene;
    use controller::Window;

    /// Kernel invocations over 50 steps of the human window on `overrides`.
    fn kernels(overrides: &[&str]) -> (u64, u64, u64) {
        let scene = overrides.iter().fold(Scene::default(), |s, o| s.with_override(o).unwrap());
        let before = counters::read();
        let mut plant = Oesophagus::new(&scene).unwrap();
        let mut sensor = plant.sense();
        for _ in 0..50 {
            sensor = plant.step(Window::HUMAN.actuate(sensor, scene.rings)).unwrap().sensor;
        }
        let after = counters::read();
        (after.0 - before.0, after.1 - before.1, after.2 - before.2)
    }

    /// The contact search stays bounded on a state that is blowing up
    /// (found by fuzzing: an infinite offset once made the ring range wrap
    /// to 2^64 rings), and is the whole period, once, for a huge reach.
    #[test]
    fn contact_search_is_bounded_for_any_state() {
        // Rings in a range, counted without walking it (i128: cannot wrap).
        let len =
            |r: std::ops::RangeInclusive<i64>| (i128::from(*r.end()) - i128::from(*r.start()) + 1).max(0);
        let mut plant = Oesophagus::new(&Scene::default()).unwrap();
        let rings = i128::from(plant.scene.rings);
        let normal = len(plant.rings_in_reach(0));
        assert!((5..20).contains(&normal), "{normal} rings in reach");
        plant.max_axial_offset = f64::INFINITY;
        assert_eq!(len(plant.rings_in_reach(0)), 0);
        plant.max_axial_offset = 1e300;
        assert_eq!(len(plant.rings_in_reach(0)), rings);
        plant.max_axial_offset = 0.0;
        plant.bodies.beads[0].body.x.z = f64::NAN;
        assert_eq!(len(plant.rings_in_reach(0)), 0);
        plant.bodies.beads[0].body.x.z = 1e17;
        assert!(len(plant.rings_in_reach(0)) <= rings);
    }

    /// A scene without contraction, damping or contact never evaluates that
    /// term: counted per kernel invocation (counters exist only in this
    /// test build), not timed.
    #[test]
    fn terms_a_scene_lacks_are_never_evaluated() {
        let (contraction, damped, undamped) = kernels(&[]);
        assert!(contraction >= 50 && damped >= 50 && undamped == 0, "{contraction} {damped} {undamped}");
        let (contraction, damped, undamped) = kernels(&["f_c=0"]);
        assert_eq!(contraction, 0);
        assert!(damped > 0 && undamped == 0);
        let (contraction, damped, undamped) = kernels(&["gamma_n=0"]);
        assert!(contraction > 0 && damped == 0 && undamped > 0);
        let (contraction, damped, undamped) = kernels(&["k_n=0"]);
        assert_eq!((damped, undamped), (0, 0), "contact evaluated without contact");
        // Without contact the bolus never fires a neuron, so the window contracts nothing either.
        assert_eq!(contraction, 0);
        let (contraction, damped, undamped) = kernels(&["k_n=0", "f_c=0", "gamma_n=0"]);
        assert_eq!((contraction, damped, undamped), (0, 0, 0));
    }
}
