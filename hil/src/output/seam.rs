//! Test seams of the writers, so the fault tests can hit every write of a
//! run exactly: each write step (a staged result file, the commit point, a
//! rename into place, a frame of a dump) is counted, and two variables of
//! the environment act on the N-th (1-based) step:
//!
//! - `PERISTALSIS_TEST_KILL_AT_WRITE=N` aborts the process there (a kill);
//! - `PERISTALSIS_TEST_ENOSPC_AT_WRITE=N` makes that step and every later
//!   one fail with ENOSPC (a disk that filled up stays full).
//!
//! Unset (the normal case) they cost one environment look-up per step.

use super::OutputError;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

const KILL_AT: &str = "PERISTALSIS_TEST_KILL_AT_WRITE";
const FULL_AT: &str = "PERISTALSIS_TEST_ENOSPC_AT_WRITE";

/// The error of a full disk, as the OS gives it ("No space left on device").
fn disk_full() -> std::io::Error {
    #[cfg(unix)]
    return std::io::Error::from_raw_os_error(libc::ENOSPC);
    #[cfg(not(unix))]
    return std::io::ErrorKind::StorageFull.into();
}

fn at(var: &str) -> Option<usize> {
    std::env::var(var).ok().and_then(|v| v.parse::<usize>().ok())
}

/// Counts one write step on `path`; aborts or fails there if a seam says so.
pub(crate) fn step(path: &Path) -> Result<(), OutputError> {
    static STEPS: AtomicUsize = AtomicUsize::new(0);
    let n = STEPS.fetch_add(1, Ordering::SeqCst) + 1;
    if at(KILL_AT) == Some(n) {
        std::process::abort();
    }
    match at(FULL_AT) {
        Some(full) if n >= full => Err(OutputError::io(path, disk_full())),
        _ => Ok(()),
    }
}
