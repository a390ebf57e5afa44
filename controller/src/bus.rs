//! The two words that cross the plant-controller bus, for tubes of up to
//! [`MAX_RINGS`] rings.
//!
//! Both are fixed-capacity bitsets (no allocator): [`BUS_WORDS`] `u32`s, one
//! bit per ring, ring `k` in bit `k % 32` of word `k / 32`. Each also keeps
//! how many of its words are in use (the highest word with a bit, plus one),
//! so every operation touches only those: one word on the paper's 20-ring
//! tube, whatever the capacity. The capacity is set at build time by
//! `PERISTALSIS_BUS_RINGS` (a multiple of 32, from 32 to [`WIRE_RINGS`];
//! default [`DEFAULT_BUS_RINGS`] = 1024, what the host, the plant and the tests
//! use): the firmware builds set it to their tube capacity
//! (`scripts/firmware-build.sh`), since RAM grows by `MAX_RINGS / 4` bytes per
//! sensor word and `MAX_RINGS / 8` per actuator word, frame buffers included.
//! Words on the wire carry their own word count, so builds of different widths
//! talk to each other; a `Setup` of a tube past [`MAX_RINGS`] is refused as
//! not fitting.

mod sensor;
#[cfg(test)]
mod tests;

pub use sensor::{SensorWord, Side};

/// The bus width when `PERISTALSIS_BUS_RINGS` is not set: the host's, the plant's, every test's.
pub const DEFAULT_BUS_RINGS: u32 = 1024;

/// The widest bus the frame protocol can carry: 255 words of 32 rings (the
/// word count is a byte).
pub const WIRE_RINGS: u32 = 255 * 32;

/// The most rings a bus word can address (a multiple of 32): `PERISTALSIS_BUS_RINGS`
/// at build time, else [`DEFAULT_BUS_RINGS`]. Anything else is a compile error.
pub const MAX_RINGS: u32 = bus_rings(option_env!("PERISTALSIS_BUS_RINGS"));

/// The most rings a state space (and so a `Setup` frame) names: [`MAX_RINGS`],
/// and at least the default bus's 1024, so a narrower build still reads a wide
/// tube's `Setup` and refuses it as not fitting.
pub const SPACE_RINGS: u32 = if MAX_RINGS > DEFAULT_BUS_RINGS { MAX_RINGS } else { DEFAULT_BUS_RINGS };

/// The bus width `text` names (decimal), checked at compile time: a multiple of
/// 32 from 32 to [`WIRE_RINGS`]; `None`: [`DEFAULT_BUS_RINGS`].
const fn bus_rings(text: Option<&str>) -> u32 {
    let Some(text) = text else { return DEFAULT_BUS_RINGS };
    let bytes = text.as_bytes();
    assert!(!bytes.is_empty(), "PERISTALSIS_BUS_RINGS is empty: a multiple of 32 rings, 32 ..= 8160");
    let mut rings = 0u32;
    let mut rest = bytes;
    while let [digit, tail @ ..] = rest {
        assert!(
            digit.is_ascii_digit(),
            "PERISTALSIS_BUS_RINGS: decimal digits only (a multiple of 32 rings)"
        );
        assert!(rings <= WIRE_RINGS, "PERISTALSIS_BUS_RINGS: at most 8160 rings (255 words of 32)");
        rings = rings * 10 + (*digit - b'0') as u32;
        rest = tail;
    }
    assert!(rings.is_multiple_of(32), "PERISTALSIS_BUS_RINGS: a multiple of 32 rings (whole bus words)");
    assert!(rings >= 32 && rings <= WIRE_RINGS, "PERISTALSIS_BUS_RINGS: 32 ..= 8160 rings");
    rings
}

/// `u32` words of one bit plane at capacity: `MAX_RINGS / 32`.
pub const BUS_WORDS: usize = (MAX_RINGS / 32) as usize;

/// Words of a bit plane that hold a tube of `rings` rings: `ceil(rings / 32)`.
pub const fn words_for(rings: u32) -> usize {
    rings.div_ceil(32) as usize
}

/// The bits of word `word` below ring `rings` (all of them for a word wholly on the tube).
#[inline(always)]
pub(crate) const fn tube_mask(word: usize, rings: u32) -> u32 {
    let first = (word as u32).saturating_mul(32);
    if rings >= first.saturating_add(32) {
        u32::MAX
    } else if rings <= first {
        0
    } else {
        u32::MAX >> (32 - (rings - first))
    }
}

/// The number of words in use of `planes`: the highest nonzero one, plus one.
pub(crate) fn used(plane: &[u32; BUS_WORDS]) -> u16 {
    // At most BUS_WORDS <= 255 words.
    plane.iter().rposition(|&w| w != 0).map_or(0, |i| i as u16 + 1)
}

/// The muscles that contract during the next control step: bit `k` = ring `k`.
/// Equality compares the words in use only (the rest are zero in both).
#[derive(Clone, Copy, Debug, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ActuatorWord {
    /// Words in use: every word from `len` on is zero, word `len - 1` is not.
    len: u16,
    bits: [u32; BUS_WORDS],
}

impl PartialEq for ActuatorWord {
    #[inline]
    fn eq(&self, other: &Self) -> bool {
        self.len == other.len && self.words() == other.words()
    }
}

impl Default for ActuatorWord {
    fn default() -> Self {
        ActuatorWord::RELAXED
    }
}

impl ActuatorWord {
    /// No ring contracts.
    pub const RELAXED: ActuatorWord = ActuatorWord { len: 0, bits: [0; BUS_WORDS] };

    /// Rings 0..32 of `bits` (bit `k` = ring `k`) contract; any pattern is a word.
    pub const fn from_bits(bits: u32) -> ActuatorWord {
        let mut word = ActuatorWord::RELAXED;
        word.bits[0] = bits;
        word.len = (bits != 0) as u16;
        word
    }

    /// The word of these bit-plane words (ring `32 i + b` = bit `b` of
    /// `words[i]`); `None` if there are more than [`BUS_WORDS`].
    pub fn from_words(words: &[u32]) -> Option<ActuatorWord> {
        let mut word = ActuatorWord::RELAXED;
        word.bits.get_mut(..words.len())?.copy_from_slice(words);
        word.len = used(&word.bits);
        Some(word)
    }

    /// The words in use, lowest rings first (empty when relaxed).
    pub fn words(&self) -> &[u32] {
        self.bits.get(..usize::from(self.len)).unwrap_or(&self.bits)
    }

    /// Rings 0..32 as bits (the whole word on a tube of up to 32 rings).
    pub const fn low_bits(&self) -> u32 {
        self.bits[0]
    }

    /// Rings `64 k .. 64 k + 64` as bits (0 past the word's end).
    #[inline(always)]
    pub fn word64(&self, k: usize) -> u64 {
        let word = |i: usize| u64::from(self.bits.get(i).copied().unwrap_or(0));
        word(2 * k) | word(2 * k + 1) << 32
    }

    /// Whether ring `ring` contracts (false for rings beyond the word).
    pub fn contracts(&self, ring: u32) -> bool {
        self.bits.get((ring / 32) as usize).is_some_and(|w| (w >> (ring % 32)) & 1 == 1)
    }

    /// This word with ring `ring` contracting too (unchanged if out of range).
    pub fn with(mut self, ring: u32) -> ActuatorWord {
        self.set(ring);
        self
    }

    /// Ring `ring` contracts too (nothing changes if it is out of range).
    #[inline(always)]
    pub fn set(&mut self, ring: u32) {
        let w = (ring / 32) as usize;
        if let Some(bits) = self.bits.get_mut(w) {
            *bits |= 1 << (ring % 32);
            if w as u16 >= self.len {
                self.len = w as u16 + 1;
            }
        }
    }

    /// Rings `32 w + b` for each set bit `b` of `bits` contract too (a word
    /// at a time); nothing past the bus.
    #[inline(always)]
    pub(crate) fn or_word(&mut self, w: usize, bits: u32) {
        if let Some(word) = self.bits.get_mut(w) {
            *word |= bits;
            if bits != 0 && w as u16 >= self.len {
                self.len = w as u16 + 1;
            }
        }
    }

    /// Only rings 0..32 of `bits` contract, in place (the words in use
    /// before are cleared: one store on a tube of up to 32 rings).
    #[inline(always)]
    pub fn set_low(&mut self, bits: u32) {
        for w in self.bits.iter_mut().take(usize::from(self.len)).skip(1) {
            *w = 0;
        }
        self.bits[0] = bits;
        self.len = u16::from(bits != 0);
    }

    /// Rings 0..32 of `bits` contract too.
    #[inline(always)]
    pub fn or_low(&mut self, bits: u32) {
        self.bits[0] |= bits;
        if self.len == 0 && bits != 0 {
            self.len = 1;
        }
    }

    /// The rings of `self` or `other`.
    pub fn union(mut self, other: &ActuatorWord) -> ActuatorWord {
        for (a, b) in self.bits.iter_mut().zip(other.words()) {
            *a |= b;
        }
        self.len = self.len.max(other.len);
        self
    }

    /// The rings of `self` that are not in `other`.
    pub fn minus(mut self, other: &ActuatorWord) -> ActuatorWord {
        for (a, b) in self.bits.iter_mut().zip(other.words()) {
            *a &= !b;
        }
        self.len = used(&self.bits);
        self
    }

    /// True when no ring contracts.
    pub const fn is_relaxed(&self) -> bool {
        self.len == 0
    }

    /// The contracting rings, ascending.
    pub fn rings(&self) -> impl Iterator<Item = u32> + '_ {
        set_bits(self.words())
    }
}

/// The set bits of a bit plane as ring numbers, ascending.
pub(crate) fn set_bits(words: &[u32]) -> impl Iterator<Item = u32> + '_ {
    words.iter().zip(0u32..).flat_map(|(&w, i)| {
        let mut rest = w;
        core::iter::from_fn(move || {
            if rest == 0 {
                return None;
            }
            let b = rest.trailing_zeros();
            rest &= rest - 1;
            Some(i * 32 + b)
        })
    })
}
