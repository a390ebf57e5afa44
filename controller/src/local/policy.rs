//! The greedy local controller: one action per node row, every node of the
//! tube reading the same rows. What a flashed firmware runs in local mode.

use super::reach::Reach;
use super::{Muscle, NodeSpace};
use crate::bus::{ActuatorWord, SensorWord};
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
        Some(NodePolicy { actions, reach: Reach::new(space)?, actuator: ActuatorWord::RELAXED })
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
    pub fn step(&mut self, sensor: &SensorWord) -> &ActuatorWord {
        self.reach.observe(sensor);
        self.actuator.set_low(0);
        // A word of nodes at a time: its contracting nodes gathered, then stored once.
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
            self.actuator.or_word(w as usize, contract);
        }
        &self.actuator
    }
}
