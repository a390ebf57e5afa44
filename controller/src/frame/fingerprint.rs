//! The check value of a greedy policy, so a host knows a firmware holds its table.

use super::field::{Field, Writer};
use super::framing::CRC;
use crate::local::{Muscle, Topology};
use crate::state::StateSpace;
use crate::table::Action;
use crate::window::Window;

/// A check value of a central greedy policy: CRC-16 of the space's wire
/// bytes (as in `Setup`) and the greedy window index of every row in order.
/// A host compares it with a firmware's [`super::Message::Ready`] to know
/// the firmware holds its table.
pub fn fingerprint(space: &StateSpace, windows: impl Iterator<Item = Window>) -> u16 {
    digest(space, None, windows)
}

/// The check value of a local greedy policy: as [`fingerprint`], over the
/// space the node table was trained on, then the topology byte, then the
/// greedy muscle of every node row (so no central policy shares it).
pub fn node_fingerprint(space: &StateSpace, muscles: impl Iterator<Item = Muscle>) -> u16 {
    digest(space, Some(Topology::Local), muscles)
}

fn digest<A: Action>(
    space: &StateSpace,
    topology: Option<Topology>,
    actions: impl Iterator<Item = A>,
) -> u16 {
    let mut bytes = [0u8; <StateSpace as Field>::LEN];
    space.put(&mut Writer::new(&mut bytes));
    let mut digest = CRC.digest();
    digest.update(&bytes);
    if let Some(t) = topology {
        digest.update(&[t as u8]);
    }
    for a in actions {
        // Action indices are below 32.
        digest.update(&[a.index() as u8]);
    }
    digest.finalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fingerprint_tells_policies_apart() {
        let space = StateSpace::paper(20).unwrap();
        let a = fingerprint(&space, (0..21).map(|_| Window::HUMAN));
        let b = fingerprint(&space, (0..21).map(|i| if i == 7 { Window::default() } else { Window::HUMAN }));
        let c = fingerprint(&StateSpace::paper(19).unwrap(), (0..21).map(|_| Window::HUMAN));
        assert!(a != b && a != c);
        // A node table's fingerprint is not a central one's with the same action indices.
        let muscles = (0..21).map(|i| Muscle::from_bool(i % 2 == 1));
        let windows = (0..21).map(|i| Window::from_index(i % 2).unwrap());
        assert_ne!(node_fingerprint(&space, muscles), fingerprint(&space, windows));
    }
}
