//! `peristalsis controller --stdio`: the controller as a host process that
//! speaks the frames of [`controller::frame`] on stdin/stdout, so any plant
//! (a LAMMPS Python driver, another simulator) can couple to it. It serves
//! the same learning brain ([`Learner`]) with the same loop
//! ([`controller::frame::serve`]) as the learning firmware (see
//! docs/firmware.md); only the link and the table size differ.

use crate::learn::FixedTable;
use controller::frame::{Frame, Learner, Link, Message, Trained};
use controller::{StateSpace, MAX_STATES};
use rand_pcg::Pcg32;
use std::io::{Read, Write};

pub use controller::frame::Served;

/// What the learner holds before the first `Setup`: the smallest space.
const IDLE: StateSpace = match StateSpace::paper(1) {
    Some(space) => space,
    None => panic!("the one-ring paper space has 2 rows"),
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

/// Serves frames from `input` to `output` until `Finish` or end of input.
/// `table`: the trained table to start from (its space must be the one
/// `Setup` names); without it, a zero table of `Setup`'s space.
pub fn serve(
    table: Option<(StateSpace, Box<FixedTable>)>,
    input: impl Read,
    output: impl Write,
) -> std::io::Result<Served> {
    let trained = table.as_ref().map(|(space, table)| Trained::new(*space, table));
    let learner = Learner::<Pcg32, (), MAX_STATES>::new(IDLE, trained);
    let mut learner = Box::new(learner.ok_or_else(|| std::io::Error::other("the idle space does not fit"))?);
    controller::frame::serve(&mut Stdio { input, output }, &mut *learner)
}
