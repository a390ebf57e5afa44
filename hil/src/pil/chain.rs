//! The local controller distributed over a chain of targets, as a soft
//! peristaltic robot or a gut model would wire it: each target (a QEMU
//! instance of `fw-greedy-local`, or any frame-speaking process) owns a
//! segment of consecutive rings and decides only their muscles. What a node
//! sees reaches [`REACH`] rings each way, so a target also needs the
//! neurons of the [`REACH`] rings past each end of its segment: its
//! neighbours' boundary neurons, and nothing else. Here the host carries
//! them (it plays the bus between the targets): target `i` is set up for a
//! tube of its own rings plus the two halos, gets those rings' fire and side
//! bits every step, and answers with their muscles, of which the host keeps
//! its own rings'. A node's row depends only on the neurons in its reach and
//! each neuron's own dwell, so the chain must act exactly as one controller
//! on the whole tube: every step is compared with SIL bit for bit.

use super::client::{Client, WireError};
use super::setup::{connect, holds, Started};
use super::{against_sil, Difference, EpisodeReport, Mode, Options, PilError};
use crate::learn::driver::Learner;
use crate::learn::EpisodePlan;
use crate::sil::BusController;
use controller::{ActuatorWord, SensorWord, Step, Topology, REACH};
use plant::Oesophagus;
use serde::Serialize;
use std::time::Instant;

/// One target of the chain.
#[derive(Clone, Debug, Serialize)]
pub struct Segment {
    /// The first ring it owns.
    pub first_ring: u32,
    /// Rings it owns (decides).
    pub rings: u32,
    /// The tube it is set up for: its rings and the boundary rings each side.
    pub tube_rings: u32,
    /// What runs it.
    pub controller: String,
}

/// `peristalsis pil --chain N --json`.
#[derive(Clone, Debug, Serialize)]
pub struct ChainReport {
    /// The targets, in ring order.
    pub segments: Vec<Segment>,
    /// Boundary neurons each target gets from each neighbour per step ([`REACH`] unless a
    /// negative control asked for fewer).
    pub boundary_neurons: u32,
    /// Final dz of every episode, in order.
    pub final_dz: Vec<f64>,
    /// Per episode, beside SIL's on the whole tube.
    pub episodes: Vec<EpisodeReport>,
    /// The chain's actuator words and the bolus trajectory bit-identical to one SIL controller.
    pub identical_to_sil: bool,
    /// The first difference, if any.
    pub first_difference: Option<Difference>,
    /// Control steps in the loop.
    pub steps: u64,
    /// Wall time of the whole run (s).
    pub wall_seconds: f64,
}

/// Why a chain cannot run.
#[derive(Debug, thiserror::Error)]
pub enum ChainError {
    /// Only the greedy local controller is split into segments.
    #[error("--chain: needs a local table in greedy mode (--mode greedy --table a local q_table.json); a central table or a learning run is one controller")]
    NotLocalGreedy,
    /// More boundary neurons than a node's reach, which would change nothing.
    #[error("--chain-boundary {0}: must be 0 to {REACH} (a node's reach)")]
    Boundary(u32),
    /// More targets than rings, or none.
    #[error("--chain {segments}: must be 1 to {rings} (each target owns at least one of the tube's {rings} rings)")]
    Segments {
        /// Asked for.
        segments: u32,
        /// The tube's rings.
        rings: u32,
    },
}

/// The targets in ring order, and the tube's rings.
struct Chain {
    links: Vec<(Client, Segment)>,
    rings: u32,
    /// Boundary rings each side of a segment.
    boundary: u32,
    steps: u32,
}

impl Chain {
    /// `segment`'s sensor word: rings `first - boundary .. first + rings + boundary` of the tube
    /// (periodic), with their fire and side bits.
    fn word_for(&self, sensor: &SensorWord, segment: &Segment) -> SensorWord {
        let mut word = SensorWord::NONE;
        for j in 0..segment.tube_rings {
            let ring = (segment.first_ring + self.rings - self.boundary + j) % self.rings;
            if let Some(side) = sensor.side_of(ring) {
                word.set(j, side);
            }
        }
        word
    }
}

impl Learner for Chain {
    fn begin(&mut self, _episode: u32, plan: Option<EpisodePlan>) -> Result<(), WireError> {
        self.links.iter_mut().try_for_each(|(wire, _)| wire.start(plan.as_ref()))
    }
}

impl BusController for Chain {
    type Error = WireError;

    fn step(&mut self, sensor: &SensorWord, _reward: f64) -> Result<Step, WireError> {
        let mut actuator = ActuatorWord::RELAXED;
        for i in 0..self.links.len() {
            let word = self.word_for(sensor, &self.links[i].1);
            let (wire, segment) = &mut self.links[i];
            let answer = wire.step(word, 0.0, false, None)?.actuator;
            for j in 0..segment.rings {
                if answer.contracts(j + self.boundary) {
                    actuator.set(segment.first_ring + j);
                }
            }
        }
        self.steps += 1;
        Ok(Step::nodes(actuator, false))
    }
}

/// `options`' greedy local table run by `segments` targets of `options.via` on `start`'s tube,
/// each owning `rings / segments` rings (rounded down at each boundary), against one SIL
/// controller on the whole tube. `boundary`: the neurons each target gets from each neighbour,
/// [`REACH`] for the controller itself; fewer is the negative control (the segments then
/// differ from the whole at their ends).
pub fn run_chain(
    start: &Oesophagus,
    options: &Options,
    segments: u32,
    boundary: u32,
) -> Result<ChainReport, PilError> {
    let clock = Instant::now();
    let rings = start.scene().rings;
    if options.mode != Mode::Greedy {
        return Err(ChainError::NotLocalGreedy.into());
    }
    if boundary > REACH {
        return Err(ChainError::Boundary(boundary).into());
    }
    if segments == 0 || segments > rings {
        return Err(ChainError::Segments { segments, rings }.into());
    }
    let mut whole = holds(options, rings)?;
    if whole.topology != Topology::Local {
        return Err(ChainError::NotLocalGreedy.into());
    }
    let (mut links, mut processes) = (Vec::new(), Vec::new());
    for i in 0..segments {
        let (first, end) = (i * rings / segments, (i + 1) * rings / segments);
        let tube_rings = end - first + 2 * boundary;
        let Started { wire, qemu, name, .. } = connect(options, &holds(options, tube_rings)?)?;
        processes.push(qemu);
        let segment = Segment { first_ring: first, rings: end - first, tube_rings, controller: name };
        links.push((wire, segment));
    }
    let mut chain = Chain { links, rings, boundary, steps: 0 };
    let (episodes, first_difference) =
        against_sil(start, &options.config, options.episodes, |_| false, &mut chain, &mut whole.twin)?;
    let Chain { links, steps, .. } = chain;
    let mut report_segments = Vec::new();
    for (mut wire, segment) in links {
        let (_, answered) = wire.finish_run()?;
        if answered != steps {
            return Err(PilError::StepCount { answered, sent: steps });
        }
        wire.close()?;
        report_segments.push(segment);
    }
    drop(processes);
    Ok(ChainReport {
        segments: report_segments,
        boundary_neurons: boundary,
        final_dz: episodes.iter().map(|e| e.final_dz).collect(),
        identical_to_sil: first_difference.is_none(),
        episodes,
        first_difference,
        steps: u64::from(steps),
        wall_seconds: clock.elapsed().as_secs_f64(),
    })
}
