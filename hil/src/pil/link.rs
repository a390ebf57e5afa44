//! The transport of `pil`: raw bytes to and from a controller on the other
//! end of a byte stream (QEMU's FIFOs, or a process's stdin/stdout), read
//! by a thread so every wait has a deadline. Knows nothing of frames.

use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

/// What went wrong on the link.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The controller side no longer reads.
    #[error("cannot send to the {0}")]
    Send(String),
    /// The stream ended (the controller side died).
    #[error("no reply: the {0}")]
    Closed(String),
    /// The controller process did not start.
    #[error("starting controller `{program}`: {cause}")]
    Spawn {
        /// The program.
        program: String,
        /// Why.
        #[source]
        cause: std::io::Error,
    },
    /// An empty `--process` command.
    #[error("no controller command")]
    NoCommand,
    /// The controller side exited badly after the run.
    #[error("the {what} exited with {status} after the run")]
    Exit {
        /// The controller side.
        what: String,
        /// Its exit status.
        status: String,
    },
    /// The controller side did not exit after the run.
    #[error("the {0} did not exit after the run")]
    NoExit(String),
}

/// A byte stream to a controller process (QEMU or any `--process`).
pub struct Link {
    tx: Box<dyn Write + Send>,
    rx: Receiver<std::io::Result<Vec<u8>>>,
    child: Child,
    timeout: Duration,
    what: String,
    stderr_file: Option<PathBuf>,
}

fn reader_thread(mut input: impl Read + Send + 'static) -> Receiver<std::io::Result<Vec<u8>>> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut buf = [0u8; 512];
        loop {
            match input.read(&mut buf) {
                Ok(0) => {
                    let _ =
                        tx.send(Err(std::io::Error::new(std::io::ErrorKind::UnexpectedEof, "end of stream")));
                    break;
                }
                Ok(n) => {
                    if tx.send(Ok(buf[..n].to_vec())).is_err() {
                        break;
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    let _ = tx.send(Err(e));
                    break;
                }
            }
        }
    });
    rx
}

impl Link {
    /// A link over `tx` / `rx` to `child`, called `what` in messages;
    /// `stderr_file` holds the child's stderr (shown when it dies).
    pub(super) fn new(
        tx: Box<dyn Write + Send>,
        rx: impl Read + Send + 'static,
        child: Child,
        timeout: Duration,
        what: String,
        stderr_file: Option<PathBuf>,
    ) -> Link {
        Link { tx, rx: reader_thread(rx), child, timeout, what, stderr_file }
    }

    /// Starts a process that speaks frames on stdin/stdout.
    pub fn process(argv: &[String], timeout: Duration) -> Result<Link, LinkError> {
        let (program, args) = argv.split_first().ok_or(LinkError::NoCommand)?;
        let spawn_error = |cause| LinkError::Spawn { program: program.clone(), cause };
        let mut child = Command::new(program)
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(spawn_error)?;
        let missing = |what: &str| spawn_error(std::io::Error::other(format!("no {what}")));
        let tx = child.stdin.take().ok_or_else(|| missing("stdin"))?;
        let rx = child.stdout.take().ok_or_else(|| missing("stdout"))?;
        Ok(Link::new(Box::new(tx), rx, child, timeout, format!("controller `{}`", argv.join(" ")), None))
    }

    /// What is on the other end, for messages.
    pub fn what(&self) -> &str {
        &self.what
    }

    /// How long a reply may take.
    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    /// The other end and its state (exited or running, its stderr), for messages.
    pub fn died(&mut self) -> String {
        let status = match self.child.try_wait() {
            Ok(Some(s)) => format!("exited ({s})"),
            _ => "is still running".into(),
        };
        let err = self
            .stderr_file
            .as_ref()
            .and_then(|p| plant::capped::read_to_string(p, 1 << 20).ok())
            .unwrap_or_default();
        let err =
            err.lines().filter(|l| !l.contains("Timer with period zero")).collect::<Vec<_>>().join("; ");
        if err.is_empty() {
            format!("{} {status}", self.what)
        } else {
            format!("{} {status}: {err}", self.what)
        }
    }

    /// Sends `bytes` as they are.
    pub fn send(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        if self.tx.write_all(bytes).and_then(|()| self.tx.flush()).is_err() {
            return Err(LinkError::Send(self.died()));
        }
        Ok(())
    }

    /// The next bytes from the controller, as they arrive; `None` if none
    /// came before `deadline`.
    pub fn recv(&mut self, deadline: Instant) -> Result<Option<Vec<u8>>, LinkError> {
        let left = deadline.saturating_duration_since(Instant::now());
        match self.rx.recv_timeout(left) {
            Ok(Ok(bytes)) => Ok(Some(bytes)),
            Ok(Err(_)) | Err(RecvTimeoutError::Disconnected) => {
                std::thread::sleep(Duration::from_millis(50));
                Err(LinkError::Closed(self.died()))
            }
            Err(RecvTimeoutError::Timeout) => Ok(None),
        }
    }

    /// Closes the stream to the controller and waits for it to exit.
    pub fn close(mut self) -> Result<(), LinkError> {
        drop(self.tx);
        let deadline = Instant::now() + self.timeout;
        loop {
            match self.child.try_wait() {
                Ok(Some(s)) if s.success() => return Ok(()),
                Ok(Some(s)) => return Err(LinkError::Exit { what: self.what, status: s.to_string() }),
                Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(5)),
                _ => {
                    let _ = self.child.kill();
                    return Err(LinkError::NoExit(self.what));
                }
            }
        }
    }
}
