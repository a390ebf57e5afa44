//! The bus over a byte stream: framed messages between a plant and a
//! controller that runs somewhere else (a QEMU firmware, a stdin/stdout
//! process). See docs/firmware.md.
//!
//! Layers, each importing only those above it:
//! - [`codes`]: the one-byte codes ([`Build`], [`ErrorCode`]) and [`FrameError`].
//! - `field`: the payload codec, what each field type is in bytes.
//! - [`schema`]: the one layout table: every message, its kind byte and its
//!   fields in order, from which [`Kind`], [`Message`], the payload lengths
//!   ([`KINDS`]) and the payload's encoding and decoding all come.
//! - [`framing`]: a frame as bytes: header, CRC-16, COBS, delimiters.
//! - [`decoder`]: a byte stream to frames, resynchronising after faults.
//! - [`seq`]: the sequence check of the receiver of requests.
//! - [`server`]: the controller side: one `handle(frame) -> reply` over a
//!   [`Brain`].
//! - [`serve`](mod@serve): the byte-serving loop over a [`Link`], and
//!   [`learner`]: the learning build's [`Brain`] around a `Session`; what the
//!   firmware and `peristalsis controller --stdio` both run.
//!
//! The conversation is lock-step: the plant sends one request, the
//! controller answers exactly one reply with the same seq. A repeated seq
//! is [`ErrorCode::Repeated`], a jump is [`ErrorCode::Lost`]; either way the
//! frame is not applied, a [`Message::Error`] is answered and the expected
//! seq stays where it was. The sender of requests checks that each reply
//! echoes its seq. A corrupt frame (bad CRC, length or payload) is dropped
//! the same way. Nothing here allocates or panics.

pub mod codes;
pub mod decoder;
#[cfg(test)]
mod faults;
mod field;
mod fingerprint;
pub mod framing;
#[cfg(feature = "learning")]
pub mod learner;
#[cfg(feature = "learning")]
pub mod local;
pub mod schema;
pub mod seq;
pub mod serve;
pub mod server;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod wide;

pub use codes::{Build, ErrorCode, FrameError};
pub use decoder::Decoder;
pub use fingerprint::{fingerprint, node_fingerprint};
pub use framing::{crc16, CRC_LEN, DELIMITER, HEADER_LEN, MAX_ENCODED, MAX_FRAME, MAX_RAW};
#[cfg(feature = "learning")]
pub use learner::{Learner, Meter, Trained};
#[cfg(feature = "learning")]
pub use local::{LocalLearner, TrainedNodes};
pub use schema::{payload_len, Frame, Kind, Message, KINDS, MAX_PAYLOAD};
pub use seq::SeqCheck;
pub use serve::{serve, Ended, Link, Served};
pub use server::{Brain, Server};
