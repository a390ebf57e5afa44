//! The neuromorphic peristalsis controller.
//!
//! `no_std`, no allocator: everything here must run on a Cortex-M without an
//! FPU. The controller only ever sees [`SensorWord`]s (which ring fires) and,
//! while learning, the reward; it answers with an [`ActuatorWord`] (which
//! rings contract). Those two words are the whole bus between plant and
//! controller.
//!
//! - [`QValue`]: the number a [`QTable`] holds; [`DefaultFixed`] (I8F24) on
//!   target, `f32`/`f64` as float references, all through one update rule.
//! - [`StateSpace`]: sensor word to table row (the paper's firing ring, or
//!   firing ring x dwell bucket), with a name and a label per row; the row
//!   rule is written once there, and [`Tracker`] follows it step by step.
//! - [`Controller`]: one step = sensor word (+ reward) in, actuator word out.
//! - `Session` (`learning`): a controller with its RNG and episode settings,
//!   start / step / end; what every learner (host, stdio, firmware) runs.
//! - [`Schedule`]: a learning run's epsilon and alpha per episode, computed
//!   on target in f32 (`micromath`'s `exp`), so a device needs no host to
//!   schedule it.
//! - [`frame`]: the bus over a byte stream, and the server both the
//!   firmware and `peristalsis controller --stdio` run.
//!
//! Features: `learning` (default) compiles whole modules: the update rule,
//! exploration, the controller's learning steps, `Session` and the
//! `rand_core` dependency; without it only the greedy lookup remains. The
//! learning settings ([`Epsilon`], [`Exploration`], [`Params`]) are plain
//! data every build can carry over the bus.
//! `defmt` derives `defmt::Format` for the public types.
#![no_std]
#![forbid(unsafe_code)]
#![deny(clippy::indexing_slicing, clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![cfg_attr(test, allow(clippy::indexing_slicing, clippy::unwrap_used, clippy::expect_used, clippy::panic))]

mod bus;
mod controller;
#[cfg(feature = "learning")]
mod explore;
pub mod frame;
mod greedy;
#[cfg(feature = "learning")]
mod learn;
mod local;
#[cfg(feature = "learning")]
mod rule;
mod schedule;
#[cfg(feature = "learning")]
mod session;
mod settings;
mod state;
mod table;
#[cfg(all(test, feature = "learning"))]
mod test_rng;
mod value;
mod visit_rate;
mod window;

pub use bus::{
    words_for, ActuatorWord, SensorWord, Side, BUS_WORDS, DEFAULT_BUS_RINGS, MAX_RINGS, SPACE_RINGS,
    WIRE_RINGS,
};
pub use controller::{Controller, Step};
pub use greedy::{greedy_windows, GreedyPolicy};
#[cfg(feature = "learning")]
pub use local::NodeLearner;
pub use local::{greedy_muscles, Muscle, NodePolicy, NodeSpace, NodeState, Topology, MAX_NODE_ROWS, REACH};
#[cfg(feature = "learning")]
pub use rand_core;
pub use schedule::{Decay, Schedule, ScheduleError};
#[cfg(feature = "learning")]
pub use session::Session;
pub use settings::{Bootstrap, Epsilon, Exploration, Params, Rate, Update, VISIT_HALF_LIFE};
pub use state::{
    DwellRange, Label, State, StateSpace, Tracker, MAX_DWELL_BUCKETS, MAX_STATES, MAX_TABLE_RINGS,
};
pub use table::{Action, QTable, ACTIONS};
pub use value::{DefaultFixed, QValue, I16F16, I4F12, I8F24};
pub use window::{Window, WindowParseError, WINDOW_LEN};

/// Rows of the paper's state space on a tube of `rings` rings: one per ring
/// plus "none" (21 for the default 20 rings), for sizing a table type.
pub const fn paper_states(rings: usize) -> usize {
    rings.saturating_add(1)
}
