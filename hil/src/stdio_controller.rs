//! `peristalsis controller --stdio`: the controller as a host process that
//! speaks the frames of [`controller::frame`] on stdin/stdout, so any plant
//! (a LAMMPS Python driver, another simulator) can couple to it. It runs the
//! same [`Server`] and [`Session`] as the learning firmware (see
//! docs/firmware.md); only the transport and the table size differ.

use crate::learn::FixedTable;
use crate::pil::table_fingerprint;
use controller::frame::{Brain, Build, ErrorCode, Message, Server, MAX_FRAME};
use controller::rand_core::SeedableRng;
use controller::{
    Controller, DefaultFixed, Epsilon, Exploration, Params, QTable, SensorWord, Session, StateSpace, Step,
    MAX_STATES,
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

/// The host learner: a [`Session`] over the largest table, started from a
/// trained table or from zero.
struct HostBrain {
    table: Option<(StateSpace, Box<FixedTable>)>,
    fingerprint: u16,
    session: Option<Box<Session<DefaultFixed, Pcg32, MAX_STATES>>>,
}

impl HostBrain {
    fn session(&mut self) -> Result<&mut Session<DefaultFixed, Pcg32, MAX_STATES>, ErrorCode> {
        self.session.as_deref_mut().ok_or(ErrorCode::Unexpected)
    }
}

impl Brain for HostBrain {
    const BUILD: Build = Build::Learn;
    const CAPACITY: u16 = MAX_STATES as u16;

    fn setup(&mut self, space: StateSpace, seed: u64) -> Result<u16, ErrorCode> {
        let start = match &self.table {
            Some((s, _)) if *s != space => {
                eprintln!("controller: Setup names state space {space:?}; the table's is {s:?}");
                return Err(ErrorCode::DoesNotFit);
            }
            Some((_, t)) => **t,
            None => QTable::new(),
        };
        let controller = Controller::new(space, start).ok_or(ErrorCode::DoesNotFit)?;
        let session = Session::new(controller, Pcg32::seed_from_u64(seed), Exploration::PerStep);
        self.session = Some(Box::new(session));
        Ok(self.fingerprint)
    }

    fn start(
        &mut self,
        epsilon: Epsilon,
        params: Params<DefaultFixed>,
        exploration: Exploration,
    ) -> Result<(), ErrorCode> {
        let session = self.session()?;
        session.set_exploration(exploration);
        session.start(params, epsilon);
        Ok(())
    }

    fn sense(&mut self, sensor: SensorWord) -> Result<Step, ErrorCode> {
        Ok(self.session()?.greedy_step(sensor))
    }

    fn learn(&mut self, sensor: SensorWord, reward: DefaultFixed) -> Result<Step, ErrorCode> {
        Ok(self.session()?.step(sensor, reward))
    }

    fn end(&mut self, sensor: SensorWord, reward: DefaultFixed) -> Result<(), ErrorCode> {
        self.session()?.end(sensor, reward);
        Ok(())
    }
}

/// Serves frames from `input` to `output` until `Finish` or end of input.
/// `table`: the trained table to start from (its space must be the one
/// `Setup` names); without it, a zero table of `Setup`'s space.
pub fn serve(
    table: Option<(StateSpace, Box<FixedTable>)>,
    mut input: impl Read,
    mut output: impl Write,
) -> std::io::Result<Served> {
    let fingerprint = table.as_ref().map_or(0, |(space, t)| table_fingerprint(*space, t));
    let mut server = Server::new(HostBrain { table, fingerprint, session: None });
    let mut buf = [0u8; 4096];
    let mut out = [0u8; MAX_FRAME];
    let served = |server: &Server<HostBrain>| Served { steps: server.steps(), errors: server.errors() };
    loop {
        let n = match input.read(&mut buf) {
            Ok(0) => return Ok(served(&server)),
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        let mut rest = &buf[..n];
        while !rest.is_empty() {
            let (used, reply) = server.receive(rest);
            rest = &rest[used..];
            let Some(reply) = reply else { continue };
            if let Message::Error { code, expected } = reply.msg {
                eprintln!(
                    "controller: request seq {} not applied: {} (expected seq {expected})",
                    reply.seq,
                    code.describe()
                );
            }
            let n = reply.encode(&mut out);
            output.write_all(&out[..n])?;
            output.flush()?;
            if server.finished() {
                return Ok(served(&server));
            }
        }
    }
}
