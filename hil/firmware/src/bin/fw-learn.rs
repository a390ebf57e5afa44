//! Learning firmware: the controller's learning brain
//! ([`controller::frame::Learner`]: a `Session` of the fixed-point (I8F24)
//! Q-learner) with its Pcg32 exploration RNG, seeded and configured by frames
//! from the host.
#![no_std]
#![no_main]

use controller::StateSpace;
use cortex_m_rt::entry;
use peristalsis_firmware::{self_test, serve, Markers};
use rand_pcg::Pcg32;

/// Table rows this build holds: a shared-dwell state space of up to 7
/// buckets + "none" (the default scene has 4 rows; dwell edges 2, 8, 32
/// give 5 + 1). 8 x 32 x 4 = 1 KiB of Q-values; the paper's 21 rows and the
/// per-ring dwell spaces answer `DoesNotFit`.
const ROWS: usize = 8;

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

/// The learner: a `Session` renewed in place by each `Setup` (never moved:
/// the table is most of the RAM), its steps between the instruction-count
/// markers (`peristalsis pil` reports them, and each self-scheduled
/// `Begin`'s schedule computation as `schedule_instructions`).
type Learner = controller::frame::Learner<'static, Pcg32, Markers, ROWS>;

/// Built out of line into the caller's slot, once at boot (before the
/// stack is painted, so its temporaries do not count). A `Learner`, not
/// an `Option`: matching an `Option` in `main` kept a second copy of the
/// session (1.6 KB) in `main`'s frame for as long as it ran.
#[inline(never)]
fn learner() -> Learner {
    let Some(learner) = Learner::new(IDLE, None) else { panic!("the idle space's 2 rows fit the table") };
    learner
}

#[entry]
fn main() -> ! {
    let mut learner = learner();
    // The self-test (no host link) runs the zero table of the default scene's space
    // (20 rings, dwell edges 2, 8): every window ties, so only rows and actuator words are checked.
    serve(&mut learner, |brain| self_test(brain, SELF_TEST_SPACE, |_| None))
}
