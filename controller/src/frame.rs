//! The bus over a byte stream: framed messages between a plant and a
//! controller that runs somewhere else (a QEMU firmware, a stdin/stdout
//! process).
//!
//! One frame on the wire:
//!
//! | bytes | field | |
//! | --- | --- | --- |
//! | 1 | `SYNC` = `0xA5` | start of a frame, for resynchronising a stream |
//! | 1 | kind | which [`Message`] |
//! | 1 | seq | sequence number, +1 (mod 256) per request; a reply echoes its request's |
//! | 1 | len | payload bytes (each kind has one fixed length, at most [`MAX_PAYLOAD`]) |
//! | len | payload | little-endian integers, layout per kind below |
//! | 2 | CRC | CRC-16/CCITT-FALSE of kind, seq, len and payload, little-endian |
//!
//! Why CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF): frames are at most
//! 33 bytes, where it has Hamming distance 4 (every 1-, 2- and 3-bit error
//! is caught), catches every burst of up to 16 bits and lets a random
//! corruption through with probability 2^-16. CRC-8 would have distance 4
//! only up to ~15 bytes and a 2^-8 residual. Computed with a 16-entry
//! nibble table (32 bytes of flash, no division, no multiply).
//!
//! The conversation is lock-step: the plant sends one request, the
//! controller answers exactly one reply with the same seq. The receiver of
//! requests checks the seq with [`SeqCheck`]: a repeated seq is
//! [`ErrorCode::Repeated`], a jump is [`ErrorCode::Lost`]; either way the
//! frame is not applied, an [`Message::Error`] is answered and the
//! expected seq stays where it was. The sender of requests checks that each
//! reply echoes its seq. A corrupt frame (bad CRC, length or payload) is
//! dropped the same way; [`Decoder`] then hunts for the next `SYNC`.
//!
//! Nothing here allocates or panics.

use crate::bus::{ActuatorWord, SensorWord};
use crate::state::{StateSpace, MAX_DWELL_BUCKETS};
use crate::window::Window;

/// First byte of every frame.
pub const SYNC: u8 = 0xA5;
/// Bytes before the payload: sync, kind, seq, len.
pub const HEADER_LEN: usize = 4;
/// Bytes of the checksum after the payload.
pub const CRC_LEN: usize = 2;
/// The longest payload of any kind ([`Message::Setup`]).
pub const MAX_PAYLOAD: usize = 27;
/// The longest frame.
pub const MAX_FRAME: usize = HEADER_LEN + MAX_PAYLOAD + CRC_LEN;

/// Which controller a firmware or process is (in [`Message::Ready`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u8)]
pub enum Build {
    /// Greedy policy only, table compiled in (no learning code).
    Greedy = 1,
    /// The fixed-point learner with its RNG (also answers greedy steps).
    Learn = 2,
}

/// What went wrong, as carried in a [`Message::Error`] reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u8)]
pub enum ErrorCode {
    /// A byte that should have been `SYNC` was not.
    Sync = 1,
    /// The checksum does not match.
    Crc = 2,
    /// The length byte is not the kind's length (or exceeds [`MAX_PAYLOAD`]).
    Length = 3,
    /// Unknown kind.
    Kind = 4,
    /// The payload does not decode (e.g. a sensor word with two bits set).
    Payload = 5,
    /// A sequence number was skipped: a frame was lost.
    Lost = 6,
    /// The same sequence number again: a repeated frame.
    Repeated = 7,
    /// A valid frame that this controller cannot take now (e.g. a step
    /// before `Setup`, a learning step on a greedy-only build).
    Unexpected = 8,
    /// The scene does not fit this controller: state space differs from the
    /// compiled-in table's, or has more rows than the build holds.
    DoesNotFit = 9,
}

impl ErrorCode {
    /// From the wire byte.
    pub const fn from_u8(b: u8) -> Option<ErrorCode> {
        Some(match b {
            1 => ErrorCode::Sync,
            2 => ErrorCode::Crc,
            3 => ErrorCode::Length,
            4 => ErrorCode::Kind,
            5 => ErrorCode::Payload,
            6 => ErrorCode::Lost,
            7 => ErrorCode::Repeated,
            8 => ErrorCode::Unexpected,
            9 => ErrorCode::DoesNotFit,
            _ => return None,
        })
    }

    /// A short description, for host-side messages.
    pub const fn describe(self) -> &'static str {
        match self {
            ErrorCode::Sync => "bad sync byte",
            ErrorCode::Crc => "checksum mismatch (corrupt frame)",
            ErrorCode::Length => "wrong payload length",
            ErrorCode::Kind => "unknown frame kind",
            ErrorCode::Payload => "payload does not decode",
            ErrorCode::Lost => "sequence number skipped (lost frame)",
            ErrorCode::Repeated => "sequence number repeated (repeated frame)",
            ErrorCode::Unexpected => "frame not valid in this state or build",
            ErrorCode::DoesNotFit => "the scene does not fit this controller (state space / table size)",
        }
    }
}

/// One message. Requests go plant -> controller, replies controller -> plant.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Message {
    /// Request (kind 0x01, 27 bytes): the state space and the RNG seed.
    /// Payload: rings u8, shared u8 (0/1), edge count u8, 7 dwell edges
    /// u16 (unused ones 0), seed u64, capacity hint u16 (0).
    Setup {
        /// The state space of the scene.
        space: StateSpace,
        /// Seed of the exploration RNG (learning builds; `Pcg32::seed_from_u64`).
        seed: u64,
    },
    /// Request (0x02, 14 bytes): an episode starts; resets the dwell history.
    /// Payload: epsilon u32 (units of 2^-16), alpha i32 and gamma i32 (I8F24
    /// bits), hold u16 (exploration: 0 = per step, n = hold a random window
    /// for n decisions, 0xFFFF = hold it while the same ring fires).
    Start {
        /// Exploration probability in units of 2^-16 (`Epsilon::bits`).
        epsilon: u32,
        /// Learning rate, I8F24 bits.
        alpha: i32,
        /// Discount, I8F24 bits.
        gamma: i32,
        /// Exploration: 0 `PerStep`, n `HoldFor(n)`, 0xFFFF `HoldWhileRingFires`.
        hold: u16,
    },
    /// Request (0x03, 4 bytes): a greedy step. Payload: sensor word u32.
    Sense {
        /// This step's sensor word.
        sensor: SensorWord,
    },
    /// Request (0x04, 8 bytes): a learning step. Payload: sensor u32, reward i32 (I8F24 bits).
    Learn {
        /// This step's sensor word.
        sensor: SensorWord,
        /// The reward earned by the previous actuator word (I8F24 bits).
        reward: i32,
    },
    /// Request (0x05, 8 bytes): the episode ends; a learning build applies
    /// the last reward (`end_episode`). Payload as [`Message::Learn`].
    End {
        /// The sensor word after the last step.
        sensor: SensorWord,
        /// The last reward (I8F24 bits).
        reward: i32,
    },
    /// Request (0x06, 0 bytes): send the cost report and stop.
    Finish,
    /// Reply to `Setup` (0x81, 5 bytes): build u8, capacity u16 (table rows
    /// the build holds), fingerprint u16 ([`fingerprint`] of the compiled
    /// table; 0 for a learning build).
    Ready {
        /// Which build answered.
        build: Build,
        /// Table rows this build holds.
        capacity: u16,
        /// The compiled-in policy's fingerprint.
        fingerprint: u16,
    },
    /// Reply to `Sense`/`Learn` (0x82, 8 bytes): actuator u32, state u16,
    /// window u8, explored u8.
    Act {
        /// The rings that contract during the next plant step.
        actuator: ActuatorWord,
        /// The table row of the sensor word.
        state: u16,
        /// The window acted on.
        window: Window,
        /// Whether the window was an exploring draw.
        explored: bool,
    },
    /// Reply to `Start` and `End` (0x83, 0 bytes).
    Ack,
    /// Reply to `Finish` (0x84, 8 bytes): stack high-water mark u32 (bytes),
    /// steps answered u32.
    Report {
        /// Deepest stack use seen (bytes, by stack painting).
        stack_bytes: u32,
        /// Control steps answered since boot.
        steps: u32,
    },
    /// Reply to any request that was not applied (0x85, 2 bytes): code u8,
    /// expected seq u8.
    Error {
        /// What went wrong.
        code: ErrorCode,
        /// The seq the receiver expects next.
        expected: u8,
    },
}

impl Message {
    /// The kind byte.
    pub const fn kind(&self) -> u8 {
        match self {
            Message::Setup { .. } => 0x01,
            Message::Start { .. } => 0x02,
            Message::Sense { .. } => 0x03,
            Message::Learn { .. } => 0x04,
            Message::End { .. } => 0x05,
            Message::Finish => 0x06,
            Message::Ready { .. } => 0x81,
            Message::Act { .. } => 0x82,
            Message::Ack => 0x83,
            Message::Report { .. } => 0x84,
            Message::Error { .. } => 0x85,
        }
    }

    /// Whether this is a reply (controller -> plant).
    pub const fn is_reply(&self) -> bool {
        self.kind() & 0x80 != 0
    }
}

/// The payload length of each kind; `None` for an unknown kind.
pub const fn payload_len(kind: u8) -> Option<usize> {
    Some(match kind {
        0x01 => 27,
        0x02 => 14,
        0x03 => 4,
        0x04 | 0x05 => 8,
        0x06 => 0,
        0x81 => 5,
        0x82 => 8,
        0x83 => 0,
        0x84 => 8,
        0x85 => 2,
        _ => return None,
    })
}

/// `hold` of `Exploration::HoldWhileRingFires`.
pub const HOLD_WHILE_RING_FIRES: u16 = 0xFFFF;

/// The exploration of a `Start` frame's `hold` field.
#[cfg(feature = "learning")]
pub const fn exploration(hold: u16) -> crate::Exploration {
    match hold {
        0 => crate::Exploration::PerStep,
        HOLD_WHILE_RING_FIRES => crate::Exploration::HoldWhileRingFires,
        n => crate::Exploration::HoldFor(n),
    }
}

/// The `hold` field of a `Start` frame for an exploration.
#[cfg(feature = "learning")]
pub const fn hold_of(exploration: crate::Exploration) -> u16 {
    match exploration {
        crate::Exploration::PerStep => 0,
        crate::Exploration::HoldWhileRingFires => HOLD_WHILE_RING_FIRES,
        // HoldFor(0xFFFF) (a 27-minute hold at 400 steps per episode) is not representable.
        crate::Exploration::HoldFor(n) => n,
    }
}

/// A message with its sequence number.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Frame {
    /// Sequence number.
    pub seq: u8,
    /// The message.
    pub msg: Message,
}

/// Why bytes did not make a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum FrameError {
    /// First byte not `SYNC`.
    Sync(u8),
    /// Unknown kind byte.
    Kind(u8),
    /// Length byte is not the kind's, or the buffer is not one whole frame.
    Length(u8),
    /// Checksum mismatch.
    Crc {
        /// What the frame carried.
        carried: u16,
        /// What its bytes hash to.
        computed: u16,
    },
    /// Payload invalid for its kind.
    Payload,
}

impl FrameError {
    /// The code to report in a [`Message::Error`] reply.
    pub const fn code(self) -> ErrorCode {
        match self {
            FrameError::Sync(_) => ErrorCode::Sync,
            FrameError::Kind(_) => ErrorCode::Kind,
            FrameError::Length(_) => ErrorCode::Length,
            FrameError::Crc { .. } => ErrorCode::Crc,
            FrameError::Payload => ErrorCode::Payload,
        }
    }
}

impl core::fmt::Display for FrameError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            FrameError::Sync(b) => write!(f, "byte {b:#04x} where a frame should start (sync {SYNC:#04x})"),
            FrameError::Kind(k) => write!(f, "unknown frame kind {k:#04x}"),
            FrameError::Length(n) => write!(f, "wrong frame length {n}"),
            FrameError::Crc { carried, computed } => {
                write!(f, "checksum mismatch: frame carries {carried:#06x}, its bytes give {computed:#06x}")
            }
            FrameError::Payload => f.write_str("payload does not decode for its kind"),
        }
    }
}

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
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.array())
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
        let len = payload_len(kind).unwrap_or(0);
        let mut w = Writer { buf: out, at: 0 };
        w.u8(SYNC);
        w.u8(kind);
        w.u8(self.seq);
        w.u8(len as u8);
        match self.msg {
            Message::Setup { space, seed } => {
                w.bytes(&space_bytes(&space));
                w.u64(seed);
                w.u16(0);
            }
            Message::Start { epsilon, alpha, gamma, hold } => {
                w.u32(epsilon);
                w.u32(alpha as u32);
                w.u32(gamma as u32);
                w.u16(hold);
            }
            Message::Sense { sensor } => w.u32(sensor.bits()),
            Message::Learn { sensor, reward } | Message::End { sensor, reward } => {
                w.u32(sensor.bits());
                w.u32(reward as u32);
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
        let want = payload_len(kind).ok_or(FrameError::Kind(kind))?;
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
            0x02 => Message::Start { epsilon: r.u32(), alpha: r.i32(), gamma: r.i32(), hold: r.u16() },
            0x03 => Message::Sense { sensor: sensor(r.u32())? },
            0x04 => Message::Learn { sensor: sensor(r.u32())?, reward: r.i32() },
            0x05 => Message::End { sensor: sensor(r.u32())?, reward: r.i32() },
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

/// A stream decoder: push bytes as they arrive, get frames and errors out.
///
/// After an error it drops the first byte of the bad candidate and hunts
/// for the next `SYNC`, reporting one [`FrameError::Sync`] per run of
/// garbage bytes, so a stream recovers from noise. [`Decoder::wanted`]
/// says how many bytes to read next, so a firmware can read a frame in two
/// calls (header, then the rest) instead of byte by byte.
#[derive(Clone, Debug)]
pub struct Decoder {
    /// The current candidate frame, from its `SYNC` on.
    buf: heapless::Vec<u8, MAX_FRAME>,
    hunting: bool,
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new()
    }
}

impl Decoder {
    /// An empty decoder.
    pub const fn new() -> Decoder {
        Decoder { buf: heapless::Vec::new(), hunting: false }
    }

    /// Bytes to read before the current frame can be complete (at least 1).
    pub fn wanted(&self) -> usize {
        let len = self.buf.len();
        if len < HEADER_LEN {
            return HEADER_LEN - len;
        }
        let kind = self.buf.get(1).copied().unwrap_or(0);
        let total = HEADER_LEN + payload_len(kind).unwrap_or(0) + CRC_LEN;
        total.saturating_sub(len).max(1)
    }

    /// Feeds `bytes`; returns how many were consumed and the frame or error
    /// they completed, if any. Call again with the rest until all are consumed.
    pub fn push(&mut self, bytes: &[u8]) -> (usize, Option<Result<Frame, FrameError>>) {
        for (i, &b) in bytes.iter().enumerate() {
            if let Some(result) = self.push_byte(b) {
                return (i + 1, Some(result));
            }
        }
        (bytes.len(), None)
    }

    /// Feeds one byte.
    pub fn push_byte(&mut self, b: u8) -> Option<Result<Frame, FrameError>> {
        if self.buf.is_empty() {
            if b != SYNC {
                if self.hunting {
                    return None;
                }
                self.hunting = true;
                return Some(Err(FrameError::Sync(b)));
            }
            self.hunting = false;
        }
        // A full buffer cannot happen (the length check below ends every
        // candidate by MAX_FRAME bytes); a byte that did not fit is dropped.
        let _ = self.buf.push(b);
        let len = self.buf.len();
        if len < HEADER_LEN {
            return None;
        }
        let kind = self.buf.get(1).copied().unwrap_or(0);
        let stated = self.buf.get(3).copied().unwrap_or(0);
        let error = match payload_len(kind) {
            None => Some(FrameError::Kind(kind)),
            Some(n) if n != usize::from(stated) => Some(FrameError::Length(stated)),
            Some(n) if len < HEADER_LEN + n + CRC_LEN => return None,
            Some(_) => None,
        };
        let result = match error {
            Some(e) => Err(e),
            None => Frame::decode(&self.buf),
        };
        if result.is_ok() {
            self.buf.clear();
        } else {
            self.resync();
        }
        Some(result)
    }

    /// Drops the first byte of a bad candidate and re-reads the rest from
    /// the next `SYNC` on (they may hold the start of a good frame).
    fn resync(&mut self) {
        let old = self.buf.clone();
        self.buf.clear();
        self.hunting = true;
        let rest = old.get(1..).unwrap_or(&[]);
        let start = rest.iter().position(|&b| b == SYNC).unwrap_or(rest.len());
        for &b in rest.get(start..).unwrap_or(&[]) {
            // A complete frame can't be inside fewer bytes than the bad one
            // had, except a short kind; if one completes, it is dropped
            // with the bad candidate (never applied twice or half).
            if self.push_byte(b).is_some() {
                self.buf.clear();
                self.hunting = true;
            }
        }
    }
}

/// Sequence checking on the receiving side of requests.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SeqCheck {
    last: Option<u8>,
}

impl SeqCheck {
    /// Nothing received yet: the first seq is accepted whatever it is.
    pub const fn new() -> SeqCheck {
        SeqCheck { last: None }
    }

    /// The seq expected next (0 before the first frame).
    pub const fn expected(&self) -> u8 {
        match self.last {
            Some(s) => s.wrapping_add(1),
            None => 0,
        }
    }

    /// Accepts `seq` if it is the next one; otherwise reports why not and
    /// leaves the expectation unchanged.
    pub fn check(&mut self, seq: u8) -> Result<(), ErrorCode> {
        match self.last {
            Some(last) if seq == last => Err(ErrorCode::Repeated),
            Some(last) if seq != last.wrapping_add(1) => Err(ErrorCode::Lost),
            _ => {
                self.last = Some(seq);
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use proptest::prelude::*;
    use std::vec::Vec;

    fn samples() -> Vec<Frame> {
        let space = StateSpace::shared(20, &[2, 8]).unwrap();
        let msgs = [
            Message::Setup { space, seed: 0x0123_4567_89AB_CDEF },
            Message::Setup { space: StateSpace::paper(32).unwrap(), seed: 1 },
            Message::Setup { space: StateSpace::dwell(5, &[2, 3, 4, 5, 6, 7, 8]).unwrap(), seed: u64::MAX },
            Message::Start { epsilon: 65536, alpha: -5, gamma: i32::MAX, hold: 7 },
            Message::Sense { sensor: SensorWord::firing(31).unwrap() },
            Message::Sense { sensor: SensorWord::NONE },
            Message::Learn { sensor: SensorWord::firing(3).unwrap(), reward: -123_456 },
            Message::End { sensor: SensorWord::NONE, reward: i32::MIN },
            Message::Finish,
            Message::Ready { build: Build::Learn, capacity: 64, fingerprint: 0xBEEF },
            Message::Act {
                actuator: ActuatorWord::from_bits(0xFFFF_FFFF),
                state: 60,
                window: Window::HUMAN,
                explored: true,
            },
            Message::Ack,
            Message::Report { stack_bytes: 1234, steps: 400 },
            Message::Error { code: ErrorCode::DoesNotFit, expected: 255 },
        ];
        msgs.iter().enumerate().map(|(i, &m)| Frame::new((i as u8).wrapping_mul(37), m)).collect()
    }

    fn bytes(f: &Frame) -> Vec<u8> {
        let mut buf = [0u8; MAX_FRAME];
        let n = f.encode(&mut buf);
        buf[..n].to_vec()
    }

    #[test]
    fn crc_check_value() {
        assert_eq!(crc16(b"123456789"), 0x29B1);
        assert_eq!(crc16(b""), 0xFFFF);
    }

    #[test]
    fn every_kind_round_trips() {
        for f in samples() {
            let b = bytes(&f);
            assert_eq!(b.len(), HEADER_LEN + payload_len(f.msg.kind()).unwrap() + CRC_LEN);
            assert!(b.len() <= MAX_FRAME);
            assert_eq!(Frame::decode(&b), Ok(f));
            assert_eq!(f.msg.is_reply(), f.msg.kind() >= 0x80);
        }
    }

    #[test]
    fn every_single_bit_flip_is_detected() {
        for f in samples() {
            let b = bytes(&f);
            for bit in 0..b.len() * 8 {
                let mut c = b.clone();
                c[bit / 8] ^= 1 << (bit % 8);
                assert!(Frame::decode(&c).is_err(), "{f:?} bit {bit}");
                let mut d = Decoder::new();
                let mut rest = &c[..];
                while !rest.is_empty() {
                    let (used, out) = d.push(rest);
                    assert!(!matches!(out, Some(Ok(_))), "stream applied a corrupt frame {f:?} bit {bit}");
                    rest = &rest[used..];
                }
            }
        }
    }

    #[test]
    fn stream_resyncs_after_garbage_and_corruption() {
        let frames = samples();
        let mut stream = std::vec![0x00, 0x13, SYNC, 0x99];
        let mut good = Vec::new();
        for (i, f) in frames.iter().enumerate() {
            let mut b = bytes(f);
            if i % 3 == 1 {
                let last = b.len() - 1;
                b[last] ^= 0x40; // corrupt: must be dropped
            } else {
                good.push(*f);
            }
            stream.extend(b);
        }
        let mut d = Decoder::new();
        let (mut got, mut errors) = (Vec::new(), 0);
        let mut rest = &stream[..];
        while !rest.is_empty() {
            let want = d.wanted().min(rest.len());
            let (used, out) = d.push(&rest[..want]);
            match out {
                Some(Ok(f)) => got.push(f),
                Some(Err(_)) => errors += 1,
                None => {}
            }
            rest = &rest[used..];
        }
        assert_eq!(got, good);
        assert!(errors >= frames.len() / 3);
    }

    #[test]
    fn sequence_check_reports_lost_and_repeated() {
        let mut s = SeqCheck::new();
        assert_eq!(s.expected(), 0);
        assert_eq!(s.check(254), Ok(()));
        assert_eq!(s.check(255), Ok(()));
        assert_eq!(s.check(255), Err(ErrorCode::Repeated));
        assert_eq!(s.check(1), Err(ErrorCode::Lost));
        assert_eq!(s.expected(), 0, "errors leave the expectation");
        assert_eq!(s.check(0), Ok(()));
    }

    #[test]
    fn bad_payloads_are_rejected() {
        // Sensor word with two bits set, with a valid checksum.
        let mut b = bytes(&Frame::new(1, Message::Sense { sensor: SensorWord::NONE }));
        b[4] = 0b11;
        let crc = crc16(&b[1..8]);
        b[8..10].copy_from_slice(&crc.to_le_bytes());
        assert_eq!(Frame::decode(&b), Err(FrameError::Payload));
        assert_eq!(Frame::decode(&[]), Err(FrameError::Length(0)));
        assert_eq!(Frame::decode(&[SYNC, 0x7F, 0, 0, 0, 0]), Err(FrameError::Kind(0x7F)));
        for code in 1..=9 {
            assert_eq!(ErrorCode::from_u8(code).map(|c| c as u8), Some(code));
        }
        assert_eq!(ErrorCode::from_u8(0), None);
    }

    #[test]
    fn fingerprint_tells_policies_apart() {
        let space = StateSpace::paper(20).unwrap();
        let a = fingerprint(&space, (0..21).map(|_| Window::HUMAN));
        let b = fingerprint(&space, (0..21).map(|i| if i == 7 { Window::default() } else { Window::HUMAN }));
        let c = fingerprint(&StateSpace::paper(19).unwrap(), (0..21).map(|_| Window::HUMAN));
        assert!(a != b && a != c);
    }

    proptest! {
        #[test]
        fn random_bytes_never_panic(data in proptest::collection::vec(any::<u8>(), 0..200)) {
            let _ = Frame::decode(&data);
            let mut d = Decoder::new();
            let mut rest = &data[..];
            while !rest.is_empty() {
                let (used, _) = d.push(rest);
                prop_assert!(used >= 1 && used <= rest.len());
                rest = &rest[used..];
            }
            prop_assert!(d.wanted() >= 1);
        }

        #[test]
        fn valid_frames_in_noise_are_found(seq in any::<u8>(), bits in any::<u32>(), reward in any::<i32>(),
                                            noise in proptest::collection::vec(any::<u8>(), 0..40)) {
            let f = Frame::new(seq, Message::Learn { sensor: SensorWord::from_bits(bits & 0x8000_0000).unwrap(), reward });
            let mut stream: Vec<u8> = noise.iter().map(|&b| if b == SYNC { 0 } else { b }).collect();
            stream.extend(bytes(&f));
            let mut d = Decoder::new();
            let mut found = Vec::new();
            let mut rest = &stream[..];
            while !rest.is_empty() {
                let (used, out) = d.push(rest);
                if let Some(Ok(g)) = out { found.push(g); }
                rest = &rest[used..];
            }
            prop_assert_eq!(found, std::vec![f]);
        }

        #[test]
        fn random_single_bit_flips_of_random_frames(seq in any::<u8>(), bits in 0u32..32, reward in any::<i32>(), flip in 0usize..(14 * 8)) {
            let f = Frame::new(seq, Message::Learn { sensor: SensorWord::firing(bits).unwrap(), reward });
            let mut b = bytes(&f);
            b[flip / 8] ^= 1 << (flip % 8);
            prop_assert!(Frame::decode(&b).is_err());
        }
    }
}
