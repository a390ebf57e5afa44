//! The controller side of the bus: one [`Server::handle`] that turns each
//! decoded request into exactly one reply, over a [`Brain`] that does the
//! controlling. The firmware and `peristalsis controller --stdio` both run
//! it; they keep only their transport.

use super::codes::{Build, ErrorCode, FrameError};
use super::decoder::Decoder;
use super::schema::{Frame, Message};
use super::seq::SeqCheck;
use crate::bus::{SensorWord, MAX_RINGS};
use crate::controller::Step;
use crate::local::Topology;
#[cfg(feature = "learning")]
use crate::schedule::Schedule;
use crate::settings::{Epsilon, Exploration, Params};
use crate::state::StateSpace;
use crate::value::DefaultFixed;

/// What a build does with each applied request. The [`Server`] has already
/// checked the sequence number, that `Setup` came first and that sensor
/// words name a ring of the tube.
pub trait Brain {
    /// Which build this is (in [`Message::Ready`]).
    const BUILD: Build;
    /// Table rows the build holds.
    const CAPACITY: u16;
    /// `Setup`: the scene's state space, seed and topology. Returns the
    /// fingerprint of the compiled-in policy (0 for a learner); a topology
    /// the build does not run is [`ErrorCode::DoesNotFit`].
    fn setup(&mut self, space: StateSpace, topology: Topology, seed: u64) -> Result<u16, ErrorCode>;
    /// `Start`: a new episode with these learning settings.
    fn start(
        &mut self,
        epsilon: Epsilon,
        params: Params<DefaultFixed>,
        exploration: Exploration,
    ) -> Result<(), ErrorCode>;
    /// `Begin`: episode `episode` of the run `schedule` (the last `Schedule`
    /// frame's) starts, as a `start` with the settings the schedule computes
    /// for it. A build overrides it only to measure that computation.
    #[cfg(feature = "learning")]
    fn begin(&mut self, schedule: &Schedule, episode: u32) -> Result<(), ErrorCode> {
        let (epsilon, params) = (schedule.epsilon(episode), schedule.params(episode));
        self.start(epsilon, params, schedule.exploration())
    }
    /// `Load`: one entry of the table a learning run starts from, with its
    /// update count; an entry outside the space `Setup` named is
    /// [`ErrorCode::DoesNotFit`]. A build that does not learn refuses it.
    #[cfg(feature = "learning")]
    fn load(&mut self, row: u16, action: u8, value: DefaultFixed, visits: u16) -> Result<(), ErrorCode> {
        let _ = (row, action, value, visits);
        Err(ErrorCode::Unexpected)
    }
    /// `Sense`: one greedy step (held by the brain: a step's actuator word is
    /// a few hundred bytes, read where it lies).
    fn sense(&mut self, sensor: &SensorWord) -> Result<&Step, ErrorCode>;
    /// `Learn`: one learning step.
    fn learn(&mut self, sensor: &SensorWord, reward: DefaultFixed) -> Result<&Step, ErrorCode>;
    /// `End`: the episode's last reward.
    fn end(&mut self, sensor: SensorWord, reward: DefaultFixed) -> Result<(), ErrorCode>;
    /// Deepest stack use so far, for the `Report` (0 where not measured).
    fn stack_bytes(&self) -> u32 {
        0
    }
}

/// A brain held elsewhere (a firmware's static or a `main` local): the
/// [`Server`] borrows it instead of moving a table-sized value around.
impl<B: Brain> Brain for &mut B {
    const BUILD: Build = B::BUILD;
    const CAPACITY: u16 = B::CAPACITY;
    fn setup(&mut self, space: StateSpace, topology: Topology, seed: u64) -> Result<u16, ErrorCode> {
        (**self).setup(space, topology, seed)
    }
    fn start(
        &mut self,
        epsilon: Epsilon,
        params: Params<DefaultFixed>,
        exploration: Exploration,
    ) -> Result<(), ErrorCode> {
        (**self).start(epsilon, params, exploration)
    }
    #[cfg(feature = "learning")]
    fn begin(&mut self, schedule: &Schedule, episode: u32) -> Result<(), ErrorCode> {
        (**self).begin(schedule, episode)
    }
    #[cfg(feature = "learning")]
    fn load(&mut self, row: u16, action: u8, value: DefaultFixed, visits: u16) -> Result<(), ErrorCode> {
        (**self).load(row, action, value, visits)
    }
    fn sense(&mut self, sensor: &SensorWord) -> Result<&Step, ErrorCode> {
        (**self).sense(sensor)
    }
    fn learn(&mut self, sensor: &SensorWord, reward: DefaultFixed) -> Result<&Step, ErrorCode> {
        (**self).learn(sensor, reward)
    }
    fn end(&mut self, sensor: SensorWord, reward: DefaultFixed) -> Result<(), ErrorCode> {
        (**self).end(sensor, reward)
    }
    fn stack_bytes(&self) -> u32 {
        (**self).stack_bytes()
    }
}

/// The `Act` reply of a step. Rows are below MAX_STATES = 257, so they fit a u16.
fn act(step: &Step) -> Message {
    Message::Act {
        actuator: step.actuator,
        state: step.state as u16,
        window: step.window,
        explored: step.explored,
    }
}

/// The controller side of the bus: the [`Decoder`] of requests and their
/// handling (sequence check, `Setup` first, sensor words checked against
/// the tube, dispatch to the [`Brain`], the reply).
///
/// The fault contract (docs/firmware.md), for a sender that waits for each
/// reply and on a timeout sends the same request again:
/// - only an intact frame (COBS and CRC) with the next seq is applied, once;
/// - the same request again (same seq and CRC: a retransmission after a
///   lost reply) gets the same reply again and is not applied again;
/// - a frame that did not arrive intact is answered by at most one
///   [`ErrorCode::Crc`] error until the next intact frame (one damaged frame
///   may arrive as two candidates; its seq cannot be trusted), otherwise
///   the sender times out.
#[derive(Debug)]
pub struct Server<B> {
    brain: B,
    decoder: Decoder,
    seq: SeqCheck,
    /// The seq and CRC of the last request whose seq was accepted, and its
    /// reply. (Seq and CRC, not the message: comparing two messages field
    /// by field costs 440 bytes of flash.)
    last: Option<(u8, u16, Frame)>,
    /// A damaged frame was answered since the last intact one.
    refused_damage: bool,
    /// Rings of the tube `Setup` named; `None` before a successful `Setup`.
    rings: Option<u32>,
    /// The self-scheduled run `Schedule` set up, until the next `Setup` (learning builds only:
    /// a greedy one refuses `Schedule`).
    #[cfg(feature = "learning")]
    schedule: Option<Schedule>,
    steps: u32,
    errors: u32,
    finished: bool,
}

impl<B: Brain> Server<B> {
    /// A server that has seen no request yet.
    pub const fn new(brain: B) -> Self {
        Server {
            brain,
            decoder: Decoder::new(),
            seq: SeqCheck::new(),
            last: None,
            refused_damage: false,
            rings: None,
            #[cfg(feature = "learning")]
            schedule: None,
            steps: 0,
            errors: 0,
            finished: false,
        }
    }

    /// Bytes to read next that cannot run past the end of a well-formed
    /// frame ([`Decoder::wanted`]).
    pub fn wanted(&self) -> usize {
        self.decoder.wanted()
    }

    /// Feeds request bytes as they arrive; returns how many were consumed
    /// and the reply, if one is due. Call again with the rest until all are
    /// consumed. The reply: the request's; the same again for a resent
    /// request; an [`Message::Error`] (nothing applied) for a sequence
    /// fault, a request the brain refused or the first damaged frame; none
    /// for a further damaged frame.
    pub fn receive(&mut self, bytes: &[u8]) -> (usize, Option<Frame>) {
        let mut used = 0;
        for &b in bytes {
            used += 1;
            let Some(input) = self.decoder.push_byte(b) else { continue };
            if let Some(reply) = self.handle(input) {
                return (used, Some(reply));
            }
        }
        (used, None)
    }

    fn handle(&mut self, input: Result<Frame, FrameError>) -> Option<Frame> {
        let frame = match input {
            Ok(frame) => frame,
            Err(_) if self.refused_damage => return None,
            Err(e) => {
                self.refused_damage = true;
                return Some(self.refuse(self.seq.expected(), e.code()));
            }
        };
        self.refused_damage = false;
        let crc = self.decoder.crc();
        if let Some((seq, request_crc, reply)) = self.last {
            if (seq, request_crc) == (frame.seq, crc) {
                return Some(reply);
            }
        }
        // Any `Setup` starts a session at its own seq. Before the first one
        // only `Finish` moves the sequence: a frame refused then must not fix
        // the start, or no later `Setup` could be accepted.
        let in_sequence = match frame.msg {
            Message::Setup { .. } => {
                self.seq = SeqCheck::new();
                self.seq.check(frame.seq)
            }
            Message::Finish => self.seq.check(frame.seq),
            _ if self.rings.is_none() => Err(ErrorCode::Unexpected),
            _ => self.seq.check(frame.seq),
        };
        if let Err(code) = in_sequence {
            return Some(self.refuse(frame.seq, code));
        }
        let reply = match self.apply(frame.msg) {
            Ok(msg) => {
                self.finished = matches!(msg, Message::Report { .. });
                Frame::new(frame.seq, msg)
            }
            Err(code) => self.refuse(frame.seq, code),
        };
        self.last = Some((frame.seq, crc, reply));
        Some(reply)
    }

    fn refuse(&mut self, seq: u8, code: ErrorCode) -> Frame {
        self.errors = self.errors.saturating_add(1);
        Frame::new(seq, Message::Error { code, expected: self.seq.expected() })
    }

    fn apply(&mut self, msg: Message) -> Result<Message, ErrorCode> {
        if let Message::Setup { space, seed, topology } = msg {
            self.rings = None;
            #[cfg(feature = "learning")]
            {
                self.schedule = None;
            }
            // A tube past this build's bus (`PERISTALSIS_BUS_RINGS`): its words would not fit.
            if space.rings() > MAX_RINGS {
                return Err(ErrorCode::DoesNotFit);
            }
            let fingerprint = self.brain.setup(space, topology, seed)?;
            self.rings = Some(space.rings());
            return Ok(Message::Ready { build: B::BUILD, capacity: B::CAPACITY, fingerprint });
        }
        if let Message::Finish = msg {
            return Ok(Message::Report { stack_bytes: self.brain.stack_bytes(), steps: self.steps });
        }
        let rings = self.rings.ok_or(ErrorCode::Unexpected)?;
        // A ring beyond the tube (or a second bit that is not its next ring) is a corrupt payload, not "none".
        let on_tube = |sensor: &SensorWord| if sensor.fits(rings) { Ok(()) } else { Err(ErrorCode::Payload) };
        match msg {
            Message::Start { epsilon, params, exploration } => {
                self.brain.start(epsilon, params, exploration).map(|()| Message::Ack)
            }
            #[cfg(feature = "learning")]
            Message::Schedule { schedule } if B::BUILD == Build::Learn => {
                self.schedule = Some(schedule);
                Ok(Message::Ack)
            }
            #[cfg(feature = "learning")]
            Message::Begin { episode } => {
                let schedule = self.schedule.ok_or(ErrorCode::Unexpected)?;
                self.brain.begin(&schedule, episode).map(|()| Message::Ack)
            }
            #[cfg(feature = "learning")]
            Message::Load { row, action, value, visits } => {
                self.brain.load(row, action, value, visits).map(|()| Message::Ack)
            }
            Message::Sense { sensor } => {
                on_tube(&sensor)?;
                let step = self.brain.sense(&sensor)?;
                self.steps = self.steps.saturating_add(1);
                Ok(act(step))
            }
            Message::Learn { sensor, reward } => {
                on_tube(&sensor)?;
                let step = self.brain.learn(&sensor, reward)?;
                self.steps = self.steps.saturating_add(1);
                Ok(act(step))
            }
            Message::End { sensor, reward } => {
                on_tube(&sensor)?;
                self.brain.end(sensor, reward).map(|()| Message::Ack)
            }
            _ => Err(ErrorCode::Unexpected),
        }
    }

    /// Whether `Finish` has been answered (the transport may stop).
    pub const fn finished(&self) -> bool {
        self.finished
    }

    /// Control steps answered.
    pub const fn steps(&self) -> u32 {
        self.steps
    }

    /// Requests answered with an error (not applied).
    pub const fn errors(&self) -> u32 {
        self.errors
    }

    /// The brain.
    pub fn brain(&self) -> &B {
        &self.brain
    }
}
