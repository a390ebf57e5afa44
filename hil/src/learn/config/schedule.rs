//! Each training episode's alpha and epsilon. The host's schedule is computed in f64 (every
//! result so far was trained with it); the on-target ones are the controller's own
//! [`Schedule`] in f32, so SIL and a self-scheduled target agree bit for bit.

use super::{Config, ConfigError, Range, ScheduleKind};
use controller::{Decay, DefaultFixed, Epsilon, Exploration, Params, QValue, Schedule, ScheduleError};

/// What one training episode runs with (see [`Config::episode`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodePlan {
    /// Learning rate.
    pub alpha: f64,
    /// Discount.
    pub gamma: f64,
    /// Exploration probability.
    pub epsilon: Epsilon,
    /// Exploration rule.
    pub exploration: Exploration,
}

impl EpisodePlan {
    /// The Bellman parameters in the number format `V`.
    pub fn params<V: QValue>(&self) -> Params<V> {
        Params::from_f64(self.alpha, self.gamma)
    }
}

impl Config {
    /// The controller's schedule of this configuration (`None` for the host's own,
    /// [`ScheduleKind::Host`]): the one a self-scheduled target runs.
    pub fn schedule(&self) -> Result<Option<Schedule>, ConfigError> {
        let start = Epsilon::from_f64(self.epsilon_start);
        let decay = match self.schedule {
            ScheduleKind::Host => return Ok(None),
            ScheduleKind::OnTarget => Decay::Linear { start, share: self.decay as f32 },
            ScheduleKind::OnTargetExp => match self.tau {
                Some(tau) => Decay::Exponential { start, tau: tau as f32 },
                None => return Err(ConfigError::NoTau),
            },
        };
        let fixed = <DefaultFixed as QValue>::from_f64;
        Schedule::new(
            self.episodes,
            decay,
            fixed(self.alpha),
            fixed(self.alpha_end),
            fixed(self.gamma),
            self.exploration(),
        )
        .map(Some)
        .map_err(|e| match e {
            // In range as an f64, out of it as the target's f32.
            ScheduleError::Tau => ConfigError::Range {
                key: "tau",
                value: self.tau.map_or("none".into(), |t| t.to_string()),
                range: Range::Positive,
            },
            other => ConfigError::Schedule(other),
        })
    }

    /// Epsilon in `episode` (0-based) of the host's f64 schedule ([`ScheduleKind::Host`]).
    pub fn epsilon(&self, episode: u32) -> Epsilon {
        let end = self.decay * f64::from(self.episodes);
        let e = f64::from(episode);
        if e >= end {
            Epsilon::ZERO
        } else {
            Epsilon::from_f64(self.epsilon_start * (1.0 - e / end))
        }
    }

    /// Learning rate in `episode` (0-based) of the host's f64 schedule.
    pub fn alpha_at(&self, episode: u32) -> f64 {
        let span = f64::from(self.episodes.saturating_sub(1).max(1));
        let t = (f64::from(episode) / span).min(1.0);
        self.alpha + (self.alpha_end - self.alpha) * t
    }

    /// The settings of training episode `episode` (0-based): the one place the schedules are
    /// read, by training, the SIL twin of `pil` and the formats report alike.
    pub fn episode(&self, episode: u32) -> EpisodePlan {
        // A configuration that fails here fails `validate` first, before any episode runs.
        if let Ok(Some(schedule)) = self.schedule() {
            return EpisodePlan {
                // I8F24 to f64 is exact, so `params()` gives these bits back.
                alpha: schedule.alpha(episode).to_f64(),
                gamma: self.gamma,
                epsilon: schedule.epsilon(episode),
                exploration: schedule.exploration(),
            };
        }
        EpisodePlan {
            alpha: self.alpha_at(episode),
            gamma: self.gamma,
            epsilon: self.epsilon(episode),
            exploration: self.exploration(),
        }
    }
}
