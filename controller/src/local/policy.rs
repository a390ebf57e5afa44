//! The greedy local controller: one action per node row, every node of the
//! tube reading the same rows. What a flashed firmware runs in local mode.

use super::reach::{wrap, Reach};
#[cfg(test)]
use super::MAX_NODE_ROWS;
use super::{nearest_in, Muscle, NodeSpace, REACH};
use crate::bus::{ActuatorWord, SensorWord};
use crate::state::MAX_DWELL_BUCKETS;
use crate::table::QTable;
use crate::value::{QValue, I8F24};
use crate::window::Window;

/// The greedy muscle of every row of a node table of raw I8F24 bits (an
/// exported `Q_BITS`), at compile time: as [`QTable::greedy_muscle`] picks
/// it (ties relax). A `const` of the result keeps none of the bits in flash.
pub const fn greedy_muscles<const S: usize>(bits: &[[i32; Muscle::COUNT]; S]) -> [Muscle; S] {
    let table = QTable::<I8F24, S, { Muscle::COUNT }>::from_bits(bits);
    let mut muscles = [Muscle::Relax; S];
    let mut best: &[u8] = table.greedy_indices();
    let mut out: &mut [Muscle] = &mut muscles;
    while let ([a, rest_best @ ..], [slot, rest_out @ ..]) = (best, out) {
        *slot = Muscle::from_bool(*a == 1);
        best = rest_best;
        out = rest_out;
    }
    muscles
}

/// A greedy node policy over `S` rows for a tube of at most `R` rings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct NodePolicy<const S: usize, const R: usize> {
    actions: [Muscle; S],
    /// Of each tail ([`Reach::tail_of`]: a dwell bucket and side), what the
    /// five nodes around a firing ring do when it is the only one in their
    /// reach: bit `j` is node `ring - 2 + j`, which sees it alone at pattern
    /// bit `4 - j` (set once per table, from `actions`).
    around: [u8; AROUND],
    reach: Reach<R>,
    actuator: ActuatorWord,
}

impl<const S: usize, const R: usize> NodePolicy<S, R> {
    /// The policy with these actions (row order); `None` if the space has
    /// more rows than `S` or its tube more rings than `R`.
    pub fn from_actions(space: NodeSpace, actions: [Muscle; S]) -> Option<Self> {
        if space.count() > S {
            return None;
        }
        let reach = Reach::new(space)?;
        Some(NodePolicy {
            actions,
            around: around(&actions, reach.stride()),
            reach,
            actuator: ActuatorWord::RELAXED,
        })
    }

    /// The greedy policy of a node table (ties relax).
    pub fn from_table<V: QValue, const T: usize>(space: NodeSpace, table: &QTable<V, T, 2>) -> Option<Self> {
        let mut actions = [Muscle::Relax; S];
        for (row, action) in actions.iter_mut().enumerate() {
            *action = table.greedy_muscle(row).unwrap_or_default();
        }
        NodePolicy::from_actions(space, actions)
    }

    /// The node policy that acts as the central policy `windows` (the greedy
    /// window of each row of `space.central()`, in row order) whenever at
    /// most one neuron fires: a node with the neuron at offset d contracts
    /// iff bit `2 - d` of its central row's window is set. With several in
    /// reach, which no central space tells apart, the node answers each of
    /// them with the window of its nearest one's row: the union of the
    /// windows (for a window every row shares, such as the human one,
    /// exactly the central union). `None` if `windows` is short of a row.
    pub fn from_central(space: NodeSpace, windows: &[Window]) -> Option<Self> {
        let mut actions = [Muscle::Relax; S];
        for (row, action) in actions.iter_mut().enumerate().take(space.count()) {
            *action = space.central_muscle(row, windows)?;
        }
        NodePolicy::from_actions(space, actions)
    }

    /// The same policy on a tube of `rings` rings (rows do not depend on the
    /// ring count); `None` below 5 rings or past `R`.
    pub fn on(&self, rings: u32) -> Option<Self> {
        NodePolicy::from_actions(self.reach.space().on(rings)?, self.actions)
    }

    /// Moves the policy, in place, to a tube of `rings` rings and resets it;
    /// `false` (nothing changed) below 5 rings or past `R`.
    pub fn retube(&mut self, rings: u32) -> bool {
        let Some(space) = self.reach.space().on(rings) else { return false };
        let moved = self.reach.retube(space);
        self.actuator = ActuatorWord::RELAXED;
        moved
    }

    /// The node space.
    pub const fn space(&self) -> &NodeSpace {
        self.reach.space()
    }

    /// The actions of the space's rows, in row order.
    pub fn actions(&self) -> &[Muscle] {
        self.actions.get(..self.space().count()).unwrap_or(&self.actions)
    }

    /// Starts an episode: forgets every ring's dwell.
    pub fn reset(&mut self) {
        self.reach.reset();
        self.actuator = ActuatorWord::RELAXED;
    }

    /// One greedy step: every node in reach of a firing neuron looks up its
    /// row; the others relax. The word is held here (a few hundred bytes).
    /// A firing ring with no other within `2 x REACH` rings, away from the
    /// tube's ends, is the only one its five nodes see: their muscles are
    /// [`NodePolicy::around`] of its tail, placed in one go; the nodes of the
    /// others look their rows up one by one ([`NodePolicy::step_by_rows`]'s
    /// result either way).
    pub fn step(&mut self, sensor: &SensorWord) -> &ActuatorWord {
        self.reach.observe_fire(sensor);
        self.actuator.set_low(0);
        let Self { actions, around, reach, actuator } = self;
        let mut place = |ring, prev, next| place(actions, around, reach, actuator, ring, prev, next);
        // Each firing ring is placed once the next is known: (before it, it).
        let (mut prev, mut pending) = (u32::MAX, u32::MAX);
        for (w, &word) in (0u32..).zip(reach.fire()) {
            let mut rest = word;
            while rest != 0 {
                let ring = w * 32 + rest.trailing_zeros();
                rest &= rest - 1;
                if pending != u32::MAX {
                    place(pending, prev, ring);
                }
                (prev, pending) = (pending, ring);
            }
        }
        if pending != u32::MAX {
            place(pending, prev, u32::MAX);
        }
        &self.actuator
    }

    /// The step by its definition: every node in reach of a firing neuron
    /// looks its row up ([`Reach::row_in`]); the others relax.
    #[cfg(test)]
    pub(crate) fn step_by_rows(&mut self, sensor: &SensorWord) -> ActuatorWord {
        self.reach.observe(sensor);
        let mut out = ActuatorWord::RELAXED;
        for (w, &near) in (0u32..).zip(self.reach.near()) {
            let (mut rest, mut contract) = (near, 0u32);
            let span = if near != 0 { self.reach.span(w as usize) } else { 0 };
            while rest != 0 {
                let bit = rest.trailing_zeros();
                rest &= rest - 1;
                let row = self.reach.row_in(span, w * 32 + bit);
                if self.actions.get(row).is_some_and(|a| a.contracts()) {
                    contract |= 1 << bit;
                }
            }
            out.or_word(w as usize, contract);
        }
        out
    }
}

/// The five nodes around firing ring `ring`, its firing neighbours
/// `prev` before and `next` after it (`u32::MAX`: none).
#[inline(always)]
fn place<const R: usize>(
    actions: &[Muscle],
    around: &[u8; AROUND],
    reach: &Reach<R>,
    actuator: &mut ActuatorWord,
    ring: u32,
    prev: u32,
    next: u32,
) {
    let rings = reach.space().rings();
    let gap = 2 * REACH;
    // Away from the ends the neighbours' distance is the ring difference (none round the seam).
    if ring >= gap && ring + gap < rings {
        let alone = ring.wrapping_sub(prev) > gap && next.wrapping_sub(ring) > gap;
        let mask = if alone {
            u32::from(around.get(usize::from(reach.tail_of(ring))).copied().unwrap_or(0))
        } else {
            crowded(actions, reach, ring)
        };
        let first = ring - REACH;
        let (w, s) = ((first / 32) as usize, first % 32);
        actuator.or_word(w, mask << s);
        // The bits past the word (none when s < 28): two shifts, as a shift by 32 is none.
        actuator.or_word(w + 1, (mask >> 1) >> (31 - s));
    } else {
        for k in 0..=2 * REACH {
            let node = wrap(ring, k as i32 - REACH as i32, rings);
            if actions.get(reach.row(node)).is_some_and(|a| a.contracts()) {
                actuator.or_word((node / 32) as usize, 1 << (node % 32));
            }
        }
    }
}

/// The muscles of the five nodes around firing ring `ring` (bit `j`: node
/// `ring - 2 + j`), `2 x REACH` rings or more from the tube's ends, by their
/// rows ([`Reach::row_in`] without the wrap): the fire bits of rings
/// `ring - 4 ..= ring + 4` read once, node `ring - 2 + j`'s pattern their bits `j ..= j + 4`.
#[inline(always)]
fn crowded<const R: usize>(actions: &[Muscle], reach: &Reach<R>, ring: u32) -> u32 {
    let first = ring - 2 * REACH;
    let (w, s) = ((first / 32) as usize, first % 32);
    let fire = reach.fire();
    let word = |v: usize| fire.get(v).copied().unwrap_or(0);
    let bits = (word(w) >> s) | ((word(w + 1) << 1) << (31 - s));
    let stride = reach.stride();
    let mut mask = 0u32;
    for j in 0..=2 * REACH {
        let pattern = (bits >> j) & PATTERN;
        // Ring `ring` is in every one of these reaches: the pattern is not empty.
        let nearest = (ring - REACH + j).wrapping_add_signed(nearest_in(pattern));
        let row = (pattern as usize).wrapping_sub(1) * stride + usize::from(reach.tail_of(nearest));
        if actions.get(row).is_some_and(|a| a.contracts()) {
            mask |= 1 << j;
        }
    }
    mask
}

/// A node's five reach bits.
const PATTERN: u32 = (1 << (2 * REACH + 1)) - 1;

/// Tails a node space has at most: 2 sides x the dwell buckets.
const AROUND: usize = 2 * MAX_DWELL_BUCKETS;

/// [`NodePolicy::around`] of `actions` with `stride` rows a pattern.
fn around<const S: usize>(actions: &[Muscle; S], stride: usize) -> [u8; AROUND] {
    let mut out = [0u8; AROUND];
    for (tail, slot) in out.iter_mut().enumerate().take(stride) {
        for j in 0..=2 * REACH {
            // Pattern 1 << (4 - j): row (pattern - 1) x stride + tail.
            let row = ((1usize << (2 * REACH - j)) - 1) * stride + tail;
            if actions.get(row).is_some_and(|a| a.contracts()) {
                *slot |= 1 << j;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bus::Side;
    use crate::state::StateSpace;
    extern crate std;
    use proptest::prelude::*;

    proptest! {
        /// The greedy step (a lone firing ring's nodes placed from its tail, the others row by row)
        /// is the step by its definition, every node looking its row up: random tables, tubes of
        /// 5 ..= 200 rings (both ends wrapped, neurons crowded and alone), words held a few steps.
        #[test]
        fn the_step_is_the_step_by_rows(
            rings in 5u32..=200,
            side in any::<bool>(),
            muscles in proptest::collection::vec(any::<bool>(), MAX_NODE_ROWS),
            steps in proptest::collection::vec(
                (proptest::collection::vec((0u32..200, any::<bool>()), 0..10), 1usize..5), 1..8),
        ) {
            let central = if side { StateSpace::shared_side(rings, &[2, 4]) } else { StateSpace::shared(rings, &[3]) };
            let space = NodeSpace::new(central.unwrap()).unwrap();
            let mut actions = [Muscle::Relax; MAX_NODE_ROWS];
            for (a, &m) in actions.iter_mut().zip(&muscles) {
                *a = Muscle::from_bool(m);
            }
            let mut fast = NodePolicy::<MAX_NODE_ROWS, 256>::from_actions(space, actions).unwrap();
            let mut rows = fast;
            for (k, (fired, hold)) in steps.iter().enumerate() {
                let mut sensor = SensorWord::NONE;
                for &(ring, ahead) in fired {
                    sensor = sensor.and(ring % rings, if ahead { Side::Ahead } else { Side::Behind }).unwrap();
                }
                for _ in 0..*hold {
                    let want = rows.step_by_rows(&sensor);
                    prop_assert_eq!(*fast.step(&sensor), want, "step {} {:?}", k, fired);
                }
            }
        }
    }
}
