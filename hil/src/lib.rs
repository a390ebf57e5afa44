//! Software-in-the-loop harness: the plant and a controller, coupled only
//! through the bus words.

pub mod budget;
pub mod export;
pub mod fuzz;
pub mod harness;
pub mod learner;
pub mod output;
pub mod picture;
pub mod pil;
pub mod plots;
pub mod policy;
pub mod progress;
pub mod report;
pub mod serve;
pub mod study;
pub mod sweep;
pub mod train;
pub mod trajectory;
pub mod verify;
pub mod vtk;

pub use harness::{run_episode, BusController, EpisodeSummary, Moment};
pub use policy::FixedPolicy;
