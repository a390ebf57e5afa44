//! Epsilon-greedy exploration without floats: one `u32` draw per decision.

use crate::settings::Epsilon;
use crate::window::Window;
use rand_core::RngCore;

/// Epsilon-greedy: one draw; its high 16 bits decide whether to explore and
/// its low 5 bits pick the random window. One draw per decision, explore or
/// not, keeps two learners on one seed in step.
pub(crate) fn choose<R: RngCore + ?Sized>(greedy: Window, epsilon: Epsilon, rng: &mut R) -> (Window, bool) {
    match choose_index(epsilon, Window::COUNT, rng) {
        Some(index) => (Window::from_index(index).unwrap_or(greedy), true),
        None => (greedy, false),
    }
}

/// The epsilon-greedy draw of [`choose`] for a row of `count` actions: the
/// random action's index when exploring (the draw's low bits modulo
/// `count`), `None` to act greedily. One draw, either way.
pub(crate) fn choose_index<R: RngCore + ?Sized>(
    epsilon: Epsilon,
    count: usize,
    rng: &mut R,
) -> Option<usize> {
    let draw = rng.next_u32();
    ((draw >> 16) < epsilon.bits()).then(|| (draw as usize) % count.max(1))
}
