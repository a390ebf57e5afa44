//! The one-byte codes of the wire ([`Build`], [`ErrorCode`]) and why bytes
//! did not make a frame ([`FrameError`]): plain data the payload codec, the
//! framing and the server all name, so it sits below them.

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
    /// The length field is not one of the kind's lengths (or exceeds [`super::MAX_PAYLOAD`]).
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
    /// compiled-in table's, has more rows than the build holds, or a tube
    /// longer than the build's (its bus words, `PERISTALSIS_BUS_RINGS`, or its node capacity).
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
            ErrorCode::DoesNotFit => {
                "the scene does not fit this controller (state space / table size / tube length)"
            }
        }
    }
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
    /// Length field is not one of the kind's, or the buffer is not one whole frame.
    Length(u16),
    /// Checksum mismatch.
    Crc {
        /// What the frame carried.
        carried: u16,
        /// What its bytes hash to.
        computed: u16,
    },
    /// Payload invalid for its kind.
    Payload,
    /// An update-rule byte of no known rule (`Start`, `Schedule`;
    /// [`crate::Update::from_code`]).
    Update(u8),
}

impl FrameError {
    /// The code to report in a [`Message::Error`] reply.
    pub const fn code(self) -> ErrorCode {
        match self {
            FrameError::Framing | FrameError::Crc { .. } => ErrorCode::Crc,
            FrameError::Kind(_) => ErrorCode::Kind,
            FrameError::Length(_) => ErrorCode::Length,
            FrameError::Payload | FrameError::Update(_) => ErrorCode::Payload,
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
            FrameError::Update(code) => {
                write!(f, "update rule byte {code} names no rule (0 ..= {})", crate::Update::ALL.len() - 1)
            }
        }
    }
}

impl core::error::Error for FrameError {}
