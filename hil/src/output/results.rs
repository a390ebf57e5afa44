//! A results directory (`--out`) that commits as a whole. New files are
//! staged in `DIR/.staging/`; [`Results::commit`] syncs them, writes the
//! list of names (`.staging/COMMIT`, atomically: the commit point) and moves
//! them into place. A run killed before the commit point leaves the previous
//! results untouched (the stage is discarded by the next open); one killed
//! after it is rolled forward by the next open, so the directory never keeps
//! a mix of two runs. The directory is locked for the run
//! (`DIR/.peristalsis.lock`, holding the owner's pid); a second run gets an
//! error naming the holder, and a lock whose process is gone is taken over.

use super::{write_atomic, OutputError};
use std::io::Write as _;
use std::path::{Path, PathBuf};

const STAGING: &str = ".staging";
const COMMIT: &str = "COMMIT";
const LOCK: &str = ".peristalsis.lock";
/// Test seam: abort the process at this (1-based) step of writing results.
const KILL_AT: &str = "PERISTALSIS_TEST_KILL_AT_WRITE";

/// An open, locked results directory with a stage of new files.
pub struct Results {
    dir: PathBuf,
    staged: Vec<PathBuf>,
    lock: PathBuf,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |cause| OutputError::Io { path: path.to_path_buf(), cause }
}

/// Counts the steps of writing; aborts at the one the test seam names.
fn step() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static STEPS: AtomicUsize = AtomicUsize::new(0);
    let n = STEPS.fetch_add(1, Ordering::SeqCst) + 1;
    if std::env::var(KILL_AT).ok().and_then(|v| v.parse::<usize>().ok()) == Some(n) {
        std::process::abort();
    }
}

fn process_alive(pid: u32) -> bool {
    Path::new("/proc").join(pid.to_string()).exists() || !Path::new("/proc/self").exists()
}

fn take_lock(dir: &Path) -> Result<PathBuf, OutputError> {
    let path = dir.join(LOCK);
    for _ in 0..2 {
        match std::fs::OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(mut f) => {
                writeln!(f, "pid {}", std::process::id()).map_err(io(&path))?;
                return Ok(path);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let holder = std::fs::read_to_string(&path).unwrap_or_default();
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
        let list = std::fs::read_to_string(&commit).map_err(io(&commit))?;
        for name in list.lines().filter(|l| !l.is_empty()) {
            let (from, to) = (staging.join(name), dir.join(name));
            if from.exists() {
                if let Some(parent) = to.parent() {
                    std::fs::create_dir_all(parent).map_err(io(parent))?;
                }
                step();
                std::fs::rename(&from, &to).map_err(io(&to))?;
            }
        }
    }
    if staging.exists() {
        std::fs::remove_dir_all(&staging).map_err(io(&staging))?;
    }
    Ok(())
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
        step();
        let path = self.dir.join(STAGING).join(name);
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
        step();
        write_atomic(&staging.join(COMMIT), list.as_bytes())?;
        recover(&self.dir)
    }
}

impl Drop for Results {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.lock);
    }
}
