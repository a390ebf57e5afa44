//! The check value of a greedy policy, so a host knows a firmware holds its table.

use super::field::{Field, Writer};
use super::framing::CRC;
use crate::state::StateSpace;
use crate::window::Window;

/// A check value of a greedy policy: CRC-16 of the space's wire bytes (as
/// in `Setup`) and the greedy window index of every row in order. A host
/// compares it with a firmware's [`super::Message::Ready`] to know the
/// firmware holds its table.
pub fn fingerprint(space: &StateSpace, windows: impl Iterator<Item = Window>) -> u16 {
    let mut bytes = [0u8; <StateSpace as Field>::LEN];
    space.put(&mut Writer::new(&mut bytes));
    let mut digest = CRC.digest();
    digest.update(&bytes);
    for w in windows {
        // Window indices are below 32.
        digest.update(&[w.index() as u8]);
    }
    digest.finalize()
}
