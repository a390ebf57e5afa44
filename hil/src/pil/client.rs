//! The protocol client of `pil`: frames over a [`Link`], lock-step (one
//! request, its reply), with the sequence numbers and the reply checks.
//! The only host code that speaks [`controller::frame`]; the fault sweep
//! drives it frame by frame ([`Client::send_bytes`], [`Client::next_frame`]).

use super::inject::Fault;
use super::link::{Link, LinkError};
use crate::learn::{EntryVisits, EpisodePlan, FixedTable, Tables};
use controller::frame::{fingerprint, Build, Decoder, ErrorCode, Frame, FrameError, Message, MAX_FRAME};
use controller::{
    DefaultFixed, Epsilon, Exploration, Params, QValue, SensorWord, StateSpace, Step, Topology,
};
use plant::BlowUp;
use std::time::{Duration, Instant};

/// What went wrong on the wire.
#[derive(Debug, thiserror::Error)]
pub enum WireError {
    /// The link failed.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// A reply that does not decode.
    #[error("frame error in a reply from the {what}: {error}")]
    Decode {
        /// The controller side.
        what: String,
        /// The decoder's complaint.
        #[source]
        error: FrameError,
    },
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

/// The frame encoded as on the wire, delimiters included.
pub fn encode(frame: &Frame) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    let n = frame.encode(&mut buf);
    buf.get(..n).unwrap_or_default().to_vec()
}

/// A controller on the other end of a [`Link`], spoken to in frames.
pub struct Client {
    link: Link,
    decoder: Decoder,
    /// Received bytes not yet decoded.
    backlog: Vec<u8>,
    seq: u8,
}

impl Client {
    /// A client over `link`, its first request seq 0.
    pub fn new(link: Link) -> Client {
        Client { link, decoder: Decoder::new(), backlog: Vec::new(), seq: 0 }
    }

    /// What is on the other end, for messages.
    pub fn what(&self) -> &str {
        self.link.what()
    }

    /// The seq of the next request, and counts it sent.
    pub fn next_seq(&mut self) -> u8 {
        let seq = self.seq;
        self.seq = self.seq.wrapping_add(1);
        seq
    }

    /// Sends `bytes` as they are (a frame the fault sweep may have damaged).
    pub fn send_bytes(&mut self, bytes: &[u8]) -> Result<(), WireError> {
        Ok(self.link.send(bytes)?)
    }

    /// The next frame decoded from what the controller sends (or why bytes
    /// were not one), waiting until `deadline`; `None` if none completed by
    /// then. `arrive` turns each chunk as it arrives into the bytes the
    /// decoder gets (the sweep's damage on the way back).
    pub fn next_frame(
        &mut self,
        deadline: Instant,
        arrive: &mut dyn FnMut(Vec<u8>) -> Vec<u8>,
    ) -> Result<Option<Result<Frame, FrameError>>, WireError> {
        loop {
            if let Some(result) = self.buffered_frame() {
                return Ok(Some(result));
            }
            match self.link.recv(deadline)? {
                Some(bytes) => self.backlog.extend(arrive(bytes)),
                None => return Ok(None),
            }
        }
    }

    /// The next frame (or error) in what has already arrived, without waiting.
    pub fn buffered_frame(&mut self) -> Option<Result<Frame, FrameError>> {
        while !self.backlog.is_empty() {
            let (used, out) = self.decoder.push(&self.backlog);
            self.backlog.drain(..used);
            if out.is_some() {
                return out;
            }
        }
        None
    }

    /// Forgets a partly received frame (after a timeout, a late tail must
    /// not join the next frame).
    pub fn forget_partial(&mut self) {
        self.decoder.clear();
        self.backlog.clear();
    }

    /// Sends `msg` (with an optional fault) and returns the reply.
    fn request(&mut self, msg: Message, fault: Option<Fault>) -> Result<Message, WireError> {
        let seq = self.next_seq();
        let seq = fault.map_or(seq, |f| f.seq(seq));
        let mut bytes = encode(&Frame::new(seq, msg));
        if let Some(f) = fault {
            f.damage(&mut bytes);
        }
        self.send_bytes(&bytes)?;
        let timeout = self.link.timeout();
        let frame = match self.next_frame(Instant::now() + timeout, &mut |bytes| bytes)? {
            Some(Ok(frame)) => frame,
            Some(Err(error)) => return Err(WireError::Decode { what: self.what().into(), error }),
            None => return Err(WireError::Timeout { timeout, died: self.link.died() }),
        };
        if frame.seq != seq {
            return Err(WireError::Seq { got: frame.seq, sent: seq, what: self.what().into() });
        }
        match frame.msg {
            Message::Error { code, expected } => {
                Err(WireError::Rejected { what: self.what().into(), code, seq, expected })
            }
            m if !m.is_reply() => {
                Err(WireError::NotAReply { what: self.what().into(), kind: m.kind() as u8 })
            }
            m => Ok(m),
        }
    }

    /// `Setup`: the state space, the topology and the seed; the controller says what it is.
    pub fn setup(&mut self, space: StateSpace, topology: Topology, seed: u64) -> Result<Ready, WireError> {
        match self.request(Message::Setup { space, seed, topology }, None)? {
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
        self.expect_ack(start_message(plan), "Start")
    }

    /// `Load` of every entry of `tables` (the first `rows` rows) with its update count (0
    /// without `visits`): a warm start, after `Setup` and before the first episode.
    pub fn load(
        &mut self,
        tables: &Tables,
        visits: Option<&EntryVisits>,
        rows: usize,
    ) -> Result<(), WireError> {
        let entries = match tables {
            Tables::Central(c) => entries((0..rows).filter_map(|r| c.fixed.row(r))),
            Tables::Local(l) => entries((0..rows).filter_map(|r| l.fixed.row(r))),
        };
        for (row, action, value) in entries {
            let count = visits.and_then(|v| v.get(row)?.get(action).copied()).unwrap_or(0);
            // Rows and actions of a table fit the frame's u16 and u8 (at most 497 rows, 32 actions).
            let (row, action) = (row as u16, action as u8);
            self.expect_ack(Message::Load { row, action, value, visits: count }, "Load")?;
        }
        Ok(())
    }

    /// `Schedule`: a self-scheduled learning run; each [`Client::begin`] then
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
    pub fn close(self) -> Result<(), WireError> {
        Ok(self.link.close()?)
    }
}

/// The `Start` of an episode: learning with `plan`, or greedy (`None`: all fields 0).
pub fn start_message(plan: Option<&EpisodePlan>) -> Message {
    match plan {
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
    }
}

/// Every (row, action, value) of `rows`, in order.
fn entries<'t, const N: usize>(
    rows: impl Iterator<Item = &'t [DefaultFixed; N]>,
) -> Vec<(usize, usize, DefaultFixed)> {
    rows.enumerate().flat_map(|(r, q)| q.iter().enumerate().map(move |(a, &v)| (r, a, v))).collect()
}
