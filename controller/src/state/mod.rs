//! States: which table row a sensor word selects.
//!
//! The paper's state is the firing ring, plus "none". Beyond the paper, the
//! row can also carry how long the same ring has kept firing (its dwell
//! time, bucketed), which tells a resting bolus from a moving one using the
//! sensor words alone. Rows are numbered `ring * buckets + bucket`, and
//! "none" is the last row, `rings * buckets`.
//!
//! The tube is periodic and uniform, so every ring is equivalent: a
//! *shared* (ring-invariant) space keeps one row per dwell bucket for all
//! rings (rows `0 .. buckets`, then "none"), so what is learnt on one ring
//! holds on every ring, including rings the bolus has never reached.
//!
//! A shared space may also split each dwell bucket by the side the sensor
//! word reports ([`crate::bus::Side`]: which neighbour of the firing ring
//! bulges more, i.e. whether the bolus is behind or ahead of the ring's
//! centre): rows `0 .. buckets` behind, `buckets .. 2 buckets` ahead, then
//! "none". It needs a side-aware sensor; with a one-bit sensor the ahead
//! rows are never reached.

mod label;
mod tracker;

pub use label::{DwellRange, Label};
pub use tracker::Tracker;

use crate::bus::{SensorWord, Side, SPACE_RINGS};

/// The most dwell buckets a state space may have.
pub const MAX_DWELL_BUCKETS: usize = 8;
/// The most rings of a space with rows per ring (the paper's and the dwell
/// space): their tables grow with the tube. A shared space's rows do not, so
/// it takes any tube a `Setup` can name ([`SPACE_RINGS`]: the bus's
/// [`crate::MAX_RINGS`], at least 1024; a build with a narrower bus refuses
/// the longer tubes when they are set up).
pub const MAX_TABLE_RINGS: u32 = 32;
/// The most rows any state space needs: 32 rings x 8 buckets + "none".
pub const MAX_STATES: usize = MAX_TABLE_RINGS as usize * MAX_DWELL_BUCKETS + 1;

/// How sensor words map to table rows: the ring count and the dwell buckets.
///
/// Dwell d counts the consecutive steps the current ring has fired (1 on the
/// step it starts firing). Its bucket is the number of `edges` <= d, so
/// edges `[4, 16]` give buckets d = 1..3, 4..15 and 16 or more.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct StateSpace {
    rings: u16,
    edge_count: u8,
    edges: [u16; MAX_DWELL_BUCKETS - 1],
    shared: bool,
    /// Rows split by the sensor word's side (shared spaces only).
    side: bool,
}

/// One decoded state, for names and for looking rows up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum State {
    /// No neuron fires.
    None,
    /// Ring `ring` fires (paper state space).
    Ring(u8),
    /// Ring `ring` fires and its dwell time is in bucket `bucket`.
    RingDwell {
        /// The firing ring.
        ring: u8,
        /// The dwell bucket, 0 = just started firing.
        bucket: u8,
    },
    /// Some ring fires (shared space without dwell buckets).
    AnyRing,
    /// Some ring fires and its dwell time is in bucket `bucket` (shared space).
    Dwell {
        /// The dwell bucket, 0 = just started firing.
        bucket: u8,
    },
    /// Some ring fires, its dwell time is in bucket `bucket`, and the bolus
    /// is on `side` of its centre (shared side space).
    DwellSide {
        /// The dwell bucket, 0 = just started firing.
        bucket: u8,
        /// Which neighbour of the firing ring bulges more.
        side: Side,
    },
}

impl core::fmt::Display for State {
    /// "none", "ring 3", "ring 3 dwell 1", "any ring", "dwell 1", "dwell 1
    /// behind" or "dwell 1 ahead": stable names for JSON keys.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            State::None => f.write_str("none"),
            State::Ring(ring) => write!(f, "ring {ring}"),
            State::RingDwell { ring, bucket } => write!(f, "ring {ring} dwell {bucket}"),
            State::AnyRing => f.write_str("any ring"),
            State::Dwell { bucket } => write!(f, "dwell {bucket}"),
            State::DwellSide { bucket, side } => write!(f, "dwell {bucket} {}", side.name()),
        }
    }
}

impl Side {
    /// "behind" or "ahead".
    pub const fn name(self) -> &'static str {
        match self {
            Side::Behind => "behind",
            Side::Ahead => "ahead",
        }
    }
}

impl StateSpace {
    /// The paper's states: the firing ring (`rings` of them, 1..=32) plus "none".
    pub const fn paper(rings: u32) -> Option<StateSpace> {
        StateSpace::dwell(rings, &[])
    }

    /// Firing ring x dwell bucket, plus "none". `edges` must be strictly
    /// increasing, each at least 2, at most `MAX_DWELL_BUCKETS - 1` of them.
    pub const fn dwell(rings: u32, edges: &[u16]) -> Option<StateSpace> {
        StateSpace::with_edges(rings, edges, false)
    }

    /// Ring-invariant states: one row per dwell bucket shared by all rings,
    /// plus "none" (`edges` empty: one row for "any ring" plus "none"). Same
    /// rules for `edges` as [`StateSpace::dwell`].
    pub const fn shared(rings: u32, edges: &[u16]) -> Option<StateSpace> {
        StateSpace::with_edges(rings, edges, true)
    }

    /// [`StateSpace::shared`] with every dwell bucket split by side (behind
    /// or ahead of the firing ring's centre): `2 (edges + 1) + 1` rows. A
    /// side word needs a tube of at least 3 rings.
    pub const fn shared_side(rings: u32, edges: &[u16]) -> Option<StateSpace> {
        match StateSpace::with_edges(rings, edges, true) {
            Some(space) if rings >= 3 => Some(StateSpace { side: true, ..space }),
            _ => None,
        }
    }

    const fn with_edges(rings: u32, edges: &[u16], shared: bool) -> Option<StateSpace> {
        let cap = if shared { SPACE_RINGS } else { MAX_TABLE_RINGS };
        if rings == 0 || rings > cap || edges.len() >= MAX_DWELL_BUCKETS {
            return None;
        }
        let mut stored = [0u16; MAX_DWELL_BUCKETS - 1];
        let mut rest = edges;
        let mut out: &mut [u16] = &mut stored;
        let mut previous = 1u16;
        while let ([edge, rest_in @ ..], [slot, rest_out @ ..]) = (rest, out) {
            if *edge <= previous {
                return None;
            }
            *slot = *edge;
            previous = *edge;
            rest = rest_in;
            out = rest_out;
        }
        Some(StateSpace {
            rings: rings as u16,
            edge_count: edges.len() as u8,
            edges: stored,
            shared,
            side: false,
        })
    }

    /// The same rows on a tube of `rings` rings: `None` for a space with rows
    /// per ring (its rows would change) or a ring count it cannot take.
    pub const fn on(&self, rings: u32) -> Option<StateSpace> {
        if !self.shared || rings == 0 || rings > SPACE_RINGS || (self.side && rings < 3) {
            return None;
        }
        Some(StateSpace { rings: rings as u16, ..*self })
    }

    /// Rings on the tube.
    pub const fn rings(&self) -> u32 {
        self.rings as u32
    }

    /// Dwell buckets per ring (1 for the paper's state space).
    pub const fn buckets(&self) -> usize {
        self.edge_count as usize + 1
    }

    /// The dwell edges (empty for the paper's state space).
    pub fn edges(&self) -> &[u16] {
        self.edges.get(..self.edge_count as usize).unwrap_or(&[])
    }

    /// Whether all rings share their rows (ring-invariant space).
    pub const fn is_shared(&self) -> bool {
        self.shared
    }

    /// Whether the rows are split by the sensor word's side.
    pub const fn has_side(&self) -> bool {
        self.side
    }

    /// Table rows this space uses: `rings * buckets + 1`, `buckets + 1`
    /// when shared, `2 buckets + 1` when shared by side.
    pub const fn count(&self) -> usize {
        if self.side {
            2 * self.buckets() + 1
        } else if self.shared {
            self.buckets() + 1
        } else {
            self.rings as usize * self.buckets() + 1
        }
    }

    /// The row of "none", the last one.
    pub const fn none_index(&self) -> usize {
        self.count() - 1
    }

    /// The state in row `index`, `None` past the last row.
    pub const fn decode(&self, index: usize) -> Option<State> {
        let buckets = self.buckets();
        if index == self.none_index() {
            Some(State::None)
        } else if index > self.none_index() {
            None
        } else if self.side {
            let side = if index < buckets { Side::Behind } else { Side::Ahead };
            Some(State::DwellSide { bucket: (index % buckets) as u8, side })
        } else if self.shared && self.edge_count == 0 {
            Some(State::AnyRing)
        } else if self.shared {
            Some(State::Dwell { bucket: index as u8 })
        } else if self.edge_count == 0 {
            Some(State::Ring(index as u8))
        } else {
            Some(State::RingDwell { ring: (index / buckets) as u8, bucket: (index % buckets) as u8 })
        }
    }

    /// The row of `state`, `None` if the state is not in this space.
    pub const fn index(&self, state: State) -> Option<usize> {
        match state {
            State::None => Some(self.none_index()),
            State::AnyRing if self.shared && !self.side && self.edge_count == 0 => Some(0),
            State::DwellSide { bucket, side } if self.side && (bucket as usize) < self.buckets() => {
                Some(bucket as usize + if let Side::Ahead = side { self.buckets() } else { 0 })
            }
            State::Dwell { bucket }
                if self.shared && !self.side && self.edge_count > 0 && (bucket as usize) < self.buckets() =>
            {
                Some(bucket as usize)
            }
            State::Ring(ring) if !self.shared && self.edge_count == 0 && (ring as u32) < self.rings() => {
                Some(ring as usize)
            }
            State::RingDwell { ring, bucket }
                if !self.shared
                    && self.edge_count > 0
                    && (ring as u32) < self.rings()
                    && (bucket as usize) < self.buckets() =>
            {
                Some(ring as usize * self.buckets() + bucket as usize)
            }
            _ => None,
        }
    }

    /// Edge `k` (`NO_EDGE` past the last one), in a `const fn`.
    const fn edge_or_none(&self, k: usize) -> u32 {
        if k >= self.edge_count as usize {
            return NO_EDGE;
        }
        let (mut rest, mut k): (&[u16], usize) = (&self.edges, k);
        while let [edge, tail @ ..] = rest {
            if k == 0 {
                return *edge as u32;
            }
            k -= 1;
            rest = tail;
        }
        NO_EDGE
    }

    /// The dwell bucket of dwell time `dwell`: the number of edges `<= dwell`
    /// (the definition; the trackers keep it incrementally, one step at a time).
    pub fn bucket(&self, dwell: u16) -> usize {
        self.edges().iter().take_while(|&&edge| edge <= dwell).count()
    }

    /// The row of ring `ring` firing for the `dwell`-th step in a row (1 on
    /// the first), the bolus on `side` of its centre (ignored by spaces
    /// without side rows); `None` for a ring beyond the tube. The definition
    /// the trackers ([`Tracker`], [`crate::GreedyPolicy`]) follow step by step.
    pub fn row(&self, ring: u32, dwell: u16, side: Side) -> Option<usize> {
        if ring >= self.rings() {
            return None;
        }
        let rule = RowRule::new(self);
        // At most 7 edges: the bucket fits a u32.
        let bucket = self.bucket(dwell) as u32;
        Some(rule.row(ring, bucket, rule.offset(matches!(side, Side::Ahead))))
    }

    /// The row of `sensor` after its ring has fired `dwell` steps in a row:
    /// [`StateSpace::row`] of its ring and side, "none" for no ring, several
    /// rings, or a word that does not fit the tube ([`SensorWord::one_on`]).
    pub fn row_of(&self, sensor: SensorWord, dwell: u16) -> usize {
        match sensor.one_on(self.rings()) {
            Some((ring, ahead)) => {
                let side = if ahead { Side::Ahead } else { Side::Behind };
                self.row(ring, dwell, side).unwrap_or(self.none_index())
            }
            None => self.none_index(),
        }
    }
}

/// The row rule, written once: ring `r` in dwell bucket `b` is row `r *
/// stride + b`, plus `ahead` for an ahead word. Stride 0 when all rings share
/// their rows, else `buckets`; `ahead` is `buckets` in a side space, else 0.
/// [`StateSpace::row`] applies it to a dwell time, the trackers to the bucket
/// they keep step by step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub(crate) struct RowRule {
    stride: u32,
    ahead: u32,
}

impl RowRule {
    pub(crate) const fn new(space: &StateSpace) -> RowRule {
        let buckets = space.buckets() as u32;
        RowRule {
            stride: if space.shared { 0 } else { buckets },
            ahead: if space.side { buckets } else { 0 },
        }
    }

    /// The row offset of a word's side: `ahead` for an ahead (two-bit) word, else 0.
    #[inline(always)]
    pub(crate) const fn offset(self, ahead: bool) -> u32 {
        if ahead {
            self.ahead
        } else {
            0
        }
    }

    /// The row of `ring` in `bucket`, `offset` ([`RowRule::offset`]) rows on.
    #[inline(always)]
    pub(crate) const fn row(self, ring: u32, bucket: u32, offset: u32) -> usize {
        (ring * self.stride + bucket + offset) as usize
    }
}

/// No further dwell edge (above every dwell a `u16` can count).
const NO_EDGE: u32 = u32::MAX;

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::string::ToString;

    fn ring(k: u32) -> SensorWord {
        SensorWord::firing(k).unwrap()
    }

    #[test]
    fn paper_space_is_one_row_per_ring_plus_none() {
        let space = StateSpace::paper(20).unwrap();
        assert_eq!(space.count(), 21);
        let mut t = Tracker::new(space);
        assert_eq!(t.observe(ring(3)), 3);
        assert_eq!(t.observe(ring(3)), 3);
        assert_eq!(t.observe(SensorWord::NONE), 20);
        assert_eq!(t.observe(ring(25)), 20, "ring beyond the tube reads as none");
        assert_eq!(space.decode(3).unwrap().to_string(), "ring 3");
        assert_eq!(space.decode(20).unwrap().to_string(), "none");
        assert_eq!(space.decode(21), None);
        assert!(StateSpace::paper(0).is_none() && StateSpace::paper(33).is_none());
        // Rows per ring stop at 32 rings; shared rows take any tube the bus carries.
        assert!(StateSpace::dwell(MAX_TABLE_RINGS + 1, &[2]).is_none());
        assert_eq!(StateSpace::shared_side(SPACE_RINGS, &[2]).map(|s| s.count()), Some(5));
        assert!(StateSpace::shared(SPACE_RINGS + 1, &[2]).is_none());
        assert_eq!(StateSpace::paper(32).unwrap().count(), 33);
    }

    #[test]
    fn dwell_space_counts_consecutive_steps_of_one_ring() {
        let space = StateSpace::dwell(20, &[2, 4]).unwrap();
        assert_eq!((space.buckets(), space.count()), (3, 61));
        let mut t = Tracker::new(space);
        let rows: std::vec::Vec<usize> = [5, 5, 5, 5, 5, 6, 6].iter().map(|&k| t.observe(ring(k))).collect();
        assert_eq!(rows, [15, 16, 16, 17, 17, 18, 19]);
        assert_eq!(t.observe(SensorWord::NONE), 60);
        assert_eq!(t.observe(ring(6)), 18, "none breaks the dwell");
        assert_eq!(space.decode(17).unwrap().to_string(), "ring 5 dwell 2");
        for i in 0..space.count() {
            assert_eq!(space.index(space.decode(i).unwrap()), Some(i));
        }
        assert_eq!(space.index(State::Ring(1)), None);
        assert!(StateSpace::dwell(20, &[3, 3]).is_none());
        assert!(StateSpace::dwell(20, &[1]).is_none());
        assert!(StateSpace::dwell(20, &[2, 3, 4, 5, 6, 7, 8, 9]).is_none());
        assert_eq!(StateSpace::dwell(32, &[2, 3, 4, 5, 6, 7, 8]).unwrap().count(), MAX_STATES);
    }

    #[test]
    fn shared_space_is_one_row_per_dwell_bucket_for_all_rings() {
        let space = StateSpace::shared(20, &[2, 4]).unwrap();
        assert!(space.is_shared());
        assert_eq!((space.buckets(), space.count(), space.none_index()), (3, 4, 3));
        let mut t = Tracker::new(space);
        let rows: std::vec::Vec<usize> =
            [5, 5, 5, 5, 6, 7, 7, 19].iter().map(|&k| t.observe(ring(k))).collect();
        assert_eq!(rows, [0, 1, 1, 2, 0, 0, 1, 0]);
        assert_eq!(t.observe(SensorWord::NONE), 3);
        assert_eq!(t.observe(ring(20)), 3, "ring beyond the tube reads as none");
        let names: std::vec::Vec<std::string::String> =
            (0..4).map(|i| space.decode(i).unwrap().to_string()).collect();
        assert_eq!(names, ["dwell 0", "dwell 1", "dwell 2", "none"]);
        for i in 0..space.count() {
            assert_eq!(space.index(space.decode(i).unwrap()), Some(i));
        }
        assert_eq!(space.decode(4), None);
        assert_eq!(space.index(State::RingDwell { ring: 0, bucket: 0 }), None);
        assert_eq!(space.index(State::AnyRing), None);
        let one = StateSpace::shared(20, &[]).unwrap();
        assert_eq!(one.count(), 2);
        assert_eq!(one.decode(0).unwrap().to_string(), "any ring");
        assert_eq!(one.index(State::AnyRing), Some(0));
        assert_eq!(one.index(State::Ring(0)), None);
        assert_eq!(StateSpace::paper(20).unwrap().index(State::AnyRing), None);
        let mut t = Tracker::new(one);
        assert_eq!((t.observe(ring(0)), t.observe(ring(13)), t.observe(SensorWord::NONE)), (0, 0, 1));
        assert!(StateSpace::shared(20, &[3, 3]).is_none() && StateSpace::shared(0, &[]).is_none());
        assert_ne!(StateSpace::shared(20, &[]), StateSpace::paper(20));
    }

    #[test]
    fn side_space_splits_every_dwell_bucket_by_side() {
        let space = StateSpace::shared_side(20, &[2, 8, 32]).unwrap();
        assert!(space.is_shared() && space.has_side());
        assert_eq!((space.buckets(), space.count(), space.none_index()), (4, 9, 8));
        let side = |k: u32, ahead: bool| {
            SensorWord::firing_side(k, if ahead { Side::Ahead } else { Side::Behind }, 20).unwrap()
        };
        let mut t = Tracker::new(space);
        // The dwell runs on through a change of side; a new ring restarts it.
        let stream = [(5, false), (5, true), (5, true), (5, false), (6, true), (19, true), (19, false)];
        let rows: std::vec::Vec<usize> = stream.iter().map(|&(k, a)| t.observe(side(k, a))).collect();
        assert_eq!(rows, [0, 5, 5, 1, 4, 4, 1]);
        assert_eq!(t.observe(SensorWord::NONE), 8);
        // A ring of a longer tube (a fault), or two firing neurons (a central space reads one): "none".
        assert_eq!(t.observe(SensorWord::firing_side(20, Side::Ahead, 21).unwrap()), 8);
        assert_eq!(t.observe(SensorWord::firing(1).unwrap().and(5, Side::Ahead).unwrap()), 8);
        let names: std::vec::Vec<std::string::String> =
            (0..9).map(|i| space.decode(i).unwrap().to_string()).collect();
        assert_eq!(names[..2], ["dwell 0 behind", "dwell 1 behind"]);
        assert_eq!(names[4..], ["dwell 0 ahead", "dwell 1 ahead", "dwell 2 ahead", "dwell 3 ahead", "none"]);
        for i in 0..space.count() {
            assert_eq!(space.index(space.decode(i).unwrap()), Some(i));
        }
        assert_eq!(space.index(State::Dwell { bucket: 0 }), None);
        assert_eq!(
            StateSpace::shared(20, &[2]).unwrap().index(State::DwellSide { bucket: 0, side: Side::Behind }),
            None
        );
        assert_ne!(space, StateSpace::shared(20, &[2, 8, 32]).unwrap());
        assert!(StateSpace::shared_side(2, &[]).is_none() && StateSpace::shared_side(20, &[1]).is_none());
        assert_eq!(StateSpace::shared_side(3, &[]).unwrap().count(), 3);
        // A space without side rows reads a side word by its ring alone.
        let mut plain = Tracker::new(StateSpace::shared(20, &[2, 8, 32]).unwrap());
        let rows: std::vec::Vec<usize> = stream.iter().map(|&(k, a)| plain.observe(side(k, a))).collect();
        assert_eq!(rows, [0, 1, 1, 1, 0, 0, 1]);
    }
}
