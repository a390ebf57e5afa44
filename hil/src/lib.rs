//! Software-in-the-loop harness: the plant and a controller, coupled only
//! through the bus words.

pub mod harness;
pub mod picture;
pub mod policy;
pub mod trajectory;

pub use harness::{run_episode, BusController, EpisodeSummary};
pub use policy::FixedPolicy;
