//! The one way the tools read a file: to a cap. A special file (`/dev/zero`,
//! a FIFO that never ends) or a runaway file is refused once it passes the
//! cap instead of filling memory; each caller states its own cap, and
//! docs/reliability.md lists them.

use std::io::Read;
use std::path::Path;

/// Why a capped read failed.
#[derive(Debug, thiserror::Error)]
pub enum CappedReadError {
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error("larger than {cap} bytes, the most this file may hold")]
    TooLarge { cap: u64 },
    #[error("not UTF-8 text")]
    NotUtf8,
}

/// For callers whose errors carry an `io::Error`: the cap and the encoding
/// become `InvalidData` errors with the same message.
impl From<CappedReadError> for std::io::Error {
    fn from(e: CappedReadError) -> std::io::Error {
        match e {
            CappedReadError::Io(e) => e,
            other => std::io::Error::new(std::io::ErrorKind::InvalidData, other),
        }
    }
}

/// The bytes of `path`, refused past `cap` bytes (at most `cap + 1` are read).
pub fn read(path: &Path, cap: u64) -> Result<Vec<u8>, CappedReadError> {
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(cap.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > cap {
        return Err(CappedReadError::TooLarge { cap });
    }
    Ok(bytes)
}

/// The text of `path`, refused past `cap` bytes or when it is not UTF-8.
pub fn read_to_string(path: &Path, cap: u64) -> Result<String, CappedReadError> {
    String::from_utf8(read(path, cap)?).map_err(|_| CappedReadError::NotUtf8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_within_its_cap_is_read_and_one_past_it_refused() {
        let dir = std::env::temp_dir().join(format!("capped-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("f");
        std::fs::write(&path, b"12345").unwrap();
        assert_eq!(read_to_string(&path, 5).unwrap(), "12345");
        assert!(matches!(read(&path, 4), Err(CappedReadError::TooLarge { cap: 4 })));
        std::fs::write(&path, [0xff, 0xfe]).unwrap();
        assert!(matches!(read_to_string(&path, 5), Err(CappedReadError::NotUtf8)));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn an_endless_special_file_stops_at_the_cap() {
        let err = read(Path::new("/dev/zero"), 1 << 16).unwrap_err();
        assert_eq!(err.to_string(), "larger than 65536 bytes, the most this file may hold");
    }
}
