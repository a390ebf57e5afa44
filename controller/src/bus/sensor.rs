//! The sensor word: which neurons fire, and on which side of each the bolus is.

use super::{set_bits, tube_mask, used, words_for, BUS_WORDS, MAX_RINGS};

/// What the neuron layer reports each control step: the firing neurons
/// (none, one, or several at once), and for each, from a side-aware sensor,
/// which of its neighbours bulges more.
///
/// Two bit planes of [`BUS_WORDS`] words each: bit `k` of the *fire* plane
/// means ring `k` fires; bit `k` of the *ahead* plane means ring `k` fires
/// and ring `k + 1` (mod the ring count) bulges more than ring `k - 1`: the
/// bolus is ahead of the firing ring's centre ([`Side::Ahead`]). An ahead bit
/// is only ever set with its fire bit, so every firing neuron keeps its own
/// side however many fire together (neighbours included). No bit set means
/// no neuron fires (no bolus, or one too small to press on the membrane),
/// which is a state in its own right.
///
/// The central state spaces read one firing neuron ([`SensorWord::ring_on`]):
/// a word with several reads as "none" there; a scene whose sensing can
/// fire several is for fixed windows ([`crate::Window::actuate`] contracts
/// the union) and the local controller.
/// Equality compares the words in use only (the rest are zero in both).
#[derive(Clone, Copy, Debug, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SensorWord {
    /// Words in use: from `len` on both planes are zero, and the fire
    /// plane's word `len - 1` is not (so equal words are equal values).
    len: u16,
    fire: [u32; BUS_WORDS],
    ahead: [u32; BUS_WORDS],
}

/// Which neighbour of the firing ring bulges more (a side-aware sensor).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Side {
    /// Ring `k - 1` bulges at least as much as ring `k + 1`: the bolus is
    /// at or behind the firing ring's centre (also any word of a sensor
    /// without sides).
    Behind,
    /// Ring `k + 1` bulges more: the bolus is ahead of the centre.
    Ahead,
}

impl PartialEq for SensorWord {
    #[inline]
    fn eq(&self, other: &Self) -> bool {
        self.len == other.len
            && self.fire_words() == other.fire_words()
            && self.ahead_words() == other.ahead_words()
    }
}

impl Default for SensorWord {
    fn default() -> Self {
        SensorWord::NONE
    }
}

impl SensorWord {
    /// No neuron fires.
    pub const NONE: SensorWord = SensorWord { len: 0, fire: [0; BUS_WORDS], ahead: [0; BUS_WORDS] };

    /// Ring `ring` fires (behind); `None` if the ring does not fit in the word.
    pub fn firing(ring: u32) -> Option<SensorWord> {
        SensorWord::NONE.and(ring, Side::Behind)
    }

    /// Ring `ring` of a tube of `rings` fires, with the bolus on `side` of
    /// its centre; `None` unless `3 <= rings <= MAX_RINGS` and `ring < rings`
    /// (a side needs two distinct neighbours).
    pub fn firing_side(ring: u32, side: Side, rings: u32) -> Option<SensorWord> {
        if !(3..=MAX_RINGS).contains(&rings) || ring >= rings {
            return None;
        }
        SensorWord::NONE.and(ring, side)
    }

    /// This word with ring `ring` firing too, on `side` (replacing its side
    /// if it fired already); `None` if the ring does not fit in the word.
    pub fn and(mut self, ring: u32, side: Side) -> Option<SensorWord> {
        if self.set(ring, side) {
            Some(self)
        } else {
            None
        }
    }

    /// Ring `ring` fires too, on `side` (in place: what a plant building
    /// its word each step uses); false, and nothing changed, if the ring
    /// does not fit in the word.
    #[inline(always)]
    pub fn set(&mut self, ring: u32, side: Side) -> bool {
        let (w, bit) = ((ring / 32) as usize, 1u32 << (ring % 32));
        let (Some(fire), Some(ahead)) = (self.fire.get_mut(w), self.ahead.get_mut(w)) else {
            return false;
        };
        *fire |= bit;
        match side {
            Side::Ahead => *ahead |= bit,
            Side::Behind => *ahead &= !bit,
        }
        if w as u16 >= self.len {
            self.len = w as u16 + 1;
        }
        true
    }

    /// No neuron fires, in place: only the words in use are cleared.
    #[inline(always)]
    pub fn clear(&mut self) {
        let n = usize::from(self.len);
        if n <= 1 {
            // One word at most (any word of a tube of up to 32 rings): two stores, no memset call.
            self.fire[0] = 0;
            self.ahead[0] = 0;
        } else if let (Some(fire), Some(ahead)) = (self.fire.get_mut(..n), self.ahead.get_mut(..n)) {
            fire.fill(0);
            ahead.fill(0);
        }
        self.len = 0;
    }

    /// Reads a word off the bus from its two planes (equal lengths, at
    /// most [`BUS_WORDS`] words, every ahead bit with its fire bit); `None`
    /// otherwise.
    pub fn from_planes(fire: &[u32], ahead: &[u32]) -> Option<SensorWord> {
        if fire.len() != ahead.len() || fire.iter().zip(ahead).any(|(f, a)| a & !f != 0) {
            return None;
        }
        let mut word = SensorWord::NONE;
        word.fire.get_mut(..fire.len())?.copy_from_slice(fire);
        word.ahead.get_mut(..ahead.len())?.copy_from_slice(ahead);
        word.len = used(&word.fire);
        Some(word)
    }

    /// The fire plane's words in use (empty when no neuron fires).
    pub fn fire_words(&self) -> &[u32] {
        self.fire.get(..usize::from(self.len)).unwrap_or(&self.fire)
    }

    /// The ahead plane's words, as many as [`SensorWord::fire_words`].
    pub fn ahead_words(&self) -> &[u32] {
        self.ahead.get(..usize::from(self.len)).unwrap_or(&self.ahead)
    }

    /// Whether no neuron fires.
    pub const fn is_none(&self) -> bool {
        self.len == 0
    }

    /// How many neurons fire.
    pub fn count(&self) -> u32 {
        self.fire_words().iter().map(|w| w.count_ones()).sum()
    }

    /// The firing rings, ascending.
    pub fn rings(&self) -> impl Iterator<Item = u32> + '_ {
        set_bits(self.fire_words())
    }

    /// The lowest firing ring (the firing ring of a one-neuron word), or
    /// `None` when no neuron fires.
    #[inline]
    pub fn ring(&self) -> Option<u32> {
        match (self.len, self.fire[0]) {
            (0, _) => None,
            // Ring 0..32 fires (every word of a tube of up to 32 rings): one trailing-zero count.
            (_, low) if low != 0 => Some(low.trailing_zeros()),
            _ => self.rings().next(),
        }
    }

    /// The side of the lowest firing ring, `None` when no neuron fires.
    pub fn side(&self) -> Option<Side> {
        self.ring().and_then(|ring| self.side_of(ring))
    }

    /// The side of ring `ring`, `None` if it does not fire.
    pub fn side_of(&self, ring: u32) -> Option<Side> {
        let w = (ring / 32) as usize;
        let (&fire, &ahead) = (self.fire.get(w)?, self.ahead.get(w)?);
        if (fire >> (ring % 32)) & 1 == 0 {
            None
        } else if (ahead >> (ring % 32)) & 1 == 1 {
            Some(Side::Ahead)
        } else {
            Some(Side::Behind)
        }
    }

    /// Rings 0..32 of the fire and ahead planes: the whole word when
    /// [`SensorWord::used_words`] is at most 1 (a tube of up to 32 rings).
    #[inline(always)]
    pub const fn low(&self) -> (u32, u32) {
        (self.fire[0], self.ahead[0])
    }

    /// Words in use (0 when no neuron fires; 1 for any word of a tube of up to 32 rings).
    #[inline(always)]
    pub const fn used_words(&self) -> usize {
        self.len as usize
    }

    /// The firing ring and whether it is ahead, if exactly one neuron fires
    /// and the word fits a tube of `rings` rings ([`SensorWord::fits`]);
    /// else `None` (none fires, several do, or a bus fault). The decode of
    /// every control step of a central controller: on a tube of up to 32
    /// rings one word, one trailing-zero count.
    #[inline(always)]
    pub fn one_on(&self, rings: u32) -> Option<(u32, bool)> {
        let top = usize::from(self.len).checked_sub(1)?;
        let (&bits, &ahead) = (self.fire.get(top)?, self.ahead.get(top)?);
        if bits & bits.wrapping_sub(1) != 0 {
            return None;
        }
        // Exactly one bit in the top word; the words below must be empty.
        if top > 0 && self.fire.get(..top)?.iter().any(|&w| w != 0) {
            return None;
        }
        let ring = top as u32 * 32 + bits.trailing_zeros();
        (ring < rings).then_some((ring, ahead != 0))
    }

    /// The firing ring if exactly one neuron fires and the word fits a tube
    /// of `rings` rings ([`SensorWord::one_on`] without the side).
    #[inline(always)]
    pub fn ring_on(&self, rings: u32) -> Option<u32> {
        self.one_on(rings).map(|(ring, _)| ring)
    }

    /// Whether every firing ring is on a tube of `rings` rings (touches one word).
    pub fn fits(&self, rings: u32) -> bool {
        let Some(top) = usize::from(self.len).checked_sub(1) else { return true };
        top < words_for(rings) && self.fire.get(top).is_some_and(|&w| w & !tube_mask(top, rings) == 0)
    }
}
