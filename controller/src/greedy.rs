//! The inference-only controller: one greedy window per table row, no
//! Q-values. What a flashed firmware needs to run a trained policy.

use crate::bus::{ActuatorWord, SensorWord};
use crate::controller::Step;
use crate::state::{RowRule, StateSpace, MAX_DWELL_BUCKETS};
use crate::table::{QTable, ACTIONS};
use crate::value::{QValue, I8F24};
use crate::window::{Window, WINDOW_LEN};

/// No ring fired on the previous step.
const NO_RING: u32 = u32::MAX;

/// A greedy policy over `S` rows: acts exactly as
/// [`crate::Controller::greedy_step`] on the table it was made from,
/// holding `S` bytes instead of `S x 32` values.
///
/// The step is cut to a few dozen instructions: the dwell bucket is kept
/// up to date by a countdown to the next edge (dwell grows by one per step
/// on the same ring, and edges are strictly increasing from 2, so every
/// edge is met exactly once, before the dwell could saturate), the row is
/// one multiply-add and the window is placed with 32-bit shifts, and while
/// the same ring fires in the same bucket (most steps) the step is the last
/// one again, remembered. Equivalence with the controller is tested on every state space shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct GreedyPolicy<const S: usize> {
    space: StateSpace,
    windows: [Window; S],
    rings: u32,
    mask: u32,
    /// Ring, bucket and side to row: the space's rule.
    rule: RowRule,
    /// Steps from one edge to the next: `gaps[0] = e0 - 1`, `gaps[k] =
    /// e_k - e_(k-1)`, then 0 (no further edge).
    gaps: [u16; MAX_DWELL_BUCKETS],
    // Tracking: the ring that fired last step, its bucket, steps to the next edge.
    ring: u32,
    bucket: u32,
    countdown: u32,
    /// The last step while `ring` fires, and the side rows it was offset by:
    /// while ring, bucket and side stay, so do its row, window and actuator
    /// word, and the step is this one again.
    last: Step,
    last_side: u32,
    /// The step of "none" (no ring, or a word that does not fit).
    none: Step,
}

/// The greedy window of every row of a table of raw I8F24 bits (e.g. an
/// exported `Q_BITS`), at compile time: the lowest index of each row's
/// largest value, as [`QTable::greedy`] picks it. A `const` of the result
/// keeps none of the bits in flash.
pub const fn greedy_windows<const S: usize>(bits: &[[i32; ACTIONS]; S]) -> [Window; S] {
    // The table's own const constructor finds the greedy actions (one argmax
    // for every table); only the windows survive into the result.
    let table = QTable::<I8F24, S>::from_bits(bits);
    let mut windows = [Window::HUMAN; S];
    let mut best: &[u8] = table.greedy_indices();
    let mut out: &mut [Window] = &mut windows;
    while let ([a, rest_best @ ..], [slot, rest_out @ ..]) = (best, out) {
        *slot = match Window::from_index(*a as usize) {
            Some(w) => w,
            None => Window::HUMAN,
        };
        best = rest_best;
        out = rest_out;
    }
    windows
}

impl<const S: usize> GreedyPolicy<S> {
    /// The policy with these greedy windows (row order); `None` if the
    /// space has more rows than `S`.
    pub fn from_windows(space: StateSpace, windows: [Window; S]) -> Option<Self> {
        if space.count() > S {
            return None;
        }
        let mut gaps = [0u16; MAX_DWELL_BUCKETS];
        let mut previous = 1u16;
        for (gap, &edge) in gaps.iter_mut().zip(space.edges()) {
            // Edges are strictly increasing from 2 (StateSpace checks).
            *gap = edge.saturating_sub(previous);
            previous = edge;
        }
        let rings = space.rings();
        let none_state = space.none_index();
        let none = Step {
            state: none_state,
            window: windows.get(none_state).copied().unwrap_or_default(),
            actuator: ActuatorWord::RELAXED,
            explored: false,
        };
        Some(GreedyPolicy {
            space,
            windows,
            rings,
            mask: if rings >= 32 { u32::MAX } else { u32::MAX >> (32 - rings) },
            rule: RowRule::new(&space),
            gaps,
            ring: NO_RING,
            bucket: 0,
            countdown: 0,
            last: none,
            last_side: 0,
            none,
        })
    }

    /// The greedy policy of a table of raw I8F24 bits ([`greedy_windows`]).
    pub fn from_bits(space: StateSpace, bits: &[[i32; ACTIONS]; S]) -> Option<Self> {
        GreedyPolicy::from_windows(space, greedy_windows(bits))
    }

    /// The greedy policy of `table` (rows beyond `S` are ignored).
    pub fn from_table<V: QValue, const T: usize>(space: StateSpace, table: &QTable<V, T>) -> Option<Self> {
        let mut windows = [Window::default(); S];
        for (s, w) in windows.iter_mut().enumerate() {
            *w = table.greedy(s).unwrap_or_default();
        }
        GreedyPolicy::from_windows(space, windows)
    }

    /// The state space.
    pub const fn space(&self) -> &StateSpace {
        &self.space
    }

    /// The greedy window of row `state`.
    pub fn window(&self, state: usize) -> Option<Window> {
        self.windows.get(state).copied()
    }

    /// The windows of the space's rows, in row order.
    pub fn windows(&self) -> &[Window] {
        self.windows.get(..self.space.count()).unwrap_or(&self.windows)
    }

    /// Starts an episode: forgets the dwell history.
    pub fn reset(&mut self) {
        self.ring = NO_RING;
    }

    /// The window of row `state`, which the tracking keeps below
    /// `space.count() <= S`. For a power-of-two `S` (the default space's 4
    /// rows) the index is masked to `S - 1`, the identity on every row, so
    /// the lookup needs no bound check (2 instructions a step on a Cortex-M3).
    #[inline(always)]
    fn row_window(&self, state: usize) -> Window {
        let index = if S.is_power_of_two() { state & (S - 1) } else { state };
        self.windows.get(index).copied().unwrap_or_default()
    }

    /// One greedy step: the step, held in the policy (a step's actuator word
    /// is a few hundred bytes: it is placed where it lies, not returned by value).
    #[inline(always)]
    pub fn step(&mut self, sensor: &SensorWord) -> &Step {
        let (fire, ahead) = sensor.low();
        if sensor.used_words() <= 1 && fire & fire.wrapping_sub(1) == 0 {
            // No bit or one bit among rings 0..32 (every word of the paper's
            // tube): its lowest bit is the ring, 32 when no ring fires, which
            // the bound check catches as "none" on a tube of up to 32 rings
            // (a wider one needs the word count to tell).
            let ring = if sensor.used_words() == 1 { fire.trailing_zeros() } else { u32::MAX };
            self.step_ring(ring, self.rule.offset(ahead != 0))
        } else {
            self.step_wide(sensor)
        }
    }

    /// A word of several firing rings ("none" to a central space) or of
    /// one ring past ring 31. Out of line, so the one-word path keeps its registers.
    #[cold]
    #[inline(never)]
    fn step_wide(&mut self, sensor: &SensorWord) -> &Step {
        match sensor.one_on(self.rings) {
            Some((ring, ahead)) => self.step_ring(ring, self.rule.offset(ahead)),
            None => self.step_ring(u32::MAX, 0),
        }
    }

    /// The step for firing ring `ring` (>= `rings`: none), `side` rows on
    /// from its dwell row ([`RowRule::offset`] of the word's side). While the
    /// same ring fires in the same bucket and on the same side, the step is
    /// the last one (no row, window or actuator word to compute).
    #[inline(always)]
    fn step_ring(&mut self, ring: u32, side: u32) -> &Step {
        if ring >= self.rings {
            // No ring, or a word that does not fit the tube (a bus fault): "none".
            self.ring = NO_RING;
            return &self.none;
        }
        if ring != self.ring {
            // Dwell 1: bucket 0 (every edge is at least 2).
            self.ring = ring;
            self.bucket = 0;
            self.countdown = u32::from(self.gaps[0]);
        } else if self.countdown == 0 || self.count_down() {
            // Same ring, same bucket: the same step, unless the side changed.
            if side == self.last_side {
                return &self.last;
            }
        } else {
            self.bucket += 1;
            // At most 7 edges, so bucket <= 7 indexes the 8 gaps.
            self.countdown = self.gaps.get(self.bucket as usize & 7).map_or(0, |&g| u32::from(g));
        }
        self.last_side = side;
        self.place(ring, side);
        &self.last
    }

    /// The actuator word of `window` around `ring` on a tube of under 5 or
    /// over 32 rings, out of line: its word on the stack stays out of the
    /// one-word path's frame.
    #[cold]
    #[inline(never)]
    fn place_wide(&mut self, ring: u32, window: Window) {
        self.last.actuator = window.around(Some(ring), self.rings);
    }

    /// One step nearer the next edge; false when it is reached.
    #[inline(always)]
    fn count_down(&mut self) -> bool {
        self.countdown -= 1;
        self.countdown != 0
    }

    /// The step of ring `ring` firing in the current bucket, placed into
    /// `last`: its row, the row's window and that window placed around the
    /// ring (only the actuator word's words in use are rewritten).
    #[inline(always)]
    fn place(&mut self, ring: u32, side: u32) {
        let state = self.rule.row(ring, self.bucket, side);
        let window = self.row_window(state);
        self.last.state = state;
        self.last.window = window;
        if self.rings < WINDOW_LEN || self.rings > 32 {
            self.place_wide(ring, window);
        } else {
            // a_{i-2} on ring i - 2 (mod rings); the bits past the last ring
            // wrap to ring 0 (`Window::actuate` in 32-bit shifts). The wrap
            // shift is 32 only for rings = 32 and start = 0, where it wraps
            // to a shift of 0 and ORs the word onto itself: still exact.
            let start = if ring >= 2 { ring - 2 } else { ring + self.rings - 2 };
            let w = window.index() as u32;
            self.last.actuator.set_low(((w << start) | w.wrapping_shr(self.rings - start)) & self.mask);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bus::{SensorWord, Side};
    use crate::controller::Controller;
    use crate::value::I8F24;

    #[test]
    fn acts_as_the_controller_on_the_same_table() {
        const BITS: [[i32; ACTIONS]; 4] = {
            let mut b = [[0i32; ACTIONS]; 4];
            b[0][3] = 7;
            b[1][17] = 9;
            b[1][18] = 9;
            b[2] = [-4; ACTIONS];
            b[3][30] = 1;
            b
        };
        let space = StateSpace::shared(20, &[2, 8]).unwrap();
        const W: [Window; 4] = greedy_windows(&BITS);
        let mut p = GreedyPolicy::from_windows(space, W).unwrap();
        let mut c = Controller::<I8F24, 4>::new(space, QTable::from_bits(&BITS)).unwrap();
        assert_eq!(GreedyPolicy::from_table(space, c.table()), Some(p));
        let mut x = 12345u32;
        for _ in 0..2000 {
            x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
            let r = (x >> 16) % 23;
            let sensor = SensorWord::firing(r).unwrap_or(SensorWord::NONE);
            assert_eq!(*p.step(&sensor), c.greedy_step(sensor));
        }
        assert_eq!(p.windows().len(), 4);
        assert!(GreedyPolicy::<3>::from_bits(space, &[[0; ACTIONS]; 3]).is_none());
    }

    /// Every shape of state space, many ring counts, random tables and
    /// sensor streams with long dwells: the step equals the controller's.
    #[test]
    fn equals_the_controller_on_every_space_shape() {
        let mut x = 0x2545_F491_4F6C_DD1Du64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let edge_sets: [&[u16]; 5] = [&[], &[2], &[2, 8], &[3, 4, 9], &[2, 3, 4, 5, 6, 7, 65535]];
        for rings in [1, 2, 4, 5, 6, 19, 20, 27, 28, 31, 32, 33, 64, 100, 1024] {
            for edges in edge_sets {
                for kind in ["dwell", "shared", "side"] {
                    let space = match kind {
                        "dwell" if rings > crate::MAX_TABLE_RINGS => continue,
                        "dwell" => StateSpace::dwell(rings, edges),
                        "shared" => StateSpace::shared(rings, edges),
                        _ if rings < 3 => continue,
                        _ => StateSpace::shared_side(rings, edges),
                    }
                    .unwrap();
                    const ROWS: usize = crate::MAX_STATES;
                    let mut bits = [[0i32; ACTIONS]; ROWS];
                    for row in bits.iter_mut() {
                        for v in row.iter_mut() {
                            *v = (next() % 7) as i32 - 3;
                        }
                    }
                    let table = QTable::<I8F24, ROWS>::from_bits(&bits);
                    let mut c = Controller::new(space, table).unwrap();
                    let mut p = GreedyPolicy::<ROWS>::from_bits(space, &bits).unwrap();
                    let mut ring = 0u32;
                    for _ in 0..3000 {
                        let r = next();
                        if r % 5 == 0 {
                            ring = (r >> 8) as u32 % (rings + 2); // rings, rings + 1: none
                        }
                        if r % 401 == 0 {
                            // A new episode now and then: the remembered step is forgotten too.
                            p.reset();
                            c.reset();
                        }
                        // Either side of the ring's centre, and now and then a word of
                        // two firing rings, or of a ring past this tube.
                        let side = if r & 0x100 == 0 { Side::Behind } else { Side::Ahead };
                        let sensor = match r % 11 {
                            0 => SensorWord::firing_side(ring, Side::Ahead, rings + 2),
                            1 => {
                                SensorWord::firing(ring).and_then(|w| w.and((ring + 1) % rings.max(1), side))
                            }
                            _ => SensorWord::firing_side(ring, side, rings.max(3)),
                        }
                        .or(SensorWord::firing(ring))
                        .unwrap_or(SensorWord::NONE);
                        assert_eq!(
                            *p.step(&sensor),
                            c.greedy_step(sensor),
                            "rings {rings} edges {edges:?} {kind} {sensor:?}"
                        );
                    }
                    if edges.last() != Some(&65535) {
                        continue;
                    }
                    // Saturated dwell at and past the last edge.
                    p.reset();
                    c.reset();
                    let sensor = SensorWord::firing(0).unwrap();
                    for _ in 0..70_000 {
                        assert_eq!(*p.step(&sensor), c.greedy_step(sensor));
                    }
                }
            }
        }
    }
}
