//! Framing: a [`Frame`] as raw bytes guarded by a CRC, COBS-encoded between
//! two `0x00` delimiters. The payload inside is the layout table's
//! (`schema`); this only adds the header and the checksum around it and
//! takes them off again.
//!
//! | raw bytes | field | |
//! | --- | --- | --- |
//! | 1 | kind | which [`Message`] ([`Kind`]) |
//! | 1 | seq | sequence number, +1 (mod 256) per request; a reply echoes its request's |
//! | 2 | len | payload bytes, little-endian (a kind without a bus word has one fixed length, [`KINDS`]; one with a word, the word's: at most [`KINDS`]'s) |
//! | len | payload | the message's fields in order (`field`) |
//! | 2 | CRC | CRC-16/CCITT-FALSE (`crc::CRC_16_IBM_3740`) of kind, seq, len and payload |
//!
//! Wide words travel whole in one frame, their length in the payload: a bus
//! word is a word count and that many 32-ring words (`field`), so the paper's
//! 20-ring `Sense` is 9 payload bytes and a 1024-ring one 257; the header's
//! length is two bytes for that. No chunks: a frame is still one request,
//! applied once or not at all, and every fault stays inside its frame.
//!
//! On the wire: `0x00`, COBS(raw) (raw + 1 bytes: COBS replaces every zero
//! and adds one byte per 254), `0x00`. Zero never occurs inside a frame, so
//! a receiver resynchronises structurally: whatever a fault did, the next
//! `0x00` ends the damaged frame and the bytes after it are a frame of
//! their own. The leading `0x00` ends a frame whose trailing delimiter was
//! lost, so a lost delimiter costs one frame, not two.
//!
//! Why CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF): frames are at most
//! [`MAX_RAW`] raw bytes (272 at 1024 rings, 4 kbit), well within the
//! 32,751 bits up to which it has Hamming distance 4 (every 1-, 2- and 3-bit
//! error is caught); it catches every burst of up to 16 bits and lets a
//! random corruption through with probability 2^-16.

use super::codes::FrameError;
use super::field::{Reader, Writer};
#[allow(unused_imports)]
use super::schema::KINDS;
use super::schema::{Frame, Kind, Message, MAX_PAYLOAD};

/// The frame delimiter: the one byte value COBS keeps out of every frame.
pub const DELIMITER: u8 = 0x00;
/// Raw bytes before the payload: kind, seq, len (2).
pub const HEADER_LEN: usize = 4;
/// Raw bytes of the checksum after the payload.
pub const CRC_LEN: usize = 2;
/// The longest raw (un-encoded) frame.
pub const MAX_RAW: usize = HEADER_LEN + MAX_PAYLOAD + CRC_LEN;
/// The longest COBS encoding of a raw frame, without delimiters.
pub const MAX_ENCODED: usize = MAX_RAW + MAX_RAW.div_ceil(254);
/// The longest frame on the wire, both delimiters included.
pub const MAX_FRAME: usize = MAX_ENCODED + 2;

/// The CRC (bitwise, no lookup table: the paper's frames are at most 34
/// bytes, and flash is scarcer than the few instructions per byte).
pub(super) const CRC: crc::Crc<u16, crc::NoTable> = crc::Crc::<u16, crc::NoTable>::new(&crc::CRC_16_IBM_3740);

/// CRC-16/CCITT-FALSE of `data` ("123456789" gives 0x29B1).
pub fn crc16(data: &[u8]) -> u16 {
    CRC.checksum(data)
}

impl Frame {
    /// Writes the frame into `out`, delimiters included, and returns its
    /// length (at most [`MAX_FRAME`]).
    pub fn encode(&self, out: &mut [u8; MAX_FRAME]) -> usize {
        let mut raw = [0u8; MAX_RAW];
        let n = self.encode_raw(&mut raw);
        let (first, rest) = out.split_at_mut(1);
        first.fill(DELIMITER);
        // MAX_ENCODED bytes fit any raw frame: the encoder cannot run short.
        let encoded = cobs::try_encode(raw.get(..n).unwrap_or(&[]), rest).unwrap_or(0);
        if let Some(last) = rest.get_mut(encoded) {
            *last = DELIMITER;
        }
        encoded + 2
    }

    /// Writes the raw (un-encoded) frame into `out` and returns its length.
    /// Out of line: inlined into `encode` it costs 100 bytes more flash.
    #[inline(never)]
    pub fn encode_raw(&self, out: &mut [u8; MAX_RAW]) -> usize {
        let kind = self.msg.kind();
        let len = self.msg.payload_len();
        let mut w = Writer::new(out);
        w.u8(kind.byte());
        w.u8(self.seq);
        // Payloads are at most MAX_PAYLOAD (a few hundred bytes): a u16.
        w.bytes(&(len as u16).to_le_bytes());
        self.msg.put_payload(&mut w);
        let end = HEADER_LEN + len;
        let crc = crc16(w.bytes_so_far());
        w.bytes(&crc.to_le_bytes());
        end + CRC_LEN
    }

    /// Decodes one raw (un-encoded) frame. The CRC is checked first, so
    /// any damage is reported as a checksum mismatch; a kind, length or
    /// payload error means an intact frame from a sender that is wrong.
    pub fn decode_raw(bytes: &[u8]) -> Result<Frame, FrameError> {
        // Too short for a header and a CRC: a piece of a frame.
        let end = bytes.len().checked_sub(CRC_LEN).filter(|&end| end >= HEADER_LEN);
        let end = end.ok_or(FrameError::Framing)?;
        let computed = crc16(bytes.get(..end).unwrap_or(&[]));
        let carried = u16::from_le_bytes(Reader::new(bytes.get(end..).unwrap_or(&[])).array());
        if carried != computed {
            return Err(FrameError::Crc { carried, computed });
        }
        let &[kind, seq, lo, hi, ..] = bytes else {
            return Err(FrameError::Length(bytes.len().min(usize::from(u16::MAX)) as u16));
        };
        let len = u16::from_le_bytes([lo, hi]);
        let kind = Kind::from_u8(kind).ok_or(FrameError::Kind(kind))?;
        let n = usize::from(len);
        if n < kind.min_payload_len() || n > kind.payload_len() || end != HEADER_LEN + n {
            return Err(FrameError::Length(len));
        }
        let payload = bytes.get(HEADER_LEN..end).unwrap_or(&[]);
        let mut reader = Reader::new(payload);
        let msg = Message::take_payload(kind, &mut reader)?;
        // A variable-length payload must be exactly its fields; a fixed one is by the check above.
        if !reader.at_end() {
            return Err(FrameError::Length(len));
        }
        Ok(Frame { seq, msg })
    }
}
