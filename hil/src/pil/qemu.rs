//! Launching QEMU on a firmware ELF and opening the FIFO pair it talks on
//! (the firmware opens `h2f` for reading, then `f2h` for writing).

use super::link::Link;
use super::{TARGETS, TARGET_NAMES};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The least time QEMU is given to start the firmware and open its link,
/// whatever the reply timeout.
const LINK_OPEN_TIMEOUT: Duration = Duration::from_secs(20);

/// Why QEMU could not run the firmware.
#[derive(Debug, thiserror::Error)]
pub enum QemuError {
    /// QEMU is not installed (or not at the path given).
    #[error("QEMU `{qemu}` not found ({cause}): install it with `bash scripts/firmware-setup.sh` (Debian: apt-get install qemu-system-arm)")]
    NotFound {
        /// The executable.
        qemu: String,
        /// Why.
        cause: std::io::Error,
    },
    /// `qemu --version` failed.
    #[error("QEMU `{qemu} --version` failed ({status})")]
    Version {
        /// The executable.
        qemu: String,
        /// Its exit status.
        status: String,
    },
    /// A target with no known board.
    #[error("target {0}: expected one of {names}", names = TARGET_NAMES.join(", "))]
    Target(String),
    /// A file or FIFO of the run.
    #[error("{}: {cause}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        cause: std::io::Error,
    },
    /// No `mkfifo`.
    #[error("mkfifo (coreutils) to make the QEMU link: {0}")]
    NoMkfifo(std::io::Error),
    /// `mkfifo` failed.
    #[error("mkfifo {} failed", .0.display())]
    Mkfifo(PathBuf),
    /// QEMU did not start.
    #[error("starting QEMU `{qemu}`: {cause}")]
    Start {
        /// The executable.
        qemu: String,
        /// Why.
        cause: std::io::Error,
    },
    /// QEMU exited before the firmware opened its link.
    #[error("QEMU exited ({status}) before the firmware opened its link: {stderr}")]
    Exited {
        /// QEMU's exit status.
        status: String,
        /// What it said on stderr.
        stderr: String,
    },
    /// The firmware did not open its request FIFO in time.
    #[error("the firmware {} did not open its link within {timeout:?}", firmware.display())]
    NoLink {
        /// The firmware.
        firmware: PathBuf,
        /// How long was waited.
        timeout: Duration,
    },
    /// The firmware did not open its reply FIFO.
    #[error("the firmware did not open its reply FIFO")]
    NoReplyFifo,
}

impl QemuError {
    fn io(path: &Path, cause: std::io::Error) -> QemuError {
        QemuError::Io { path: path.to_path_buf(), cause }
    }
}

/// `firmware PATH`, as messages name the ELF.
fn firmware_name(firmware: &Path) -> PathBuf {
    PathBuf::from(format!("firmware {}", firmware.display()))
}

/// A fresh private directory for one run's FIFOs and logs.
fn run_dir() -> Result<PathBuf, QemuError> {
    static COUNTER: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    let dir = std::env::temp_dir().join(format!("peristalsis-pil-{}-{n}-{nanos}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| QemuError::io(&dir, e))?;
    Ok(dir)
}

fn mkfifo(path: &Path) -> Result<(), QemuError> {
    let status = Command::new("mkfifo").arg(path).status().map_err(QemuError::NoMkfifo)?;
    if status.success() {
        Ok(())
    } else {
        Err(QemuError::Mkfifo(path.to_path_buf()))
    }
}

/// QEMU found and runnable, else a message that says how to get it.
pub fn check_qemu(qemu: &str) -> Result<(), QemuError> {
    match Command::new(qemu).arg("--version").stdout(Stdio::null()).stderr(Stdio::null()).status() {
        Ok(s) if s.success() => Ok(()),
        Ok(s) => Err(QemuError::Version { qemu: qemu.into(), status: s.to_string() }),
        Err(cause) => Err(QemuError::NotFound { qemu: qemu.into(), cause }),
    }
}

/// A QEMU run's private directory (removed when dropped) and its
/// instruction-count log, if the plugin ran.
pub struct QemuRun {
    dir: PathBuf,
    /// The plugin's log.
    pub insn_log: Option<PathBuf>,
}

impl QemuRun {
    /// Starts QEMU on `firmware` and opens the FIFO pair.
    /// `plugin`: the instruction-count plugin and the marker addresses.
    pub fn launch(
        qemu: &str,
        firmware: &Path,
        target: &str,
        plugin: Option<(&Path, u32, u32)>,
        defmt_log: Option<&Path>,
        timeout: Duration,
    ) -> Result<(Link, QemuRun), QemuError> {
        let board = TARGETS
            .iter()
            .find(|(t, _)| *t == target)
            .map(|(_, b)| *b)
            .ok_or_else(|| QemuError::Target(target.into()))?;
        let dir = run_dir()?;
        let (h2f, f2h) = (dir.join("h2f"), dir.join("f2h"));
        mkfifo(&h2f)?;
        mkfifo(&f2h)?;
        let stdout_path = defmt_log.map(Path::to_path_buf).unwrap_or_else(|| dir.join("defmt.bin"));
        let stdout = std::fs::File::create(&stdout_path).map_err(|e| QemuError::io(&stdout_path, e))?;
        let stderr_path = dir.join("qemu.stderr");
        let stderr = std::fs::File::create(&stderr_path).map_err(|e| QemuError::io(&stderr_path, e))?;
        let mut cmd = Command::new(qemu);
        cmd.args(board)
            .args(["-display", "none", "-monitor", "none", "-serial", "none"])
            .args(["-semihosting-config", "enable=on,target=native"]);
        let mut insn_log = None;
        if let Some((so, start, stop)) = plugin {
            let log = dir.join("insncount.log");
            cmd.arg("-plugin").arg(format!("{},start={start:#x},stop={stop:#x},verbose=on", so.display()));
            cmd.args(["-d", "plugin", "-D"]).arg(&log);
            insn_log = Some(log);
        }
        let firmware_abs =
            std::fs::canonicalize(firmware).map_err(|e| QemuError::io(&firmware_name(firmware), e))?;
        cmd.arg("-kernel")
            .arg(&firmware_abs)
            .current_dir(&dir)
            .stdin(Stdio::null())
            .stdout(stdout)
            .stderr(stderr);
        let mut child = cmd.spawn().map_err(|cause| QemuError::Start { qemu: qemu.into(), cause })?;
        // The firmware opens h2f for reading, then f2h for writing.
        let rx_path = f2h.clone();
        let (open_tx, open_rx) = mpsc::channel();
        std::thread::spawn(move || {
            let r = std::fs::File::open(&rx_path);
            let _ = open_tx.send(r);
        });
        // QEMU's start-up is not a reply: a sweep's short reply timeout
        // (0.15 s) would fail a loaded machine's slow start. A dead QEMU is
        // still seen at once (try_wait below).
        let open_timeout = timeout.max(LINK_OPEN_TIMEOUT);
        let deadline = Instant::now() + open_timeout;
        let tx = open_requests(&h2f, || {
            if let Ok(Some(status)) = child.try_wait() {
                let err = plant::capped::read_to_string(&stderr_path, 1 << 20).unwrap_or_default();
                return Err(QemuError::Exited { status: status.to_string(), stderr: err.trim().into() });
            }
            if Instant::now() > deadline {
                let _ = child.kill();
                return Err(QemuError::NoLink { firmware: firmware.to_path_buf(), timeout: open_timeout });
            }
            std::thread::sleep(Duration::from_millis(2));
            Ok(())
        })?;
        let rx_file = match open_rx.recv_timeout(open_timeout) {
            Ok(Ok(f)) => f,
            Ok(Err(e)) => return Err(QemuError::io(&f2h, e)),
            Err(_) => {
                let _ = child.kill();
                return Err(QemuError::NoReplyFifo);
            }
        };
        let what = format!("firmware {}", firmware.display());
        let link = Link::new(Box::new(tx), rx_file, child, timeout, what, Some(stderr_path));
        Ok((link, QemuRun { dir, insn_log }))
    }
}

/// Opens the request FIFO for writing once the firmware has it open for
/// reading, and keeps that very descriptor (made blocking) as the link.
///
/// Opening without blocking tells a dead QEMU from a slow one (`wait` runs
/// between tries and may give up). The descriptor must not be closed and
/// reopened: the firmware's open returns as soon as a writer appears, and a
/// read while no writer is open is an end of file, so in the gap the
/// firmware took its empty reads for the host's close and exited with
/// success before its first reply (the startup race of issue 25).
fn open_requests(
    h2f: &Path,
    mut wait: impl FnMut() -> Result<(), QemuError>,
) -> Result<std::fs::File, QemuError> {
    use std::os::unix::fs::OpenOptionsExt;
    use std::os::unix::io::AsRawFd;
    let file = loop {
        match std::fs::OpenOptions::new().write(true).custom_flags(libc::O_NONBLOCK).open(h2f) {
            Ok(file) => break file,
            // No reader yet (ENXIO): the firmware has not opened it.
            Err(_) => wait()?,
        }
    };
    let fd = file.as_raw_fd();
    // SAFETY: F_GETFL/F_SETFL on a descriptor this function owns.
    let blocking = unsafe {
        let flags = libc::fcntl(fd, libc::F_GETFL);
        flags >= 0 && libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK) == 0
    };
    if blocking {
        Ok(file)
    } else {
        Err(QemuError::io(h2f, std::io::Error::last_os_error()))
    }
}

impl Drop for QemuRun {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Read, Write};

    /// A reader that opens the FIFO as the firmware does and reads at once
    /// gets the host's first byte, however late the host writes it: it never
    /// sees an end of file between the host's open and its first write.
    #[test]
    fn the_firmware_never_sees_the_request_fifo_closed_at_start() {
        let dir = run_dir().unwrap();
        for round in 0..20 {
            let h2f = dir.join(format!("h2f-{round}"));
            mkfifo(&h2f).unwrap();
            let path = h2f.clone();
            let firmware = std::thread::spawn(move || {
                let mut input = std::fs::File::open(&path).unwrap();
                let mut byte = [0u8; 1];
                input.read(&mut byte).unwrap()
            });
            let mut tx = open_requests(&h2f, || {
                std::thread::sleep(Duration::from_millis(1));
                Ok(())
            })
            .unwrap();
            // A host slow to send its first frame.
            std::thread::sleep(Duration::from_millis(20));
            tx.write_all(b"x").unwrap();
            assert_eq!(firmware.join().unwrap(), 1, "round {round}: the reader saw the FIFO closed");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
