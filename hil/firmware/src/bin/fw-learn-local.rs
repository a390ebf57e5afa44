//! Local learning firmware: a node in every ring on one shared fixed-point
//! (I8F24) node table ([`controller::frame::LocalLearner`]) with its Pcg32
//! exploration RNG, seeded and configured by frames from the host. Tubes of
//! 5 up to [`capacity::RINGS`] rings (`PERISTALSIS_RINGS` at build time).
#![no_std]
#![no_main]

use controller::{NodeSpace, StateSpace};
use cortex_m_rt::entry;
use peristalsis_firmware::{capacity, self_test_nodes, serve, Markers};
use rand_pcg::Pcg32;

/// Node rows this build holds: a node space of up to 2 dwell buckets with
/// sides (31 x 2 x 2 + "none"), the `local` configuration's (side:32).
const ROWS: usize = 125;

/// What the learner holds before the first `Setup`, and its self-test's
/// space: the `local` configuration's on the paper's 20 rings.
const IDLE: NodeSpace = match StateSpace::shared_side(20, &[32]) {
    Some(space) => match NodeSpace::new(space) {
        Some(nodes) => nodes,
        None => panic!("20 rings make a node space"),
    },
    None => panic!("20 rings with dwell edge 32 is a valid space"),
};

type Learner = controller::frame::LocalLearner<'static, Pcg32, Markers, ROWS, { capacity::RINGS }>;

/// Built out of line into the caller's slot, once at boot (see fw-learn).
#[inline(never)]
fn learner() -> Learner {
    let Some(learner) = Learner::new(IDLE, None) else { panic!("the idle space fits the build") };
    learner
}

#[entry]
fn main() -> ! {
    let mut learner = learner();
    // The self-test (no host link) runs the zero table: every row ties, so every node relaxes.
    serve(&mut learner, |brain| self_test_nodes(brain, IDLE, |_| controller::Muscle::Relax))
}
