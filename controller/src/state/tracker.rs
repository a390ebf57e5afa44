//! The tracker: the row rule applied one sensor word at a time, with the
//! dwell bucket kept incrementally.

use super::{RowRule, StateSpace};
use crate::bus::SensorWord;

/// Turns the stream of sensor words into rows, remembering the dwell time:
/// [`StateSpace::row_of`] one step at a time. What the learning controller
/// runs, and what a host (the Python door) uses to name the rows it sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Tracker {
    space: StateSpace,
    rule: RowRule,
    ring: Option<u32>,
    dwell: u16,
    /// `space.bucket(dwell)`, kept up to date one step at a time (the dwell
    /// only ever grows by one or restarts at one), so a step costs one
    /// comparison with `next_edge` instead of a walk over the edges.
    bucket: u8,
    /// The edge that ends `bucket` (`NO_EDGE`, `u32::MAX`, past the last one).
    next_edge: u32,
}

impl Tracker {
    /// A tracker of `space`, at the start of an episode.
    pub const fn new(space: StateSpace) -> Tracker {
        Tracker {
            space,
            rule: RowRule::new(&space),
            ring: None,
            dwell: 0,
            bucket: 0,
            next_edge: space.edge_or_none(0),
        }
    }

    /// The state space.
    pub const fn space(&self) -> &StateSpace {
        &self.space
    }

    /// The ring of the last observed word, if it fitted the tube.
    pub const fn ring(&self) -> Option<u32> {
        self.ring
    }

    /// Consecutive steps the last observed ring has fired (1 on the first,
    /// saturating at `u16::MAX`); 0 when no ring fired.
    pub const fn dwell(&self) -> u16 {
        self.dwell
    }

    /// Whether the last observed ring also fired the step before.
    #[cfg(feature = "learning")]
    pub(crate) const fn same_ring(&self) -> bool {
        self.dwell > 1
    }

    /// Forgets the history (start of an episode).
    pub fn reset(&mut self) {
        self.ring = None;
        self.dwell = 0;
        self.bucket = 0;
    }

    /// The row for this step's sensor word. A word that does not fit the
    /// tube (a ring beyond it: a bus fault) or with several firing neurons
    /// (a central space reads one) reads as "none", whose windows contract nothing. Spaces
    /// without side rows ignore the side; the dwell counts steps of the same
    /// ring, whichever its side.
    /// The word by value or by reference (it is a few hundred bytes).
    pub fn observe(&mut self, sensor: impl core::borrow::Borrow<SensorWord>) -> usize {
        let Some((ring, ahead)) = sensor.borrow().one_on(self.space.rings()) else {
            self.ring = None;
            self.dwell = 0;
            self.bucket = 0;
            return self.space.none_index();
        };
        if self.ring == Some(ring) {
            self.dwell = self.dwell.saturating_add(1);
            // Edges are >= 2 and strictly increasing: at most one is crossed.
            if u32::from(self.dwell) >= self.next_edge {
                self.bucket += 1;
                self.next_edge = self.space.edge_or_none(usize::from(self.bucket));
            }
        } else {
            self.ring = Some(ring);
            self.dwell = 1;
            self.bucket = 0;
            self.next_edge = self.space.edge_or_none(0);
        }
        self.rule.row(ring, u32::from(self.bucket), self.rule.offset(ahead))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bus::Side;
    use crate::state::State;

    #[test]
    fn incremental_bucket_equals_the_definition() {
        // A deterministic pseudo-random walk of firing rings with long and short dwells.
        for edges in [&[2u16][..], &[2, 8], &[3, 4, 5, 40], &[2, 3, 4, 5, 6, 7, 300]] {
            let space = StateSpace::dwell(6, edges).unwrap();
            let mut t = Tracker::new(space);
            let (mut x, mut ring, mut dwell) = (12345u32, 0u32, 0u16);
            for _ in 0..5000 {
                x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                let next = if (x >> 16) % 23 == 0 { (x >> 8) % 7 } else { ring }; // 6 = none
                let sensor = if next == 6 { SensorWord::NONE } else { SensorWord::firing(next).unwrap() };
                dwell = if next != 6 && next == ring && dwell > 0 {
                    dwell.saturating_add(1)
                } else {
                    u16::from(next != 6)
                };
                ring = next;
                let want = if next == 6 {
                    space.none_index()
                } else {
                    next as usize * space.buckets() + space.bucket(dwell)
                };
                assert_eq!(space.row_of(sensor, dwell), want);
                assert_eq!(t.observe(sensor), want, "edges {edges:?}, ring {next}, dwell {dwell}");
                assert_eq!(t.dwell(), dwell);
            }
        }
    }

    /// The tracker's rows are the definition's ([`StateSpace::row_of`] of the
    /// word and its dwell) on every shape of space, side words and faults included.
    #[test]
    fn tracker_follows_the_row_rule_on_every_shape() {
        let mut x = 0x9E37_79B9u32;
        for rings in [3, 5, 20, 32] {
            for edges in [&[][..], &[2], &[2, 8, 32], &[3, 4, 5, 6, 7, 8, 65535]] {
                for space in [
                    StateSpace::paper(rings).filter(|_| edges.is_empty()),
                    StateSpace::dwell(rings, edges),
                    StateSpace::shared(rings, edges),
                    StateSpace::shared_side(rings, edges),
                ]
                .into_iter()
                .flatten()
                {
                    let mut t = Tracker::new(space);
                    let (mut ring, mut dwell, mut last) = (0u32, 0u16, None);
                    for _ in 0..3000 {
                        x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                        if (x >> 16).is_multiple_of(13) {
                            ring = (x >> 8) % (rings + 2);
                        }
                        let side = if x & 0x40 == 0 { Side::Behind } else { Side::Ahead };
                        let sensor = match (x >> 4) % 17 {
                            0 => {
                                SensorWord::firing(3).and_then(|w| w.and(5, side)).unwrap_or(SensorWord::NONE)
                            }
                            _ => SensorWord::firing_side(ring, side, rings).unwrap_or(SensorWord::NONE),
                        };
                        let fired = sensor.ring_on(rings);
                        dwell = match fired {
                            None => 0,
                            Some(r) if Some(r) == last => dwell.saturating_add(1),
                            Some(_) => 1,
                        };
                        last = fired;
                        let row = t.observe(sensor);
                        assert_eq!(row, space.row_of(sensor, dwell), "{space:?} {sensor:?} dwell {dwell}");
                        assert_eq!((t.ring(), t.dwell()), (fired, dwell));
                        let named = space.decode(row).unwrap();
                        match fired {
                            Some(r) => assert_eq!(space.row(r, dwell, sensor.side().unwrap()), Some(row)),
                            None => assert_eq!(named, State::None),
                        }
                    }
                }
            }
        }
        let space = StateSpace::shared_side(20, &[2]).unwrap();
        assert_eq!(space.row(20, 1, Side::Behind), None);
        assert_eq!(space.row(19, 5, Side::Ahead), Some(3));
    }
}
