//! The payload codec: how each field type of a message is laid out in
//! bytes (little-endian integers), with the checks its decoding makes. The
//! layout table in `schema` lists each message's fields; this says what a
//! field is on the wire. Nothing here knows about framing (COBS, CRC).

use super::codes::{Build, ErrorCode, FrameError};
use crate::bus::{ActuatorWord, SensorWord, BUS_WORDS};
use crate::schedule::{Decay, Schedule};
use crate::settings::{Epsilon, Exploration, Params, Update};
use crate::state::{StateSpace, MAX_DWELL_BUCKETS};
use crate::value::DefaultFixed;
use crate::window::Window;

/// Writes bytes into a buffer from its start; bytes past its end are
/// dropped (the layout table sizes every buffer, so none are).
pub(super) struct Writer<'a> {
    buf: &'a mut [u8],
    at: usize,
}

impl<'a> Writer<'a> {
    /// A writer at the start of `buf`.
    pub(super) fn new(buf: &'a mut [u8]) -> Self {
        Writer { buf, at: 0 }
    }

    /// What has been written so far.
    pub(super) fn bytes_so_far(&self) -> &[u8] {
        self.buf.get(..self.at).unwrap_or(&[])
    }

    /// One byte.
    pub(super) fn u8(&mut self, b: u8) {
        if let Some(slot) = self.buf.get_mut(self.at) {
            *slot = b;
        }
        self.at += 1;
    }

    /// Bytes in order.
    pub(super) fn bytes(&mut self, bs: &[u8]) {
        for &b in bs {
            self.u8(b);
        }
    }

    /// `n` zero bytes (reserved or unserved payload).
    #[cfg(not(feature = "learning"))]
    pub(super) fn zeros(&mut self, n: usize) {
        (0..n).for_each(|_| self.u8(0));
    }
}

/// Reads bytes from a buffer from its start; bytes past its end read as 0
/// (the frame's length is checked before its payload is read).
pub(super) struct Reader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    /// A reader at the start of `buf`.
    pub(super) fn new(buf: &'a [u8]) -> Self {
        Reader { buf, at: 0 }
    }

    /// The next `N` bytes.
    pub(super) fn array<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        for slot in out.iter_mut() {
            *slot = self.buf.get(self.at).copied().unwrap_or(0);
            self.at += 1;
        }
        out
    }

    /// Skips `n` bytes (reserved payload).
    #[cfg(not(feature = "learning"))]
    pub(super) fn skip(&mut self, n: usize) {
        self.at += n;
    }

    /// Whether every byte was read, and none past the end: a payload of a
    /// kind with a variable length must be exactly its fields.
    pub(super) fn at_end(&self) -> bool {
        self.at == self.buf.len()
    }
}

/// A type as a payload field: its length, its bytes, and its decoding,
/// which refuses bytes no value has. Most fields have one length; a bus
/// word's depends on its value (`MIN ..= LEN`).
pub(super) trait Field: Sized {
    /// Bytes on the wire (at most, for a field of variable length).
    const LEN: usize;
    /// The fewest bytes on the wire.
    const MIN: usize = Self::LEN;
    /// Bytes on the wire of this value.
    fn len(&self) -> usize {
        Self::LEN
    }
    /// Writes the field.
    fn put(&self, w: &mut Writer<'_>);
    /// Reads the field.
    fn take(r: &mut Reader<'_>) -> Result<Self, FrameError>;
}

/// Little-endian integers.
macro_rules! int_fields {
    ($($t:ty),*) => {$(
        impl Field for $t {
            const LEN: usize = core::mem::size_of::<$t>();
            fn put(&self, w: &mut Writer<'_>) {
                w.bytes(&self.to_le_bytes());
            }
            fn take(r: &mut Reader<'_>) -> Result<Self, FrameError> {
                Ok(<$t>::from_le_bytes(r.array()))
            }
        }
    )*};
}
int_fields!(u8, u16, u32, u64);

/// A fixed-point value: its `i32` bits (I8F24).
impl Field for DefaultFixed {
    const LEN: usize = 4;
    fn put(&self, w: &mut Writer<'_>) {
        w.bytes(&self.to_bits().to_le_bytes());
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, FrameError> {
        Ok(DefaultFixed::from_bits(i32::from_le_bytes(r.array())))
    }
}

/// 0 or 1.
/// 0 central, 1 local (the byte `Setup` reserved before: older hosts send 0).
impl Field for crate::local::Topology {
    const LEN: usize = 1;
    fn put(&self, w: &mut Writer<'_>) {
        w.u8(*self as u8);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, FrameError> {
        crate::local::Topology::from_u8(u8::take(r)?).ok_or(FrameError::Payload)
    }
}

impl Field for bool {
    const LEN: usize = 1;
    fn put(&self, w: &mut Writer<'_>) {
        w.u8(u8::from(*self));
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, FrameError> {
        match u8::take(r)? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(FrameError::Payload),
        }
    }
}

// The word count goes in a byte.
const _: () = assert!(BUS_WORDS <= 255);

/// A bus word's wire form: a word count `n` (`u8`, at most
/// [`BUS_WORDS`]), then its `n` words of 32 rings each, lowest rings first,
/// each a little-endian `u32`. `n` is the word's own (the highest word with a
/// bit, plus one: 0 for no ring, 1 on a tube of up to 32 rings), so each word
/// has one encoding: a count past it (a zero top word) is refused.
fn put_plane(words: &[u32], w: &mut Writer<'_>) {
    for word in words {
        word.put(w);
    }
}

/// Reads `n` words of a plane into the front of `out`.
fn take_plane(n: usize, out: &mut [u32; BUS_WORDS], r: &mut Reader<'_>) -> Result<(), FrameError> {
    for slot in out.get_mut(..n).ok_or(FrameError::Payload)? {
        *slot = u32::take(r)?;
    }
    Ok(())
}

/// The count byte, refused past [`BUS_WORDS`].
fn take_count(r: &mut Reader<'_>) -> Result<usize, FrameError> {
    let n = usize::from(u8::take(r)?);
    if n > BUS_WORDS {
        return Err(FrameError::Payload);
    }
    Ok(n)
}

/// The count, then the fire plane's `n` words, then the ahead plane's `n`
/// words ([`SensorWord`]); an ahead bit without its fire bit, or a zero top
/// word, is refused.
impl Field for SensorWord {
    const LEN: usize = 1 + 2 * 4 * BUS_WORDS;
    const MIN: usize = 1;
    fn len(&self) -> usize {
        1 + 2 * 4 * self.used_words()
    }
    fn put(&self, w: &mut Writer<'_>) {
        // At most BUS_WORDS <= 255 words.
        w.u8(self.used_words() as u8);
        put_plane(self.fire_words(), w);
        put_plane(self.ahead_words(), w);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, FrameError> {
        let n = take_count(r)?;
        let (mut fire, mut ahead) = ([0u32; BUS_WORDS], [0u32; BUS_WORDS]);
        take_plane(n, &mut fire, r)?;
        take_plane(n, &mut ahead, r)?;
        let word = SensorWord::from_planes(&fire, &ahead).ok_or(FrameError::Payload)?;
        if word.used_words() != n {
            return Err(FrameError::Payload);
        }
        Ok(word)
    }
}

/// The count, then the `n` words ([`ActuatorWord`]); a zero top word is refused.
impl Field for ActuatorWord {
    const LEN: usize = 1 + 4 * BUS_WORDS;
    const MIN: usize = 1;
    fn len(&self) -> usize {
        1 + 4 * self.words().len()
    }
    fn put(&self, w: &mut Writer<'_>) {
        // At most BUS_WORDS <= 255 words.
        w.u8(self.words().len() as u8);
        put_plane(self.words(), w);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, FrameError> {
        let n = take_count(r)?;
        let mut bits = [0u32; BUS_WORDS];
        take_plane(n, &mut bits, r)?;
        let word = ActuatorWord::from_words(&bits).ok_or(FrameError::Payload)?;
        if word.words().len() != n {
            return Err(FrameError::Payload);
        }
        Ok(word)
    }
}

/// The window's index, `u8` (below 32).
impl Field for Window {
    const LEN: usize = 1;
    fn put(&self, w: &mut Writer<'_>) {
        // Window indices are below 32.
        w.u8(self.index() as u8);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, FrameError> {
        Window::from_index(usize::from(u8::take(r)?)).ok_or(FrameError::Payload)
    }
}

/// `u8`: 1 greedy, 2 learn.
impl Field for Build {
    const LEN: usize = 1;
    fn put(&self, w: &mut Writer<'_>) {
        w.u8(*self as u8);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, FrameError> {
        match u8::take(r)? {
            1 => Ok(Build::Greedy),
            2 => Ok(Build::Learn),
            _ => Err(FrameError::Payload),
        }
    }
}

/// `u8`, [`ErrorCode::from_u8`].
impl Field for ErrorCode {
    const LEN: usize = 1;
    fn put(&self, w: &mut Writer<'_>) {
        w.u8(*self as u8);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, FrameError> {
        ErrorCode::from_u8(u8::take(r)?).ok_or(FrameError::Payload)
    }
}

/// `u32` in units of 2^-16; above 1 (65536) is refused.
impl Field for Epsilon {
    const LEN: usize = 4;
    fn put(&self, w: &mut Writer<'_>) {
        self.bits().put(w);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, FrameError> {
        Epsilon::from_bits(u32::take(r)?).ok_or(FrameError::Payload)
    }
}

/// alpha, then gamma (each I8F24 bits).
impl Field for Params<DefaultFixed> {
    const LEN: usize = 2 * DefaultFixed::LEN;
    fn put(&self, w: &mut Writer<'_>) {
        self.alpha.put(w);
        self.gamma.put(w);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, FrameError> {
        Ok(Params { alpha: DefaultFixed::take(r)?, gamma: DefaultFixed::take(r)? })
    }
}

/// hold `u16` ([`Exploration::hold`], any value up to
/// [`Exploration::MAX_HOLD`]), then the update rule `u8` ([`Update::code`]).
/// An unknown rule is [`FrameError::Update`]; a segment rule with a hold
/// other than 0 is refused (a segment rule takes none).
impl Field for Exploration {
    const LEN: usize = 3;
    fn put(&self, w: &mut Writer<'_>) {
        self.hold().put(w);
        w.u8(self.update().code());
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, FrameError> {
        let hold = u16::take(r)?;
        let code = u8::take(r)?;
        let update = Update::from_code(code).ok_or(FrameError::Update(code))?;
        if hold != 0 && update != Update::OneStep {
            return Err(FrameError::Payload);
        }
        Ok(Exploration::new(hold, update))
    }
}

/// rings `u8`, shared `u8` (0 per ring, 1 shared, 2 shared by side), edge
/// count `u8`, 7 dwell edges `u16` (unused ones 0); a space
/// [`StateSpace`] refuses is refused.
impl Field for StateSpace {
    const LEN: usize = 4 + 2 * (MAX_DWELL_BUCKETS - 1);
    fn put(&self, w: &mut Writer<'_>) {
        // rings <= MAX_RINGS fit a u16; at most 7 edges a byte.
        (self.rings() as u16).put(w);
        w.u8(u8::from(self.is_shared()) + u8::from(self.has_side()));
        w.u8(self.edges().len() as u8);
        for k in 0..MAX_DWELL_BUCKETS - 1 {
            self.edges().get(k).copied().unwrap_or(0).put(w);
        }
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, FrameError> {
        let rings = u32::from(u16::take(r)?);
        let shared = u8::take(r)?;
        let count = usize::from(u8::take(r)?);
        let mut edges = [0u16; MAX_DWELL_BUCKETS - 1];
        for e in edges.iter_mut() {
            *e = u16::take(r)?;
        }
        let used = edges.get(..count).ok_or(FrameError::Payload)?;
        if edges.get(count..).is_some_and(|unused| unused.iter().any(|&e| e != 0)) {
            return Err(FrameError::Payload);
        }
        match shared {
            0 => StateSpace::dwell(rings, used),
            1 => StateSpace::shared(rings, used),
            2 => StateSpace::shared_side(rings, used),
            _ => None,
        }
        .ok_or(FrameError::Payload)
    }
}

/// episodes `u32`, decay `u8` (1 linear, 2 exponential), epsilon at episode
/// 0 (as [`Epsilon`]), shape `f32` bits (linear: share of the episodes, in
/// [0, 1]; exponential: tau in episodes, > 0), alpha, alpha_end, gamma
/// (I8F24 bits, alphas in [0, 1]), the exploration (as [`Exploration`]); a
/// schedule [`Schedule::new`] refuses is refused.
impl Field for Schedule {
    const LEN: usize = 4 + 1 + Epsilon::LEN + 4 + 3 * DefaultFixed::LEN + Exploration::LEN;
    fn put(&self, w: &mut Writer<'_>) {
        let (kind, start, shape) = match self.decay() {
            Decay::Linear { start, share } => (1, start, share),
            Decay::Exponential { start, tau } => (2, start, tau),
        };
        let (alpha, alpha_end) = self.alpha_range();
        self.episodes().put(w);
        w.u8(kind);
        start.put(w);
        shape.to_bits().put(w);
        alpha.put(w);
        alpha_end.put(w);
        self.gamma().put(w);
        self.exploration().put(w);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, FrameError> {
        let episodes = u32::take(r)?;
        let kind = u8::take(r)?;
        let start = Epsilon::take(r)?;
        let shape = f32::from_bits(u32::take(r)?);
        let decay = match kind {
            1 => Decay::Linear { start, share: shape },
            2 => Decay::Exponential { start, tau: shape },
            _ => return Err(FrameError::Payload),
        };
        let (alpha, alpha_end, gamma) =
            (DefaultFixed::take(r)?, DefaultFixed::take(r)?, DefaultFixed::take(r)?);
        let exploration = Exploration::take(r)?;
        Schedule::new(episodes, decay, alpha, alpha_end, gamma, exploration).map_err(|_| FrameError::Payload)
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::super::*;
    use crate::settings::{Bootstrap, Exploration, Rate, Update};
    use crate::{DefaultFixed, Epsilon, Params, BUS_WORDS};

    /// A `Start` with hold and update bytes `hold`, `code` as they are on the wire, decoded.
    fn start_with(hold: u16, code: u8) -> Result<Message, FrameError> {
        let msg = Message::Start {
            epsilon: Epsilon::ONE,
            params: Params { alpha: DefaultFixed::ONE, gamma: DefaultFixed::ZERO },
            exploration: Exploration::PerStep,
        };
        let mut raw = [0u8; MAX_RAW];
        let n = Frame::new(3, msg).encode_raw(&mut raw);
        let end = n - CRC_LEN;
        raw[end - 3..end - 1].copy_from_slice(&hold.to_le_bytes());
        raw[end - 1] = code;
        let crc = crc16(&raw[..end]);
        raw[end..n].copy_from_slice(&crc.to_le_bytes());
        Frame::decode_raw(&raw[..n]).map(|f| f.msg)
    }

    #[test]
    fn the_update_rule_is_a_byte_of_its_own() {
        assert_eq!(Kind::Start.payload_len(), 15, "epsilon 4, alpha 4, gamma 4, hold 2, update 1");
        assert_eq!(Kind::Schedule.payload_len(), 28);
        assert_eq!(MAX_PAYLOAD, Kind::Learn.payload_len());
        for update in Update::ALL {
            let holds: &[u16] =
                if update == Update::OneStep { &[0, 1, 2, 65532, Exploration::MAX_HOLD] } else { &[0] };
            for &hold in holds {
                let exploration = Exploration::new(hold, update);
                assert!(matches!(
                    start_with(hold, update.code()),
                    Ok(Message::Start { exploration: e, .. }) if e == exploration
                ));
            }
        }
        assert_eq!(start_with(0, 5), Err(FrameError::Update(5)));
        assert_eq!(start_with(0, 0xFF), Err(FrameError::Update(0xFF)));
        assert_eq!(FrameError::Update(5).code(), ErrorCode::Payload);
        assert_eq!(start_with(7, 1), Err(FrameError::Payload), "a segment rule takes no hold");
        let sarsa = Exploration::Segments(Bootstrap::Sarsa, Rate::Schedule);
        assert!(matches!(start_with(0, 1), Ok(Message::Start { exploration, .. }) if exploration == sarsa));
    }

    #[test]
    fn kinds_lengths_are_the_fields_summed() {
        let lens: std::vec::Vec<usize> = KINDS.iter().map(|&(_, len)| len).collect();
        // A sensor word: its count byte and two planes of 32-ring words; an actuator word one plane.
        let (sensor, actuator) = (1 + 8 * BUS_WORDS, 1 + 4 * BUS_WORDS);
        assert_eq!(lens, [27, 15, sensor, sensor + 4, sensor + 4, 0, 28, 4, 9, 5, actuator + 4, 0, 8, 2]);
        let shortest: std::vec::Vec<usize> = KINDS.iter().map(|&(kind, _)| kind.min_payload_len()).collect();
        assert_eq!(shortest, [27, 15, 1, 5, 5, 0, 28, 4, 9, 5, 5, 0, 8, 2]);
        for &(kind, len) in KINDS {
            assert_eq!((Kind::from_u8(kind.byte()), payload_len(kind.byte())), (Some(kind), Some(len)));
        }
        let raw = HEADER_LEN + sensor + 4 + CRC_LEN;
        assert_eq!(MAX_FRAME, raw + raw.div_ceil(254) + 2, "raw bytes, COBS code bytes, two delimiters");
    }

    /// docs/firmware.md's table states each kind's length as the layout table has it.
    #[test]
    fn the_documented_lengths_are_the_tables() {
        let doc = include_str!("../../../docs/firmware.md");
        for &(kind, len) in KINDS {
            let row = doc.lines().find(|l| l.starts_with(&std::format!("| {:#04x} |", kind.byte())));
            let row = row.unwrap_or_else(|| panic!("no row for kind {kind:?}"));
            let min = kind.min_payload_len();
            let stated = if len == 0 {
                row.ends_with("| none |")
            } else if min < len {
                row.contains(&std::format!("({min} to {len}"))
            } else {
                row.contains(&std::format!("({len}"))
            };
            assert!(stated, "{kind:?} is {len} bytes: {row}");
        }
    }
}
