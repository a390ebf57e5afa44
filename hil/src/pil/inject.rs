//! Fault injection into one step's request (`peristalsis pil --fault
//! KIND@STEP`): a deliberate error, to show the error path. The byte-fault
//! sweep beside it (`faults`) damages bytes instead.

/// A deliberate fault on one step's request frame (for testing the error path).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// Flip one payload bit (checksum error).
    Corrupt(u32),
    /// Reuse the previous sequence number (a repeated frame).
    Repeat(u32),
    /// Skip a sequence number (a lost frame).
    Skip(u32),
}

/// Why a `--fault` spelling is not a fault.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FaultParseError {
    /// No `@`.
    #[error("fault: KIND@STEP, KIND = corrupt | repeat | skip")]
    Syntax,
    /// The step is not a number.
    #[error("fault: `{0}` is not a step number")]
    Step(String),
    /// An unknown kind.
    #[error("fault: `{0}` is not corrupt | repeat | skip")]
    Kind(String),
}

impl std::str::FromStr for Fault {
    type Err = FaultParseError;
    fn from_str(s: &str) -> Result<Fault, FaultParseError> {
        let (kind, step) = s.split_once('@').ok_or(FaultParseError::Syntax)?;
        let step: u32 = step.parse().map_err(|_| FaultParseError::Step(step.to_string()))?;
        match kind {
            "corrupt" => Ok(Fault::Corrupt(step)),
            "repeat" => Ok(Fault::Repeat(step)),
            "skip" => Ok(Fault::Skip(step)),
            _ => Err(FaultParseError::Kind(kind.to_string())),
        }
    }
}

impl Fault {
    /// The step (0-based, over the run) whose request it damages.
    pub fn step(self) -> u32 {
        match self {
            Fault::Corrupt(k) | Fault::Repeat(k) | Fault::Skip(k) => k,
        }
    }

    /// The seq sent instead of `seq`.
    pub(super) fn seq(self, seq: u8) -> u8 {
        match self {
            Fault::Repeat(_) => seq.wrapping_sub(1),
            Fault::Skip(_) => seq.wrapping_add(1),
            Fault::Corrupt(_) => seq,
        }
    }

    /// Damages the encoded frame `bytes` (delimiters included).
    pub(super) fn damage(self, bytes: &mut [u8]) {
        if let (Fault::Corrupt(_), Some(b)) = (self, bytes.get_mut(5)) {
            *b ^= 0x10;
        }
    }
}
