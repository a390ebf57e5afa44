//! The byte-fault sweep against a real controller (the firmware in QEMU, or
//! any `--process`): the host-side sweep of `controller::frame` (one
//! decoder, one server), run once over the real link.
//!
//! A case is one short conversation (`Setup`, `Start`, a few steps on a
//! fixed sensor sequence); `Setup` resets the controller, so cases are
//! independent. The fault-free case is run first (twice: it must repeat)
//! and its replies recorded; then every case damages one byte of one frame
//! (drop, duplicate, flip, insert), at every byte position of every frame
//! of the case, in either direction: on the way to the controller, or on
//! the way back (the received bytes are damaged before the host's decoder).
//! The lock-step sender resends on a damage report or a timeout. A case
//! passes when its replies equal the fault-free ones (so every request was
//! applied exactly once: a greedy step's reply depends on the dwell history,
//! and the negative controls show that a step applied twice or left out
//! does change later replies), it took at most one resend, and from the
//! second frame after the fault on every exchange was clean (lock-step
//! again within one frame).

use super::client::{encode, start_message, Client, WireError};
use super::{setup::start_controller, Mode, PilError, Via};
use crate::learn::Config;
use crate::table::TableFile;
use controller::frame::{ErrorCode, Frame, Message, DELIMITER, MAX_FRAME};
use controller::{DefaultFixed, QValue, SensorWord, StateSpace, Topology};
use serde::Serialize;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// One fault-sweep run.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Greedy (`Sense` steps on the table) or learning (`Learn` steps from a zero table).
    pub mode: Mode,
    /// The controller side.
    pub via: Via,
    /// Greedy: the table the firmware was built with (for the state space).
    pub table: PathBuf,
    /// Learning: the configuration (state space, first episode's settings).
    pub config: Config,
    /// The seed `Setup` sends.
    pub seed: u64,
    /// Rings of the scene.
    pub rings: u32,
    /// Control steps of a case (after `Setup` and `Start`).
    pub steps: usize,
    /// How long the sender waits for a reply before it resends.
    pub timeout: Duration,
    /// Damage only the frames going this way (`None`: both). The two halves
    /// share nothing, so they may run side by side (the sweep mostly waits).
    pub only: Option<Direction>,
}

/// The ways one byte is damaged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Damage {
    /// The byte is lost.
    Drop,
    /// The byte arrives twice.
    Duplicate,
    /// One bit of the byte flips (bit `position % 8`).
    Flip,
    /// A byte arrives before it: `0x00` (a delimiter) at even positions, `0xA5` at odd ones.
    Insert,
}

const DAMAGES: [Damage; 4] = [Damage::Drop, Damage::Duplicate, Damage::Flip, Damage::Insert];

impl Damage {
    fn name(self) -> &'static str {
        match self {
            Damage::Drop => "drop",
            Damage::Duplicate => "duplicate",
            Damage::Flip => "flip",
            Damage::Insert => "insert",
        }
    }

    /// The bytes that arrive for byte `b` at position `at` of the damaged frame.
    fn arrive(self, b: u8, at: usize, out: &mut Vec<u8>) {
        match self {
            Damage::Drop => {}
            Damage::Duplicate => out.extend([b, b]),
            Damage::Flip => out.push(b ^ (1 << (at % 8))),
            Damage::Insert => out.extend([if at.is_multiple_of(2) { 0x00 } else { 0xA5 }, b]),
        }
    }
}

/// Which way the damaged bytes travel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// A request, host to controller.
    ToController,
    /// A reply, controller to host.
    ToHost,
}

impl Direction {
    fn name(self) -> &'static str {
        match self {
            Direction::ToController => "host->controller",
            Direction::ToHost => "controller->host",
        }
    }
}

/// One injected fault: `damage` at byte `at` of frame `frame` of the case.
#[derive(Clone, Copy, Debug)]
struct Injected {
    frame: usize,
    direction: Direction,
    damage: Damage,
    at: usize,
}

/// What one request's exchange came to.
#[derive(Clone, Debug, Default)]
struct Exchange {
    /// The answer (the first reply with the request's seq that is not a damage report).
    reply: Option<Message>,
    /// Transmissions after the first.
    resends: u32,
    /// Damage reports from the controller and frames the host's decoder rejected.
    damage: u32,
    /// Replies with another seq, and further answers to the same request.
    stale: u32,
}

impl Exchange {
    fn clean(&self) -> bool {
        self.resends == 0 && self.damage == 0 && self.stale == 0
    }
}

/// Transmissions of one request before the sender gives up.
const MAX_TRANSMISSIONS: u32 = 3;

/// The host end: the client, and the sender's timeouts.
struct Sender {
    client: Client,
    timeout: Duration,
    /// After a damage report, how long the link must stay quiet before the
    /// sender resends (an answer may follow: a resent frame's opening
    /// delimiter closes the damaged frame before it).
    settle: Duration,
    /// Control steps sent (each once, however often it was transmitted).
    steps: u64,
}

impl Sender {
    /// Sends `msg` with the next seq, damaged once by `fault`, until answered.
    fn exchange(
        &mut self,
        msg: Message,
        fault: Option<(Direction, Damage, usize)>,
    ) -> Result<Exchange, WireError> {
        let frame = Frame::new(self.client.next_seq(), msg);
        self.steps += u64::from(matches!(msg, Message::Sense { .. } | Message::Learn { .. }));
        let clean = encode(&frame);
        let mut ex = Exchange::default();
        for transmission in 0..MAX_TRANSMISSIONS {
            ex.resends = transmission;
            let fault = fault.filter(|_| transmission == 0);
            let mut bytes = match fault {
                Some((Direction::ToController, damage, at)) => damaged(&clean, damage, at),
                _ => clean.clone(),
            };
            if transmission > 0 {
                // Empty frames after a resend: a damaged header may have claimed a longer frame,
                // and a controller that reads that many bytes before it decodes them (the firmware)
                // would otherwise sit on the resend until the next one arrives.
                bytes.extend([DELIMITER; MAX_FRAME]);
            }
            self.client.send_bytes(&bytes)?;
            let to_host = fault.filter(|f| f.0 == Direction::ToHost);
            let mut received = 0usize;
            // The bytes that arrive for each chunk sent back (damaged on the way, if so).
            let mut arrive = |chunk: Vec<u8>| {
                let mut arrived = Vec::with_capacity(chunk.len() + 1);
                for b in chunk {
                    match to_host {
                        Some((_, damage, at)) if at == received => damage.arrive(b, at, &mut arrived),
                        _ => arrived.push(b),
                    }
                    received += 1;
                }
                arrived
            };
            let deadline = Instant::now() + self.timeout;
            let mut quiet_until: Option<Instant> = None;
            loop {
                let until = quiet_until.map_or(deadline, |q| q.min(deadline));
                let Some(result) = self.client.next_frame(until, &mut arrive)? else {
                    // Timed out (or quiet after damage): a partial reply is stale.
                    self.client.forget_partial();
                    break;
                };
                if ex.take(result, frame.seq) {
                    quiet_until = Some(Instant::now() + self.settle);
                }
                if ex.reply.is_some() {
                    // What else arrived with the answer counts to this exchange.
                    while let Some(result) = self.client.buffered_frame() {
                        ex.take(result, frame.seq);
                    }
                    return Ok(ex);
                }
            }
        }
        Ok(ex)
    }
}

impl Exchange {
    /// Counts one decoded result for the request with `seq`; true for damage
    /// (a frame that does not decode, or the controller's damage report).
    fn take(&mut self, result: Result<Frame, controller::frame::FrameError>, seq: u8) -> bool {
        match result {
            Err(_) => {
                self.damage += 1;
                true
            }
            Ok(f) if f.seq != seq || self.reply.is_some() => {
                self.stale += 1;
                false
            }
            Ok(f) if matches!(f.msg, Message::Error { code: ErrorCode::Crc, .. }) => {
                self.damage += 1;
                true
            }
            Ok(f) => {
                self.reply = Some(f.msg);
                false
            }
        }
    }
}

fn damaged(bytes: &[u8], damage: Damage, at: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(bytes.len() + 1);
    for (i, &b) in bytes.iter().enumerate() {
        if i == at {
            damage.arrive(b, at, &mut out);
        } else {
            out.push(b);
        }
    }
    out
}

/// The requests of one case.
fn conversation(options: &SweepOptions) -> Result<Vec<Message>, PilError> {
    let (space, topology, start): (StateSpace, Topology, Message) = match options.mode {
        Mode::Greedy => {
            let file = TableFile::read(&options.table).map_err(PilError::TableRead)?;
            let tables = super::setup::tables_for(&file, options.rings)
                .map_err(|why| PilError::TableFit { path: options.table.clone(), why })?;
            let (space, topology) = tables.setup();
            (space, topology, start_message(None))
        }
        Mode::Learn => {
            let space = options
                .config
                .validate(options.rings)
                .map_err(|cause| PilError::Config { name: options.config.name.clone(), cause })?;
            (space, options.config.controller.topology(), start_message(Some(&options.config.episode(0))))
        }
    };
    let mut msgs = vec![Message::Setup { space, seed: options.seed, topology }, start];
    for i in 0..options.steps {
        // One ring fires for the first 8 steps, or up to the space's first dwell edge if later (its
        // dwell crosses the reference table's edges at 2 and 8, a local table's at 32, so a step
        // applied twice or left out moves a later step's row), then none, then a ring three on
        // every two steps. On a wider tube the rings spread out by rings / 20 and, past 32 rings,
        // count from the far end, so every frame is wide (a word goes up to its highest ring).
        let spread = (options.rings / 20).max(1);
        let first = usize::from(space.edges().first().copied().unwrap_or(0).max(8));
        let ring = if i < first { 3 } else { u32::try_from(i / 2 * 3).unwrap_or(0) }.saturating_mul(spread)
            % options.rings.max(1);
        let ring = if options.rings > 32 { options.rings - 1 - ring } else { ring };
        let sensor = if i == first { SensorWord::NONE } else { SensorWord::firing(ring).unwrap_or_default() };
        msgs.push(match options.mode {
            Mode::Greedy => Message::Sense { sensor },
            Mode::Learn => {
                let reward = DefaultFixed::from_f64((i % 5) as f64 * 0.25 - 0.5);
                Message::Learn { sensor, reward }
            }
        });
    }
    Ok(msgs)
}

/// One row of the table: a direction and a kind of damage.
#[derive(Clone, Debug, Serialize)]
pub struct SweepRow {
    /// `host->controller` or `controller->host`.
    pub direction: &'static str,
    /// `drop`, `duplicate`, `flip` or `insert`.
    pub fault: &'static str,
    /// Cases run (one fault each).
    pub cases: u32,
    /// Resends over those cases.
    pub resends: u32,
    /// Cases whose replies differ from the fault-free run (a step lost, applied twice or corrupt).
    pub mismatches: u32,
    /// Cases with more than one resend.
    pub over_one_resend: u32,
    /// Cases not clean again from the second frame after the fault.
    pub lock_step_lost: u32,
}

/// The negative controls: a step applied twice, or left out, without the
/// host seeing it, must change a later reply.
#[derive(Clone, Debug, Serialize)]
pub struct NegativeControl {
    /// Steps tried (every step that has a later one).
    pub positions: u32,
    /// Of those, doubled steps the comparison caught.
    pub doubled_detected: u32,
    /// Of those, left-out steps the comparison caught.
    pub skipped_detected: u32,
}

/// `peristalsis pil --fault-sweep --json`.
#[derive(Clone, Debug, Serialize)]
pub struct SweepReport {
    /// Greedy or learn.
    pub mode: Mode,
    /// What ran the controller.
    pub controller: String,
    /// Frames of a case (`Setup`, `Start`, steps).
    pub frames_per_case: usize,
    /// The reply timeout (ms).
    pub timeout_ms: f64,
    /// Cases with a fault.
    pub cases: u32,
    /// Per direction and kind of damage.
    pub rows: Vec<SweepRow>,
    /// The comparison catches doubled and left-out steps.
    pub negative_control: NegativeControl,
    /// The first violations, described (at most 20).
    pub violations: Vec<String>,
    /// All violations.
    pub violation_count: u32,
    /// Wall time of the sweep (s).
    pub wall_seconds: f64,
}

impl SweepReport {
    /// No case broke the contract and the negative controls caught every change.
    pub fn passed(&self) -> bool {
        self.violation_count == 0
    }
}

/// Runs `msgs` as one case: one exchange per request (`reply: None` where it went unanswered).
fn run_case(
    sender: &mut Sender,
    msgs: &[Message],
    fault: Option<Injected>,
) -> Result<Vec<Exchange>, WireError> {
    msgs.iter()
        .enumerate()
        .map(|(i, &msg)| {
            let f = fault.filter(|f| f.frame == i).map(|f| (f.direction, f.damage, f.at));
            sender.exchange(msg, f)
        })
        .collect()
}

fn replies(exchanges: &[Exchange]) -> Vec<Option<Message>> {
    exchanges.iter().map(|e| e.reply).collect()
}

/// The sweep: the fault-free reference, every single-byte fault, the negative controls.
pub fn sweep(options: &SweepOptions) -> Result<SweepReport, PilError> {
    let clock = Instant::now();
    let msgs = conversation(options)?;
    let started = start_controller(&options.via, options.timeout)?;
    let mut sender =
        Sender { client: started.wire, timeout: options.timeout, settle: options.timeout / 4, steps: 0 };

    // A warm-up case first, its resends allowed: QEMU translates the firmware's
    // code on first use, which on a loaded machine can outlast the short reply
    // timeout once. The reference that follows must be clean.
    run_case(&mut sender, &msgs, None)?;
    let reference = run_case(&mut sender, &msgs, None)?;
    if let Some((i, e)) = reference.iter().enumerate().find(|(_, e)| !e.clean()) {
        return Err(PilError::Sweep(format!("the fault-free case is not clean at frame {i}: {e:?}")));
    }
    let want = replies(&reference);
    if let Some(bad) = want.iter().flatten().find(|m| matches!(m, Message::Error { .. })) {
        return Err(PilError::Sweep(format!("the controller refused the fault-free case: {bad:?}")));
    }
    if replies(&run_case(&mut sender, &msgs, None)?) != want {
        return Err(PilError::Sweep("the fault-free case does not repeat (Setup does not reset?)".into()));
    }

    let mut violations = Vec::new();
    let mut rows = Vec::new();
    let mut cases = 0;
    let directions = [Direction::ToController, Direction::ToHost];
    for direction in directions.into_iter().filter(|d| options.only.is_none_or(|only| only == *d)) {
        for damage in DAMAGES {
            let mut row = SweepRow {
                direction: direction.name(),
                fault: damage.name(),
                cases: 0,
                resends: 0,
                mismatches: 0,
                over_one_resend: 0,
                lock_step_lost: 0,
            };
            for (frame, &msg) in msgs.iter().enumerate() {
                let len = match direction {
                    Direction::ToController => encode(&Frame::new(0, msg)).len(),
                    Direction::ToHost => want
                        .get(frame)
                        .copied()
                        .flatten()
                        .map_or(0, |reply| encode(&Frame::new(0, reply)).len()),
                };
                for at in 0..len {
                    let fault = Injected { frame, direction, damage, at };
                    let got = run_case(&mut sender, &msgs, Some(fault))?;
                    row.cases += 1;
                    let resends: u32 = got.iter().map(|e| e.resends).sum();
                    row.resends += resends;
                    let mut why = Vec::new();
                    if replies(&got) != want {
                        row.mismatches += 1;
                        why.push("replies differ from the fault-free run".to_string());
                    }
                    if resends > 1 {
                        row.over_one_resend += 1;
                        why.push(format!("{resends} resends"));
                    }
                    if got.iter().skip(frame + 2).any(|e| !e.clean()) {
                        row.lock_step_lost += 1;
                        why.push("not in lock-step from the second frame after the fault".into());
                    }
                    if !why.is_empty() {
                        violations.push(format!("{fault:?}: {} ({got:?})", why.join(", ")));
                    }
                }
            }
            cases += row.cases;
            rows.push(row);
        }
    }

    // Negative controls: step k applied twice (its second reply hidden), or left out.
    let first_step = 2;
    let mut control = NegativeControl { positions: 0, doubled_detected: 0, skipped_detected: 0 };
    for k in first_step..msgs.len().saturating_sub(1) {
        control.positions += 1;
        let mut doubled = msgs.clone();
        doubled.insert(k + 1, msgs[k]);
        let mut seen = replies(&run_case(&mut sender, &doubled, None)?);
        seen.remove(k + 1);
        control.doubled_detected += u32::from(seen != want);
        let mut skipped = msgs.clone();
        skipped.remove(k);
        let seen = replies(&run_case(&mut sender, &skipped, None)?);
        let mut want_skipped = want.clone();
        want_skipped.remove(k);
        control.skipped_detected += u32::from(seen != want_skipped);
    }
    if control.doubled_detected == 0 || control.skipped_detected == 0 {
        violations
            .push(format!("negative control: a doubled or left-out step is never detected ({control:?})"));
    }

    // Every step the controller applied, over the whole run: each case's steps exactly once.
    let sent_steps = sender.steps;
    let report = sender.exchange(Message::Finish, None)?;
    match report.reply {
        Some(Message::Report { steps, .. }) if u64::from(steps) == sent_steps => {}
        other => violations.push(format!(
            "the controller applied other steps than sent: {sent_steps} sent, Finish answered {other:?}"
        )),
    }
    sender.client.close()?;
    drop(started.qemu);
    let violation_count = u32::try_from(violations.len()).unwrap_or(u32::MAX);
    violations.truncate(20);
    Ok(SweepReport {
        mode: options.mode,
        controller: started.name,
        frames_per_case: msgs.len(),
        timeout_ms: options.timeout.as_secs_f64() * 1e3,
        cases,
        rows,
        negative_control: control,
        violations,
        violation_count,
        wall_seconds: clock.elapsed().as_secs_f64(),
    })
}
