//! The neuromorphic peristalsis controller.
//!
//! `no_std`, no allocator: everything here must run on a Cortex-M without an
//! FPU. The controller only ever sees [`SensorWord`]s (which ring fires) and,
//! while learning, the reward; it answers with an [`ActuatorWord`] (which
//! rings contract). Those two words are the whole bus between plant and
//! controller.
#![no_std]
#![forbid(unsafe_code)]

mod bus;
mod window;

pub use bus::{ActuatorWord, SensorWord, MAX_RINGS};
pub use window::{Window, WindowParseError, WINDOW_LEN};
