//! `peristalsis controller --stdio`: the controller as a host process that
//! speaks the frames of [`controller::frame`] on stdin/stdout, so any plant
//! (a LAMMPS Python driver, another simulator) can couple to it. It answers
//! exactly as the learning firmware does (see docs/firmware.md): `Setup`
//! (state space + seed), then per episode `Start`, `Sense`/`Learn` steps,
//! `End`, and finally `Finish` (or end of input).

use crate::learner::FixedTable;
use crate::pil::table_fingerprint;
use controller::frame::{Build, Decoder, ErrorCode, Frame, Message, SeqCheck, MAX_FRAME};
use controller::rand_core::SeedableRng;
use controller::{
    Controller, DefaultFixed, Epsilon, Exploration, Params, QTable, StateSpace, Step, MAX_STATES,
};
use rand_pcg::Pcg32;
use std::io::{Read, Write};

/// What the process learnt and did, for a closing line on stderr.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Served {
    /// Control steps answered.
    pub steps: u32,
    /// Requests answered with an error (not applied).
    pub errors: u32,
}

struct State {
    controller: Box<Controller<DefaultFixed, MAX_STATES>>,
    rng: Pcg32,
    params: Params<DefaultFixed>,
    epsilon: Epsilon,
    exploration: Exploration,
}

/// Serves frames from `input` to `output` until `Finish` or end of input.
/// `table`: the trained table to start from (its space must be the one
/// `Setup` names); without it, a zero table of `Setup`'s space.
pub fn serve(
    table: Option<(StateSpace, Box<FixedTable>)>,
    mut input: impl Read,
    mut output: impl Write,
) -> std::io::Result<Served> {
    let mut decoder = Decoder::new();
    let mut seq = SeqCheck::new();
    let mut state: Option<State> = None;
    let mut served = Served::default();
    let mut buf = [0u8; 4096];
    let mut out = [0u8; MAX_FRAME];
    let fingerprint = table.as_ref().map_or(0, |(space, t)| table_fingerprint(*space, t));
    loop {
        let n = match input.read(&mut buf) {
            Ok(0) => return Ok(served),
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        let mut rest = &buf[..n];
        while !rest.is_empty() {
            let (used, result) = decoder.push(rest);
            rest = &rest[used..];
            let (reply_seq, reply) = match result {
                None => continue,
                Some(Err(e)) => {
                    eprintln!("controller: frame error: {e}; not applied");
                    (seq.expected(), Err(e.code()))
                }
                Some(Ok(frame)) => match seq.check(frame.seq) {
                    Err(code) => {
                        eprintln!("controller: frame seq {}: {}; not applied", frame.seq, code.describe());
                        (frame.seq, Err(code))
                    }
                    Ok(()) => (frame.seq, apply(frame.msg, &table, fingerprint, &mut state, &mut served)),
                },
            };
            let msg = match reply {
                Ok(m) => m,
                Err(code) => {
                    served.errors += 1;
                    Message::Error { code, expected: seq.expected() }
                }
            };
            let n = Frame::new(reply_seq, msg).encode(&mut out);
            output.write_all(&out[..n])?;
            output.flush()?;
            if let Message::Report { .. } = msg {
                return Ok(served);
            }
        }
    }
}

fn apply(
    msg: Message,
    table: &Option<(StateSpace, Box<FixedTable>)>,
    fingerprint: u16,
    state: &mut Option<State>,
    served: &mut Served,
) -> Result<Message, ErrorCode> {
    let act = |s: Step, served: &mut Served| {
        served.steps += 1;
        // Rows are below MAX_STATES = 257.
        Message::Act { actuator: s.actuator, state: s.state as u16, window: s.window, explored: s.explored }
    };
    match msg {
        Message::Setup { space, seed } => {
            let start = match table {
                Some((s, _)) if *s != space => {
                    eprintln!("controller: Setup names state space {space:?}; the table's is {s:?}");
                    return Err(ErrorCode::DoesNotFit);
                }
                Some((_, t)) => **t,
                None => QTable::new(),
            };
            let controller = Controller::new(space, start).ok_or(ErrorCode::DoesNotFit)?;
            *state = Some(State {
                controller: Box::new(controller),
                rng: Pcg32::seed_from_u64(seed),
                params: Params { alpha: DefaultFixed::ZERO, gamma: DefaultFixed::ZERO },
                epsilon: Epsilon::ZERO,
                exploration: Exploration::PerStep,
            });
            Ok(Message::Ready { build: Build::Learn, capacity: MAX_STATES as u16, fingerprint })
        }
        Message::Finish => Ok(Message::Report { stack_bytes: 0, steps: served.steps }),
        _ => {
            let st = state.as_mut().ok_or(ErrorCode::Unexpected)?;
            match msg {
                Message::Start { epsilon, alpha, gamma, hold } => {
                    st.controller.reset();
                    st.epsilon = Epsilon::from_ratio(epsilon, 1 << 16);
                    st.params = Params {
                        alpha: DefaultFixed::from_bits(alpha),
                        gamma: DefaultFixed::from_bits(gamma),
                    };
                    st.exploration = controller::frame::exploration(hold);
                    Ok(Message::Ack)
                }
                Message::Sense { sensor } => Ok(act(st.controller.greedy_step(sensor), served)),
                Message::Learn { sensor, reward } => {
                    let reward = DefaultFixed::from_bits(reward);
                    let s = st.controller.learn_step_with(
                        sensor,
                        reward,
                        &st.params,
                        st.epsilon,
                        st.exploration,
                        &mut st.rng,
                    );
                    Ok(act(s, served))
                }
                Message::End { sensor, reward } => {
                    st.controller.end_episode(sensor, DefaultFixed::from_bits(reward), &st.params);
                    Ok(Message::Ack)
                }
                _ => Err(ErrorCode::Unexpected),
            }
        }
    }
}
