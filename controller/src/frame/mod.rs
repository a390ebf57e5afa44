//! The bus over a byte stream: framed messages between a plant and a
//! controller that runs somewhere else (a QEMU firmware, a stdin/stdout
//! process). See docs/firmware.md.
//!
//! - [`schema`]: the messages, their kinds and payload lengths ([`KINDS`]).
//! - [`codec`]: a frame to and from bytes, with its CRC.
//! - [`decoder`]: a byte stream to frames, resynchronising after faults.
//! - [`seq`]: the sequence check of the receiver of requests.
//! - [`server`]: the controller side: one `handle(frame) -> reply` over a
//!   [`Brain`], run by the firmware and by `peristalsis controller --stdio`.
//!
//! The conversation is lock-step: the plant sends one request, the
//! controller answers exactly one reply with the same seq. A repeated seq
//! is [`ErrorCode::Repeated`], a jump is [`ErrorCode::Lost`]; either way the
//! frame is not applied, a [`Message::Error`] is answered and the expected
//! seq stays where it was. The sender of requests checks that each reply
//! echoes its seq. A corrupt frame (bad CRC, length or payload) is dropped
//! the same way. Nothing here allocates or panics.

pub mod codec;
pub mod decoder;
#[cfg(test)]
mod faults;
pub mod schema;
pub mod seq;
pub mod server;
#[cfg(test)]
mod tests;

pub use codec::{crc16, fingerprint, CRC_LEN, DELIMITER, HEADER_LEN, MAX_ENCODED, MAX_FRAME, MAX_RAW};
pub use decoder::Decoder;
pub use schema::{payload_len, Build, ErrorCode, Frame, FrameError, Kind, Message, KINDS, MAX_PAYLOAD};
pub use seq::SeqCheck;
pub use server::{Brain, Server};
