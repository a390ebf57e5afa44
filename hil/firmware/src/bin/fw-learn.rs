//! Learning firmware: a [`Session`] of the fixed-point (I8F24) Q-learner
//! with its Pcg32 exploration RNG, seeded and configured by frames from the
//! host.
#![no_std]
#![no_main]

use controller::frame::{Build, ErrorCode};
use controller::rand_core::SeedableRng;
use controller::{
    Controller, DefaultFixed, Epsilon, Exploration, Params, QTable, Schedule, SensorWord, Session,
    StateSpace, Step,
};
use cortex_m_rt::entry;
use peristalsis_firmware::{measured, serve, stack_bytes, Brain};
use rand_pcg::Pcg32;

/// Table rows this build holds: a shared-dwell state space of up to 7
/// buckets + "none" (the default scene has 4 rows; dwell edges 2, 8, 32
/// give 5 + 1). 8 x 32 x 4 = 1 KiB of Q-values; the paper's 21 rows and the
/// per-ring dwell spaces answer `DoesNotFit`.
const ROWS: usize = 8;

type Learning = Session<DefaultFixed, Pcg32, ROWS>;

/// What the session holds before the first `Setup`: the smallest space.
const IDLE: StateSpace = match StateSpace::paper(1) {
    Some(space) => space,
    None => panic!("the one-ring paper space has 2 rows"),
};

/// The space of the self-test: the default scene's (20 rings, shared, dwell edges 2 and 8).
const SELF_TEST_SPACE: StateSpace = match StateSpace::shared(20, &[2, 8]) {
    Some(space) => space,
    None => panic!("20 rings with dwell edges 2, 8 is a valid space"),
};

/// The session, renewed in place by each `Setup` (never moved: the table is
/// most of the RAM); `ready` once a `Setup` fitted.
struct Learner {
    session: Learning,
    ready: bool,
}

impl Learner {
    /// Built out of line into the caller's slot, once at boot (before the
    /// stack is painted, so its temporaries do not count). A `Learner`, not
    /// an `Option`: matching an `Option` in `main` kept a second copy of the
    /// session (1.6 KB) in `main`'s frame for as long as it ran.
    #[inline(never)]
    fn new() -> Learner {
        let Some(controller) = Controller::new(IDLE, QTable::new()) else {
            panic!("the idle space's 2 rows fit the table")
        };
        let session = Session::new(controller, Pcg32::seed_from_u64(0), Exploration::PerStep);
        Learner { session, ready: false }
    }

    fn session(&mut self) -> Result<&mut Learning, ErrorCode> {
        if self.ready {
            Ok(&mut self.session)
        } else {
            Err(ErrorCode::Unexpected)
        }
    }
}

impl Brain for Learner {
    const BUILD: Build = Build::Learn;
    const CAPACITY: u16 = ROWS as u16;

    fn setup(&mut self, space: StateSpace, seed: u64) -> Result<u16, ErrorCode> {
        self.ready = false;
        if !self.session.renew(space, Pcg32::seed_from_u64(seed), Exploration::PerStep) {
            defmt::warn!("setup: {} rows do not fit this build's {}", space.count(), ROWS);
            return Err(ErrorCode::DoesNotFit);
        }
        self.ready = true;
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

    /// A self-scheduled episode: epsilon (f32, `micromath`'s exp) and alpha computed here,
    /// between the instruction-count markers (`peristalsis pil` reports it as
    /// `schedule_instructions`).
    fn begin(&mut self, schedule: &Schedule, episode: u32) -> Result<(), ErrorCode> {
        let (epsilon, params) = measured(|| (schedule.epsilon(episode), schedule.params(episode)));
        self.start(epsilon, params, schedule.exploration())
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
    let mut learner = Learner::new();
    // The self-test (no host link) runs the zero table of the default scene's space
    // (20 rings, dwell edges 2, 8): every window ties, so only rows and actuator words are checked.
    serve(&mut learner, SELF_TEST_SPACE, |_| None)
}
