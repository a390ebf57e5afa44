//! Row labels: each row named by the dwell range it covers, written through
//! `Display` so a firmware can print them without an allocator.

use super::{State, StateSpace};
use crate::bus::Side;

impl StateSpace {
    /// The dwell times bucket `bucket` covers, `None` past the last bucket.
    pub fn dwell_range(&self, bucket: usize) -> Option<DwellRange> {
        if bucket >= self.buckets() {
            return None;
        }
        let edges = self.edges();
        let first = match bucket.checked_sub(1) {
            None => 1,
            Some(previous) => edges.get(previous).copied().unwrap_or(1),
        };
        // Edges are at least 2, so the step before the next edge is at least 1.
        let last = edges.get(bucket).map(|&next| next.saturating_sub(1));
        Some(DwellRange { first, last })
    }

    /// The name of row `index` with the dwell range it covers: "dwell 1",
    /// "dwell 2-7", "ring 3 dwell 32+", "ring 3", "any ring", "dwell 8-31
    /// ahead", "ahead" (a side space without edges), "none". `None` past the
    /// last row. A [`State`]'s own name counts buckets instead ("dwell 1" is
    /// bucket 1), the stable key.
    pub fn label(&self, index: usize) -> Option<Label> {
        let state = self.decode(index)?;
        let range = |bucket: u8| self.dwell_range(usize::from(bucket));
        let label = match state {
            State::Dwell { bucket } => Label::Dwell { ring: None, range: range(bucket)?, side: None },
            State::RingDwell { ring, bucket } => {
                Label::Dwell { ring: Some(ring), range: range(bucket)?, side: None }
            }
            State::DwellSide { side, .. } if self.edge_count == 0 => Label::Side(side),
            State::DwellSide { bucket, side } => {
                Label::Dwell { ring: None, range: range(bucket)?, side: Some(side) }
            }
            other => Label::State(other),
        };
        Some(label)
    }
}
/// The dwell times one bucket covers (consecutive steps the ring has fired,
/// 1 on the first): `first ..= last`, or `first` and on. Shown as "1",
/// "2-7" or "32+".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct DwellRange {
    /// The shortest dwell in the bucket.
    pub first: u16,
    /// The longest, `None` for the last bucket (no upper bound).
    pub last: Option<u16>,
}

impl core::fmt::Display for DwellRange {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.last {
            None => write!(f, "{}+", self.first),
            Some(last) if last == self.first => write!(f, "{last}"),
            Some(last) => write!(f, "{}-{last}", self.first),
        }
    }
}

/// A row's name by the dwell range it covers ([`StateSpace::label`]),
/// written out by its `Display`: no allocation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Label {
    /// A state without dwell buckets: its own name.
    State(State),
    /// A side space's row without dwell edges: "behind" or "ahead".
    Side(Side),
    /// A dwell bucket, of one ring or of all, on one side or either.
    Dwell {
        /// The ring, when rows are per ring.
        ring: Option<u8>,
        /// The dwell times of the bucket.
        range: DwellRange,
        /// The side, in a side space.
        side: Option<Side>,
    },
}

impl core::fmt::Display for Label {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Label::State(state) => state.fmt(f),
            Label::Side(side) => f.write_str(side.name()),
            Label::Dwell { ring, range, side } => {
                if let Some(ring) = ring {
                    write!(f, "ring {ring} ")?;
                }
                write!(f, "dwell {range}")?;
                match side {
                    Some(side) => write!(f, " {}", side.name()),
                    None => Ok(()),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::string::ToString;

    #[test]
    fn labels_name_the_dwell_ranges() {
        let labels = |space: StateSpace| -> std::vec::Vec<std::string::String> {
            (0..=space.count()).filter_map(|s| space.label(s)).map(|l| l.to_string()).collect()
        };
        let shared = StateSpace::shared(20, &[2, 8, 32]).unwrap();
        assert_eq!(labels(shared), ["dwell 1", "dwell 2-7", "dwell 8-31", "dwell 32+", "none"]);
        let dwell = labels(StateSpace::dwell(20, &[3]).unwrap());
        assert_eq!(dwell[..3], ["ring 0 dwell 1-2", "ring 0 dwell 3+", "ring 1 dwell 1-2"]);
        assert_eq!(dwell.len(), 41);
        let side = labels(StateSpace::shared_side(20, &[32]).unwrap());
        assert_eq!(
            side,
            ["dwell 1-31 behind", "dwell 32+ behind", "dwell 1-31 ahead", "dwell 32+ ahead", "none"]
        );
        assert_eq!(labels(StateSpace::shared_side(20, &[]).unwrap()), ["behind", "ahead", "none"]);
        assert_eq!(labels(StateSpace::shared(20, &[]).unwrap()), ["any ring", "none"]);
        assert_eq!(labels(StateSpace::paper(3).unwrap()), ["ring 0", "ring 1", "ring 2", "none"]);
        assert_eq!(shared.dwell_range(1), Some(DwellRange { first: 2, last: Some(7) }));
        assert_eq!(shared.dwell_range(4), None);
        assert_eq!(StateSpace::paper(3).unwrap().dwell_range(0), Some(DwellRange { first: 1, last: None }));
    }
}
