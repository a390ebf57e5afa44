//! Window actions: which of the M = 5 rings around the firing ring contract.

use crate::bus::{ActuatorWord, SensorWord, MAX_RINGS};

/// Rings in a window, M in the paper: i-2 .. i+2 around the firing ring i.
pub const WINDOW_LEN: u32 = 5;

/// One of the 2^M window actions, in the paper's notation
/// `[a_{i-2} a_{i-1} a_i a_{i+1} a_{i+2}]`.
///
/// Bit `d` (0 = least significant) is `a_{i-2+d}`, so the human policy
/// `[1 1 0 0 0]` is `0b00011`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Window(u8);

/// A window string that is not M characters of `0`/`1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct WindowParseError;

impl core::fmt::Display for WindowParseError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "a window is {WINDOW_LEN} characters of 0 and 1, written a(i-2)..a(i+2), e.g. 11000")
    }
}

impl core::error::Error for WindowParseError {}

impl Window {
    /// Number of distinct windows, 2^M.
    pub const COUNT: usize = 1 << WINDOW_LEN;
    /// The paper's human policy `[1 1 0 0 0]`: contract the two rings behind the bolus.
    pub const HUMAN: Window = Window(0b00011);
    /// Nothing contracts (also what a local controller's step names: no one window decided it).
    pub const EMPTY: Window = Window(0);

    /// The window with action index `index` (its bits), `None` if `index >= 2^M`.
    pub const fn from_index(index: usize) -> Option<Window> {
        if index < Self::COUNT {
            Some(Window(index as u8))
        } else {
            None
        }
    }

    /// The action index, `0 .. 2^M`.
    pub const fn index(self) -> usize {
        self.0 as usize
    }

    /// Parses the paper's notation, e.g. `"11000"`; spaces and brackets are ignored.
    pub fn parse(text: &str) -> Result<Window, WindowParseError> {
        let mut bits = 0u8;
        let mut count = 0u32;
        for c in text.chars().filter(|c| !matches!(c, ' ' | '[' | ']')) {
            let bit = match c {
                '0' => 0,
                '1' => 1,
                _ => return Err(WindowParseError),
            };
            if count >= WINDOW_LEN {
                return Err(WindowParseError);
            }
            bits |= bit << count;
            count += 1;
        }
        if count == WINDOW_LEN {
            Ok(Window(bits))
        } else {
            Err(WindowParseError)
        }
    }

    /// Whether `a_{i-2+d}` is set, for `d` in `0..M`.
    pub const fn bit(self, d: u32) -> bool {
        d < WINDOW_LEN && (self.0 >> d) & 1 == 1
    }

    /// The paper's notation as ASCII bytes, `a_{i-2}` first.
    pub fn notation(self) -> [u8; WINDOW_LEN as usize] {
        let mut out = [b'0'; WINDOW_LEN as usize];
        for (d, c) in (0u32..).zip(out.iter_mut()) {
            if self.bit(d) {
                *c = b'1';
            }
        }
        out
    }

    /// The rings this window contracts around every firing ring of
    /// `sensor`, on a periodic tube of `rings` rings (wrapping round): the
    /// union of the window placed around each. No firing ring, a word that
    /// does not fit the tube ([`SensorWord::fits`]), or a ring count the bus
    /// cannot carry, contracts nothing. One firing ring (the paper's word)
    /// takes the one-ring path, [`Window::around`].
    #[inline(always)]
    pub fn actuate(self, sensor: SensorWord, rings: u32) -> ActuatorWord {
        let mut word = ActuatorWord::RELAXED;
        self.actuate_into(&sensor, rings, &mut word);
        word
    }

    /// [`Window::actuate`] ORed into `word` in place (a word is a few
    /// hundred bytes: a caller that holds one saves the copies).
    #[inline(always)]
    pub fn actuate_into(self, sensor: &SensorWord, rings: u32, word: &mut ActuatorWord) {
        let (fire, _) = sensor.low();
        if sensor.used_words() <= 1 && fire & fire.wrapping_sub(1) == 0 && (WINDOW_LEN..=32).contains(&rings)
        {
            // No bit or one bit in the first word, on a tube of 5 to 32 rings (the paper's case).
            if sensor.used_words() == 1 {
                word.or_low(self.low_bits(fire.trailing_zeros(), rings));
            }
            return;
        }
        self.actuate_all(sensor, rings, word);
    }

    /// [`Window::actuate_into`] of a word with several firing rings, one past ring 31, or a
    /// tube of under 5 or over 32 rings.
    #[inline(never)]
    fn actuate_all(self, sensor: &SensorWord, rings: u32, word: &mut ActuatorWord) {
        if rings == 0 || rings > MAX_RINGS || !sensor.fits(rings) {
            return;
        }
        for ring in sensor.rings() {
            self.place(word, ring, rings);
        }
    }

    /// [`Window::actuate`] for a word already decoded to its one ring
    /// ([`SensorWord::ring_on`]; `None`: contracts nothing).
    #[inline(always)]
    pub(crate) fn around(self, centre: Option<u32>, rings: u32) -> ActuatorWord {
        let Some(centre) = centre else { return ActuatorWord::RELAXED };
        if rings == 0 || rings > MAX_RINGS || centre >= rings {
            return ActuatorWord::RELAXED;
        }
        if !(WINDOW_LEN..=32).contains(&rings) {
            let mut word = ActuatorWord::RELAXED;
            self.place(&mut word, centre, rings);
            return word;
        }
        ActuatorWord::from_bits(self.low_bits(centre, rings))
    }

    /// The window's rings around ring `centre` (< `rings`, 5 <= `rings` <= 32) as bits.
    #[inline(always)]
    fn low_bits(self, centre: u32, rings: u32) -> u32 {
        if centre >= rings {
            return 0;
        }
        // O(1), no division (Cortex-M0 has none): shift the 5 window bits so
        // a_{i-2} lands on ring centre - 2 (mod rings), then fold the bits
        // that ran past the last ring back to ring 0. With rings >= 5 the
        // shift is below rings and one fold suffices. 32-bit shifts only (a
        // variable 64-bit shift is a library call on a Cortex-M): the bits
        // below ring `rings` are `window << start` masked, the folded ones
        // `window >> (rings - start)`, taken as `(window >> 1) >> (rings -
        // start - 1)` since rings - start can be 32.
        let start = if centre >= 2 { centre - 2 } else { centre + rings - 2 };
        // 5 <= rings <= 32 and start < rings: every shift below is in 0..32.
        let mask = u32::MAX >> (u32::BITS - rings);
        let bits = u32::from(self.0);
        let below = bits.wrapping_shl(start) & mask;
        let folded = (bits >> 1).wrapping_shr(rings - start - 1);
        below | folded
    }

    /// Adds this window's rings around `centre` (< `rings` <= `MAX_RINGS`)
    /// to `word`, ring by ring, wrapping without a division.
    fn place(self, word: &mut ActuatorWord, centre: u32, rings: u32) {
        if rings < WINDOW_LEN {
            *word = word.union(&self.actuate_by_ring(centre, rings));
            return;
        }
        let start = if centre >= 2 { centre - 2 } else { centre + rings - 2 };
        for d in 0..WINDOW_LEN {
            if self.bit(d) {
                let ring = start + d;
                word.set(if ring >= rings { ring - rings } else { ring });
            }
        }
    }

    /// The reference definition, ring by ring; used for tubes shorter than
    /// a window, where the window wraps onto itself.
    pub(crate) fn actuate_by_ring(self, centre: u32, rings: u32) -> ActuatorWord {
        let mut word = ActuatorWord::RELAXED;
        for d in 0..WINDOW_LEN {
            if self.bit(d) {
                // ring = centre + d - 2 (mod rings), without going negative; `checked_rem`, so
                // no division-by-zero panic is linked (a tube of 0 rings places nothing).
                if let Some(ring) = (centre + d + 2 * rings - 2).checked_rem(rings) {
                    word = word.with(ring);
                }
            }
        }
        word
    }
}

impl core::fmt::Display for Window {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        for d in 0..WINDOW_LEN {
            f.write_str(if self.bit(d) { "1" } else { "0" })?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn human_window_contracts_the_two_rings_behind() {
        let w = Window::parse("11000").unwrap();
        assert_eq!(w, Window::HUMAN);
        let word = w.actuate(SensorWord::firing(10).unwrap(), 20);
        assert_eq!(word.low_bits(), (1 << 8) | (1 << 9));
    }

    #[test]
    fn window_wraps_round_the_periodic_tube() {
        let w = Window::parse("[1 0 0 0 1]").unwrap();
        let word = w.actuate(SensorWord::firing(0).unwrap(), 20);
        assert_eq!(word.low_bits(), (1 << 18) | (1 << 2));
        let word = w.actuate(SensorWord::firing(19).unwrap(), 20);
        assert_eq!(word.low_bits(), (1 << 17) | (1 << 1));
    }

    #[test]
    fn shift_and_fold_equals_the_ring_by_ring_definition() {
        for rings in (1..=70).chain([100, 1000, MAX_RINGS]) {
            for centre in (0..rings).filter(|c| rings <= 70 || c % 37 < 3 || c + 3 > rings) {
                let sensor = SensorWord::firing(centre).unwrap();
                for i in 0..Window::COUNT {
                    let w = Window::from_index(i).unwrap();
                    assert_eq!(
                        w.actuate(sensor, rings),
                        w.actuate_by_ring(centre, rings),
                        "{rings} {centre} {w}"
                    );
                }
            }
        }
        assert!(Window::HUMAN.actuate(SensorWord::firing(20).unwrap(), 20).is_relaxed());
        assert!(Window::HUMAN.actuate(SensorWord::firing(1).unwrap(), MAX_RINGS + 1).is_relaxed());
    }

    /// Around several firing rings a window contracts the union (OR) of the
    /// single-ring windows: neighbours, far apart, across the wrap, on short
    /// and wide tubes, for every window.
    #[test]
    fn window_around_several_rings_is_the_union_of_single_ring_windows() {
        let mut x = 0x9E37_79B9u32;
        for rings in [3, 5, 20, 32, 33, 100, 1024] {
            for _ in 0..200 {
                let mut sensor = SensorWord::NONE;
                let mut want = [ActuatorWord::RELAXED; Window::COUNT];
                for _ in 0..1 + x % 4 {
                    x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                    let ring =
                        if x & 0x100 == 0 { (x >> 16) % rings } else { rings - 1 - (x >> 20) % 3.min(rings) };
                    let side = if x & 0x200 == 0 { crate::Side::Behind } else { crate::Side::Ahead };
                    sensor = sensor.and(ring, side).unwrap();
                }
                for (i, want) in want.iter_mut().enumerate() {
                    let w = Window::from_index(i).unwrap();
                    for ring in sensor.rings() {
                        *want = want.union(&w.actuate_by_ring(ring, rings));
                    }
                    assert_eq!(w.actuate(sensor, rings), *want, "{rings} rings, {w}, {sensor:?}");
                }
            }
        }
        // A word with a ring off the tube contracts nothing.
        let off = SensorWord::firing(3).unwrap().and(20, crate::Side::Behind).unwrap();
        assert!(Window::HUMAN.actuate(off, 20).is_relaxed());
    }

    #[test]
    fn no_firing_ring_contracts_nothing() {
        assert!(Window::from_index(31).unwrap().actuate(SensorWord::NONE, 20).is_relaxed());
    }

    #[test]
    fn notation_round_trips_every_window() {
        for i in 0..Window::COUNT {
            let w = Window::from_index(i).unwrap();
            let text = w.notation();
            assert_eq!(Window::parse(core::str::from_utf8(&text).unwrap()), Ok(w));
        }
        assert!(Window::parse("1100").is_err());
        assert!(Window::parse("110001").is_err());
        assert!(Window::parse("11a00").is_err());
    }
}
