//! Result files: written atomically (a temporary file in the same
//! directory, synced, then renamed over the old one), so a reader or a run
//! that is killed midway never leaves a half-written file; and the errors
//! of writing them.

pub mod dump;
pub mod results;
mod seam;

pub use dump::Dump;
pub use results::Results;

use std::io::Write as _;
use std::path::{Path, PathBuf};

/// A result file that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The file system refused.
    #[error("{}", io_message(path, cause))]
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
    /// The new results are committed, but moving them in place failed.
    #[error("--out {}: the new results are committed but not all in place ({cause}); the next run into this directory finishes moving them", dir.display())]
    Unfinished {
        /// The directory.
        dir: PathBuf,
        /// What failed.
        cause: Box<OutputError>,
    },
    /// A plot that could not be drawn.
    #[error("drawing {}: {why}{}", path.display(), staged_note(path).unwrap_or_default())]
    Plot {
        /// The SVG.
        path: PathBuf,
        /// The plotting library's message.
        why: String,
    },
}

/// For a file in a results directory's stage (or its lock): that nothing was committed.
fn staged_note(path: &Path) -> Option<String> {
    let mut dir = PathBuf::new();
    for part in path.components() {
        if part.as_os_str() == ".staging" || part.as_os_str() == results::LOCK {
            return Some(format!(
                " (nothing committed: the previous results in {} are untouched)",
                if dir.as_os_str().is_empty() { Path::new(".") } else { &dir }.display()
            ));
        }
        dir.push(part);
    }
    None
}

fn io_message(path: &Path, cause: &std::io::Error) -> String {
    format!("{}: {cause}{}", path.display(), staged_note(path).unwrap_or_default())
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

/// The directory `path` is in (`.` for a bare name).
fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// A temporary name beside `path`: `.NAME.tmp-PID` in the same directory
/// (so a rename over `path` stays on one file system), NAME cut short where
/// the whole would pass 255 bytes.
pub(crate) fn temp_beside(path: &Path) -> PathBuf {
    /// The longest file name most file systems take (bytes).
    const NAME_MAX: usize = 255;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let suffix = format!(".tmp-{}", std::process::id());
    // A legal long name must leave a legal temporary name: keep as much of it as fits.
    let mut keep = name.len().min(NAME_MAX - 1 - suffix.len());
    while !name.is_char_boundary(keep) {
        keep -= 1;
    }
    parent_of(path).join(format!(".{}{suffix}", &name[..keep]))
}

/// Syncs the directory of `path`, which makes a rename into it durable
/// (best effort: not every platform can).
pub(crate) fn sync_parent(path: &Path) {
    if let Ok(d) = std::fs::File::open(parent_of(path)) {
        let _ = d.sync_all();
    }
}

/// Writes `bytes` to `path` atomically: into `.NAME.tmp-PID` beside it,
/// synced to disk, then renamed over `path` (and the directory synced), so
/// `path` holds either its old content or all of the new. One write step
/// of the fault seams.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    seam::step(path)?;
    let temp = temp_beside(path);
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
    sync_parent(path);
    Ok(())
}

/// Pretty JSON of `value` for the file `path`.
pub fn json(path: &Path, value: &impl serde::Serialize) -> Result<String, OutputError> {
    serde_json::to_string_pretty(value).map_err(|cause| OutputError::Json { path: path.to_path_buf(), cause })
}

/// `rows` as CSV (header from the row type's field names, quoting by the
/// `csv` crate), for the file at `path`; `None` fields are empty cells.
pub fn csv<R: serde::Serialize>(
    path: &Path,
    rows: impl IntoIterator<Item = R>,
) -> Result<String, OutputError> {
    let error = |e: csv::Error| OutputError::io(path, e.into());
    let mut writer = csv::Writer::from_writer(Vec::new());
    for row in rows {
        writer.serialize(row).map_err(error)?;
    }
    let bytes = writer.into_inner().map_err(|e| OutputError::io(path, e.into_error()))?;
    String::from_utf8(bytes).map_err(|e| OutputError::io(path, std::io::Error::other(e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 250-byte name (legal) is written atomically: its temporary name fits too.
    #[test]
    fn a_long_legal_name_is_written_atomically() {
        let dir = std::env::temp_dir().join(format!("long-name-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("{}.svg", "é".repeat(123)));
        assert_eq!(path.file_name().unwrap().len(), 250);
        assert!(temp_beside(&path).file_name().unwrap().len() <= 255);
        write_atomic(&path, b"picture").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"picture");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn csv_quotes_text_and_leaves_missing_values_empty() {
        #[derive(serde::Serialize)]
        struct Row {
            scene: &'static str,
            error: Option<f64>,
            steps: u32,
        }
        let rows = [
            Row { scene: "stiff, \"k_n = 1e5\"", error: Some(2.5e-7), steps: 4 },
            Row { scene: "default", error: None, steps: 1 },
        ];
        let text = csv(Path::new("rows.csv"), rows).unwrap();
        assert_eq!(text, "scene,error,steps\n\"stiff, \"\"k_n = 1e5\"\"\",2.5e-7,4\ndefault,,1\n");
        let mut reader = ::csv::Reader::from_reader(text.as_bytes());
        let first = reader.records().next().unwrap().unwrap();
        assert_eq!(&first[0], "stiff, \"k_n = 1e5\"");
    }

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
