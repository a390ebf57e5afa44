//! The byte-serving loop: bytes from a [`Link`] into a [`Server`], its
//! replies back out. The one loop the firmware (semihosting FIFOs, RTT) and
//! `peristalsis controller --stdio` run; each keeps only its [`Link`].

use super::framing::MAX_FRAME;
use super::schema::Frame;
use super::server::{Brain, Server};

/// A byte link to the plant that frames cross.
pub trait Link {
    /// Why the link failed.
    type Error;
    /// Reads at least one byte and at most `buf.len()` into `buf`, waiting
    /// for the first; 0 when the plant has closed the link.
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error>;
    /// Writes all of one reply frame (and flushes it: the plant waits for it).
    fn write(&mut self, frame: &[u8]) -> Result<(), Self::Error>;
    /// Sees each reply before it is written (e.g. to log an `Error` or the
    /// `Report`); by default nothing.
    fn replied(&mut self, _reply: &Frame) {}
}

/// How serving ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Ended {
    /// `Finish` answered with its `Report`.
    Finished,
    /// The plant closed the link.
    Closed,
}

/// What one serving came to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Served {
    /// How it ended.
    pub ended: Ended,
    /// Control steps answered.
    pub steps: u32,
    /// Requests answered with an error (not applied).
    pub errors: u32,
}

/// Hands every byte from `link` to a [`Server`] over `brain` and writes
/// each reply, until `Finish` is answered or the plant closes the link.
/// Reads at most [`Server::wanted`] bytes at a time, so it never reads past
/// the end of a well-formed frame. An error of the link ends it.
pub fn serve<B: Brain, L: Link>(link: &mut L, brain: B) -> Result<Served, L::Error> {
    let mut server = Server::new(brain);
    let mut buf = [0u8; MAX_FRAME];
    let mut out = [0u8; MAX_FRAME];
    let served = |server: &Server<B>, ended| Served { ended, steps: server.steps(), errors: server.errors() };
    loop {
        let want = server.wanted().min(MAX_FRAME);
        let chunk = buf.get_mut(..want).unwrap_or_default();
        let got = link.read(chunk)?;
        if got == 0 {
            return Ok(served(&server, Ended::Closed));
        }
        let mut rest: &[u8] = chunk.get(..got).unwrap_or_default();
        while !rest.is_empty() {
            let (used, reply) = server.receive(rest);
            rest = rest.get(used..).unwrap_or_default();
            let Some(reply) = reply else { continue };
            link.replied(&reply);
            let n = reply.encode(&mut out);
            link.write(out.get(..n).unwrap_or_default())?;
            if server.finished() {
                return Ok(served(&server, Ended::Finished));
            }
        }
    }
}
