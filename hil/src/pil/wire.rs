//! The wire: one request frame out, one reply frame back, over a byte
//! stream to QEMU's FIFOs or a process's stdin/stdout. Everything that
//! speaks [`controller::frame`] on the host side of `pil` lives here.

use super::Fault;
use crate::learn::{EpisodePlan, FixedTable};
use crate::sil::BusController;
use controller::frame::{fingerprint, Build, Decoder, ErrorCode, Frame, FrameError, Message, MAX_FRAME};
use controller::{DefaultFixed, Epsilon, Exploration, Params, QValue, SensorWord, StateSpace, Step};
use plant::BlowUp;
use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

/// What went wrong on the wire.
#[derive(Debug, thiserror::Error)]
pub enum WireError {
    /// The controller side no longer reads.
    #[error("cannot send to the {0}")]
    Send(String),
    /// A reply that does not decode.
    #[error("frame error in a reply from the {what}: {error}")]
    Decode {
        /// The controller side.
        what: String,
        /// The decoder's complaint.
        error: FrameError,
    },
    /// The stream ended (the controller side died).
    #[error("no reply: the {0}")]
    Closed(String),
    /// No reply in time.
    #[error("no reply within {timeout:?} from the {died}")]
    Timeout {
        /// How long was waited.
        timeout: Duration,
        /// The controller side and its state.
        died: String,
    },
    /// A reply to another request.
    #[error("frame error: reply seq {got} to request seq {sent} from the {what} (a lost or repeated reply)")]
    Seq {
        /// The reply's sequence number.
        got: u8,
        /// The request's.
        sent: u8,
        /// The controller side.
        what: String,
    },
    /// The controller rejected the request (and did not apply it).
    #[error("frame error reported by the {what}: {} (request seq {seq}, it expected seq {expected}); the frame was not applied", code.describe())]
    Rejected {
        /// The controller side.
        what: String,
        /// Why.
        code: ErrorCode,
        /// The request's sequence number.
        seq: u8,
        /// The one it expected.
        expected: u8,
    },
    /// The controller sent a request instead of a reply.
    #[error("frame error: the {what} sent a request kind {kind:#04x}")]
    NotAReply {
        /// The controller side.
        what: String,
        /// The frame kind.
        kind: u8,
    },
    /// A reply of the wrong kind for the request.
    #[error("frame error: {request} answered with {reply}")]
    Unexpected {
        /// The request (`Start`, `End`, `a step`, ...).
        request: &'static str,
        /// The reply, debug-printed.
        reply: String,
    },
    /// The controller process did not start.
    #[error("starting controller `{program}`: {cause}")]
    Spawn {
        /// The program.
        program: String,
        /// Why.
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
    /// The plant blew up during a PIL episode.
    #[error(transparent)]
    BlowUp(#[from] BlowUp),
}

impl WireError {
    /// The controller answered that the scene's state space is not its own.
    pub fn is_does_not_fit(&self) -> bool {
        matches!(self, WireError::Rejected { code: ErrorCode::DoesNotFit, .. })
    }
}

/// What the controller said to `Setup`.
#[derive(Clone, Debug)]
pub struct Ready {
    /// A learning build.
    pub learns: bool,
    /// The build, for messages.
    pub build: String,
    /// Rows its table holds.
    pub capacity: usize,
    /// The greedy fingerprint of its table.
    pub fingerprint: u16,
}

/// A table as a greedy fingerprint (what `Ready` reports).
pub fn table_fingerprint(space: StateSpace, table: &FixedTable) -> u16 {
    fingerprint(&space, (0..space.count()).map(|s| table.greedy(s).unwrap_or_default()))
}

/// A controller on the other end of a byte stream.
pub struct Wire {
    tx: Box<dyn Write + Send>,
    rx: Receiver<std::io::Result<Vec<u8>>>,
    child: Child,
    decoder: Decoder,
    backlog: Vec<u8>,
    seq: u8,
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

impl Wire {
    /// A wire over `tx` / `rx` to `child`, called `what` in messages;
    /// `stderr_file` holds the child's stderr (shown when it dies).
    pub(super) fn new(
        tx: Box<dyn Write + Send>,
        rx: impl Read + Send + 'static,
        child: Child,
        timeout: Duration,
        what: String,
        stderr_file: Option<PathBuf>,
    ) -> Wire {
        Wire {
            tx,
            rx: reader_thread(rx),
            child,
            decoder: Decoder::new(),
            backlog: Vec::new(),
            seq: 0,
            timeout,
            what,
            stderr_file,
        }
    }

    /// Starts a process that speaks frames on stdin/stdout.
    pub fn process(argv: &[String], timeout: Duration) -> Result<Wire, WireError> {
        let (program, args) = argv.split_first().ok_or(WireError::NoCommand)?;
        let spawn_error = |cause| WireError::Spawn { program: program.clone(), cause };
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
        Ok(Wire::new(Box::new(tx), rx, child, timeout, format!("controller `{}`", argv.join(" ")), None))
    }

    /// What is on the other end, for messages.
    pub fn what(&self) -> &str {
        &self.what
    }

    fn died(&mut self) -> String {
        let status = match self.child.try_wait() {
            Ok(Some(s)) => format!("exited ({s})"),
            _ => "is still running".into(),
        };
        let err = self.stderr_file.as_ref().and_then(|p| std::fs::read_to_string(p).ok()).unwrap_or_default();
        let err =
            err.lines().filter(|l| !l.contains("Timer with period zero")).collect::<Vec<_>>().join("; ");
        if err.is_empty() {
            format!("{} {status}", self.what)
        } else {
            format!("{} {status}: {err}", self.what)
        }
    }

    /// Sends `msg` (with an optional fault) and returns the reply.
    fn request(&mut self, msg: Message, fault: Option<Fault>) -> Result<Message, WireError> {
        let mut seq = self.seq;
        match fault {
            Some(Fault::Repeat(_)) => seq = seq.wrapping_sub(1),
            Some(Fault::Skip(_)) => seq = seq.wrapping_add(1),
            _ => {}
        }
        self.seq = self.seq.wrapping_add(1);
        let mut buf = [0u8; MAX_FRAME];
        let n = Frame::new(seq, msg).encode(&mut buf);
        if let Some(Fault::Corrupt(_)) = fault {
            buf[5] ^= 0x10;
        }
        if self.tx.write_all(&buf[..n]).and_then(|()| self.tx.flush()).is_err() {
            return Err(WireError::Send(self.died()));
        }
        let deadline = Instant::now() + self.timeout;
        let frame = loop {
            if !self.backlog.is_empty() {
                let (used, out) = self.decoder.push(&self.backlog);
                self.backlog.drain(..used);
                match out {
                    Some(Ok(f)) => break f,
                    Some(Err(error)) => return Err(WireError::Decode { what: self.what.clone(), error }),
                    None => continue,
                }
            }
            let left = deadline.saturating_duration_since(Instant::now());
            match self.rx.recv_timeout(left) {
                Ok(Ok(bytes)) => self.backlog.extend(bytes),
                Ok(Err(_)) | Err(RecvTimeoutError::Disconnected) => {
                    std::thread::sleep(Duration::from_millis(50));
                    return Err(WireError::Closed(self.died()));
                }
                Err(RecvTimeoutError::Timeout) => {
                    return Err(WireError::Timeout { timeout: self.timeout, died: self.died() });
                }
            }
        };
        if frame.seq != seq {
            return Err(WireError::Seq { got: frame.seq, sent: seq, what: self.what.clone() });
        }
        match frame.msg {
            Message::Error { code, expected } => {
                Err(WireError::Rejected { what: self.what.clone(), code, seq, expected })
            }
            m if !m.is_reply() => Err(WireError::NotAReply { what: self.what.clone(), kind: m.kind() as u8 }),
            m => Ok(m),
        }
    }

    /// Sends `bytes` as they are (a frame the fault sweep may have damaged).
    pub(super) fn send_raw(&mut self, bytes: &[u8]) -> Result<(), WireError> {
        if self.tx.write_all(bytes).and_then(|()| self.tx.flush()).is_err() {
            return Err(WireError::Send(self.died()));
        }
        Ok(())
    }

    /// The next bytes from the controller, as they arrive (not decoded);
    /// `None` if none came before `deadline`.
    pub(super) fn recv_raw(&mut self, deadline: Instant) -> Result<Option<Vec<u8>>, WireError> {
        if !self.backlog.is_empty() {
            return Ok(Some(std::mem::take(&mut self.backlog)));
        }
        let left = deadline.saturating_duration_since(Instant::now());
        match self.rx.recv_timeout(left) {
            Ok(Ok(bytes)) => Ok(Some(bytes)),
            Ok(Err(_)) | Err(RecvTimeoutError::Disconnected) => {
                std::thread::sleep(Duration::from_millis(50));
                Err(WireError::Closed(self.died()))
            }
            Err(RecvTimeoutError::Timeout) => Ok(None),
        }
    }

    /// `Setup`: the state space and the seed; the controller says what it is.
    pub fn setup(&mut self, space: StateSpace, seed: u64) -> Result<Ready, WireError> {
        match self.request(Message::Setup { space, seed }, None)? {
            Message::Ready { build, capacity, fingerprint } => Ok(Ready {
                learns: build == Build::Learn,
                build: format!("{build:?}"),
                capacity: usize::from(capacity),
                fingerprint,
            }),
            other => Err(WireError::Unexpected { request: "Setup", reply: format!("{other:?}") }),
        }
    }

    /// `Start` of an episode: learning with `plan` (in the fixed-point
    /// format the controller runs), or greedy (`None`: all fields 0).
    pub fn start(&mut self, plan: Option<&EpisodePlan>) -> Result<(), WireError> {
        let msg = match plan {
            Some(plan) => Message::Start {
                epsilon: plan.epsilon,
                params: plan.params::<DefaultFixed>(),
                exploration: plan.exploration,
            },
            None => Message::Start {
                epsilon: Epsilon::ZERO,
                params: Params { alpha: DefaultFixed::ZERO, gamma: DefaultFixed::ZERO },
                exploration: Exploration::PerStep,
            },
        };
        self.expect_ack(msg, "Start")
    }

    /// `Schedule`: a self-scheduled learning run; each [`Wire::begin`] then
    /// starts an episode whose settings the controller computes itself.
    pub fn schedule(&mut self, schedule: controller::Schedule) -> Result<(), WireError> {
        self.expect_ack(Message::Schedule { schedule }, "Schedule")
    }

    /// `Begin` of episode `episode` of the run `Schedule` set up.
    pub fn begin(&mut self, episode: u32) -> Result<(), WireError> {
        self.expect_ack(Message::Begin { episode }, "Begin")
    }

    /// `End` of an episode: the last sensor word and reward.
    pub fn end(&mut self, sensor: SensorWord, reward: f64) -> Result<(), WireError> {
        self.expect_ack(Message::End { sensor, reward: DefaultFixed::from_f64(reward) }, "End")
    }

    fn expect_ack(&mut self, msg: Message, request: &'static str) -> Result<(), WireError> {
        match self.request(msg, None)? {
            Message::Ack => Ok(()),
            other => Err(WireError::Unexpected { request, reply: format!("{other:?}") }),
        }
    }

    /// One control step: `Learn` (with the reward) or `Sense`; the reply's step.
    pub fn step(
        &mut self,
        sensor: SensorWord,
        reward: f64,
        learning: bool,
        fault: Option<Fault>,
    ) -> Result<Step, WireError> {
        let msg = if learning {
            Message::Learn { sensor, reward: DefaultFixed::from_f64(reward) }
        } else {
            Message::Sense { sensor }
        };
        match self.request(msg, fault)? {
            Message::Act { actuator, state, window, explored } => {
                Ok(Step { state: usize::from(state), window, actuator, explored })
            }
            other => Err(WireError::Unexpected { request: "a step", reply: format!("{other:?}") }),
        }
    }

    /// `Finish`: the controller's stack high-water mark and steps answered.
    pub fn finish_run(&mut self) -> Result<(u32, u32), WireError> {
        match self.request(Message::Finish, None)? {
            Message::Report { stack_bytes, steps } => Ok((stack_bytes, steps)),
            other => Err(WireError::Unexpected { request: "Finish", reply: format!("{other:?}") }),
        }
    }

    /// Waits for the controller to exit after `Finish`.
    pub fn close(mut self) -> Result<(), WireError> {
        drop(self.tx);
        let deadline = Instant::now() + self.timeout;
        loop {
            match self.child.try_wait() {
                Ok(Some(s)) if s.success() => return Ok(()),
                Ok(Some(s)) => return Err(WireError::Exit { what: self.what, status: s.to_string() }),
                Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(5)),
                _ => {
                    let _ = self.child.kill();
                    return Err(WireError::NoExit(self.what));
                }
            }
        }
    }
}

/// The controller on target as a [`BusController`]: each step is one
/// request/reply on the wire. Counts the steps (for faults and the cost
/// per kind of step) and the round-trip time.
pub struct OnTarget {
    /// The wire.
    pub wire: Wire,
    /// This episode's steps are learning steps.
    pub learning: bool,
    /// The fault to inject (at its global step index).
    pub fault: Option<Fault>,
    /// Steps sent so far over the run.
    pub steps: u32,
    /// Per instruction-count window on target (each step, each self-scheduled `Begin`): what it measured.
    pub kinds: Vec<super::cost::Measured>,
    /// Summed round-trip time of the steps.
    pub round_trip: Duration,
}

impl BusController for OnTarget {
    type Error = WireError;

    fn step(&mut self, sensor: SensorWord, reward: f64) -> Result<Step, WireError> {
        let index = self.steps;
        let fault = self.fault.filter(|f| match *f {
            Fault::Corrupt(k) | Fault::Repeat(k) | Fault::Skip(k) => k == index,
        });
        let t = Instant::now();
        let step = self.wire.step(sensor, reward, self.learning, fault);
        self.round_trip += t.elapsed();
        self.steps += 1;
        self.kinds.push(if self.learning {
            super::cost::Measured::Learn
        } else {
            super::cost::Measured::Greedy
        });
        step
    }

    fn end(&mut self, sensor: SensorWord, reward: f64) -> Result<(), WireError> {
        self.wire.end(sensor, reward)
    }
}
