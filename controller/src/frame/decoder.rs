//! The stream decoder: bytes in as they arrive, frames (or the reason
//! bytes were not one) out.

use super::codec::{DELIMITER, MAX_ENCODED};
use super::schema::{payload_len, Frame, FrameError};

/// A stream decoder: push bytes as they arrive, get frames and errors out.
///
/// Resynchronisation is structural: the bytes between two `0x00`
/// delimiters are one candidate, decoded on its closing delimiter into
/// exactly one result (a frame, or why it is not one). Empty candidates
/// (two delimiters in a row) are skipped, and a candidate longer than any
/// frame is dropped as a whole at its delimiter. So no fault inside one
/// candidate can reach the bytes of the next.
#[derive(Clone, Debug, Default)]
pub struct Decoder {
    /// The COBS bytes of the current candidate (after its opening delimiter).
    buf: heapless::Vec<u8, MAX_ENCODED>,
    /// The current candidate outgrew `buf`: it cannot be a frame.
    overlong: bool,
}

impl Decoder {
    /// An empty decoder.
    pub const fn new() -> Decoder {
        Decoder { buf: heapless::Vec::new(), overlong: false }
    }

    /// Forgets a partial candidate (e.g. after a reply timed out, so a late
    /// tail cannot join the next frame).
    pub fn clear(&mut self) {
        self.buf.clear();
        self.overlong = false;
    }

    /// Bytes to read next that cannot run past the end of a well-formed
    /// frame (at least 1), so a firmware reads a frame in two calls: the
    /// opening delimiter, COBS code and kind, then the rest with the closing
    /// delimiter. Every frame is at least 8 bytes on the wire.
    pub fn wanted(&self) -> usize {
        // COBS: the first byte is a code; the kind is the next one unless
        // the code says the kind byte is a zero (code 1, never a valid kind).
        let (Some(&code), Some(&kind)) = (self.buf.first(), self.buf.get(1)) else {
            return 3 - self.buf.len().min(2);
        };
        let kind = if code == 1 { 0 } else { kind };
        // Raw = 3 header + payload + 2 CRC (at most 32 bytes, so COBS adds
        // one code byte); then the closing delimiter.
        let total = payload_len(kind).map_or(0, |n| n + 5 + 1 + 1);
        total.saturating_sub(self.buf.len()).max(1)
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

    /// Feeds one byte: a delimiter completes the candidate before it.
    pub fn push_byte(&mut self, b: u8) -> Option<Result<Frame, FrameError>> {
        if b != DELIMITER {
            if self.buf.push(b).is_err() {
                self.overlong = true;
            }
            return None;
        }
        if self.buf.is_empty() && !self.overlong {
            return None;
        }
        let result =
            if self.overlong { Err(FrameError::Framing) } else { Frame::decode_cobs_in_place(&mut self.buf) };
        self.clear();
        Some(result)
    }
}
