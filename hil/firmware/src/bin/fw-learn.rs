//! Learning firmware: a [`Session`] of the fixed-point (I8F24) Q-learner
//! with its Pcg32 exploration RNG, seeded and configured by frames from the
//! host.
#![no_std]
#![no_main]

use controller::frame::{Build, ErrorCode};
use controller::rand_core::SeedableRng;
use controller::{
    Controller, DefaultFixed, Epsilon, Exploration, Params, QTable, SensorWord, Session, StateSpace, Step,
};
use cortex_m_rt::entry;
use peristalsis_firmware::{measured, serve, stack_bytes, Brain};
use rand_pcg::Pcg32;

/// Table rows this build holds: every named configuration on 20 rings
/// (`dwell` has 61); 24 on the 16K-RAM Cortex-M0 (paper: 21, shared: 4).
#[cfg(not(small_ram))]
const ROWS: usize = 64;
#[cfg(small_ram)]
const ROWS: usize = 24;

type Learning = Session<DefaultFixed, Pcg32, ROWS>;

/// A session with a zero table over `space` in `slot`, written in place (a
/// temporary table would cost its size again in stack). False if it does not fit.
#[inline(never)]
fn fresh(slot: &mut Option<Learning>, space: StateSpace, seed: u64) -> bool {
    *slot = Controller::new(space, QTable::new())
        .map(|c| Session::new(c, Pcg32::seed_from_u64(seed), Exploration::PerStep));
    slot.is_some()
}

struct Learner {
    session: Option<Learning>,
}

impl Learner {
    fn session(&mut self) -> Result<&mut Learning, ErrorCode> {
        self.session.as_mut().ok_or(ErrorCode::Unexpected)
    }
}

impl Brain for Learner {
    const BUILD: Build = Build::Learn;
    const CAPACITY: u16 = ROWS as u16;

    fn setup(&mut self, space: StateSpace, seed: u64) -> Result<u16, ErrorCode> {
        if !fresh(&mut self.session, space, seed) {
            return Err(ErrorCode::DoesNotFit);
        }
        Ok(0)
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
        let session = self.session()?;
        Ok(measured(|| session.greedy_step(sensor)))
    }

    fn learn(&mut self, sensor: SensorWord, reward: DefaultFixed) -> Result<Step, ErrorCode> {
        let session = self.session()?;
        Ok(measured(|| session.step(sensor, reward)))
    }

    fn end(&mut self, sensor: SensorWord, reward: DefaultFixed) -> Result<(), ErrorCode> {
        self.session()?.end(sensor, reward);
        Ok(())
    }

    fn stack_bytes(&self) -> u32 {
        stack_bytes()
    }
}

#[entry]
fn main() -> ! {
    serve(Learner { session: None })
}
