//! Sequence checking on the receiving side of requests.

use super::codes::ErrorCode;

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
