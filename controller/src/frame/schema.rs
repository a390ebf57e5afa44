//! The messages and their layouts: one table ([`messages!`] below) names
//! every message with its kind byte and its fields in wire order, and from
//! it come the [`Kind`]s, [`Message`], each kind's payload length
//! ([`KINDS`]) and the payload's encoding and decoding. What each field type
//! is in bytes is `field`'s business; framing (COBS, CRC) is `framing`'s.

use super::codes::{Build, ErrorCode, FrameError};
use super::field::{Field, Reader, Writer};
use crate::bus::{ActuatorWord, SensorWord};
use crate::local::Topology;
use crate::schedule::Schedule;
use crate::settings::{Epsilon, Exploration, Params};
use crate::state::StateSpace;
use crate::value::DefaultFixed;
use crate::window::Window;

/// The layout table's expansion: per entry `Name = kind { field: Type, .. }`
/// (unit when it has no payload), `+ n` for `n` reserved zero bytes at the
/// end, and `#[cfg(..)]` for a message only some builds serve (the others
/// read it as [`Message::Unserved`]). Payload length = the fields'
/// lengths summed, plus the reserved bytes: fixed, except for a message
/// with a bus word, whose length follows the word's (`field`), between the
/// kind's [`Kind::min_payload_len`] and [`Kind::payload_len`].
macro_rules! messages {
    ($(
        $(#[doc = $doc:expr])*
        $(#[cfg($cfg:meta)])?
        $name:ident = $byte:literal $({ $( $(#[doc = $fdoc:expr])* $field:ident : $ty:ty ),* $(,)? })? $(+ $pad:literal)?
    ),* $(,)?) => {
        /// Which message a frame holds, by its kind byte. Requests (plant ->
        /// controller) are below 0x80, replies at 0x80 and above.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[cfg_attr(feature = "defmt", derive(defmt::Format))]
        #[repr(u8)]
        pub enum Kind {
            $( #[doc = concat!("`Message::", stringify!($name), "`.")] $name = $byte, )*
        }

        /// Every kind with its (longest) payload length in bytes, from the layout table.
        pub const KINDS: &[(Kind, usize)] = &[ $( (Kind::$name, Kind::$name.payload_len()), )* ];

        impl Kind {
            /// The kind of a wire byte; `None` for an unknown one.
            pub const fn from_u8(byte: u8) -> Option<Kind> {
                match byte {
                    $( $byte => Some(Kind::$name), )*
                    _ => None,
                }
            }

            /// The longest payload of this kind (the only one, for a kind without a bus word).
            pub const fn payload_len(self) -> usize {
                match self {
                    $( Kind::$name => 0 $($( + <$ty as Field>::LEN )*)? $( + $pad )?, )*
                }
            }

            /// The shortest payload of this kind.
            pub const fn min_payload_len(self) -> usize {
                match self {
                    $( Kind::$name => 0 $($( + <$ty as Field>::MIN )*)? $( + $pad )?, )*
                }
            }
        }

        /// One message. Requests go plant -> controller, replies controller
        /// -> plant. Each one's payload is its fields in order, each as its
        /// type's wire form (`field`); docs/firmware.md has the table.
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[cfg_attr(feature = "defmt", derive(defmt::Format))]
        pub enum Message {
            $(
                $(#[doc = $doc])*
                #[doc = concat!("\n\nKind `", stringify!($byte), "`.")]
                $(#[cfg($cfg)])?
                $name $({ $( $(#[doc = $fdoc])* $field: $ty ),* })?,
            )*
            /// A request that only a learning build serves (`Schedule`, `Begin`)
            /// as a build without `learning` reads it: the kind alone, its payload
            /// not decoded (a greedy build needs no schedule code), answered with
            /// [`ErrorCode::Unexpected`]. Encoded with a zero payload of the kind's length.
            #[cfg(not(feature = "learning"))]
            Unserved(Kind),
        }

        impl Message {
            /// The kind.
            pub const fn kind(&self) -> Kind {
                match self {
                    $( $(#[cfg($cfg)])? Message::$name { .. } => Kind::$name, )*
                    #[cfg(not(feature = "learning"))]
                    Message::Unserved(kind) => *kind,
                }
            }

            /// The payload's length: its fields' and the reserved bytes.
            pub fn payload_len(&self) -> usize {
                match *self {
                    $(
                        $(#[cfg($cfg)])?
                        Message::$name $({ $(ref $field),* })? => {
                            0 $($( + Field::len($field) )*)? $( + $pad )?
                        }
                    )*
                    #[cfg(not(feature = "learning"))]
                    Message::Unserved(kind) => kind.payload_len(),
                }
            }

            /// Writes the payload ([`Message::payload_len`] bytes).
            pub(super) fn put_payload(&self, w: &mut Writer<'_>) {
                match *self {
                    $(
                        $(#[cfg($cfg)])?
                        Message::$name $({ $($field),* })? => {
                            $($( Field::put(&$field, w); )*)?
                            $( w.zeros($pad); )?
                        }
                    )*
                    #[cfg(not(feature = "learning"))]
                    Message::Unserved(kind) => w.zeros(kind.payload_len()),
                }
            }

            /// Reads a payload of kind `kind` (its length already checked). Out of
            /// line in a learning build: the `Schedule` decoding's temporaries then
            /// do not sit in the serving loop's frame (fw-learn's stack, 88 B).
            #[cfg_attr(feature = "learning", inline(never))]
            pub(super) fn take_payload(kind: Kind, r: &mut Reader<'_>) -> Result<Message, FrameError> {
                Ok(match kind {
                    $(
                        $(#[cfg($cfg)])?
                        Kind::$name => {
                            let msg = Message::$name $({ $($field: Field::take(r)?),* })?;
                            $( r.skip($pad); )?
                            msg
                        }
                        $(
                            #[cfg(not($cfg))]
                            Kind::$name => {
                                // Not read, but the whole payload is the message's (its length checked).
                                r.skip(Kind::$name.payload_len());
                                Message::Unserved(Kind::$name)
                            }
                        )?
                    )*
                })
            }
        }
    };
}

messages! {
    /// Request: the state space, the RNG seed and the topology; (re)starts the controller.
    Setup = 0x01 {
        /// The state space of the scene (a local controller's node rows come from it).
        space: StateSpace,
        /// Seed of the exploration RNG (learning builds; `Pcg32::seed_from_u64`).
        seed: u64,
        /// Central or local (a node in every ring).
        topology: Topology,
    },
    /// Request: an episode starts; resets the dwell history.
    Start = 0x02 {
        /// The episode's exploration probability.
        epsilon: Epsilon,
        /// The episode's learning rate and discount.
        params: Params<DefaultFixed>,
        /// How long a random window lasts (hold `u16`), and the update rule (a byte of its own).
        exploration: Exploration,
    },
    /// Request: a greedy step.
    Sense = 0x03 {
        /// This step's sensor word.
        sensor: SensorWord,
    },
    /// Request: a learning step.
    Learn = 0x04 {
        /// This step's sensor word.
        sensor: SensorWord,
        /// The reward earned by the previous actuator word.
        reward: DefaultFixed,
    },
    /// Request: the episode ends; a learning build applies the last reward
    /// (`end_episode`).
    End = 0x05 {
        /// The sensor word after the last step.
        sensor: SensorWord,
        /// The last reward.
        reward: DefaultFixed,
    },
    /// Request: send the cost report and stop.
    Finish = 0x06,
    /// Request: a self-scheduled learning run; each [`Message::Begin`] then
    /// starts an episode whose epsilon and alpha the controller computes
    /// itself ([`Schedule`]).
    #[cfg(feature = "learning")]
    Schedule = 0x07 {
        /// The run's schedule.
        schedule: Schedule,
    },
    /// Request: episode `episode` (0-based) of the run the last
    /// [`Message::Schedule`] set up starts, as a `Start` with the
    /// schedule's settings for it.
    #[cfg(feature = "learning")]
    Begin = 0x08 {
        /// The episode's index in the run.
        episode: u32,
    },
    /// Request: one table entry and its update count, for a learning run
    /// that starts from a trained table (a warm start: `pil --init-table`);
    /// the table `Setup` made is changed entry by entry before the first
    /// episode. The next `Setup` starts over.
    #[cfg(feature = "learning")]
    Load = 0x09 {
        /// The row (a local controller: the node row).
        row: u16,
        /// The action: a window's index (a local controller: 0 relax, 1 contract).
        action: u8,
        /// Q(row, action).
        value: DefaultFixed,
        /// Updates counted for the entry (what the visits rate reads).
        visits: u16,
    },
    /// Reply to `Setup`.
    Ready = 0x81 {
        /// Which build answered.
        build: Build,
        /// Table rows this build holds.
        capacity: u16,
        /// The compiled-in policy's fingerprint ([`super::fingerprint`]; 0 for a learning build).
        fingerprint: u16,
    },
    /// Reply to `Sense`/`Learn`.
    Act = 0x82 {
        /// The rings that contract during the next plant step.
        actuator: ActuatorWord,
        /// The table row of the sensor word (a local controller: `u16::MAX`, [`crate::Step::NODES`]).
        state: u16,
        /// The window acted on (a local controller: [`Window::EMPTY`]).
        window: Window,
        /// Whether the window (a local controller: the step's decisions) was an exploring draw.
        explored: bool,
    },
    /// Reply to `Start`, `Schedule`, `Begin`, `Load` and `End`.
    Ack = 0x83,
    /// Reply to `Finish`.
    Report = 0x84 {
        /// Deepest stack use seen (bytes, by stack painting).
        stack_bytes: u32,
        /// Control steps answered since boot.
        steps: u32,
    },
    /// Reply to any request that was not applied.
    Error = 0x85 {
        /// What went wrong.
        code: ErrorCode,
        /// The seq the receiver expects next.
        expected: u8,
    },
}

/// The longest payload of any kind.
pub const MAX_PAYLOAD: usize = {
    let mut max = 0;
    let mut rest: &[(Kind, usize)] = KINDS;
    while let [(_, len), more @ ..] = rest {
        if *len > max {
            max = *len;
        }
        rest = more;
    }
    max
};

impl Kind {
    /// The wire byte.
    pub const fn byte(self) -> u8 {
        self as u8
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

/// The shortest payload of kind byte `kind`; `None` for an unknown kind.
pub const fn min_payload_len(kind: u8) -> Option<usize> {
    match Kind::from_u8(kind) {
        Some(k) => Some(k.min_payload_len()),
        None => None,
    }
}

/// The (longest) payload length of kind byte `kind`; `None` for an unknown kind.
pub const fn payload_len(kind: u8) -> Option<usize> {
    match Kind::from_u8(kind) {
        Some(k) => Some(k.payload_len()),
        None => None,
    }
}

impl Message {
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

impl Frame {
    /// A frame.
    pub const fn new(seq: u8, msg: Message) -> Frame {
        Frame { seq, msg }
    }
}
