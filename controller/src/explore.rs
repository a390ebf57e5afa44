//! Epsilon-greedy exploration without floats: one `u32` draw per decision.

use crate::settings::Epsilon;
use crate::window::Window;
use rand_core::RngCore;

/// Epsilon-greedy: one draw; its high 16 bits decide whether to explore and
/// its low 5 bits pick the random window. One draw per decision, explore or
/// not, keeps two learners on one seed in step.
pub(crate) fn choose<R: RngCore + ?Sized>(greedy: Window, epsilon: Epsilon, rng: &mut R) -> (Window, bool) {
    let draw = rng.next_u32();
    if (draw >> 16) < epsilon.bits() {
        let index = (draw as usize) % Window::COUNT;
        (Window::from_index(index).unwrap_or(greedy), true)
    } else {
        (greedy, false)
    }
}
