//! The set of contracting rings, for any tube length: what the actuator
//! word says on the bus (up to 32 rings), and what an open-loop driver
//! hands the plant directly for longer tubes.

use controller::ActuatorWord;

/// Rings of one tube, as a bitset of 64-ring words (ring k is bit k % 64 of
/// word k / 64). Bits beyond the tube are always clear.
#[derive(Debug, PartialEq, Eq)]
pub struct RingSet {
    rings: u32,
    words: Vec<u64>,
}

clone_by_field!(RingSet { rings, words });

impl RingSet {
    /// No ring of a tube of `rings` rings.
    pub fn new(rings: u32) -> RingSet {
        RingSet { rings, words: vec![0; (rings as usize).div_ceil(64)] }
    }

    /// Every ring of a tube of `rings` rings.
    pub fn all(rings: u32) -> RingSet {
        let mut set = RingSet::new(rings);
        set.insert_all();
        set
    }

    /// Adds every ring of the tube (the set becomes [`Self::all`], in place).
    pub fn insert_all(&mut self) {
        for (i, word) in self.words.iter_mut().enumerate() {
            *word = low_bits(self.rings.saturating_sub(i as u32 * 64));
        }
    }

    /// The rings of `word` on a tube of `rings` rings (bits beyond the tube dropped).
    pub fn from_word(word: ActuatorWord, rings: u32) -> RingSet {
        let mut set = RingSet::new(rings);
        for (k, slot) in set.words.iter_mut().enumerate() {
            *slot = word.word64(k) & low_bits(rings.saturating_sub(k as u32 * 64));
        }
        set
    }

    /// Number of rings of the tube this set belongs to.
    pub fn rings(&self) -> u32 {
        self.rings
    }

    /// Adds ring `ring`; returns false (and changes nothing) for a ring beyond the tube.
    pub fn insert(&mut self, ring: u32) -> bool {
        let Some(word) = self.words.get_mut(ring as usize / 64) else {
            return false;
        };
        if ring >= self.rings {
            return false;
        }
        *word |= 1 << (ring % 64);
        true
    }

    /// Whether ring `ring` is in the set (false beyond the tube).
    pub fn contains(&self, ring: u32) -> bool {
        self.words.get(ring as usize / 64).is_some_and(|w| (w >> (ring % 64)) & 1 == 1)
    }

    /// Empties the set.
    pub fn clear(&mut self) {
        self.words.iter_mut().for_each(|w| *w = 0);
    }

    /// Whether no ring is in the set.
    pub fn is_empty(&self) -> bool {
        self.words.iter().all(|&w| w == 0)
    }

    /// The rings in the set, ascending.
    pub fn iter(&self) -> impl Iterator<Item = u32> + '_ {
        self.words.iter().enumerate().flat_map(|(i, &w)| set_bits(w).map(move |b| i as u32 * 64 + b))
    }

    /// The maximal runs of consecutive rings in the set, ascending, as
    /// `first..end` ranges (a run may cross a 64-ring word).
    #[inline(always)]
    pub(super) fn runs(&self) -> impl Iterator<Item = std::ops::Range<u32>> + '_ {
        let mut from = 0;
        std::iter::from_fn(move || {
            let first = self.next_from(from, false)?;
            let end = self.next_from(first, true).unwrap_or(self.rings);
            from = end;
            Some(first..end)
        })
    }

    /// The first ring at or after `from` that is in the set (`absent`:
    /// that is not, below the tube's end).
    #[inline(always)]
    pub(super) fn next_from(&self, from: u32, absent: bool) -> Option<u32> {
        let mut word = from as usize / 64;
        let mut bits = self.words.get(word)?;
        let mut w = if absent { !bits } else { *bits } & (u64::MAX << (from % 64));
        loop {
            if w != 0 {
                let ring = word as u32 * 64 + w.trailing_zeros();
                return (ring < self.rings).then_some(ring);
            }
            word += 1;
            bits = self.words.get(word)?;
            w = if absent { !bits } else { *bits };
        }
    }

    /// The 64-ring words.
    pub(super) fn words(&self) -> &[u64] {
        &self.words
    }

    pub(super) fn words_mut(&mut self) -> &mut [u64] {
        &mut self.words
    }
}

/// The `rings` lowest bits set (all 64 for 64 or more).
pub(super) fn low_bits(rings: u32) -> u64 {
    if rings >= 64 {
        u64::MAX
    } else {
        (1u64 << rings) - 1
    }
}

/// The set bits of `w`, lowest first.
pub(super) fn set_bits(mut w: u64) -> impl Iterator<Item = u32> {
    std::iter::from_fn(move || {
        if w == 0 {
            return None;
        }
        let bit = w.trailing_zeros();
        w &= w - 1;
        Some(bit)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ring_set_holds_rings_of_its_tube_only() {
        let mut set = RingSet::new(130);
        assert!(set.is_empty());
        assert!(set.insert(0) && set.insert(64) && set.insert(129));
        assert!(!set.insert(130) && !set.insert(u32::MAX));
        assert_eq!(set.iter().collect::<Vec<_>>(), vec![0, 64, 129]);
        assert!(set.contains(64) && !set.contains(65) && !set.contains(130));
        set.clear();
        assert!(set.is_empty());
        let word = ActuatorWord::from_bits((1 << 3) | (1 << 19) | (1 << 25));
        assert_eq!(RingSet::from_word(word, 20).iter().collect::<Vec<_>>(), vec![3, 19]);
        assert_eq!(RingSet::from_word(word, 32).iter().collect::<Vec<_>>(), vec![3, 19, 25]);
    }

    /// Runs are the maximal stretches of the set, across word boundaries
    /// and up to the tube's end, against a ring-by-ring scan.
    #[test]
    fn runs_are_the_maximal_stretches_of_the_set() {
        let by_scan = |set: &RingSet| {
            let mut runs: Vec<std::ops::Range<u32>> = Vec::new();
            for ring in set.iter() {
                match runs.last_mut() {
                    Some(run) if run.end == ring => run.end += 1,
                    _ => runs.push(ring..ring + 1),
                }
            }
            runs
        };
        let mut seed = 0x9E37_79B9_7F4A_7C15_u64;
        for rings in [1, 5, 20, 63, 64, 65, 130, 200] {
            for density in [0, 1, 2, 3, 4] {
                let mut set = RingSet::new(rings);
                for ring in 0..rings {
                    seed ^= seed << 13;
                    seed ^= seed >> 7;
                    seed ^= seed << 17;
                    if seed % 4 < density {
                        set.insert(ring);
                    }
                }
                assert_eq!(set.runs().collect::<Vec<_>>(), by_scan(&set), "{rings} rings, density {density}");
            }
        }
        let mut all = RingSet::new(130);
        (0..130).for_each(|r| assert!(all.insert(r)));
        assert_eq!(all.runs().collect::<Vec<_>>(), vec![0..130]);
        assert_eq!(all, RingSet::all(130));
        assert_eq!(RingSet::all(64).iter().count(), 64);
        assert_eq!(RingSet::new(130).runs().count(), 0);
    }
}
