//! Codec, decoder and sequence check against each other.

use super::*;
use crate::bus::{ActuatorWord, SensorWord};
use crate::local::Topology;
#[cfg(feature = "learning")]
use crate::schedule::{Decay, Schedule};
#[cfg(feature = "learning")]
use crate::settings::{Bootstrap, Rate};
use crate::settings::{Epsilon, Exploration, Params};
use crate::state::StateSpace;
use crate::value::DefaultFixed;
use crate::window::Window;
extern crate std;
use proptest::prelude::*;
use std::vec::Vec;

/// A central `Setup`.
fn setup(space: StateSpace, seed: u64) -> Message {
    Message::Setup { space, seed, topology: Topology::Central }
}

fn samples() -> Vec<Frame> {
    let (space, side) =
        (StateSpace::shared(20, &[2, 8]).unwrap(), StateSpace::shared_side(20, &[2, 8, 32]).unwrap());
    let msgs = [
        setup(space, 0x0123_4567_89AB_CDEF),
        setup(StateSpace::paper(32).unwrap(), 1),
        setup(StateSpace::dwell(5, &[2, 3, 4, 5, 6, 7, 8]).unwrap(), u64::MAX),
        Message::Setup { space: side, seed: 7, topology: Topology::Local },
        Message::Start {
            epsilon: Epsilon::ONE,
            params: Params { alpha: DefaultFixed::from_bits(-5), gamma: DefaultFixed::MAX },
            exploration: Exploration::HoldFor(7),
        },
        Message::Start {
            epsilon: Epsilon::ZERO,
            params: Params::from_f64(0.1, 0.99),
            exploration: Exploration::HoldWhileRingFires,
        },
        Message::Sense { sensor: SensorWord::firing(31).unwrap() },
        Message::Sense { sensor: SensorWord::firing_side(19, crate::bus::Side::Ahead, 20).unwrap() },
        Message::Sense { sensor: SensorWord::NONE },
        Message::Learn { sensor: SensorWord::firing(3).unwrap(), reward: DefaultFixed::from_bits(-123_456) },
        Message::End { sensor: SensorWord::NONE, reward: DefaultFixed::MIN },
        Message::Finish,
        Message::Ready { build: Build::Learn, capacity: 64, fingerprint: 0xBEEF },
        Message::Act {
            actuator: ActuatorWord::from_bits(0xFFFF_FFFF),
            state: 60,
            window: Window::HUMAN,
            explored: true,
        },
        Message::Ack,
        Message::Report { stack_bytes: 1234, steps: 400 },
        Message::Error { code: ErrorCode::DoesNotFit, expected: 255 },
    ];
    #[cfg(feature = "learning")]
    let msgs = [&msgs[..], &learning_samples()[..]].concat();
    msgs.iter().enumerate().map(|(i, &m)| Frame::new((i as u8).wrapping_mul(37), m)).collect()
}

/// The frames only a learning build decodes.
#[cfg(feature = "learning")]
fn learning_samples() -> [Message; 5] {
    [
        Message::Schedule {
            schedule: Schedule::new(
                10_000,
                Decay::Linear { start: Epsilon::ONE, share: 0.9 },
                DefaultFixed::from_num(0.005),
                DefaultFixed::from_num(0.005),
                DefaultFixed::from_num(0.99),
                Exploration::Segments(Bootstrap::Sarsa, Rate::Visits),
            )
            .unwrap(),
        },
        Message::Schedule {
            schedule: Schedule::new(
                u32::MAX,
                Decay::Exponential { start: Epsilon::from_bits(1).unwrap(), tau: 2000.5 },
                DefaultFixed::ONE,
                DefaultFixed::ZERO,
                DefaultFixed::from_bits(-1),
                Exploration::HoldFor(9),
            )
            .unwrap(),
        },
        Message::Begin { episode: 0 },
        Message::Begin { episode: u32::MAX },
        Message::Load { row: 256, action: 31, value: DefaultFixed::from_bits(-7), visits: u16::MAX },
    ]
}

fn bytes(f: &Frame) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    let n = f.encode(&mut buf);
    buf[..n].to_vec()
}

#[test]
fn crc_check_value() {
    assert_eq!(crc16(b"123456789"), 0x29B1);
    assert_eq!(crc16(b""), 0xFFFF);
}

#[test]
fn every_kind_round_trips() {
    for f in samples() {
        let b = bytes(&f);
        // Raw frame + one COBS code byte + the two delimiters.
        assert_eq!(b.len(), HEADER_LEN + f.msg.payload_len() + CRC_LEN + 3);
        assert!(b.len() <= MAX_FRAME);
        assert_eq!((b[0], b[b.len() - 1]), (DELIMITER, DELIMITER));
        assert!(!b[1..b.len() - 1].contains(&DELIMITER), "no delimiter inside a frame");
        assert_eq!(Frame::decode(&b), Ok(f));
        assert_eq!(f.msg.is_reply(), f.msg.kind().byte() >= 0x80);
        assert_eq!(Kind::from_u8(f.msg.kind().byte()), Some(f.msg.kind()));
    }
}

#[test]
fn every_single_bit_flip_is_detected() {
    for f in samples() {
        let b = bytes(&f);
        for bit in 0..b.len() * 8 {
            let mut c = b.clone();
            c[bit / 8] ^= 1 << (bit % 8);
            assert!(Frame::decode(&c).is_err(), "{f:?} bit {bit}");
            let mut d = Decoder::new();
            let mut rest = &c[..];
            while !rest.is_empty() {
                let (used, out) = d.push(rest);
                assert!(!matches!(out, Some(Ok(_))), "stream applied a corrupt frame {f:?} bit {bit}");
                rest = &rest[used..];
            }
        }
    }
}

#[test]
fn stream_resyncs_after_garbage_and_corruption() {
    let frames = samples();
    let mut stream = std::vec![0x00, 0x13, 0xA5, 0x99];
    let mut good = Vec::new();
    for (i, f) in frames.iter().enumerate() {
        let mut b = bytes(f);
        if i % 3 == 1 {
            let last = b.len() - 1;
            // The closing delimiter lost: the next frame's opening one
            // still ends this one, which is dropped, and only it.
            b[last] ^= 0x40;
        } else {
            good.push(*f);
        }
        stream.extend(b);
    }
    let mut d = Decoder::new();
    let (mut got, mut errors) = (Vec::new(), 0);
    let mut rest = &stream[..];
    while !rest.is_empty() {
        let want = d.wanted().min(rest.len());
        let (used, out) = d.push(&rest[..want]);
        match out {
            Some(Ok(f)) => got.push(f),
            Some(Err(_)) => errors += 1,
            None => {}
        }
        rest = &rest[used..];
    }
    assert_eq!(got, good);
    assert!(errors >= frames.len() / 3);
}

#[test]
fn sequence_check_reports_lost_and_repeated() {
    let mut s = SeqCheck::new();
    assert_eq!(s.expected(), 0);
    assert_eq!(s.check(254), Ok(()));
    assert_eq!(s.check(255), Ok(()));
    assert_eq!(s.check(255), Err(ErrorCode::Repeated));
    assert_eq!(s.check(1), Err(ErrorCode::Lost));
    assert_eq!(s.expected(), 0, "errors leave the expectation");
    assert_eq!(s.check(0), Ok(()));
}

/// The wire bytes of `raw` with its CRC recomputed: an intact frame.
fn wire_of_raw(raw: &mut [u8]) -> Vec<u8> {
    let end = raw.len() - CRC_LEN;
    let crc = crc16(&raw[..end]);
    raw[end..].copy_from_slice(&crc.to_le_bytes());
    let mut out = std::vec![0u8; MAX_FRAME + 8];
    let n = cobs::encode(raw, &mut out[1..]);
    out.truncate(n + 2);
    out[n + 1] = DELIMITER;
    out
}

#[test]
fn bad_payloads_are_rejected() {
    // A sensor word whose ahead bit has no fire bit, with a valid checksum.
    let mut raw = [0u8; MAX_RAW];
    let n = Frame::new(1, Message::Sense { sensor: SensorWord::firing(1).unwrap() }).encode_raw(&mut raw);
    let mut raw = raw[..n].to_vec();
    raw[HEADER_LEN + 5] = 0b1;
    let wire = wire_of_raw(&mut raw);
    assert_eq!(Frame::decode_raw(&raw), Err(FrameError::Payload));
    assert_eq!(Frame::decode(&wire), Err(FrameError::Payload));
    assert_eq!(Frame::decode(&[]), Err(FrameError::Framing));
    assert_eq!(Frame::decode(&[0, 0, 0]), Err(FrameError::Framing));
    let mut unknown = std::vec![0x7F, 0, 0, 0, 0, 0];
    assert_eq!(Frame::decode(&wire_of_raw(&mut unknown)), Err(FrameError::Kind(0x7F)));
    let mut short = std::vec![0x06, 0, 1, 0, 0, 0, 0]; // Finish with a stated length of 1
    assert_eq!(Frame::decode(&wire_of_raw(&mut short)), Err(FrameError::Length(1)));
    for code in 2..=9 {
        assert_eq!(ErrorCode::from_u8(code).map(|c| c as u8), Some(code));
    }
    assert_eq!(ErrorCode::from_u8(0), None);
    assert_eq!(ErrorCode::from_u8(1), None);
}

#[test]
fn overlong_garbage_is_one_error() {
    let mut d = Decoder::new();
    let garbage = std::vec![0x55u8; 3 * MAX_FRAME];
    assert_eq!(d.push(&garbage), (garbage.len(), None));
    assert_eq!(d.push_byte(DELIMITER), Some(Err(FrameError::Framing)));
    let f = Frame::new(9, Message::Finish);
    let b = bytes(&f);
    let (used, out) = d.push(&b);
    assert_eq!((used, out), (b.len(), Some(Ok(f))));
}

proptest! {
    #[test]
    fn random_bytes_never_panic(data in proptest::collection::vec(any::<u8>(), 0..200)) {
        let _ = Frame::decode(&data);
        let mut d = Decoder::new();
        let mut rest = &data[..];
        while !rest.is_empty() {
            let (used, _) = d.push(rest);
            prop_assert!(used >= 1 && used <= rest.len());
            rest = &rest[used..];
        }
        prop_assert!(d.wanted() >= 1);
    }

    #[test]
    fn valid_frames_in_noise_are_found(seq in any::<u8>(), bits in any::<u32>(), reward in any::<i32>(),
                                        noise in proptest::collection::vec(any::<u8>(), 0..40)) {
        let f = Frame::new(seq, Message::Learn { sensor: SensorWord::firing(bits % crate::MAX_RINGS).unwrap(), reward: DefaultFixed::from_bits(reward) });
        let mut stream = noise.clone();
        stream.extend(bytes(&f));
        let mut d = Decoder::new();
        let mut found = Vec::new();
        let mut rest = &stream[..];
        while !rest.is_empty() {
            let (used, out) = d.push(rest);
            if let Some(Ok(g)) = out { found.push(g); }
            rest = &rest[used..];
        }
        prop_assert_eq!(found, std::vec![f]);
    }

    #[test]
    fn random_single_bit_flips_of_random_frames(seq in any::<u8>(), bits in 0u32..32, reward in any::<i32>(), flip in 0usize..(16 * 8)) {
        let f = Frame::new(seq, Message::Learn { sensor: SensorWord::firing(bits).unwrap(), reward: DefaultFixed::from_bits(reward) });
        let mut b = bytes(&f);
        b[flip / 8] ^= 1 << (flip % 8);
        prop_assert!(Frame::decode(&b).is_err());
    }
}

/// A brain that records what reached it.
struct Echo {
    applied: u32,
    step: crate::Step,
}

impl server::Brain for Echo {
    const BUILD: Build = Build::Learn;
    const CAPACITY: u16 = 21;
    fn setup(&mut self, _: StateSpace, _: Topology, _: u64) -> Result<u16, ErrorCode> {
        Ok(0)
    }
    fn start(&mut self, _: Epsilon, _: Params<DefaultFixed>, _: Exploration) -> Result<(), ErrorCode> {
        Ok(())
    }
    fn sense(&mut self, sensor: &SensorWord) -> Result<&crate::Step, ErrorCode> {
        self.applied += 1;
        let window = Window::HUMAN;
        self.step = crate::Step { state: 0, window, actuator: window.actuate(*sensor, 20), explored: false };
        Ok(&self.step)
    }
    fn learn(&mut self, sensor: &SensorWord, _: DefaultFixed) -> Result<&crate::Step, ErrorCode> {
        self.sense(sensor)
    }
    fn end(&mut self, _: SensorWord, _: DefaultFixed) -> Result<(), ErrorCode> {
        Ok(())
    }
}

#[test]
fn server_answers_every_request_once_and_rejects_rings_beyond_the_tube() {
    let mut s = Server::new(Echo { applied: 0, step: crate::Step::default() });
    // Whole byte strings in; the one reply due, if any, out.
    let send = |s: &mut Server<Echo>, b: &[u8]| {
        let (used, reply) = s.receive(b);
        assert_eq!(used, b.len(), "one reply per frame");
        reply
    };
    let sense =
        |seq, ring| bytes(&Frame::new(seq, Message::Sense { sensor: SensorWord::firing(ring).unwrap() }));
    let msg = |r: Option<Frame>| r.unwrap().msg;
    let r = send(&mut s, &sense(0, 3)).unwrap();
    assert_eq!(r.msg, Message::Error { code: ErrorCode::Unexpected, expected: 0 }, "step before Setup");
    let setup = Frame::new(1, setup(StateSpace::paper(20).unwrap(), 1));
    assert!(matches!(msg(send(&mut s, &bytes(&setup))), Message::Ready { .. }));
    let act = send(&mut s, &sense(2, 19));
    assert!(matches!(msg(act), Message::Act { .. }));
    assert_eq!(send(&mut s, &sense(2, 19)), act, "a resent request gets the same reply");
    assert_eq!(s.brain().applied, 1, "and is not applied again");
    let r = send(&mut s, &sense(3, 20)).unwrap();
    assert_eq!((r.seq, r.msg), (3, Message::Error { code: ErrorCode::Payload, expected: 4 }));
    assert_eq!(msg(send(&mut s, &sense(3, 5))), Message::Error { code: ErrorCode::Repeated, expected: 4 });
    let damaged = [0x00, 0x55, 0x00];
    assert_eq!(msg(send(&mut s, &damaged)), Message::Error { code: ErrorCode::Crc, expected: 4 });
    assert_eq!(send(&mut s, &damaged), None, "one damage report until an intact frame");
    assert!(matches!(msg(send(&mut s, &sense(4, 0))), Message::Act { .. }));
    assert!(send(&mut s, &damaged).is_some(), "reported again after an intact frame");
    assert_eq!(s.brain().applied, 2, "only intact, in-sequence, on-tube steps reach the brain");
    assert_eq!((s.steps(), s.errors()), (2, 5));
    assert!(!s.finished());
    let finish = bytes(&Frame::new(5, Message::Finish));
    assert_eq!(msg(send(&mut s, &finish)), Message::Report { stack_bytes: 0, steps: 2 });
    assert!(s.finished());
}

/// A brain that keeps the settings of the last `Start`; a learning build, or
/// with `GREEDY` a greedy one.
#[cfg(feature = "learning")]
#[derive(Default)]
struct Starts<const GREEDY: bool = false> {
    last: Option<(Epsilon, Params<DefaultFixed>, Exploration)>,
}

#[cfg(feature = "learning")]
impl<const GREEDY: bool> server::Brain for Starts<GREEDY> {
    const BUILD: Build = if GREEDY { Build::Greedy } else { Build::Learn };
    const CAPACITY: u16 = 8;
    fn setup(&mut self, _: StateSpace, _: Topology, _: u64) -> Result<u16, ErrorCode> {
        Ok(0)
    }
    fn start(&mut self, e: Epsilon, p: Params<DefaultFixed>, x: Exploration) -> Result<(), ErrorCode> {
        self.last = Some((e, p, x));
        Ok(())
    }
    fn sense(&mut self, _: &SensorWord) -> Result<&crate::Step, ErrorCode> {
        Err(ErrorCode::Unexpected)
    }
    fn learn(&mut self, _: &SensorWord, _: DefaultFixed) -> Result<&crate::Step, ErrorCode> {
        Err(ErrorCode::Unexpected)
    }
    fn end(&mut self, _: SensorWord, _: DefaultFixed) -> Result<(), ErrorCode> {
        Ok(())
    }
}

#[cfg(feature = "learning")]
#[test]
fn begin_starts_the_episode_the_schedule_computes() {
    let schedule = Schedule::new(
        100,
        Decay::Exponential { start: Epsilon::ONE, tau: 20.0 },
        DefaultFixed::from_num(0.1),
        DefaultFixed::from_num(0.01),
        DefaultFixed::from_num(0.99),
        Exploration::HoldFor(3),
    )
    .unwrap();
    let mut s = Server::new(Starts::<false>::default());
    let mut seq = 0u8;
    let mut ask = |s: &mut Server<Starts>, msg| {
        let reply = s.receive(&bytes(&Frame::new(seq, msg))).1.unwrap().msg;
        seq += 1;
        reply
    };
    let setup = setup(StateSpace::shared(20, &[2, 8]).unwrap(), 3);
    assert!(matches!(ask(&mut s, setup), Message::Ready { .. }));
    let unexpected = Message::Error { code: ErrorCode::Unexpected, expected: 2 };
    assert_eq!(ask(&mut s, Message::Begin { episode: 0 }), unexpected, "Begin before Schedule");
    assert_eq!(ask(&mut s, Message::Schedule { schedule }), Message::Ack);
    for episode in [0, 1, 37, 99, 1000] {
        assert_eq!(ask(&mut s, Message::Begin { episode }), Message::Ack);
        let want = (schedule.epsilon(episode), schedule.params(episode), Exploration::HoldFor(3));
        assert_eq!(s.brain().last, Some(want), "episode {episode}");
    }
    assert_eq!(s.brain().last.unwrap().0, Epsilon::ZERO, "exp(-50) is below 2^-16");
    // A new Setup forgets the schedule.
    assert!(matches!(ask(&mut s, setup), Message::Ready { .. }));
    assert!(matches!(
        ask(&mut s, Message::Begin { episode: 0 }),
        Message::Error { code: ErrorCode::Unexpected, .. }
    ));
}

#[cfg(feature = "learning")]
#[test]
fn schedule_payloads_out_of_range_are_refused() {
    let good = Schedule::new(
        10,
        Decay::Linear { start: Epsilon::ONE, share: 0.5 },
        DefaultFixed::from_num(0.1),
        DefaultFixed::from_num(0.1),
        DefaultFixed::from_num(0.9),
        Exploration::PerStep,
    )
    .unwrap();
    let raw = |patch: &dyn Fn(&mut [u8])| {
        let mut buf = [0u8; MAX_RAW];
        let n = Frame::new(4, Message::Schedule { schedule: good }).encode_raw(&mut buf);
        let mut raw = buf[..n].to_vec();
        patch(&mut raw[HEADER_LEN..n - CRC_LEN]);
        let crc = crc16(&raw[..n - CRC_LEN]);
        raw[n - CRC_LEN..].copy_from_slice(&crc.to_le_bytes());
        Frame::decode_raw(&raw)
    };
    assert_eq!(raw(&|_| {}).map(|f| f.msg), Ok(Message::Schedule { schedule: good }));
    // Payload offsets: episodes 0, decay 4, start 5, shape 9, alpha 13, alpha_end 17, gamma 21, hold 25.
    type Patch<'a> = &'a dyn Fn(&mut [u8]);
    let cases: [(&str, Patch); 6] = [
        ("no episodes", &|p| p[0..4].fill(0)),
        ("decay kind 3", &|p| p[4] = 3),
        ("epsilon above 1", &|p| p[5..9].copy_from_slice(&65537u32.to_le_bytes())),
        ("share NaN", &|p| p[9..13].copy_from_slice(&f32::NAN.to_bits().to_le_bytes())),
        ("share 2", &|p| p[9..13].copy_from_slice(&2.0f32.to_bits().to_le_bytes())),
        ("alpha 2", &|p| p[13..17].copy_from_slice(&DefaultFixed::from_num(2).to_bits().to_le_bytes())),
    ];
    for (what, patch) in cases {
        assert_eq!(raw(patch), Err(FrameError::Payload), "{what}");
    }
    let tau_zero = |p: &mut [u8]| {
        p[4] = 2;
        p[9..13].copy_from_slice(&0.0f32.to_bits().to_le_bytes());
    };
    assert_eq!(raw(&tau_zero), Err(FrameError::Payload), "tau 0");
}

#[cfg(feature = "learning")]
#[test]
fn a_greedy_build_refuses_a_schedule() {
    let mut s = Server::new(Starts::<true>::default());
    let setup = setup(StateSpace::shared(20, &[2, 8]).unwrap(), 3);
    assert!(matches!(s.receive(&bytes(&Frame::new(0, setup))).1.unwrap().msg, Message::Ready { .. }));
    let schedule = Schedule::new(
        1,
        Decay::Linear { start: Epsilon::ONE, share: 1.0 },
        DefaultFixed::ONE,
        DefaultFixed::ONE,
        DefaultFixed::ZERO,
        Exploration::PerStep,
    )
    .unwrap();
    let reply = s.receive(&bytes(&Frame::new(1, Message::Schedule { schedule }))).1.unwrap().msg;
    assert_eq!(reply, Message::Error { code: ErrorCode::Unexpected, expected: 2 });
}

/// A greedy build (no `learning`) does not decode `Schedule`, `Begin` or `Load`: they
/// arrive as [`Message::Unserved`], are answered with `Unexpected` and still
/// use their sequence number, so the link stays in step.
#[cfg(not(feature = "learning"))]
#[test]
fn a_greedy_build_answers_schedule_and_begin_unexpected() {
    use crate::frame::schema::Kind;
    let mut s = Server::new(Echo { applied: 0, step: crate::Step::default() });
    let setup = Frame::new(0, setup(StateSpace::paper(20).unwrap(), 1));
    assert!(matches!(s.receive(&bytes(&setup)).1.unwrap().msg, Message::Ready { .. }));
    // Kind, seq, length, the payload (zeros: never read), the CRC.
    for (seq, unserved) in [(1u8, Kind::Schedule), (2, Kind::Begin), (3, Kind::Load)] {
        let len = unserved.payload_len();
        let [lo, hi] = (len as u16).to_le_bytes();
        let mut raw = std::vec![unserved as u8, seq, lo, hi];
        raw.resize(HEADER_LEN + len + CRC_LEN, 0);
        let wire = wire_of_raw(&mut raw);
        assert_eq!(Frame::decode(&wire).map(|f| f.msg), Ok(Message::Unserved(unserved)));
        let reply = s.receive(&wire).1.unwrap();
        assert_eq!(
            (reply.seq, reply.msg),
            (seq, Message::Error { code: ErrorCode::Unexpected, expected: seq + 1 }),
            "{unserved:?}"
        );
    }
    let sense = Frame::new(4, Message::Sense { sensor: SensorWord::firing(5).unwrap() });
    assert!(matches!(s.receive(&bytes(&sense)).1.unwrap().msg, Message::Act { .. }), "in step after them");
    assert_eq!(s.brain().applied, 1);
}
