//! Result files: written atomically (a temporary file in the same
//! directory, synced, then renamed over the old one), so a reader or a run
//! that is killed midway never leaves a half-written file; and the errors
//! of writing them.

pub mod results;

pub use results::Results;

use std::io::Write as _;
use std::path::{Path, PathBuf};

/// A result file that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The file system refused.
    #[error("{}: {cause}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// Why.
        cause: std::io::Error,
    },
    /// A value that does not serialise.
    #[error("{}: {cause}", path.display())]
    Json {
        /// The file it was for.
        path: PathBuf,
        /// Why.
        cause: serde_json::Error,
    },
    /// Another run holds the results directory.
    #[error("--out {}: in use by another run ({holder}); if no such process is running, remove {}/.peristalsis.lock", dir.display(), dir.display())]
    Locked {
        /// The directory.
        dir: PathBuf,
        /// What the lock says of its holder.
        holder: String,
    },
    /// A plot that could not be drawn.
    #[error("drawing {}: {why}", path.display())]
    Plot {
        /// The SVG.
        path: PathBuf,
        /// The plotting library's message.
        why: String,
    },
}

impl OutputError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, cause: std::io::Error) -> OutputError {
        OutputError::Io { path: path.to_path_buf(), cause }
    }

    /// A drawing error on `path` (plotters' errors are generic, so kept as text).
    pub fn plot(path: &Path, why: &dyn std::fmt::Display) -> OutputError {
        OutputError::Plot { path: path.to_path_buf(), why: why.to_string() }
    }
}

/// Writes `bytes` to `path` atomically: into `.NAME.tmp-PID` beside it,
/// synced to disk, then renamed over `path` (and the directory synced), so
/// `path` holds either its old content or all of the new.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let temp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let written = (|| {
        let mut file = std::fs::File::create(&temp)?;
        file.write_all(bytes)?;
        file.sync_all()
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&temp);
        return Err(OutputError::io(path, e));
    }
    std::fs::rename(&temp, path).map_err(|e| {
        let _ = std::fs::remove_file(&temp);
        OutputError::io(path, e)
    })?;
    // The rename is durable once the directory is synced (best effort: not every platform can).
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Pretty JSON of `value` for the file `path`.
pub fn json(path: &Path, value: &impl serde::Serialize) -> Result<String, OutputError> {
    serde_json::to_string_pretty(value).map_err(|cause| OutputError::Json { path: path.to_path_buf(), cause })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_whole_and_leaves_no_temp() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.txt");
        write_atomic(&path, b"old").unwrap();
        write_atomic(&path, b"new content").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new content");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.txt")]);
        let missing = dir.path().join("no-such-dir").join("b.txt");
        let err = write_atomic(&missing, b"x").unwrap_err();
        assert!(matches!(err, OutputError::Io { ref path, .. } if path == &missing), "{err:?}");
    }
}
