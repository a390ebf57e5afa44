//! The stream decoder: bytes in as they arrive, frames (or the reason
//! bytes were not one) out.

use super::codec::{CRC_LEN, HEADER_LEN, MAX_FRAME, SYNC};
use super::schema::{payload_len, Frame, FrameError};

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
