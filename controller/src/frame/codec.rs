//! The codec: a [`Frame`] to and from its bytes, and the CRC that guards
//! them. Layout (little-endian integers):
//!
//! | bytes | field | |
//! | --- | --- | --- |
//! | 1 | `SYNC` = `0xA5` | start of a frame, for resynchronising a stream |
//! | 1 | kind | which [`Message`] ([`Kind`]) |
//! | 1 | seq | sequence number, +1 (mod 256) per request; a reply echoes its request's |
//! | 1 | len | payload bytes (each kind has one fixed length, [`KINDS`]) |
//! | len | payload | layout per kind in [`Message`] |
//! | 2 | CRC | CRC-16/CCITT-FALSE of kind, seq, len and payload |
//!
//! Why CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF): frames are at most
//! 33 bytes, where it has Hamming distance 4 (every 1-, 2- and 3-bit error
//! is caught), catches every burst of up to 16 bits and lets a random
//! corruption through with probability 2^-16.

#[allow(unused_imports)]
use super::schema::KINDS;
use super::schema::{Build, ErrorCode, Frame, FrameError, Kind, Message, MAX_PAYLOAD};
use crate::bus::{ActuatorWord, SensorWord};
use crate::settings::{Epsilon, Exploration, Params};
use crate::state::{StateSpace, MAX_DWELL_BUCKETS};
use crate::value::DefaultFixed;
use crate::window::Window;

/// First byte of every frame.
pub const SYNC: u8 = 0xA5;
/// Bytes before the payload: sync, kind, seq, len.
pub const HEADER_LEN: usize = 4;
/// Bytes of the checksum after the payload.
pub const CRC_LEN: usize = 2;
/// The longest frame.
pub const MAX_FRAME: usize = HEADER_LEN + MAX_PAYLOAD + CRC_LEN;
// Compile-time only; `i < 16` indexes a 16-entry array.
#[allow(clippy::indexing_slicing)]
const fn crc_table() -> [u16; 16] {
    let mut t = [0u16; 16];
    let mut i = 0;
    while i < 16 {
        let mut c = (i as u16) << 12;
        let mut k = 0;
        while k < 4 {
            c = if c & 0x8000 != 0 { (c << 1) ^ 0x1021 } else { c << 1 };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
}
const CRC_TABLE: [u16; 16] = crc_table();

/// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final
/// xor) continued from `crc`; start with `0xFFFF`.
pub fn crc16_update(mut crc: u16, data: &[u8]) -> u16 {
    for &b in data {
        for nibble in [b >> 4, b & 0x0F] {
            let i = usize::from(((crc >> 12) as u8 ^ nibble) & 0x0F);
            crc = (crc << 4) ^ CRC_TABLE.get(i).copied().unwrap_or(0);
        }
    }
    crc
}

/// CRC-16/CCITT-FALSE of `data` ("123456789" gives 0x29B1).
pub fn crc16(data: &[u8]) -> u16 {
    crc16_update(0xFFFF, data)
}

/// The bytes of a state space on the wire (and in a fingerprint):
/// rings, shared, edge count, 7 edges u16.
fn space_bytes(space: &StateSpace) -> [u8; 17] {
    let mut out = [0u8; 17];
    let mut w = Writer { buf: &mut out, at: 0 };
    // rings <= 32 and at most 7 edges: both fit a byte.
    w.u8(space.rings() as u8);
    w.u8(u8::from(space.is_shared()));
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
    let mut crc = crc16_update(0xFFFF, &space_bytes(space));
    for w in windows {
        crc = crc16_update(crc, &[w.index() as u8]);
    }
    crc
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

    /// Writes the frame into `out` and returns its length (at most [`MAX_FRAME`]).
    pub fn encode(&self, out: &mut [u8; MAX_FRAME]) -> usize {
        let kind = self.msg.kind();
        let len = kind.payload_len();
        let mut w = Writer { buf: out, at: 0 };
        w.u8(SYNC);
        w.u8(kind.byte());
        w.u8(self.seq);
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
        let crc = crc16(w.buf.get(1..end).unwrap_or(&[]));
        w.u16(crc);
        end + CRC_LEN
    }

    /// Decodes exactly one whole frame from `bytes` (no bytes more or less).
    pub fn decode(bytes: &[u8]) -> Result<Frame, FrameError> {
        let (&sync, rest) = bytes.split_first().ok_or(FrameError::Length(0))?;
        if sync != SYNC {
            return Err(FrameError::Sync(sync));
        }
        let &[kind, seq, len, ..] = rest else {
            return Err(FrameError::Length(bytes.len().min(255) as u8));
        };
        let want = Kind::from_u8(kind).ok_or(FrameError::Kind(kind))?.payload_len();
        if usize::from(len) != want {
            return Err(FrameError::Length(len));
        }
        if bytes.len() != HEADER_LEN + want + CRC_LEN {
            return Err(FrameError::Length(len));
        }
        let end = HEADER_LEN + want;
        let body = bytes.get(1..end).ok_or(FrameError::Length(len))?;
        let computed = crc16(body);
        let carried = Reader { buf: bytes, at: end }.u16();
        if carried != computed {
            return Err(FrameError::Crc { carried, computed });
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
