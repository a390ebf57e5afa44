//! The local controller: a node in every ring, as the enteric nervous system
//! wires it. Every node runs the same table; a node sees only the neurons
//! within the window's reach (two rings each way) and decides only its own
//! muscle, contract or relax.
//!
//! A node's state is which neurons in its reach fire (a 5-bit pattern,
//! written as a window is: ring `node - 2` first) with the dwell bucket and
//! side of the nearest of them (behind before ahead at equal distance). With
//! one firing neuron (the paper's `"max"` sensing) the five nodes around it
//! together express every window of a central shared space: node `n` with
//! the neuron at offset `d` = ring - node reads bit `2 - d` of the window
//! ([`NodePolicy::from_central`]). With several in reach the pattern tells
//! them apart (which is nearest, which ahead), so a node can learn which to
//! answer; the converted policy answers all of them (the union of the window
//! around each, the human rule applied to every bolus). A node with nothing
//! in reach relaxes and takes no decision (as a central "none" contracts
//! nothing), so a step costs in the firing neurons, not in the ring count.
//!
//! Rows do not depend on the ring count: a table trained on one tube runs on
//! any tube of at least [`WINDOW_LEN`] rings.

#[cfg(feature = "learning")]
mod learner;
mod policy;
mod reach;

#[cfg(feature = "learning")]
pub use learner::NodeLearner;
pub use policy::{greedy_muscles, NodePolicy};

use crate::bus::Side;
use crate::state::{StateSpace, MAX_DWELL_BUCKETS};
use crate::table::Action;
use crate::window::{Window, WINDOW_LEN};

/// A node's action: its own ring's muscle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Muscle {
    /// Column 0 (ties go to it, so an untrained row relaxes).
    #[default]
    Relax,
    /// Column 1.
    Contract,
}

impl Muscle {
    /// Actions per node row.
    pub const COUNT: usize = 2;
    /// Both, in column order.
    pub const ALL: [Muscle; Muscle::COUNT] = [Muscle::Relax, Muscle::Contract];

    /// The action of column `index`, `None` past the last.
    pub const fn from_index(index: usize) -> Option<Muscle> {
        match index {
            0 => Some(Muscle::Relax),
            1 => Some(Muscle::Contract),
            _ => None,
        }
    }

    /// `Contract` when `on`.
    pub const fn from_bool(on: bool) -> Muscle {
        if on {
            Muscle::Contract
        } else {
            Muscle::Relax
        }
    }

    /// Whether the muscle contracts.
    pub const fn contracts(self) -> bool {
        matches!(self, Muscle::Contract)
    }

    /// "relax" or "contract".
    pub const fn name(self) -> &'static str {
        match self {
            Muscle::Relax => "relax",
            Muscle::Contract => "contract",
        }
    }
}

impl Action for Muscle {
    fn index(self) -> usize {
        self as usize
    }
}

/// Where a controller decides, as `Setup` names it: one table for the whole
/// tube (a window around the firing neuron), or a node in every ring.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u8)]
pub enum Topology {
    /// One table, one window (wire byte 0: the byte `Setup` reserved before).
    #[default]
    Central = 0,
    /// A node in every ring on one node table (wire byte 1).
    Local = 1,
}

impl Topology {
    /// From the wire byte; `None` for another.
    pub const fn from_u8(byte: u8) -> Option<Topology> {
        match byte {
            0 => Some(Topology::Central),
            1 => Some(Topology::Local),
            _ => None,
        }
    }
}

/// Rings a node sees each way: the window's half-width.
pub const REACH: u32 = WINDOW_LEN / 2;
/// Offsets a firing neuron can have from a node: `-REACH ..= REACH`.
const OFFSETS: usize = WINDOW_LEN as usize;
/// Firing patterns a node in reach can see: every nonzero 5-bit pattern.
const PATTERNS: usize = (1 << OFFSETS) - 1;
/// The most rows a node space has: 31 patterns x 2 sides x 8 buckets + "none".
pub const MAX_NODE_ROWS: usize = PATTERNS * 2 * MAX_DWELL_BUCKETS + 1;

/// One decoded node state, for names and for looking rows up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum NodeState {
    /// No neuron fires in reach.
    None,
    /// Some neurons fire in reach.
    Near {
        /// Which: bit `k` is ring `node - 2 + k` (nonzero).
        pattern: u8,
        /// The nearest one's dwell bucket, 0 = just started firing.
        bucket: u8,
        /// The nearest one's side (`None` in a space without side rows).
        side: Option<Side>,
    },
}

impl NodeState {
    /// The nearest firing neuron's offset from the node (`-2 ..= 2`; 0 for "none").
    pub const fn nearest(&self) -> i32 {
        match *self {
            NodeState::None => 0,
            NodeState::Near { pattern, .. } => nearest_of(pattern as u32),
        }
    }
}

/// The nearest offset of a nonzero pattern, behind first at equal distance.
pub(crate) const fn nearest_of(pattern: u32) -> i32 {
    let mut rest: &[i32] = &NEAREST_FIRST;
    while let [offset, tail @ ..] = rest {
        if (pattern >> (*offset + REACH as i32)) & 1 == 1 {
            return *offset;
        }
        rest = tail;
    }
    0
}

/// [`nearest_of`] of every 5-bit pattern, computed at compile time: a step
/// looks the nearest up instead of scanning the reach.
const NEAREST: [i8; 1 << OFFSETS] = {
    let mut table = [0i8; 1 << OFFSETS];
    let (mut slots, mut pattern): (&mut [i8], u32) = (&mut table, 0);
    while let [slot, rest @ ..] = slots {
        *slot = nearest_of(pattern) as i8;
        (slots, pattern) = (rest, pattern + 1);
    }
    table
};

/// [`nearest_of`] by lookup (a pattern's bits past the reach are ignored).
#[inline(always)]
pub(crate) fn nearest_in(pattern: u32) -> i32 {
    NEAREST.get((pattern & PATTERNS as u32) as usize).map_or(0, |&o| i32::from(o))
}

/// The offsets from the nearest on: the order a node looks at its reach in.
pub(crate) const NEAREST_FIRST: [i32; OFFSETS] = [0, -1, 1, -2, 2];

impl core::fmt::Display for NodeState {
    /// "none", or "reach 01000 dwell 0 ahead" (the pattern as a window is
    /// written, ring node-2 first; no side in a space without side rows):
    /// stable JSON keys.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let NodeState::Near { pattern, bucket, side } = *self else {
            return f.write_str("none");
        };
        f.write_str("reach ")?;
        for k in 0..OFFSETS {
            f.write_str(if (pattern >> k) & 1 == 1 { "1" } else { "0" })?;
        }
        write!(f, " dwell {bucket}")?;
        if let Some(side) = side {
            write!(f, " {}", side.name())?;
        }
        Ok(())
    }
}

/// The node states of a local controller: those of a central shared space
/// (its dwell edges and side rows), seen from a node.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct NodeSpace {
    central: StateSpace,
}

impl NodeSpace {
    /// The nodes of `central`, a shared space (rows that do not depend on the
    /// ring), on its tube; `None` for a space with rows per ring or a tube of
    /// under [`WINDOW_LEN`] rings (a node's reach would meet itself).
    pub const fn new(central: StateSpace) -> Option<NodeSpace> {
        if central.is_shared() && central.rings() >= WINDOW_LEN {
            Some(NodeSpace { central })
        } else {
            None
        }
    }

    /// The central space the nodes read (its edges, side and tube).
    pub const fn central(&self) -> &StateSpace {
        &self.central
    }

    /// Rings on the tube.
    pub const fn rings(&self) -> u32 {
        self.central.rings()
    }

    /// The same nodes on a tube of `rings` rings (`None` below [`WINDOW_LEN`]
    /// or past the bus): rows, and so tables, carry over unchanged.
    pub const fn on(&self, rings: u32) -> Option<NodeSpace> {
        match self.central.on(rings) {
            Some(central) => NodeSpace::new(central),
            None => None,
        }
    }

    const fn sides(&self) -> usize {
        if self.central.has_side() {
            2
        } else {
            1
        }
    }

    /// Table rows: `31 x sides x buckets + 1` (125 for the default
    /// behind/ahead x dwell 1-31/32+).
    pub const fn count(&self) -> usize {
        PATTERNS * self.sides() * self.central.buckets() + 1
    }

    /// The row of "none", the last one.
    pub const fn none_index(&self) -> usize {
        self.count() - 1
    }

    /// The row of a node that sees `pattern` fire in its reach (bit `k`: ring
    /// `node - 2 + k`; 0 is "none"), its nearest in dwell `bucket` and on
    /// `side` (ignored without side rows); `None` out of range.
    pub const fn row(&self, pattern: u32, bucket: usize, side: Side) -> Option<usize> {
        if pattern == 0 {
            return Some(self.none_index());
        }
        if pattern > PATTERNS as u32 || bucket >= self.central.buckets() {
            return None;
        }
        let s = if self.central.has_side() && matches!(side, Side::Ahead) { 1 } else { 0 };
        Some(((pattern as usize - 1) * self.sides() + s) * self.central.buckets() + bucket)
    }

    /// The state in row `index`, `None` past the last row.
    pub const fn decode(&self, index: usize) -> Option<NodeState> {
        if index == self.none_index() {
            return Some(NodeState::None);
        } else if index > self.none_index() {
            return None;
        }
        let buckets = self.central.buckets();
        let bucket = index % buckets;
        let rest = index / buckets;
        let (s, pattern) = (rest % self.sides(), rest / self.sides() + 1);
        let side = match (self.central.has_side(), s) {
            (false, _) => None,
            (true, 0) => Some(Side::Behind),
            (true, _) => Some(Side::Ahead),
        };
        Some(NodeState::Near { pattern: pattern as u8, bucket: bucket as u8, side })
    }

    /// The central row of a node row's nearest neuron (its bucket and side)
    /// and the pattern of firing neurons; `None` for "none". A node answers
    /// the neuron at offset `d` with bit `2 - d` of that row's window.
    pub const fn central_row(&self, index: usize) -> Option<(usize, u32)> {
        match self.decode(index) {
            Some(NodeState::Near { pattern, bucket, side }) => {
                let ahead = matches!(side, Some(Side::Ahead));
                let row = bucket as usize + if ahead { self.central.buckets() } else { 0 };
                Some((row, pattern as u32))
            }
            _ => None,
        }
    }
}

impl<V: crate::value::QValue, const S: usize> crate::table::QTable<V, S, { Muscle::COUNT }> {
    /// The greedy muscle of node row `state` (ties relax), as [`crate::QTable::greedy`] gives a
    /// central row's window; `None` past the last row.
    pub fn greedy_muscle(&self, state: usize) -> Option<Muscle> {
        self.greedy_index(state).and_then(Muscle::from_index)
    }
}

impl NodeSpace {
    /// What node row `row` does under the central policy `windows` (the window of each row of
    /// [`NodeSpace::central`]): contract iff the window of its nearest neuron's row, placed
    /// around any neuron of its reach, covers the node (bit `2 - d` for the neuron at offset
    /// d). "none" relaxes. `None` if `windows` is short of the row.
    pub fn central_muscle(&self, row: usize, windows: &[Window]) -> Option<Muscle> {
        let Some((central, pattern)) = self.central_row(row) else {
            return Some(Muscle::Relax);
        };
        let window = windows.get(central)?;
        // Bit k of the pattern is offset k - 2, answered by window bit 4 - k.
        let answered = (0..WINDOW_LEN).any(|k| (pattern >> k) & 1 == 1 && window.bit(WINDOW_LEN - 1 - k));
        Some(Muscle::from_bool(answered))
    }
}

#[cfg(test)]
mod tests;
