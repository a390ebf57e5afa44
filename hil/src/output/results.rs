//! A results directory (`--out`) that commits as a whole. New files are
//! staged in `DIR/.staging/`; [`Results::commit`] syncs them, writes the
//! list of names (`.staging/COMMIT`, atomically: the commit point) and moves
//! them into place. A run killed before the commit point leaves the previous
//! results untouched (the stage is discarded by the next open); one killed
//! after it is rolled forward by the next open, so the directory never keeps
//! a mix of two runs. The directory is locked for the run
//! (`DIR/.peristalsis.lock`, holding the owner's pid); a second run gets an
//! error naming the holder, and a lock whose process is gone is taken over.
//! A run that fails before the commit point (a full disk, a plot that cannot
//! be drawn) discards its stage and leaves the previous results as they were.

use super::{seam, write_atomic, OutputError};
use std::io::Write as _;
use std::path::{Path, PathBuf};

const STAGING: &str = ".staging";
const COMMIT: &str = "COMMIT";
pub(crate) const LOCK: &str = ".peristalsis.lock";

/// An open, locked results directory with a stage of new files.
pub struct Results {
    dir: PathBuf,
    staged: Vec<PathBuf>,
    lock: PathBuf,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |cause| OutputError::Io { path: path.to_path_buf(), cause }
}

fn process_alive(pid: u32) -> bool {
    Path::new("/proc").join(pid.to_string()).exists() || !Path::new("/proc/self").exists()
}

fn take_lock(dir: &Path) -> Result<PathBuf, OutputError> {
    let path = dir.join(LOCK);
    for _ in 0..2 {
        match std::fs::OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(mut f) => {
                if let Err(e) = writeln!(f, "pid {}", std::process::id()) {
                    // A lock without its holder (a full disk) would block every later run.
                    let _ = std::fs::remove_file(&path);
                    return Err(io(&path)(e));
                }
                return Ok(path);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let holder = plant::capped::read_to_string(&path, 4096).unwrap_or_default();
                let pid = holder.trim().strip_prefix("pid ").and_then(|p| p.parse::<u32>().ok());
                match pid {
                    Some(pid) if !process_alive(pid) => {
                        let _ = std::fs::remove_file(&path);
                    }
                    _ => {
                        return Err(OutputError::Locked {
                            dir: dir.to_path_buf(),
                            holder: holder.trim().to_string(),
                        })
                    }
                }
            }
            Err(e) => return Err(io(&path)(e)),
        }
    }
    Err(OutputError::Locked { dir: dir.to_path_buf(), holder: "a process that keeps retaking it".into() })
}

/// Finishes or discards what a killed run left in `dir`'s stage.
pub fn recover(dir: &Path) -> Result<(), OutputError> {
    let staging = dir.join(STAGING);
    let commit = staging.join(COMMIT);
    if commit.exists() {
        let list = plant::capped::read_to_string(&commit, 64 << 10).map_err(|e| io(&commit)(e.into()))?;
        for name in list.lines().filter(|l| !l.is_empty()) {
            let (from, to) = (staging.join(name), dir.join(name));
            if from.exists() {
                if let Some(parent) = to.parent() {
                    std::fs::create_dir_all(parent).map_err(io(parent))?;
                }
                seam::step(&to)?;
                std::fs::rename(&from, &to).map_err(io(&to))?;
            }
        }
    }
    if staging.exists() {
        std::fs::remove_dir_all(&staging).map_err(io(&staging))?;
    }
    Ok(())
}

/// Rolls forward a stage that a writer committed but did not finish moving
/// into place (killed after its commit point), so that a reader never sees
/// the new files of one run beside the old files of another. A writer still
/// moving its files holds the lock: the reader waits for it (up to
/// `PATIENCE`). A directory without a committed stage is left alone (no lock
/// taken, no write needed).
pub fn settle(dir: &Path) -> Result<(), OutputError> {
    const PATIENCE: std::time::Duration = std::time::Duration::from_secs(10);
    let started = std::time::Instant::now();
    while dir.join(STAGING).join(COMMIT).exists() {
        match take_lock(dir) {
            Ok(lock) => {
                let rolled = recover(dir);
                let _ = std::fs::remove_file(&lock);
                return rolled;
            }
            Err(OutputError::Locked { .. }) if started.elapsed() < PATIENCE => {
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// Reads several files of a results directory as one set: `read` runs on a
/// settled directory ([`settle`]) and again if any of `names` was replaced
/// while it read (a commit between its reads), so what it returns comes
/// from one run's files.
pub fn read_set<T>(dir: &Path, names: &[&str], mut read: impl FnMut() -> T) -> Result<T, OutputError> {
    let identity = || -> Vec<Option<(u64, u64)>> {
        names
            .iter()
            .map(|n| {
                let meta = std::fs::metadata(dir.join(n)).ok()?;
                #[cfg(unix)]
                let id = std::os::unix::fs::MetadataExt::ino(&meta);
                #[cfg(not(unix))]
                let id = 0;
                let modified = meta.modified().ok()?.duration_since(std::time::UNIX_EPOCH).ok()?;
                Some((id, modified.as_nanos() as u64))
            })
            .collect()
    };
    for _ in 0..100 {
        settle(dir)?;
        let before = identity();
        let value = read();
        if identity() == before && !dir.join(STAGING).join(COMMIT).exists() {
            return Ok(value);
        }
    }
    Err(OutputError::Locked {
        dir: dir.to_path_buf(),
        holder: "writers that keep replacing its files".into(),
    })
}

impl Results {
    /// Creates (if needed) and locks `dir`, and recovers what a killed run
    /// left there. Call it before the work whose results go there, so a bad
    /// `--out` fails at once.
    pub fn open(dir: &Path) -> Result<Results, OutputError> {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let lock = take_lock(dir)?;
        let results = Results { dir: dir.to_path_buf(), staged: Vec::new(), lock };
        recover(dir)?;
        std::fs::create_dir(dir.join(STAGING)).map_err(io(dir))?;
        Ok(results)
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Stages the file `name` (relative to the directory): returns where to
    /// write it now. Its final path is `dir().join(name)`.
    pub fn stage(&mut self, name: &Path) -> Result<PathBuf, OutputError> {
        let path = self.dir.join(STAGING).join(name);
        seam::step(&path)?;
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(io(parent))?;
        }
        self.staged.push(name.to_path_buf());
        Ok(path)
    }

    /// Stages `name` with `bytes`; returns its final path.
    pub fn write(&mut self, name: &Path, bytes: &[u8]) -> Result<PathBuf, OutputError> {
        let path = self.stage(name)?;
        std::fs::write(&path, bytes).map_err(io(&path))?;
        Ok(self.dir.join(name))
    }

    /// Where staged files go: for a writer that names its own files in it
    /// (each then recorded with [`Results::adopt`]).
    pub fn staging(&self) -> PathBuf {
        self.dir.join(STAGING)
    }

    /// Records `name`, already written into [`Results::staging`], as part of
    /// the commit; returns its final path.
    pub fn adopt(&mut self, name: &Path) -> Result<PathBuf, OutputError> {
        let path = self.staging().join(name);
        seam::step(&path)?;
        if !path.is_file() {
            return Err(io(&path)(std::io::Error::new(std::io::ErrorKind::NotFound, "not in the stage")));
        }
        self.staged.push(name.to_path_buf());
        Ok(self.dir.join(name))
    }

    /// Syncs the staged files, records them (the commit point) and moves
    /// them into place.
    pub fn commit(self) -> Result<(), OutputError> {
        let staging = self.dir.join(STAGING);
        let mut list = String::new();
        for name in &self.staged {
            let path = staging.join(name);
            std::fs::File::open(&path).and_then(|f| f.sync_all()).map_err(io(&path))?;
            list += &format!("{}\n", name.display());
        }
        let commit = staging.join(COMMIT);
        write_atomic(&commit, list.as_bytes())?; // a write step of the seams
        recover(&self.dir)
            .map_err(|cause| OutputError::Unfinished { dir: self.dir.clone(), cause: Box::new(cause) })
    }
}

impl Drop for Results {
    /// Unlocks; a run that failed before its commit point discards its stage
    /// here (one past it is moved in place, if the disk lets it now).
    fn drop(&mut self) {
        let _ = recover(&self.dir);
        let _ = std::fs::remove_file(&self.lock);
    }
}
