//! A trajectory dump (`simulate --dump FILE`) that fails fast and leaves no
//! half file: frames stream into a temporary file beside FILE, which is
//! synced and renamed over FILE when the episode is done, so a failed run
//! leaves the previous dump as it was. A write error is kept in a
//! [`Failure`], and the controller wrapped in [`StopOnFailure`] ends the
//! episode at the next control step, not at the episode's end.
//!
//! A FILE that exists and is not a regular file (`/dev/stdout`, a FIFO, a
//! device) is written in place.

use super::{seam, OutputError};
use crate::viz::trajectory::XyzWriter;
use crate::BusController;
use controller::{ActuatorWord, SensorWord, Step};
use plant::{BlowUp, Oesophagus};
use std::cell::RefCell;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// An open dump: every `every`-th control step (and the start) as a frame.
pub struct Dump {
    writer: Option<XyzWriter<BufWriter<File>>>,
    path: PathBuf,
    /// Where the frames go until [`Dump::finish`]; `None` when written in place.
    temp: Option<PathBuf>,
    every: u64,
}

impl Dump {
    /// Opens the dump for `path`, writing every `every`-th control step (at least 1).
    pub fn create(path: &Path, every: u64) -> Result<Dump, OutputError> {
        let in_place = std::fs::metadata(path).is_ok_and(|m| !m.is_file());
        let temp = (!in_place).then(|| super::temp_beside(path));
        let file = File::create(temp.as_deref().unwrap_or(path)).map_err(|e| OutputError::io(path, e))?;
        Ok(Dump {
            writer: Some(XyzWriter::new(BufWriter::new(file))),
            path: path.to_path_buf(),
            temp,
            every: every.max(1),
        })
    }

    /// The file the dump ends up in.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the frame of `plant` now, if its step is one of the dumped ones.
    pub fn frame(&mut self, plant: &Oesophagus, word: ActuatorWord) -> Result<(), OutputError> {
        if !plant.steps_done().is_multiple_of(self.every) {
            return Ok(());
        }
        seam::step(&self.path)?;
        match self.writer.as_mut() {
            Some(w) => w.write_frame(plant, word).map_err(|e| OutputError::io(&self.path, e)),
            None => Ok(()),
        }
    }

    /// Flushes and syncs the frames and puts the file in place.
    pub fn finish(mut self) -> Result<PathBuf, OutputError> {
        let io = |e| OutputError::io(&self.path, e);
        let writer = self.writer.take().ok_or_else(|| io(std::io::ErrorKind::BrokenPipe.into()))?;
        let file = writer.finish().map_err(io)?.into_inner().map_err(|e| io(e.into_error()))?;
        seam::step(&self.path)?;
        if let Some(temp) = self.temp.take() {
            let placed = file.sync_all().and_then(|()| std::fs::rename(&temp, &self.path));
            if let Err(e) = placed {
                let _ = std::fs::remove_file(&temp);
                return Err(io(e));
            }
            super::sync_parent(&self.path);
        }
        Ok(self.path.clone())
    }
}

impl Drop for Dump {
    /// A dump that was not finished leaves no temporary file.
    fn drop(&mut self) {
        self.writer = None;
        if let Some(temp) = &self.temp {
            let _ = std::fs::remove_file(temp);
        }
    }
}

/// A write error of an episode's observer, kept until the loop can stop on it.
#[derive(Debug, Default)]
pub struct Failure(RefCell<Option<OutputError>>);

impl Failure {
    /// Keeps the first error of `result`.
    pub fn record(&self, result: Result<(), OutputError>) {
        if let Err(e) = result {
            self.0.borrow_mut().get_or_insert(e);
        }
    }

    /// Whether an error was recorded.
    pub fn failed(&self) -> bool {
        self.0.borrow().is_some()
    }

    fn take(&self) -> Option<OutputError> {
        self.0.borrow_mut().take()
    }
}

/// Why an episode under [`StopOnFailure`] stopped.
#[derive(Debug, thiserror::Error)]
pub enum Stopped<E: std::error::Error + 'static> {
    /// The controller (or the plant: a blow-up) stopped it.
    #[error(transparent)]
    Controller(E),
    /// A write failed; the episode stopped at this control step.
    #[error("{cause} (the run stopped at control step {step})")]
    Output {
        /// Control steps done when it stopped.
        step: u32,
        /// The write error.
        cause: OutputError,
    },
}

impl<E: std::error::Error + From<BlowUp>> From<BlowUp> for Stopped<E> {
    fn from(e: BlowUp) -> Self {
        Stopped::Controller(e.into())
    }
}

/// `inner`, stopping the episode as soon as `failure` holds an error.
pub struct StopOnFailure<'a, C> {
    inner: C,
    failure: &'a Failure,
    steps: u32,
}

impl<'a, C> StopOnFailure<'a, C> {
    /// Wraps `inner`.
    pub fn new(inner: C, failure: &'a Failure) -> Self {
        StopOnFailure { inner, failure, steps: 0 }
    }

    fn check<E: std::error::Error>(&self) -> Result<(), Stopped<E>> {
        match self.failure.take() {
            Some(cause) => Err(Stopped::Output { step: self.steps, cause }),
            None => Ok(()),
        }
    }
}

impl<C: BusController> BusController for StopOnFailure<'_, C>
where
    C::Error: std::error::Error + 'static,
{
    type Error = Stopped<C::Error>;

    fn step(&mut self, sensor: &SensorWord, reward: f64) -> Result<Step, Self::Error> {
        self.check()?;
        self.steps = self.steps.saturating_add(1);
        self.inner.step(sensor, reward).map_err(Stopped::Controller)
    }

    fn end(&mut self, sensor: SensorWord, reward: f64) -> Result<(), Self::Error> {
        self.check()?;
        self.inner.end(sensor, reward).map_err(Stopped::Controller)
    }
}
