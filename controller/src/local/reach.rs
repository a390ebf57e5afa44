//! What the nodes see: which rings fire, how long each has fired, and which
//! nodes have a firing neuron in reach. Kept sparse: a step touches the
//! firing rings, the rings that stopped firing and the nodes around them.

use super::{nearest_in, NodeSpace, REACH};
#[cfg(any(feature = "learning", test))]
use crate::bus::words_for;
use crate::bus::{SensorWord, BUS_WORDS, MAX_RINGS};

/// Per-ring dwell and the nodes in reach, for a tube of at most `R` rings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub(crate) struct Reach<const R: usize> {
    space: NodeSpace,
    /// Consecutive steps each ring has fired (0: not firing), saturating.
    dwell: [u16; R],
    /// Of each firing ring, what its dwell bucket and side add to the row of
    /// a node it is the nearest firing neuron of: row = (pattern - 1) x
    /// `stride` + tail ([`NodeSpace::row`]'s order), set once a step per
    /// firing ring instead of once per node.
    tail: [u8; R],
    /// Rows per firing pattern: sides x dwell buckets.
    stride: usize,
    /// The fire plane of the last word observed (empty for a word that does
    /// not fit the tube).
    fire: [u32; BUS_WORDS],
    /// Words in use of `fire`.
    fire_words: usize,
    /// Nodes with a firing neuron within [`REACH`] rings (the learner's; the
    /// greedy step places the nodes per firing ring).
    #[cfg(any(feature = "learning", test))]
    near: [u32; BUS_WORDS],
    #[cfg(any(feature = "learning", test))]
    near_words: usize,
}

impl<const R: usize> Reach<R> {
    /// Nothing fired yet on `space`'s tube; `None` if it has more than `R`
    /// rings or more than the bus carries.
    pub(crate) const fn new(space: NodeSpace) -> Option<Self> {
        if space.rings() as usize > R || space.rings() > MAX_RINGS {
            return None;
        }
        Some(Reach {
            space,
            dwell: [0; R],
            tail: [0; R],
            stride: stride(&space),
            fire: [0; BUS_WORDS],
            fire_words: 0,
            #[cfg(any(feature = "learning", test))]
            near: [0; BUS_WORDS],
            #[cfg(any(feature = "learning", test))]
            near_words: 0,
        })
    }

    pub(crate) const fn space(&self) -> &NodeSpace {
        &self.space
    }

    /// The same reach on `space` (another tube), history forgotten; `false`
    /// (nothing changed) if it has more than `R` rings or more than the bus carries.
    pub(crate) fn retube(&mut self, space: NodeSpace) -> bool {
        if space.rings() as usize > R || space.rings() > MAX_RINGS {
            return false;
        }
        self.reset();
        self.space = space;
        self.stride = stride(&space);
        true
    }

    /// Forgets the history (start of an episode).
    pub(crate) fn reset(&mut self) {
        #[cfg(any(feature = "learning", test))]
        self.observe(&SensorWord::NONE);
        #[cfg(not(any(feature = "learning", test)))]
        self.observe_fire(&SensorWord::NONE);
    }

    /// Takes this step's word: every firing ring's dwell grows by one (or
    /// starts at one) and its tail is set, every ring that stopped firing
    /// drops to 0, and the nodes in reach are marked. A word that does not
    /// fit the tube (a bus fault) reads as no neuron firing.
    #[cfg(any(feature = "learning", test))]
    pub(crate) fn observe(&mut self, sensor: &SensorWord) {
        self.observe_fire(sensor);
        for w in self.near.iter_mut().take(self.near_words) {
            *w = 0;
        }
        self.near_words = 0;
        if self.fire_words > 0 {
            self.mark_near(self.space.rings());
        }
    }

    /// [`Reach::observe`] without marking the nodes in reach (the greedy step
    /// places them per firing ring): the dwell, tail and fire plane only.
    pub(crate) fn observe_fire(&mut self, sensor: &SensorWord) {
        let space = self.space;
        let rings = space.rings();
        let fits = sensor.fits(rings);
        let (fire, ahead) =
            if fits { (sensor.fire_words(), sensor.ahead_words()) } else { (&[][..], &[][..]) };
        let words = self.fire_words.max(fire.len());
        let central = space.central();
        let side_rows = if central.has_side() { central.buckets() } else { 0 };
        for w in 0..words {
            let now = fire.get(w).copied().unwrap_or(0);
            let ahead_now = ahead.get(w).copied().unwrap_or(0);
            let Some(before) = self.fire.get_mut(w) else { break };
            let base = (w as u32) * 32;
            // The set bits by hand (the iterators cost several times as much on target).
            let mut stopped = *before & !now;
            while stopped != 0 {
                let bit = stopped.trailing_zeros();
                stopped &= stopped - 1;
                if let Some(d) = self.dwell.get_mut((base + bit) as usize) {
                    *d = 0;
                }
            }
            let mut rest = now;
            while rest != 0 {
                let bit = rest.trailing_zeros();
                rest &= rest - 1;
                let ring = (base + bit) as usize;
                let (Some(d), Some(t)) = (self.dwell.get_mut(ring), self.tail.get_mut(ring)) else {
                    continue;
                };
                *d = if (*before >> bit) & 1 == 1 { d.saturating_add(1) } else { 1 };
                let side = if (ahead_now >> bit) & 1 == 1 { side_rows } else { 0 };
                // At most 2 x 8 rows a pattern: fits a byte.
                *t = (side + central.bucket(*d)) as u8;
            }
            *before = now;
        }
        self.fire_words = fire.len();
    }

    /// The fire plane of the last word observed (empty when none fires).
    pub(crate) fn fire(&self) -> &[u32] {
        self.fire.get(..self.fire_words).unwrap_or(&[])
    }

    /// Ring `ring`'s tail: its dwell bucket and side's part of a row ([`Reach::tail`]).
    #[inline(always)]
    pub(crate) fn tail_of(&self, ring: u32) -> u8 {
        self.tail.get(ring as usize).copied().unwrap_or(0)
    }

    /// Rows per firing pattern: sides x dwell buckets.
    pub(crate) const fn stride(&self) -> usize {
        self.stride
    }

    /// Marks the nodes within [`REACH`] of a firing ring: a word at a time
    /// (each word's firing rings shifted both ways, with the neighbouring
    /// words' carries), then round the tube's ends ring by ring.
    #[cfg(any(feature = "learning", test))]
    fn mark_near(&mut self, rings: u32) {
        let n = words_for(rings);
        let fire = &self.fire;
        for (w, slot) in self.near.iter_mut().enumerate().take(n) {
            let f = fire.get(w).copied().unwrap_or(0);
            let before = w.checked_sub(1).and_then(|v| fire.get(v)).copied().unwrap_or(0);
            let after = fire.get(w + 1).copied().unwrap_or(0);
            // REACH = 2: two rings each way.
            *slot = f
                | f << 1
                | f << 2
                | f >> 1
                | f >> 2
                | before >> 31
                | before >> 30
                | after << 31
                | after << 30;
        }
        // Rings past the tube's last are no nodes: the reach wraps round instead.
        let top = n.saturating_sub(1);
        let last_bits = rings - (top as u32) * 32;
        if let Some(slot) = self.near.get_mut(top) {
            if last_bits < 32 {
                *slot &= (1u32 << last_bits) - 1;
            }
        }
        for ring in [0, 1, rings.saturating_sub(2), rings.saturating_sub(1)] {
            if !self.fires(ring) {
                continue;
            }
            for d in 0..=2 * REACH {
                let node = wrap(ring, d as i32 - REACH as i32, rings);
                if let Some(w) = self.near.get_mut((node / 32) as usize) {
                    *w |= 1 << (node % 32);
                }
            }
        }
        self.near_words = n;
    }

    /// The nodes in reach of a firing neuron this step, a plane of
    /// [`crate::bus::words_for`] the tube's rings (empty when none fires).
    #[cfg(any(feature = "learning", test))]
    pub(crate) fn near(&self) -> &[u32] {
        self.near.get(..self.near_words).unwrap_or(&[])
    }

    fn fires(&self, ring: u32) -> bool {
        self.fire.get((ring / 32) as usize).is_some_and(|w| (w >> (ring % 32)) & 1 == 1)
    }

    /// The fire bits word `w`'s nodes see, round the tube: bit `k` is ring
    /// `32 w - 2 + k` (wrapped), so node `32 w + b`'s pattern is bits
    /// `b ..= b + 4`. The word's own rings shifted in, the two rings before it
    /// and the two after its last ring looked up round the tube.
    pub(crate) fn span(&self, w: usize) -> u64 {
        let rings = self.space.rings();
        let first = (w as u32).saturating_mul(32);
        let own = rings.saturating_sub(first).min(32);
        let Some(last) = (first + own).checked_sub(1) else { return 0 };
        let word = |v: usize| u64::from(self.fire.get(v).copied().unwrap_or(0));
        let bit = |ring: u32, offset: i32| u64::from(self.fires(wrap(ring, offset, rings)));
        // Inside the tube the neighbouring words' bits; at its ends, round it.
        let before = match w.checked_sub(1) {
            Some(v) => word(v) >> 30,
            None => bit(first, -2) | bit(first, -1) << 1,
        };
        let after = if last + REACH < rings { word(w + 1) & 0b11 } else { bit(last, 1) | bit(last, 2) << 1 };
        word(w) << REACH | before | after << (own + REACH)
    }

    /// Node `node`'s row from its word's [`Reach::span`]: [`Reach::row`] without the reads.
    #[inline(always)]
    pub(crate) fn row_in(&self, span: u64, node: u32) -> usize {
        let pattern = ((span >> (node % 32)) & PATTERN_MASK) as u32;
        if pattern == 0 {
            return self.space.none_index();
        }
        let offset = nearest_in(pattern);
        let rings = self.space.rings();
        // Away from the tube's ends the nearest ring needs no wrap.
        let ring = if node >= REACH && node + REACH < rings {
            node.wrapping_add_signed(offset)
        } else {
            wrap(node, offset, rings)
        };
        let tail = self.tail.get(ring as usize).copied().unwrap_or(0);
        (pattern as usize - 1) * self.stride + usize::from(tail)
    }

    /// Which neurons of node `node`'s reach fire: bit `k` is ring `node - 2 + k`.
    #[cfg(test)]
    fn pattern(&self, node: u32) -> u32 {
        ((self.span((node / 32) as usize) >> (node % 32)) & PATTERN_MASK) as u32
    }

    /// [`Reach::pattern`] by its definition, ring by ring round the tube.
    #[cfg(test)]
    fn pattern_by_ring(&self, node: u32) -> u32 {
        let mut pattern = 0u32;
        for k in 0..=2 * REACH {
            if self.fires(wrap(node, k as i32 - REACH as i32, self.space.rings())) {
                pattern |= 1 << k;
            }
        }
        pattern
    }

    /// The row of node `node` for the last word observed ("none" when no
    /// neuron fires in its reach): [`NodeSpace::row`] of its pattern with the
    /// nearest firing neuron's bucket and side, by that neuron's tail.
    pub(crate) fn row(&self, node: u32) -> usize {
        self.row_in(self.span((node / 32) as usize), node)
    }
}

/// A node's five reach bits.
const PATTERN_MASK: u64 = (1 << (2 * REACH + 1)) - 1;

/// Rows per firing pattern of `space`: sides x dwell buckets.
const fn stride(space: &NodeSpace) -> usize {
    let sides = if space.central().has_side() { 2 } else { 1 };
    sides * space.central().buckets()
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
    use crate::bus::{set_bits, Side};
    use crate::local::nearest_of;
    use crate::state::StateSpace;
    extern crate std;
    use proptest::prelude::*;
    use std::vec::Vec;

    /// A word of the rings `fired` picks (mod the tube), each ahead or behind.
    fn word(rings: u32, fired: &[(u32, bool)]) -> SensorWord {
        let mut sensor = SensorWord::NONE;
        for &(ring, ahead) in fired {
            sensor = sensor.and(ring % rings, if ahead { Side::Ahead } else { Side::Behind }).unwrap();
        }
        sensor
    }

    proptest! {
        /// Over a few steps of random words on tubes of 5 ..= 200 rings (words crossed, both ends
        /// wrapped), at every node: the reach read five bits at once is the ring-by-ring one, a
        /// node is near iff its pattern is not empty, and its row (by the nearest one's tail) is
        /// the node space's definition of its pattern, the nearest one's dwell bucket and side.
        #[test]
        fn rows_and_reach_are_the_definitions(
            rings in 5u32..=200,
            side in any::<bool>(),
            steps in proptest::collection::vec(proptest::collection::vec((0u32..200, any::<bool>()), 0..12), 1..6),
        ) {
            let central = if side { StateSpace::shared_side(rings, &[2, 4]) } else { StateSpace::shared(rings, &[3]) };
            let space = NodeSpace::new(central.unwrap()).unwrap();
            let mut reach = Reach::<256>::new(space).unwrap();
            let mut dwell = std::vec![0u16; rings as usize];
            for fired in &steps {
                let sensor = word(rings, fired);
                reach.observe(&sensor);
                let fires: Vec<bool> = (0..rings).map(|r| sensor.fire_words().get((r / 32) as usize).is_some_and(|w| w >> (r % 32) & 1 == 1)).collect();
                for r in 0..rings as usize {
                    dwell[r] = if fires[r] { dwell[r] + 1 } else { 0 };
                }
                let near: Vec<u32> = set_bits(reach.near()).collect();
                for node in 0..rings {
                    let pattern = reach.pattern_by_ring(node);
                    prop_assert_eq!(reach.pattern(node), pattern, "node {}", node);
                    prop_assert_eq!(near.contains(&node), pattern != 0, "node {} near", node);
                    let want = if pattern == 0 {
                        space.none_index()
                    } else {
                        let ring = wrap(node, nearest_of(pattern), rings);
                        let ahead = sensor.ahead_words().get((ring / 32) as usize).is_some_and(|w| w >> (ring % 32) & 1 == 1);
                        let side = if ahead { Side::Ahead } else { Side::Behind };
                        space.row(pattern, space.central().bucket(dwell[ring as usize]), side).unwrap()
                    };
                    prop_assert_eq!(reach.row(node), want, "node {} row", node);
                }
            }
        }
    }
}
