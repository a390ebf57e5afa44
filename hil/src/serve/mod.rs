//! `peristalsis controller --stdio`: the controller as a host process that
//! speaks the frames of [`controller::frame`] on stdin/stdout, so any plant
//! (a LAMMPS Python driver, another simulator) can couple to it. It serves
//! the same learning brains ([`Learner`], and [`LocalLearner`] for a `Setup`
//! that names the local topology) with the same loop
//! ([`controller::frame::serve`]) as the learning firmwares (see
//! docs/firmware.md); only the link and the table sizes differ.

use crate::learn::Tables;
use controller::frame::{
    Brain, Build, ErrorCode, Frame, Learner, Link, LocalLearner, Message, Trained, TrainedNodes,
};
use controller::{
    DefaultFixed, Epsilon, Exploration, NodeSpace, Params, SensorWord, StateSpace, Step, Topology,
    MAX_NODE_ROWS, MAX_RINGS, MAX_STATES,
};
use rand_pcg::Pcg32;
use std::io::{Read, Write};

pub use controller::frame::Served;

/// What the learner holds before the first `Setup`: the smallest space.
const IDLE: StateSpace = match StateSpace::paper(1) {
    Some(space) => space,
    None => panic!("the one-ring paper space has 2 rows"),
};

/// What the local learner holds before the first `Setup`: the smallest tube a node runs on.
const IDLE_NODES: StateSpace = match StateSpace::shared(5, &[]) {
    Some(space) => space,
    None => panic!("a shared space on 5 rings"),
};

/// stdin/stdout as the frames' link; requests not applied are logged on stderr.
struct Stdio<I, O> {
    input: I,
    output: O,
}

impl<I: Read, O: Write> Link for Stdio<I, O> {
    type Error = std::io::Error;

    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        loop {
            match self.input.read(buf) {
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                other => return other,
            }
        }
    }

    fn write(&mut self, frame: &[u8]) -> std::io::Result<()> {
        self.output.write_all(frame)?;
        self.output.flush()
    }

    fn replied(&mut self, reply: &Frame) {
        if let Message::Error { code, expected } = reply.msg {
            eprintln!(
                "controller: request seq {} not applied: {} (expected seq {expected})",
                reply.seq,
                code.describe()
            );
        }
    }
}

type Central<'t> = Learner<'t, Pcg32, (), MAX_STATES>;
type Local<'t> = LocalLearner<'t, Pcg32, (), MAX_NODE_ROWS, { MAX_RINGS as usize }>;

/// Both learning brains; each `Setup`'s topology picks the one that serves the session.
struct Either<'t> {
    central: Box<Central<'t>>,
    local: Box<Local<'t>>,
    topology: Topology,
    /// With a trained table, the one topology it runs on (the other is `DoesNotFit`).
    only: Option<Topology>,
}

/// One call on the brain of the session's topology.
macro_rules! on_brain {
    ($self:ident, $b:ident => $call:expr) => {
        match $self.topology {
            Topology::Central => {
                let $b = &mut *$self.central;
                $call
            }
            Topology::Local => {
                let $b = &mut *$self.local;
                $call
            }
        }
    };
}

impl Brain for Either<'_> {
    const BUILD: Build = Build::Learn;
    const CAPACITY: u16 = MAX_NODE_ROWS as u16;

    fn setup(&mut self, space: StateSpace, topology: Topology, seed: u64) -> Result<u16, ErrorCode> {
        if self.only.is_some_and(|only| only != topology) {
            return Err(ErrorCode::DoesNotFit);
        }
        self.topology = topology;
        on_brain!(self, b => b.setup(space, topology, seed))
    }
    fn start(
        &mut self,
        epsilon: Epsilon,
        params: Params<DefaultFixed>,
        exploration: Exploration,
    ) -> Result<(), ErrorCode> {
        on_brain!(self, b => b.start(epsilon, params, exploration))
    }
    fn begin(&mut self, schedule: &controller::Schedule, episode: u32) -> Result<(), ErrorCode> {
        on_brain!(self, b => b.begin(schedule, episode))
    }
    fn load(&mut self, row: u16, action: u8, value: DefaultFixed, visits: u16) -> Result<(), ErrorCode> {
        on_brain!(self, b => b.load(row, action, value, visits))
    }
    fn sense(&mut self, sensor: &SensorWord) -> Result<&Step, ErrorCode> {
        on_brain!(self, b => b.sense(sensor))
    }
    fn learn(&mut self, sensor: &SensorWord, reward: DefaultFixed) -> Result<&Step, ErrorCode> {
        on_brain!(self, b => b.learn(sensor, reward))
    }
    fn end(&mut self, sensor: SensorWord, reward: DefaultFixed) -> Result<(), ErrorCode> {
        on_brain!(self, b => b.end(sensor, reward))
    }
}

/// Serves frames from `input` to `output` until `Finish` or end of input.
/// `table`: the trained table to start from (a central one: `Setup` must
/// name its space; a local one: its rows, on any tube); without it, a zero
/// table of `Setup`'s space and topology. With a table, a `Setup` of the
/// other topology is refused (`DoesNotFit`).
pub fn serve(table: Option<&Tables>, input: impl Read, output: impl Write) -> std::io::Result<Served> {
    let idle = || std::io::Error::other("the idle space does not fit");
    let trained = table.and_then(Tables::central).map(|c| Trained::new(c.space, &c.fixed));
    let nodes = table.and_then(Tables::local).map(|l| TrainedNodes::new(l.space, &l.fixed));
    let idle_nodes = NodeSpace::new(IDLE_NODES).ok_or_else(idle)?;
    let mut either = Either {
        central: Box::new(Central::new(IDLE, trained).ok_or_else(idle)?),
        local: Box::new(Local::new(idle_nodes, nodes).ok_or_else(idle)?),
        topology: Topology::Central,
        only: table.map(|t| t.setup().1),
    };
    controller::frame::serve(&mut Stdio { input, output }, &mut either)
}
