//! The two words that cross the plant-controller bus.

/// The most rings a bus word can address: one bit per ring in a `u32`.
pub const MAX_RINGS: u32 = 32;

/// What the neuron layer reports each control step: at most one firing ring.
///
/// Bit `k` set means ring `k` fires; no bit set means no neuron fires (no
/// bolus, or one too small to press on the membrane), which is a state in
/// its own right. The invariant "at most one bit" is enforced by every
/// constructor, so a controller can trust it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SensorWord(u32);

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

    /// Reads a word off the bus; `None` if more than one bit is set.
    pub const fn from_bits(bits: u32) -> Option<SensorWord> {
        if bits.count_ones() <= 1 {
            Some(SensorWord(bits))
        } else {
            None
        }
    }

    /// The raw bits, as sent on the bus.
    pub const fn bits(self) -> u32 {
        self.0
    }

    /// The firing ring, or `None` when no neuron fires.
    pub const fn ring(self) -> Option<u32> {
        if self.0 == 0 {
            None
        } else {
            Some(self.0.trailing_zeros())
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

    #[test]
    fn sensor_word_holds_at_most_one_ring() {
        assert_eq!(SensorWord::NONE.ring(), None);
        assert_eq!(SensorWord::firing(7).map(SensorWord::ring), Some(Some(7)));
        assert_eq!(SensorWord::firing(32), None);
        assert_eq!(SensorWord::from_bits(0b1010), None);
        assert_eq!(SensorWord::from_bits(1 << 31).and_then(SensorWord::ring), Some(31));
    }

    #[test]
    fn actuator_word_sets_and_reads_rings() {
        let w = ActuatorWord::RELAXED.with(3).with(19).with(40);
        assert!(w.contracts(3) && w.contracts(19));
        assert!(!w.contracts(4) && !w.contracts(40));
        assert_eq!(w.bits(), (1 << 3) | (1 << 19));
    }
}
