//! The codec: a [`Frame`] to and from its bytes, and the CRC that guards
//! them. A frame is its raw bytes (little-endian integers), COBS-encoded,
//! between two `0x00` delimiters:
//!
//! | raw bytes | field | |
//! | --- | --- | --- |
//! | 1 | kind | which [`Message`] ([`Kind`]) |
//! | 1 | seq | sequence number, +1 (mod 256) per request; a reply echoes its request's |
//! | 1 | len | payload bytes (each kind has one fixed length, [`KINDS`]) |
//! | len | payload | layout per kind in [`Message`] |
//! | 2 | CRC | CRC-16/CCITT-FALSE (`crc::CRC_16_IBM_3740`) of kind, seq, len and payload |
//!
//! On the wire: `0x00`, COBS(raw) (raw + 1 bytes: COBS replaces every zero
//! and adds one byte per 254), `0x00`. Zero never occurs inside a frame, so
//! a receiver resynchronises structurally: whatever a fault did, the next
//! `0x00` ends the damaged frame and the bytes after it are a frame of
//! their own. The leading `0x00` ends a frame whose trailing delimiter was
//! lost, so a lost delimiter costs one frame, not two.
//!
//! Why CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF): frames are at most
//! 32 raw bytes, where it has Hamming distance 4 (every 1-, 2- and 3-bit
//! error is caught), catches every burst of up to 16 bits and lets a random
//! corruption through with probability 2^-16.

use super::decoder::Decoder;
#[allow(unused_imports)]
use super::schema::KINDS;
use super::schema::{Build, ErrorCode, Frame, FrameError, Kind, Message, MAX_PAYLOAD};
use crate::bus::{ActuatorWord, SensorWord};
#[cfg(feature = "learning")]
use crate::schedule::{Decay, Schedule};
use crate::settings::{Epsilon, Exploration, Params};
use crate::state::{StateSpace, MAX_DWELL_BUCKETS};
use crate::value::DefaultFixed;
use crate::window::Window;

/// The frame delimiter: the one byte value COBS keeps out of every frame.
pub const DELIMITER: u8 = 0x00;
/// Raw bytes before the payload: kind, seq, len.
pub const HEADER_LEN: usize = 3;
/// Raw bytes of the checksum after the payload.
pub const CRC_LEN: usize = 2;
/// The longest raw (un-encoded) frame.
pub const MAX_RAW: usize = HEADER_LEN + MAX_PAYLOAD + CRC_LEN;
/// The longest COBS encoding of a raw frame, without delimiters.
pub const MAX_ENCODED: usize = MAX_RAW + MAX_RAW.div_ceil(254);
/// The longest frame on the wire, both delimiters included.
pub const MAX_FRAME: usize = MAX_ENCODED + 2;

/// The CRC (bitwise, no lookup table: a frame is at most 32 bytes, and
/// flash is scarcer than the few instructions per byte).
const CRC: crc::Crc<u16, crc::NoTable> = crc::Crc::<u16, crc::NoTable>::new(&crc::CRC_16_IBM_3740);

/// CRC-16/CCITT-FALSE of `data` ("123456789" gives 0x29B1).
pub fn crc16(data: &[u8]) -> u16 {
    CRC.checksum(data)
}

/// The bytes of a state space on the wire (and in a fingerprint):
/// rings, shared (0 per ring, 1 shared, 2 shared by side), edge count, 7 edges u16.
fn space_bytes(space: &StateSpace) -> [u8; 17] {
    let mut out = [0u8; 17];
    let mut w = Writer { buf: &mut out, at: 0 };
    // rings <= 32 and at most 7 edges: both fit a byte.
    w.u8(space.rings() as u8);
    w.u8(u8::from(space.is_shared()) + u8::from(space.has_side()));
    w.u8(space.edges().len() as u8);
    for k in 0..MAX_DWELL_BUCKETS - 1 {
        w.u16(space.edges().get(k).copied().unwrap_or(0));
    }
    out
}

/// A check value of a greedy policy: CRC-16 of the space's wire bytes and
/// the greedy window index of every row in order. A host compares it with
/// a firmware's [`Message::Ready`] to know the firmware holds its table.
pub fn fingerprint(space: &StateSpace, windows: impl Iterator<Item = Window>) -> u16 {
    let mut digest = CRC.digest();
    digest.update(&space_bytes(space));
    for w in windows {
        // Window indices are below 32.
        digest.update(&[w.index() as u8]);
    }
    digest.finalize()
}

struct Writer<'a> {
    buf: &'a mut [u8],
    at: usize,
}

impl Writer<'_> {
    fn u8(&mut self, b: u8) {
        if let Some(slot) = self.buf.get_mut(self.at) {
            *slot = b;
        }
        self.at += 1;
    }
    fn bytes(&mut self, bs: &[u8]) {
        for &b in bs {
            self.u8(b);
        }
    }
    fn u16(&mut self, v: u16) {
        self.bytes(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }
    fn i32(&mut self, v: i32) {
        self.bytes(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
}

struct Reader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn array<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        for slot in out.iter_mut() {
            *slot = self.buf.get(self.at).copied().unwrap_or(0);
            self.at += 1;
        }
        out
    }
    fn u8(&mut self) -> u8 {
        let [b] = self.array::<1>();
        b
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.array())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.array())
    }
    fn fixed(&mut self) -> DefaultFixed {
        DefaultFixed::from_bits(i32::from_le_bytes(self.array()))
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.array())
    }
}

impl Frame {
    /// A frame.
    pub const fn new(seq: u8, msg: Message) -> Frame {
        Frame { seq, msg }
    }

    /// Writes the frame into `out`, delimiters included, and returns its
    /// length (at most [`MAX_FRAME`]).
    pub fn encode(&self, out: &mut [u8; MAX_FRAME]) -> usize {
        let mut raw = [0u8; MAX_RAW];
        let n = self.encode_raw(&mut raw);
        let (first, rest) = out.split_at_mut(1);
        first.fill(DELIMITER);
        // MAX_ENCODED bytes fit any raw frame: the encoder cannot run short.
        let encoded = cobs::try_encode(raw.get(..n).unwrap_or(&[]), rest).unwrap_or(0);
        if let Some(last) = rest.get_mut(encoded) {
            *last = DELIMITER;
        }
        encoded + 2
    }

    /// Writes the raw (un-encoded) frame into `out` and returns its length.
    /// Out of line: inlined into `encode` it costs 100 bytes more flash.
    #[inline(never)]
    pub fn encode_raw(&self, out: &mut [u8; MAX_RAW]) -> usize {
        let kind = self.msg.kind();
        let len = kind.payload_len();
        let mut w = Writer { buf: out, at: 0 };
        w.u8(kind.byte());
        w.u8(self.seq);
        // Payloads are at most MAX_PAYLOAD = 27 bytes.
        w.u8(len as u8);
        match self.msg {
            Message::Setup { space, seed } => {
                w.bytes(&space_bytes(&space));
                w.u64(seed);
                w.u16(0);
            }
            Message::Start { epsilon, params, exploration } => {
                w.u32(epsilon.bits());
                w.i32(params.alpha.to_bits());
                w.i32(params.gamma.to_bits());
                w.u16(exploration.hold());
            }
            #[cfg(feature = "learning")]
            Message::Schedule { schedule } => {
                let (kind, start, shape) = match schedule.decay() {
                    Decay::Linear { start, share } => (1, start, share),
                    Decay::Exponential { start, tau } => (2, start, tau),
                };
                let (alpha, alpha_end) = schedule.alpha_range();
                w.u32(schedule.episodes());
                w.u8(kind);
                w.u32(start.bits());
                w.u32(shape.to_bits());
                w.i32(alpha.to_bits());
                w.i32(alpha_end.to_bits());
                w.i32(schedule.gamma().to_bits());
                w.u16(schedule.exploration().hold());
            }
            #[cfg(feature = "learning")]
            Message::Begin { episode } => w.u32(episode),
            #[cfg(not(feature = "learning"))]
            Message::Unserved(_) => (0..len).for_each(|_| w.u8(0)),
            Message::Sense { sensor } => w.u32(sensor.bits()),
            Message::Learn { sensor, reward } | Message::End { sensor, reward } => {
                w.u32(sensor.bits());
                w.i32(reward.to_bits());
            }
            Message::Finish | Message::Ack => {}
            Message::Ready { build, capacity, fingerprint } => {
                w.u8(build as u8);
                w.u16(capacity);
                w.u16(fingerprint);
            }
            Message::Act { actuator, state, window, explored } => {
                w.u32(actuator.bits());
                w.u16(state);
                w.u8(window.index() as u8);
                w.u8(u8::from(explored));
            }
            Message::Report { stack_bytes, steps } => {
                w.u32(stack_bytes);
                w.u32(steps);
            }
            Message::Error { code, expected } => {
                w.u8(code as u8);
                w.u8(expected);
            }
        }
        let end = HEADER_LEN + len;
        let crc = crc16(w.buf.get(..end).unwrap_or(&[]));
        w.u16(crc);
        end + CRC_LEN
    }

    /// Decodes exactly one frame as it is on the wire: COBS bytes, with or
    /// without its two delimiters (no bytes more or less), through the one
    /// stream [`Decoder`].
    pub fn decode(bytes: &[u8]) -> Result<Frame, FrameError> {
        let body = bytes.strip_prefix(&[DELIMITER]).unwrap_or(bytes);
        let body = body.strip_suffix(&[DELIMITER]).unwrap_or(body);
        if body.contains(&DELIMITER) {
            return Err(FrameError::Framing);
        }
        let mut decoder = Decoder::new();
        for &b in body {
            // No delimiter inside: nothing completes before the last one.
            let _ = decoder.push_byte(b);
        }
        decoder.push_byte(DELIMITER).unwrap_or(Err(FrameError::Framing))
    }

    /// Decodes one raw (un-encoded) frame. The CRC is checked first, so
    /// any damage is reported as a checksum mismatch; a kind, length or
    /// payload error means an intact frame from a sender that is wrong.
    pub fn decode_raw(bytes: &[u8]) -> Result<Frame, FrameError> {
        // Too short for a header and a CRC: a piece of a frame.
        let end = bytes.len().checked_sub(CRC_LEN).filter(|&end| end >= HEADER_LEN);
        let end = end.ok_or(FrameError::Framing)?;
        let computed = crc16(bytes.get(..end).unwrap_or(&[]));
        let carried = Reader { buf: bytes, at: end }.u16();
        if carried != computed {
            return Err(FrameError::Crc { carried, computed });
        }
        let &[kind, seq, len, ..] = bytes else {
            return Err(FrameError::Length(bytes.len().min(255) as u8));
        };
        let want = Kind::from_u8(kind).ok_or(FrameError::Kind(kind))?.payload_len();
        if usize::from(len) != want || end != HEADER_LEN + want {
            return Err(FrameError::Length(len));
        }
        let mut r = Reader { buf: bytes, at: HEADER_LEN };
        let sensor = |bits: u32| SensorWord::from_bits(bits).ok_or(FrameError::Payload);
        let msg = match kind {
            0x01 => {
                let rings = u32::from(r.u8());
                let shared = r.u8();
                let count = usize::from(r.u8());
                let mut edges = [0u16; MAX_DWELL_BUCKETS - 1];
                for e in edges.iter_mut() {
                    *e = r.u16();
                }
                let seed = r.u64();
                let _capacity_hint = r.u16();
                let used = edges.get(..count).ok_or(FrameError::Payload)?;
                if edges.get(count..).is_some_and(|unused| unused.iter().any(|&e| e != 0)) {
                    return Err(FrameError::Payload);
                }
                let space = match shared {
                    0 => StateSpace::dwell(rings, used),
                    1 => StateSpace::shared(rings, used),
                    2 => StateSpace::shared_side(rings, used),
                    _ => None,
                }
                .ok_or(FrameError::Payload)?;
                Message::Setup { space, seed }
            }
            0x02 => Message::Start {
                epsilon: Epsilon::from_bits(r.u32()).ok_or(FrameError::Payload)?,
                params: Params { alpha: r.fixed(), gamma: r.fixed() },
                exploration: Exploration::from_hold(r.u16()),
            },
            #[cfg(feature = "learning")]
            0x07 => {
                let episodes = r.u32();
                let kind = r.u8();
                let start = Epsilon::from_bits(r.u32()).ok_or(FrameError::Payload)?;
                let shape = f32::from_bits(r.u32());
                let decay = match kind {
                    1 => Decay::Linear { start, share: shape },
                    2 => Decay::Exponential { start, tau: shape },
                    _ => return Err(FrameError::Payload),
                };
                let (alpha, alpha_end, gamma) = (r.fixed(), r.fixed(), r.fixed());
                let exploration = Exploration::from_hold(r.u16());
                let schedule = Schedule::new(episodes, decay, alpha, alpha_end, gamma, exploration)
                    .map_err(|_| FrameError::Payload)?;
                Message::Schedule { schedule }
            }
            #[cfg(feature = "learning")]
            0x08 => Message::Begin { episode: r.u32() },
            #[cfg(not(feature = "learning"))]
            0x07 => Message::Unserved(Kind::Schedule),
            #[cfg(not(feature = "learning"))]
            0x08 => Message::Unserved(Kind::Begin),
            0x03 => Message::Sense { sensor: sensor(r.u32())? },
            0x04 => Message::Learn { sensor: sensor(r.u32())?, reward: r.fixed() },
            0x05 => Message::End { sensor: sensor(r.u32())?, reward: r.fixed() },
            0x06 => Message::Finish,
            0x81 => {
                let build = match r.u8() {
                    1 => Build::Greedy,
                    2 => Build::Learn,
                    _ => return Err(FrameError::Payload),
                };
                Message::Ready { build, capacity: r.u16(), fingerprint: r.u16() }
            }
            0x82 => {
                let actuator = ActuatorWord::from_bits(r.u32());
                let state = r.u16();
                let window = Window::from_index(usize::from(r.u8())).ok_or(FrameError::Payload)?;
                let explored = match r.u8() {
                    0 => false,
                    1 => true,
                    _ => return Err(FrameError::Payload),
                };
                Message::Act { actuator, state, window, explored }
            }
            0x83 => Message::Ack,
            0x84 => Message::Report { stack_bytes: r.u32(), steps: r.u32() },
            0x85 => Message::Error {
                code: ErrorCode::from_u8(r.u8()).ok_or(FrameError::Payload)?,
                expected: r.u8(),
            },
            _ => return Err(FrameError::Kind(kind)),
        };
        Ok(Frame { seq, msg })
    }
}
