//! What the nodes see: which rings fire, how long each has fired, and which
//! nodes have a firing neuron in reach. Kept sparse: a step touches the
//! firing rings, the rings that stopped firing and the nodes around them.

use super::{nearest_in, NodeSpace, REACH};
use crate::bus::{set_bits, words_for, SensorWord, Side, BUS_WORDS};

/// Per-ring dwell and the nodes in reach, for a tube of at most `R` rings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub(crate) struct Reach<const R: usize> {
    space: NodeSpace,
    /// Consecutive steps each ring has fired (0: not firing), saturating.
    dwell: [u16; R],
    /// The fire and ahead planes of the last word observed (empty for a word
    /// that does not fit the tube).
    fire: [u32; BUS_WORDS],
    ahead: [u32; BUS_WORDS],
    /// Words in use of `fire`.
    fire_words: usize,
    /// Nodes with a firing neuron within [`REACH`] rings.
    near: [u32; BUS_WORDS],
    near_words: usize,
}

impl<const R: usize> Reach<R> {
    /// Nothing fired yet on `space`'s tube; `None` if it has more than `R` rings.
    pub(crate) const fn new(space: NodeSpace) -> Option<Self> {
        if space.rings() as usize > R {
            return None;
        }
        Some(Reach {
            space,
            dwell: [0; R],
            fire: [0; BUS_WORDS],
            ahead: [0; BUS_WORDS],
            fire_words: 0,
            near: [0; BUS_WORDS],
            near_words: 0,
        })
    }

    pub(crate) const fn space(&self) -> &NodeSpace {
        &self.space
    }

    /// The same reach on `space` (another tube), history forgotten; `false`
    /// (nothing changed) if it has more than `R` rings.
    pub(crate) fn retube(&mut self, space: NodeSpace) -> bool {
        if space.rings() as usize > R {
            return false;
        }
        self.reset();
        self.space = space;
        true
    }

    /// Forgets the history (start of an episode).
    pub(crate) fn reset(&mut self) {
        self.observe(&SensorWord::NONE);
    }

    /// Takes this step's word: every firing ring's dwell grows by one (or
    /// starts at one), every ring that stopped firing drops to 0, and the
    /// nodes in reach are marked. A word that does not fit the tube (a bus
    /// fault) reads as no neuron firing.
    pub(crate) fn observe(&mut self, sensor: &SensorWord) {
        let rings = self.space.rings();
        let fits = sensor.fits(rings);
        let (fire, ahead) =
            if fits { (sensor.fire_words(), sensor.ahead_words()) } else { (&[][..], &[][..]) };
        let words = self.fire_words.max(fire.len());
        for w in 0..words {
            let now = fire.get(w).copied().unwrap_or(0);
            let Some(before) = self.fire.get_mut(w) else { break };
            let base = (w as u32) * 32;
            for bit in set_bits(core::slice::from_ref(&(*before & !now))) {
                if let Some(d) = self.dwell.get_mut((base + bit) as usize) {
                    *d = 0;
                }
            }
            for bit in set_bits(core::slice::from_ref(&now)) {
                if let Some(d) = self.dwell.get_mut((base + bit) as usize) {
                    *d = if (*before >> bit) & 1 == 1 { d.saturating_add(1) } else { 1 };
                }
            }
            *before = now;
            if let Some(a) = self.ahead.get_mut(w) {
                *a = ahead.get(w).copied().unwrap_or(0);
            }
        }
        self.fire_words = fire.len();
        for w in self.near.iter_mut().take(self.near_words) {
            *w = 0;
        }
        self.near_words = 0;
        let used = self.fire_words;
        for ring in set_bits(self.fire.get(..used).unwrap_or(&[])) {
            for d in 0..=2 * REACH {
                // Node ring - REACH + d, wrapping round the periodic tube.
                let node = wrap(ring, d as i32 - REACH as i32, rings);
                if let Some(w) = self.near.get_mut((node / 32) as usize) {
                    *w |= 1 << (node % 32);
                }
            }
        }
        if used > 0 {
            self.near_words = words_for(rings);
        }
    }

    /// The nodes in reach of a firing neuron this step, a plane of
    /// [`crate::bus::words_for`] the tube's rings (empty when none fires).
    pub(crate) fn near(&self) -> &[u32] {
        self.near.get(..self.near_words).unwrap_or(&[])
    }

    fn fires(&self, ring: u32) -> bool {
        self.fire.get((ring / 32) as usize).is_some_and(|w| (w >> (ring % 32)) & 1 == 1)
    }

    /// Which neurons of node `node`'s reach fire: bit `k` is ring `node - 2 + k`.
    /// Away from the tube's ends, five bits of the fire plane read at once
    /// (from one word or two); near them, ring by ring round the tube.
    fn pattern(&self, node: u32) -> u32 {
        let rings = self.space.rings();
        if node >= REACH && node + REACH < rings {
            let first = node - REACH;
            let (w, b) = ((first / 32) as usize, first % 32);
            let low = self.fire.get(w).copied().unwrap_or(0) >> b;
            // Bits of the next word when the reach crosses into it (b > 27: a shift of 1 ..= 4).
            let high =
                if b + 2 * REACH >= 32 { self.fire.get(w + 1).copied().unwrap_or(0) << (32 - b) } else { 0 };
            return (low | high) & ((1 << (2 * REACH + 1)) - 1);
        }
        self.pattern_by_ring(node)
    }

    /// [`Reach::pattern`] by its definition, ring by ring round the tube.
    fn pattern_by_ring(&self, node: u32) -> u32 {
        let mut pattern = 0u32;
        for k in 0..=2 * REACH {
            if self.fires(self.ring_at(node, k as i32 - REACH as i32)) {
                pattern |= 1 << k;
            }
        }
        pattern
    }

    /// Ring `node + offset` on the periodic tube.
    #[inline(always)]
    fn ring_at(&self, node: u32, offset: i32) -> u32 {
        wrap(node, offset, self.space.rings())
    }

    /// The row of node `node` for the last word observed ("none" when no
    /// neuron fires in its reach).
    pub(crate) fn row(&self, node: u32) -> usize {
        let pattern = self.pattern(node);
        if pattern == 0 {
            return self.space.none_index();
        }
        let offset = nearest_in(pattern);
        let ring = self.ring_at(node, offset);
        let dwell = self.dwell.get(ring as usize).copied().unwrap_or(0);
        let ahead = self.ahead.get((ring / 32) as usize).is_some_and(|w| (w >> (ring % 32)) & 1 == 1);
        let side = if ahead { Side::Ahead } else { Side::Behind };
        let bucket = self.space.central().bucket(dwell);
        self.space.row(pattern, bucket, side).unwrap_or(self.space.none_index())
    }
}

/// Ring `ring + offset` on a periodic tube of `rings` rings, for `ring < rings` and `|offset| <
/// rings` (a reach of 2 on a tube of at least 5): one compare instead of a division.
#[inline(always)]
pub(super) fn wrap(ring: u32, offset: i32, rings: u32) -> u32 {
    let r = ring.wrapping_add_signed(offset);
    if offset < 0 && r > ring {
        r.wrapping_add(rings)
    } else if r >= rings {
        r - rings
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::StateSpace;
    extern crate std;
    use proptest::prelude::*;

    proptest! {
        /// The five-bits-at-once read of a reach is the ring-by-ring definition, at every node of
        /// tubes of 5 ..= 200 rings (words crossed, both ends wrapped).
        #[test]
        fn a_reach_read_at_once_is_the_ring_by_ring_one(rings in 5u32..=200, fired in proptest::collection::vec(0u32..200, 0..30)) {
            let space = NodeSpace::new(StateSpace::shared_side(rings, &[32]).unwrap()).unwrap();
            let mut reach = Reach::<256>::new(space).unwrap();
            let mut sensor = SensorWord::NONE;
            for ring in fired.iter().map(|r| r % rings) {
                sensor = sensor.and(ring, Side::Behind).unwrap();
            }
            reach.observe(&sensor);
            for node in 0..rings {
                prop_assert_eq!(reach.pattern(node), reach.pattern_by_ring(node), "node {}", node);
            }
        }
    }
}
