//! The fault contract of the bus, on the one decoder + server: a lock-step
//! sender (waits for each reply, resends on an error or a timeout) talks to
//! a [`Server`] over a recording brain through a channel that drops,
//! duplicates, flips or inserts bytes, in either direction. Against the
//! fault-free run of the same conversation:
//! - the brain sees exactly the same calls (nothing applied that did not
//!   arrive intact, nothing applied twice, nothing left out);
//! - the sender takes exactly the same replies;
//! - every transmission gets at most one answer (copies of one reply, after
//!   a retransmission, are the same bytes) or the sender times out;
//! - each fault costs at most one retransmission (lock-step again within
//!   one frame).

use super::*;
use crate::bus::{ActuatorWord, SensorWord, Side};
use crate::settings::{Epsilon, Exploration, Params};
use crate::state::StateSpace;
use crate::value::DefaultFixed;
use crate::window::Window;
extern crate std;
use proptest::prelude::*;
use std::vec::Vec;

/// A brain that records every request that reached it; its replies depend
/// on how many steps it has taken, so a step applied twice shows.
struct Recorder {
    applied: Vec<Message>,
    rings: u32,
    step: crate::Step,
}

impl Default for Recorder {
    fn default() -> Self {
        let step =
            crate::Step { state: 0, window: Window::HUMAN, actuator: ActuatorWord::RELAXED, explored: false };
        Recorder { applied: Vec::new(), rings: 20, step }
    }
}

impl Recorder {
    fn step(&mut self, msg: Message, sensor: &SensorWord) -> Result<&crate::Step, ErrorCode> {
        self.applied.push(msg);
        let window = Window::from_index(self.applied.len() % Window::COUNT).unwrap_or_default();
        self.step = crate::Step {
            state: self.applied.len(),
            window,
            actuator: window.actuate(*sensor, self.rings),
            explored: false,
        };
        Ok(&self.step)
    }
}

impl Brain for Recorder {
    const BUILD: Build = Build::Learn;
    const CAPACITY: u16 = 8;
    fn setup(&mut self, space: StateSpace, topology: crate::Topology, seed: u64) -> Result<u16, ErrorCode> {
        self.applied.push(Message::Setup { space, seed, topology });
        self.rings = space.rings();
        Ok(7)
    }
    fn start(
        &mut self,
        epsilon: Epsilon,
        params: Params<DefaultFixed>,
        exploration: Exploration,
    ) -> Result<(), ErrorCode> {
        self.applied.push(Message::Start { epsilon, params, exploration });
        Ok(())
    }
    fn sense(&mut self, sensor: &SensorWord) -> Result<&crate::Step, ErrorCode> {
        self.step(Message::Sense { sensor: *sensor }, sensor)
    }
    fn learn(&mut self, sensor: &SensorWord, reward: DefaultFixed) -> Result<&crate::Step, ErrorCode> {
        self.step(Message::Learn { sensor: *sensor, reward }, sensor)
    }
    fn end(&mut self, sensor: SensorWord, reward: DefaultFixed) -> Result<(), ErrorCode> {
        self.applied.push(Message::End { sensor, reward });
        Ok(())
    }
}

/// One conversation: Setup, Start, learning and greedy steps (rings with
/// zero and non-zero bytes, rewards of both signs), End, Finish.
fn conversation() -> Vec<Frame> {
    let space = StateSpace::shared(20, &[2, 8, 32]).unwrap();
    let mut msgs = std::vec![
        Message::Setup { space, seed: 0x00FF_0001_0000_0A00, topology: crate::Topology::Central },
        Message::Start {
            epsilon: Epsilon::from_f64(0.5),
            params: Params::from_f64(0.1, 0.99),
            exploration: Exploration::HoldWhileRingFires,
        },
    ];
    for (k, ring) in [0u32, 7, 8, 19].into_iter().enumerate() {
        let sensor = SensorWord::firing(ring).unwrap();
        let reward = DefaultFixed::from_bits((k as i32 - 2) * 0x0001_0100);
        msgs.push(Message::Learn { sensor, reward });
    }
    msgs.push(Message::Sense { sensor: SensorWord::NONE });
    msgs.push(Message::End { sensor: SensorWord::firing(3).unwrap(), reward: DefaultFixed::ZERO });
    msgs.push(Message::Finish);
    msgs.into_iter().enumerate().map(|(i, m)| Frame::new(i as u8, m)).collect()
}

/// The conversation on a tube of 1000 rings: wide frames (sensor words of up to 32 words of 32
/// rings, several firing rings with their sides, actuator words as wide), the same contract.
fn wide_conversation() -> Vec<Frame> {
    let rings = 1000;
    let mut frames = conversation();
    let several = [(1, Side::Ahead), (2, Side::Behind), (64, Side::Ahead), (999, Side::Behind)]
        .iter()
        .try_fold(SensorWord::NONE, |w, &(ring, side)| w.and(ring, side))
        .unwrap();
    for frame in frames.iter_mut() {
        frame.msg = match frame.msg {
            Message::Setup { seed, .. } => Message::Setup {
                space: StateSpace::shared(rings, &[2, 8]).unwrap(),
                seed,
                topology: crate::Topology::Central,
            },
            Message::Learn { sensor, reward } => {
                let ring = sensor.ring().unwrap_or(0) * 52 % rings;
                Message::Learn { sensor: SensorWord::firing_side(ring, Side::Ahead, rings).unwrap(), reward }
            }
            Message::Sense { .. } => Message::Sense { sensor: several },
            Message::End { reward, .. } => Message::End { sensor: SensorWord::firing(998).unwrap(), reward },
            msg => msg,
        };
    }
    frames
}

#[derive(Clone, Copy, Debug)]
enum Damage {
    Drop,
    Duplicate,
    Flip(u8),
    Insert(u8),
}

/// A fault: `damage` at byte `at` of the `transmission`-th request frame
/// sent (`to_server`) or of the replies to it.
#[derive(Clone, Copy, Debug)]
struct Fault {
    to_server: bool,
    transmission: usize,
    at: usize,
    damage: Damage,
}

fn apply(bytes: &mut Vec<u8>, fault: &Fault) {
    if bytes.is_empty() {
        return;
    }
    let at = fault.at % bytes.len();
    match fault.damage {
        Damage::Drop => {
            bytes.remove(at);
        }
        Damage::Duplicate => bytes.insert(at, bytes[at]),
        Damage::Flip(mask) => bytes[at] ^= mask.max(1),
        Damage::Insert(b) => bytes.insert(fault.at % (bytes.len() + 1), b),
    }
}

fn wire(frame: &Frame) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    let n = frame.encode(&mut buf);
    buf[..n].to_vec()
}

/// What a conversation came to.
#[derive(Debug, PartialEq)]
struct Outcome {
    applied: Vec<Message>,
    replies: Vec<Frame>,
    transmissions: usize,
}

/// Runs the conversation through `faults` with a lock-step sender.
fn run(requests: &[Frame], faults: &[Fault]) -> Outcome {
    run_after(&[], requests, faults)
}

/// [`run`] after `strays` reached the server intact first (a sender of an
/// earlier session, or the conversation's frames reordered): their replies
/// are not the conversation's.
fn run_after(strays: &[Frame], requests: &[Frame], faults: &[Fault]) -> Outcome {
    let mut server = Server::new(Recorder::default());
    for stray in strays {
        let bytes = wire(stray);
        let (used, _) = server.receive(&bytes);
        assert_eq!(used, bytes.len());
    }
    let mut to_host = Decoder::new();
    let mut replies = Vec::new();
    let mut transmissions = 0;
    // The server's every reply with a seq, to check that copies agree.
    let mut sent: Vec<Frame> = Vec::new();
    for request in requests {
        let mut attempts = 0;
        let reply = loop {
            attempts += 1;
            assert!(
                attempts <= 2 + faults.len(),
                "{request:?} not through after {attempts} attempts: {faults:?}"
            );
            let t = transmissions;
            transmissions += 1;
            let mut bytes = wire(request);
            for f in faults.iter().filter(|f| f.to_server && f.transmission == t) {
                apply(&mut bytes, f);
            }
            let mut back = Vec::new();
            let mut damage_reports = 0;
            for &b in &bytes {
                let (_, Some(reply)) = server.receive(&[b]) else { continue };
                for earlier in sent.iter().filter(|e| e.seq == reply.seq && !is_damage_report(e)) {
                    assert!(
                        is_damage_report(&reply) || *earlier == reply,
                        "two different replies to seq {}: {earlier:?}, {reply:?} ({faults:?})",
                        reply.seq
                    );
                }
                damage_reports += usize::from(is_damage_report(&reply));
                assert!(damage_reports <= 1, "two damage reports for one transmission ({faults:?})");
                sent.push(reply);
                back.extend(wire(&reply));
            }
            for f in faults.iter().filter(|f| !f.to_server && f.transmission == t) {
                apply(&mut back, f);
            }
            let got: Vec<Frame> = back.iter().filter_map(|&b| to_host.push_byte(b)?.ok()).collect();
            let mine: Vec<&Frame> = got.iter().filter(|r| r.seq == request.seq).collect();
            // An answer wins over a damage report; a report alone means resend now.
            if let Some(answer) = mine.iter().find(|r| !is_damage_report(r)) {
                let first = **answer;
                assert!(
                    mine.iter().all(|r| is_damage_report(r) || **r == first),
                    "one transmission, two answers: {mine:?}"
                );
                break first;
            }
            if mine.is_empty() {
                // Timed out: whatever partial reply arrived is stale.
                to_host.clear();
            }
        };
        replies.push(reply);
    }
    Outcome { applied: server.brain().applied.clone(), replies, transmissions }
}

fn is_damage_report(frame: &Frame) -> bool {
    matches!(frame.msg, Message::Error { code: ErrorCode::Crc, .. })
}

/// Checks one fault schedule against the fault-free run.
fn check(requests: &[Frame], clean: &Outcome, faults: &[Fault]) {
    check_after(&[], requests, clean, faults);
}

/// [`check`] with `strays` before the conversation.
fn check_after(strays: &[Frame], requests: &[Frame], clean: &Outcome, faults: &[Fault]) {
    let out = run_after(strays, requests, faults);
    assert_eq!(out.applied, clean.applied, "applied differs under {faults:?}");
    assert_eq!(out.replies, clean.replies, "replies differ under {faults:?}");
    assert!(
        out.transmissions <= requests.len() + faults.len(),
        "{} transmissions for {} requests under {faults:?}",
        out.transmissions,
        requests.len()
    );
}

#[test]
fn fault_free_conversation_is_one_transmission_per_request() {
    let requests = conversation();
    let clean = run(&requests, &[]);
    assert_eq!(clean.transmissions, requests.len());
    assert_eq!(clean.applied.len(), requests.len() - 1, "every request but Finish reaches the brain");
    assert!(matches!(clean.replies.last().map(|r| r.msg), Some(Message::Report { steps: 5, .. })));
    assert!(clean.replies.iter().all(|r| !matches!(r.msg, Message::Error { .. })));
}

#[test]
fn every_single_byte_fault_at_every_position() {
    let requests = conversation();
    let clean = run(&requests, &[]);
    let mut damages = std::vec![Damage::Drop, Damage::Duplicate];
    damages.extend((0..8).map(|bit| Damage::Flip(1 << bit)));
    damages.extend([Damage::Flip(0xFF), Damage::Insert(0x00), Damage::Insert(0x01), Damage::Insert(0xA5)]);
    let mut checked = 0;
    // Also after a stray intact `Start` (seq 1) before `Setup` (seq 0): the
    // session stuck for good before the fix, whatever the faults.
    for strays in [&[][..], &requests[1..2]] {
        for to_server in [true, false] {
            for (t, request) in requests.iter().enumerate() {
                // The bytes that transmission carries in the fault-free run.
                let len = if to_server { wire(request).len() } else { wire(&clean.replies[t]).len() };
                for at in 0..=len {
                    for &damage in &damages {
                        if at == len && !matches!(damage, Damage::Insert(_)) {
                            continue;
                        }
                        check_after(
                            strays,
                            &requests,
                            &clean,
                            &[Fault { to_server, transmission: t, at, damage }],
                        );
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(checked > 4000, "{checked} faults");
}

/// Every single-byte fault at every byte of every frame of the wide conversation, both ways:
/// its longest frames are over ten times the paper's, past one COBS block of 254 bytes.
#[test]
fn every_single_byte_fault_on_wide_frames() {
    let requests = wide_conversation();
    let clean = run(&requests, &[]);
    assert_eq!(clean.transmissions, requests.len());
    assert!(clean.replies.iter().all(|r| !matches!(r.msg, Message::Error { .. })), "{:?}", clean.replies);
    let longest = requests.iter().chain(&clean.replies).map(|f| wire(f).len()).max().unwrap_or(0);
    assert!(longest > 254, "the wide words make frames of several COBS blocks: {longest} bytes");
    let damages =
        [Damage::Drop, Damage::Duplicate, Damage::Flip(0x01), Damage::Flip(0x80), Damage::Insert(0x00)];
    let mut checked = 0;
    for to_server in [true, false] {
        for (t, request) in requests.iter().enumerate() {
            let len = if to_server { wire(request).len() } else { wire(&clean.replies[t]).len() };
            for at in 0..len {
                for &damage in &damages {
                    check(&requests, &clean, &[Fault { to_server, transmission: t, at, damage }]);
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 2000, "{checked} faults");
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        Just(Damage::Drop),
        Just(Damage::Duplicate),
        any::<u8>().prop_map(Damage::Flip),
        any::<u8>().prop_map(Damage::Insert),
    ]
}

fn fault() -> impl Strategy<Value = Fault> {
    (any::<bool>(), 0usize..14, 0usize..40, damage())
        .prop_map(|(to_server, transmission, at, damage)| Fault { to_server, transmission, at, damage })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]
    #[test]
    fn random_fault_sequences(faults in proptest::collection::vec(fault(), 1..6)) {
        let requests = conversation();
        let clean = run(&requests, &[]);
        check(&requests, &clean, &faults);
    }

    /// Any frames but `Setup` arriving first (reordered, or left from an
    /// earlier session), then the conversation with faults: the same outcome.
    #[test]
    fn strays_before_setup_then_faults(
        picks in proptest::collection::vec(1usize..10, 0..4),
        faults in proptest::collection::vec(fault(), 0..4),
    ) {
        let requests = conversation();
        let clean = run(&requests, &[]);
        // Any request but the first, `Setup` (a stray `Setup` is a session of its own).
        let strays: Vec<Frame> = picks.iter().map(|&i| requests[1 + i % (requests.len() - 1)]).collect();
        check_after(&strays, &requests, &clean, &faults);
    }

    #[test]
    fn random_fault_sequences_on_wide_frames(faults in proptest::collection::vec(fault(), 1..6)) {
        let requests = wide_conversation();
        let clean = run(&requests, &[]);
        check(&requests, &clean, &faults);
    }
}
