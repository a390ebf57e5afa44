//! The stream decoder: bytes in as they arrive, frames (or the reason
//! bytes were not one) out; and one whole frame through it.

use super::codes::FrameError;
use super::framing::{CRC_LEN, DELIMITER, HEADER_LEN, MAX_RAW};
use super::schema::{min_payload_len, Frame};
use cobs::DecodeResult;

/// A stream decoder: push bytes as they arrive, get frames and errors out.
///
/// Resynchronisation is structural: the bytes between two `0x00`
/// delimiters are one candidate, decoded on its closing delimiter into
/// exactly one result (a frame, or why it is not one). Empty candidates
/// (two delimiters in a row) are skipped, and a candidate longer than any
/// frame is dropped as a whole at its delimiter. So no fault inside one
/// candidate can reach the bytes of the next.
#[derive(Debug, Default)]
pub struct Decoder {
    /// The raw bytes decoded so far of the current candidate.
    raw: heapless::Vec<u8, MAX_RAW>,
    /// The COBS state machine (the `cobs` crate's).
    cobs: cobs::DecoderState,
    /// COBS bytes of the current candidate so far.
    encoded: usize,
    /// The current candidate is not a COBS encoding or outgrew `raw`.
    bad: bool,
    /// The CRC carried by the last frame decoded.
    crc: u16,
}

impl Decoder {
    /// An empty decoder.
    pub const fn new() -> Decoder {
        Decoder { raw: heapless::Vec::new(), cobs: cobs::DecoderState::Idle, encoded: 0, bad: false, crc: 0 }
    }

    /// Forgets a partial candidate (e.g. after a reply timed out, so a late
    /// tail cannot join the next frame).
    pub fn clear(&mut self) {
        self.raw.clear();
        self.cobs = cobs::DecoderState::Idle;
        self.encoded = 0;
        self.bad = false;
    }

    /// Bytes to read next that cannot run past the end of a well-formed
    /// frame (at least 1), so a firmware reads a frame in two calls (three
    /// for a kind with a bus word): the opening delimiter, COBS code and
    /// kind; the kind's shortest frame (with the header's length); then the
    /// rest with the closing delimiter. Every frame is at least 9 bytes on
    /// the wire. COBS adds at least one code byte (one per 254 bytes without
    /// a zero), so counting one never reads past the end.
    pub fn wanted(&self) -> usize {
        let Some(&kind) = self.raw.first() else {
            return 3 - self.encoded.min(2);
        };
        // Raw = 4 header + payload + 2 CRC; one COBS code byte at least;
        // then the closing delimiter.
        let payload = match self.raw.get(2..HEADER_LEN) {
            Some(&[lo, hi]) => usize::from(u16::from_le_bytes([lo, hi])),
            _ => min_payload_len(kind).unwrap_or(0),
        };
        let total = (payload + HEADER_LEN + CRC_LEN + 1 + 1).min(MAX_RAW + 2);
        total.saturating_sub(self.encoded).max(1)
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
            self.encoded = self.encoded.saturating_add(1);
            match self.cobs.feed(b) {
                Ok(DecodeResult::DataContinue(x)) => self.bad |= self.raw.push(x).is_err(),
                Ok(_) => {}
                Err(_) => self.bad = true,
            }
            return None;
        }
        if self.encoded == 0 {
            return None;
        }
        let complete = matches!(self.cobs.feed(DELIMITER), Ok(DecodeResult::DataComplete));
        let result = if self.bad || !complete {
            Err(FrameError::Framing)
        } else {
            Frame::decode_raw(&self.raw).inspect(|_| {
                let end = self.raw.len().saturating_sub(CRC_LEN);
                if let [lo, hi] = self.raw.get(end..).unwrap_or(&[]) {
                    self.crc = u16::from_le_bytes([*lo, *hi]);
                }
            })
        };
        self.clear();
        Some(result)
    }

    /// The CRC the last decoded frame carried: with its seq, what tells a
    /// resent frame (same bytes) from a new one.
    pub const fn crc(&self) -> u16 {
        self.crc
    }
}

impl Frame {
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
}
