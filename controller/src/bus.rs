//! The two words that cross the plant-controller bus.

/// The most rings a bus word can address: one bit per ring in a `u32`.
pub const MAX_RINGS: u32 = 32;

/// What the neuron layer reports each control step: at most one firing ring,
/// and, from a side-aware sensor, which of its neighbours bulges more.
///
/// Bit `k` alone means ring `k` fires; no bit set means no neuron fires (no
/// bolus, or one too small to press on the membrane), which is a state in
/// its own right. A side-aware sensor ([`SensorWord::firing_side`]) also
/// sets the next ring's bit, `k + 1` (mod the ring count), when ring `k + 1`
/// bulges more than ring `k - 1`: the bolus is ahead of the firing ring's
/// centre. One firing ring never sets two bits, so the two-bit word is
/// decodable on a tube of at least 3 rings. Every constructor keeps the word
/// one of these shapes: no bit, one bit, two neighbouring bits `k, k + 1`,
/// or bits `0` and `k >= 2` (ring `k` is the last ring and ring 0 is ahead).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SensorWord(u32);

/// Which neighbour of the firing ring bulges more (a side-aware sensor).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Side {
    /// Ring `k - 1` bulges at least as much as ring `k + 1`: the bolus is
    /// at or behind the firing ring's centre (also any one-bit word).
    Behind,
    /// Ring `k + 1` bulges more: the bolus is ahead of the centre.
    Ahead,
}

impl SensorWord {
    /// No neuron fires.
    pub const NONE: SensorWord = SensorWord(0);

    /// Ring `ring` fires; `None` if the ring does not fit in the word.
    pub const fn firing(ring: u32) -> Option<SensorWord> {
        if ring < MAX_RINGS {
            Some(SensorWord(1 << ring))
        } else {
            None
        }
    }

    /// Ring `ring` of a tube of `rings` fires, with the bolus on `side` of
    /// its centre; `None` unless `3 <= rings <= 32` and `ring < rings`.
    pub const fn firing_side(ring: u32, side: Side, rings: u32) -> Option<SensorWord> {
        if rings < 3 || rings > MAX_RINGS || ring >= rings {
            return None;
        }
        let next = if ring + 1 == rings { 0 } else { ring + 1 };
        match side {
            Side::Behind => Some(SensorWord(1 << ring)),
            Side::Ahead => Some(SensorWord((1 << ring) | (1 << next))),
        }
    }

    /// Reads a word off the bus; `None` unless it is one of the shapes above
    /// (no bit, one bit, or a firing ring's bit with its next ring's bit).
    pub const fn from_bits(bits: u32) -> Option<SensorWord> {
        let pair = bits.count_ones() == 2;
        let neighbours = pair && (bits >> bits.trailing_zeros()) == 0b11;
        let wrapped = pair && bits & 0b11 == 0b01;
        if bits.count_ones() <= 1 || neighbours || wrapped {
            Some(SensorWord(bits))
        } else {
            None
        }
    }

    /// The raw bits, as sent on the bus.
    pub const fn bits(self) -> u32 {
        self.0
    }

    /// The firing ring, or `None` when no neuron fires. No popcount (the
    /// Cortex-M has none): a valid word with bit 0 set, bit 1 clear and
    /// another bit set is the wrapped two-bit word.
    pub const fn ring(self) -> Option<u32> {
        if self.0 == 0 {
            None
        } else if self.0 & 0b11 == 0b01 && self.0 != 1 {
            // Bits 0 and k >= 2: ring k fires, ring 0 (next after the last) is ahead.
            Some(31 - self.0.leading_zeros())
        } else {
            Some(self.0.trailing_zeros())
        }
    }

    /// Which neighbour of the firing ring bulges more: `Ahead` for a two-bit
    /// word, `Behind` for one bit, `None` when no neuron fires.
    pub const fn side(self) -> Option<Side> {
        if self.0 == 0 {
            None
        } else if self.0 & (self.0 - 1) == 0 {
            Some(Side::Behind)
        } else {
            Some(Side::Ahead)
        }
    }

    /// The firing ring if the word fits a tube of `rings` rings
    /// ([`SensorWord::fits`]), else `None` (no ring fires, or a bus fault):
    /// [`SensorWord::ring`] and `fits` in one pass, the decode of every
    /// control step. One trailing-zero count (a few instructions on a
    /// Cortex-M0, which has no CLZ), and no rebuilt word to compare with.
    #[inline(always)]
    pub const fn ring_on(self, rings: u32) -> Option<u32> {
        let bits = self.0;
        if bits == 0 {
            return None;
        }
        let low = bits.trailing_zeros();
        // The bits from the lowest one on: 1 for a one-bit word, 0b11 for neighbours.
        let from_low = bits >> low;
        if from_low == 1 {
            return if low < rings { Some(low) } else { None };
        }
        if rings < 3 || rings > MAX_RINGS {
            return None;
        }
        if from_low == 0b11 {
            // Ring `low` with ring `low + 1` ahead: both on the tube.
            if low + 1 < rings {
                Some(low)
            } else {
                None
            }
        } else if bits == 1 | 1 << (rings - 1) {
            // The last ring, with ring 0 ahead (wrapped).
            Some(rings - 1)
        } else {
            None
        }
    }

    /// Whether the word fits a tube of `rings` rings: its firing ring is on
    /// the tube and, for a two-bit word, its second bit is the next ring
    /// (mod `rings`, so a wrapped word needs ring `rings - 1` to fire).
    pub const fn fits(self, rings: u32) -> bool {
        let bits = self.0;
        // No bit or one bit (the paper's word) first: two instructions and a compare.
        if bits & bits.wrapping_sub(1) == 0 {
            return bits == 0 || bits.trailing_zeros() < rings;
        }
        match self.ring() {
            Some(ring) if rings >= 3 && ring < rings => {
                let next = if ring + 1 == rings { 0 } else { ring + 1 };
                bits == (1 << ring) | (1 << next)
            }
            _ => false,
        }
    }
}

/// The muscles that contract during the next control step: bit `k` = ring `k`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ActuatorWord(u32);

impl ActuatorWord {
    /// No ring contracts.
    pub const RELAXED: ActuatorWord = ActuatorWord(0);

    /// Any bit pattern is a valid actuator word.
    pub const fn from_bits(bits: u32) -> ActuatorWord {
        ActuatorWord(bits)
    }

    /// The raw bits, as sent on the bus.
    pub const fn bits(self) -> u32 {
        self.0
    }

    /// Whether ring `ring` contracts (false for rings beyond the word).
    pub const fn contracts(self, ring: u32) -> bool {
        ring < MAX_RINGS && (self.0 >> ring) & 1 == 1
    }

    /// This word with ring `ring` contracting too (unchanged if out of range).
    pub const fn with(self, ring: u32) -> ActuatorWord {
        if ring < MAX_RINGS {
            ActuatorWord(self.0 | (1 << ring))
        } else {
            self
        }
    }

    /// True when no ring contracts.
    pub const fn is_relaxed(self) -> bool {
        self.0 == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;

    #[test]
    fn sensor_word_holds_at_most_one_ring() {
        assert_eq!(SensorWord::NONE.ring(), None);
        assert_eq!(SensorWord::firing(7).map(SensorWord::ring), Some(Some(7)));
        assert_eq!(SensorWord::firing(32), None);
        assert_eq!(SensorWord::from_bits(0b1010), None);
        assert_eq!(SensorWord::from_bits(1 << 31).and_then(SensorWord::ring), Some(31));
        assert_eq!(SensorWord::firing(7).and_then(SensorWord::side), Some(Side::Behind));
        assert_eq!(SensorWord::NONE.side(), None);
    }

    /// Every (ring, side) of every tube of 3..=32 rings round-trips through
    /// the bus bits, and fits its own tube; no other two-bit word is read.
    #[test]
    fn side_words_decode_to_their_ring_and_side() {
        for rings in 3..=MAX_RINGS {
            for ring in 0..rings {
                for side in [Side::Behind, Side::Ahead] {
                    let word = SensorWord::firing_side(ring, side, rings).unwrap();
                    let read = SensorWord::from_bits(word.bits()).unwrap();
                    assert_eq!((read.ring(), read.side()), (Some(ring), Some(side)), "{rings} {ring}");
                    assert!(read.fits(rings), "{rings} {ring} {side:?}");
                }
            }
        }
        assert_eq!(SensorWord::firing_side(19, Side::Ahead, 20).map(SensorWord::bits), Some(1 | 1 << 19));
        assert_eq!(SensorWord::firing_side(0, Side::Ahead, 2), None);
        assert_eq!(SensorWord::firing_side(20, Side::Behind, 20), None);
        assert_eq!(SensorWord::firing_side(3, Side::Behind, 33), None);
        for bits in [0b1010u32, 0b1001_0000, 0b111, u32::MAX, 1 << 31 | 1 << 1] {
            assert_eq!(SensorWord::from_bits(bits), None, "{bits:#b}");
        }
        // A wrapped word fits only the tube whose last ring is its firing ring.
        let wrapped = SensorWord::from_bits(1 | 1 << 19).unwrap();
        assert!(wrapped.fits(20) && !wrapped.fits(21) && !wrapped.fits(19));
        let pair = SensorWord::from_bits(0b1100).unwrap();
        assert_eq!((pair.ring(), pair.fits(4), pair.fits(3), pair.fits(20)), (Some(2), true, false, true));
        assert!(!SensorWord::firing(5).unwrap().fits(5) && SensorWord::NONE.fits(0));
        let ring_two_of_three = SensorWord::from_bits(0b101).unwrap();
        assert_eq!((ring_two_of_three.ring(), ring_two_of_three.fits(3)), (Some(2), true));
    }

    /// `ring_on` is `ring` where the word `fits`, else `None`, for every
    /// word of up to two bits (and a few more) on every tube of 0..=32 rings.
    #[test]
    fn ring_on_is_ring_where_the_word_fits() {
        let mut words = std::vec![0u32, u32::MAX, 0b111, 0b1011];
        for a in 0..32 {
            for b in a..32 {
                words.push(1 << a | 1 << b);
            }
        }
        for rings in 0..=MAX_RINGS {
            for &bits in &words {
                let word = SensorWord(bits);
                let want = if word.fits(rings) { word.ring() } else { None };
                assert_eq!(word.ring_on(rings), want, "{bits:#b} on {rings} rings");
            }
        }
    }

    #[test]
    fn actuator_word_sets_and_reads_rings() {
        let w = ActuatorWord::RELAXED.with(3).with(19).with(40);
        assert!(w.contracts(3) && w.contracts(19));
        assert!(!w.contracts(4) && !w.contracts(40));
        assert_eq!(w.bits(), (1 << 3) | (1 << 19));
    }
}
