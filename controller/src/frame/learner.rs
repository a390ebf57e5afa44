//! The learning build's [`Brain`]: one [`Session`], renewed in place by
//! each `Setup`, from a zero table or a trained one. The learning firmware
//! and `peristalsis controller --stdio` both serve it; they differ only in
//! the table size, the RNG and the [`Meter`].

use super::codes::{Build, ErrorCode};
use super::fingerprint::fingerprint;
use super::server::Brain;
use crate::bus::SensorWord;
use crate::controller::{Controller, Step};
use crate::local::Topology;
use crate::schedule::Schedule;
use crate::session::Session;
use crate::settings::{Epsilon, Exploration, Params};
use crate::state::StateSpace;
use crate::table::QTable;
use crate::value::DefaultFixed;
use core::marker::PhantomData;
use rand_core::{RngCore, SeedableRng};

/// Where a build measures its steps (the firmware's instruction-count
/// markers) and its stack; `()` measures nothing.
pub trait Meter {
    /// Runs `f`, measured.
    #[inline(always)]
    fn measure<T>(f: impl FnOnce() -> T) -> T {
        f()
    }
    /// Deepest stack use so far, for the `Report` (0 where not measured).
    fn stack_bytes() -> u32 {
        0
    }
}

impl Meter for () {}

/// A trained table that every `Setup` starts from, with its space (`Setup`
/// must name it) and its greedy fingerprint (what `Ready` reports).
#[derive(Clone, Copy, Debug)]
pub struct Trained<'t, const S: usize> {
    space: StateSpace,
    table: &'t QTable<DefaultFixed, S>,
    fingerprint: u16,
}

impl<'t, const S: usize> Trained<'t, S> {
    /// `table` over `space`.
    pub fn new(space: StateSpace, table: &'t QTable<DefaultFixed, S>) -> Self {
        let windows = (0..space.count()).map(|row| table.greedy(row).unwrap_or_default());
        Trained { space, table, fingerprint: fingerprint(&space, windows) }
    }

    /// The greedy fingerprint of the table.
    pub const fn fingerprint(&self) -> u16 {
        self.fingerprint
    }
}

/// A [`Session`] of the fixed-point learner with `S` rows and RNG `R`
/// (seeded by each `Setup`), measured by `M`.
pub struct Learner<'t, R, M, const S: usize> {
    session: Session<DefaultFixed, R, S>,
    /// A `Setup` fitted.
    ready: bool,
    /// Where each `Setup` starts; `None`: a zero table.
    trained: Option<Trained<'t, S>>,
    meter: PhantomData<M>,
}

impl<'t, R: RngCore + SeedableRng, M: Meter, const S: usize> Learner<'t, R, M, S> {
    /// A learner that waits for its `Setup`, holding `idle` (any space that
    /// fits) until then; `None` if `idle` has more rows than `S`.
    pub fn new(idle: StateSpace, trained: Option<Trained<'t, S>>) -> Option<Self> {
        let controller = Controller::new(idle, QTable::new())?;
        let session = Session::new(controller, R::seed_from_u64(0), Exploration::PerStep);
        Some(Learner { session, ready: false, trained, meter: PhantomData })
    }

    fn session(&mut self) -> Result<&mut Session<DefaultFixed, R, S>, ErrorCode> {
        if self.ready {
            Ok(&mut self.session)
        } else {
            Err(ErrorCode::Unexpected)
        }
    }

    /// The session (its table, settings).
    pub fn learning(&self) -> &Session<DefaultFixed, R, S> {
        &self.session
    }
}

impl<R: RngCore + SeedableRng, M: Meter, const S: usize> Brain for Learner<'_, R, M, S> {
    const BUILD: Build = Build::Learn;
    // Tables hold at most MAX_STATES = 257 rows.
    const CAPACITY: u16 = S as u16;

    fn setup(&mut self, space: StateSpace, topology: Topology, seed: u64) -> Result<u16, ErrorCode> {
        self.ready = false;
        if topology != Topology::Central {
            return Err(ErrorCode::DoesNotFit);
        }
        let rng = R::seed_from_u64(seed);
        let fitted = match &self.trained {
            Some(trained) if trained.space != space => false,
            Some(trained) => self.session.renew_from(space, trained.table, rng, Exploration::PerStep),
            None => self.session.renew(space, rng, Exploration::PerStep),
        };
        if !fitted {
            return Err(ErrorCode::DoesNotFit);
        }
        self.ready = true;
        Ok(self.trained.map_or(0, |t| t.fingerprint))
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

    /// A self-scheduled episode: epsilon and alpha computed here, measured.
    fn begin(&mut self, schedule: &Schedule, episode: u32) -> Result<(), ErrorCode> {
        let (epsilon, params) = M::measure(|| (schedule.epsilon(episode), schedule.params(episode)));
        self.start(epsilon, params, schedule.exploration())
    }

    fn load(&mut self, row: u16, action: u8, value: DefaultFixed, visits: u16) -> Result<(), ErrorCode> {
        let loaded = self.session()?.load(usize::from(row), usize::from(action), value, visits);
        loaded.ok_or(ErrorCode::DoesNotFit)
    }

    fn sense(&mut self, sensor: &SensorWord) -> Result<&Step, ErrorCode> {
        let session = self.session()?;
        Ok(M::measure(|| session.greedy_step_in(sensor)))
    }

    fn learn(&mut self, sensor: &SensorWord, reward: DefaultFixed) -> Result<&Step, ErrorCode> {
        let session = self.session()?;
        Ok(M::measure(|| session.step_in(sensor, reward)))
    }

    fn end(&mut self, sensor: SensorWord, reward: DefaultFixed) -> Result<(), ErrorCode> {
        self.session()?.end(sensor, reward);
        Ok(())
    }

    fn stack_bytes(&self) -> u32 {
        M::stack_bytes()
    }
}
