//! The message schema: which messages exist, their kind bytes and payload
//! lengths (one table, [`KINDS`]), and the typed payloads. How they are laid
//! out in bytes is `codec`'s business.

use crate::bus::{ActuatorWord, SensorWord};
#[cfg(feature = "learning")]
use crate::schedule::Schedule;
use crate::settings::{Epsilon, Exploration, Params};
use crate::state::StateSpace;
use crate::value::DefaultFixed;
use crate::window::Window;

/// Which message a frame holds, by its kind byte. Requests (plant ->
/// controller) are below 0x80, replies at 0x80 and above.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u8)]
pub enum Kind {
    /// [`Message::Setup`].
    Setup = 0x01,
    /// [`Message::Start`].
    Start = 0x02,
    /// [`Message::Sense`].
    Sense = 0x03,
    /// [`Message::Learn`].
    Learn = 0x04,
    /// [`Message::End`].
    End = 0x05,
    /// [`Message::Finish`].
    Finish = 0x06,
    /// [`Message::Schedule`].
    Schedule = 0x07,
    /// [`Message::Begin`].
    Begin = 0x08,
    /// [`Message::Ready`].
    Ready = 0x81,
    /// [`Message::Act`].
    Act = 0x82,
    /// [`Message::Ack`].
    Ack = 0x83,
    /// [`Message::Report`].
    Report = 0x84,
    /// [`Message::Error`].
    Error = 0x85,
}

/// Every kind with its payload length in bytes: the one table the codec,
/// the decoder and docs/firmware.md follow.
pub const KINDS: [(Kind, usize); 13] = [
    (Kind::Setup, 27),
    (Kind::Start, 14),
    (Kind::Sense, 4),
    (Kind::Learn, 8),
    (Kind::End, 8),
    (Kind::Finish, 0),
    (Kind::Schedule, 27),
    (Kind::Begin, 4),
    (Kind::Ready, 5),
    (Kind::Act, 8),
    (Kind::Ack, 0),
    (Kind::Report, 8),
    (Kind::Error, 2),
];

/// The longest payload of any kind ([`Message::Setup`]).
pub const MAX_PAYLOAD: usize = {
    let mut max = 0;
    let mut rest: &[(Kind, usize)] = &KINDS;
    while let [(_, len), more @ ..] = rest {
        if *len > max {
            max = *len;
        }
        rest = more;
    }
    max
};

impl Kind {
    /// The kind of a wire byte; `None` for an unknown one.
    pub const fn from_u8(byte: u8) -> Option<Kind> {
        let mut rest: &[(Kind, usize)] = &KINDS;
        while let [(kind, _), more @ ..] = rest {
            if *kind as u8 == byte {
                return Some(*kind);
            }
            rest = more;
        }
        None
    }

    /// The wire byte.
    pub const fn byte(self) -> u8 {
        self as u8
    }

    /// The payload length of this kind.
    pub const fn payload_len(self) -> usize {
        let mut rest: &[(Kind, usize)] = &KINDS;
        while let [(kind, len), more @ ..] = rest {
            if *kind as u8 == self as u8 {
                return *len;
            }
            rest = more;
        }
        0
    }

    /// Whether this is a reply (controller -> plant).
    pub const fn is_reply(self) -> bool {
        self as u8 & 0x80 != 0
    }
}

impl core::fmt::LowerHex for Kind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        core::fmt::LowerHex::fmt(&self.byte(), f)
    }
}

/// The payload length of kind byte `kind`; `None` for an unknown kind.
pub const fn payload_len(kind: u8) -> Option<usize> {
    match Kind::from_u8(kind) {
        Some(k) => Some(k.payload_len()),
        None => None,
    }
}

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
    /// The frame did not arrive intact: its checksum does not match, or
    /// its bytes are not a COBS encoding.
    Crc = 2,
    /// The length byte is not the kind's length (or exceeds [`MAX_PAYLOAD`]).
    Length = 3,
    /// Unknown kind.
    Kind = 4,
    /// The payload does not decode (e.g. a sensor word with two bits set that are not neighbours).
    Payload = 5,
    /// A sequence number was skipped: a frame was lost.
    Lost = 6,
    /// The same sequence number again with other content (the same bytes
    /// again are a resend, answered with the same reply).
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
            ErrorCode::Crc => "checksum or COBS framing mismatch (corrupt frame)",
            ErrorCode::Length => "wrong payload length",
            ErrorCode::Kind => "unknown frame kind",
            ErrorCode::Payload => "payload does not decode",
            ErrorCode::Lost => "sequence number skipped (lost frame)",
            ErrorCode::Repeated => "sequence number repeated with other content (repeated frame)",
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
    /// Payload: rings u8, shared u8 (0/1, 2 = shared by side), edge count u8, 7 dwell edges
    /// u16 (unused ones 0), seed u64, capacity hint u16 (0).
    Setup {
        /// The state space of the scene.
        space: StateSpace,
        /// Seed of the exploration RNG (learning builds; `Pcg32::seed_from_u64`).
        seed: u64,
    },
    /// Request (0x02, 14 bytes): an episode starts; resets the dwell history.
    /// Payload: epsilon u32 (units of 2^-16, at most 65536), alpha i32 and
    /// gamma i32 (I8F24 bits), hold u16 ([`Exploration::hold`]: 0 = per
    /// step, 1 = hold a random window while the same ring fires, n > 1 =
    /// hold it for n decisions).
    Start {
        /// The episode's exploration probability.
        epsilon: Epsilon,
        /// The episode's learning rate and discount.
        params: Params<DefaultFixed>,
        /// How long a random window lasts.
        exploration: Exploration,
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
        /// The reward earned by the previous actuator word.
        reward: DefaultFixed,
    },
    /// Request (0x05, 8 bytes): the episode ends; a learning build applies
    /// the last reward (`end_episode`). Payload as [`Message::Learn`].
    End {
        /// The sensor word after the last step.
        sensor: SensorWord,
        /// The last reward.
        reward: DefaultFixed,
    },
    /// Request (0x06, 0 bytes): send the cost report and stop.
    Finish,
    /// Request (0x07, 27 bytes): a self-scheduled learning run; each
    /// [`Message::Begin`] then starts an episode whose epsilon and alpha the
    /// controller computes itself ([`Schedule`]). Payload: episodes u32,
    /// decay u8 (1 linear, 2 exponential), epsilon at episode 0 u32 (units
    /// of 2^-16), shape f32 bits (linear: share of the episodes, in [0, 1];
    /// exponential: tau in episodes, > 0), alpha i32, alpha_end i32, gamma
    /// i32 (I8F24 bits, alphas in [0, 1]), hold u16 (as in `Start`).
    #[cfg(feature = "learning")]
    Schedule {
        /// The run's schedule.
        schedule: Schedule,
    },
    /// Request (0x08, 4 bytes): episode `episode` (0-based) of the run the
    /// last [`Message::Schedule`] set up starts, as a `Start` with the
    /// schedule's settings for it. Payload: episode u32.
    #[cfg(feature = "learning")]
    Begin {
        /// The episode's index in the run.
        episode: u32,
    },
    /// A request that only a learning build serves (`Schedule`, `Begin`)
    /// as a build without `learning` reads it: the kind alone, its payload
    /// not decoded (a greedy build needs no schedule code), answered with
    /// [`ErrorCode::Unexpected`]. Encoded with a zero payload of the kind's length.
    #[cfg(not(feature = "learning"))]
    Unserved(Kind),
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
    /// Reply to `Start`, `Schedule`, `Begin` and `End` (0x83, 0 bytes).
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
    /// The kind.
    pub const fn kind(&self) -> Kind {
        match self {
            Message::Setup { .. } => Kind::Setup,
            Message::Start { .. } => Kind::Start,
            Message::Sense { .. } => Kind::Sense,
            Message::Learn { .. } => Kind::Learn,
            Message::End { .. } => Kind::End,
            Message::Finish => Kind::Finish,
            #[cfg(feature = "learning")]
            Message::Schedule { .. } => Kind::Schedule,
            #[cfg(feature = "learning")]
            Message::Begin { .. } => Kind::Begin,
            #[cfg(not(feature = "learning"))]
            Message::Unserved(kind) => *kind,
            Message::Ready { .. } => Kind::Ready,
            Message::Act { .. } => Kind::Act,
            Message::Ack => Kind::Ack,
            Message::Report { .. } => Kind::Report,
            Message::Error { .. } => Kind::Error,
        }
    }

    /// Whether this is a reply (controller -> plant).
    pub const fn is_reply(&self) -> bool {
        self.kind().is_reply()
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
    /// The bytes between two delimiters are not a COBS encoding of a
    /// frame (or are longer than any frame).
    Framing,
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
            FrameError::Framing | FrameError::Crc { .. } => ErrorCode::Crc,
            FrameError::Kind(_) => ErrorCode::Kind,
            FrameError::Length(_) => ErrorCode::Length,
            FrameError::Payload => ErrorCode::Payload,
        }
    }
}

impl core::fmt::Display for FrameError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            FrameError::Framing => {
                f.write_str("bytes between two delimiters that are not a COBS-encoded frame")
            }
            FrameError::Kind(k) => write!(f, "unknown frame kind {k:#04x}"),
            FrameError::Length(n) => write!(f, "wrong frame length {n}"),
            FrameError::Crc { carried, computed } => {
                write!(f, "checksum mismatch: frame carries {carried:#06x}, its bytes give {computed:#06x}")
            }
            FrameError::Payload => f.write_str("payload does not decode for its kind"),
        }
    }
}
