//! The Q-table and its greedy cache.
//!
//! Besides the `S x N` values (N = 32 windows for the central controller, 2
//! muscle states for a local node), the table keeps the greedy action of every
//! row, so a greedy step and the `max_a' Q(s', a')` of an update are one
//! lookup instead of an argmax over the row. The cache is kept exact: it
//! always equals the full argmax, ties going to the lowest action index.

use crate::value::QValue;
use crate::window::Window;
use fixed::types::extra::{LeEqU16, LeEqU32};
use fixed::{FixedI16, FixedI32};

/// Actions per row of a central table: the 2^M windows.
pub const ACTIONS: usize = Window::COUNT;

/// An action a table row holds a value for: its column. The central
/// controller's [`Window`], a local node's [`crate::Muscle`].
pub trait Action: Copy {
    /// The column, `0 .. N`.
    fn index(self) -> usize;
}

impl Action for Window {
    fn index(self) -> usize {
        Window::index(self)
    }
}

/// A bare column, for code that walks a row by index.
#[cfg(any(feature = "learning", test))]
#[derive(Clone, Copy)]
struct Column(usize);

#[cfg(any(feature = "learning", test))]
impl Action for Column {
    fn index(self) -> usize {
        self.0
    }
}

/// Q-values for `S` rows (states) of `N` actions each (32 windows unless
/// said), plus the greedy action of every row.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct QTable<V, const S: usize, const N: usize = ACTIONS> {
    q: [[V; N]; S],
    best: [u8; S],
}

impl<V: QValue, const S: usize> QTable<V, S> {
    /// The greedy window of row `state` (lowest index among equal maxima).
    pub fn greedy(&self, state: usize) -> Option<Window> {
        self.greedy_index(state).and_then(Window::from_index)
    }
}

impl<V: QValue, const S: usize, const N: usize> QTable<V, S, N> {
    /// All values zero (so every row's greedy window is index 0, "00000").
    pub const fn new() -> Self {
        QTable { q: [[V::ZERO; N]; S], best: [0; S] }
    }

    /// A table holding `values`, with its greedy cache computed.
    pub fn from_values(values: [[V; N]; S]) -> Self {
        let mut table = QTable { q: values, best: [0; S] };
        for state in 0..S {
            table.rescan(state);
        }
        table
    }

    /// Sets every value to zero in place (as [`QTable::new`], without a
    /// temporary table: on a microcontroller the table is most of its RAM).
    pub fn clear(&mut self) {
        for row in self.q.iter_mut() {
            row.fill(V::ZERO);
        }
        self.best.fill(0);
    }

    /// The greedy action's column of row `state` (lowest among equal maxima).
    pub fn greedy_index(&self, state: usize) -> Option<usize> {
        self.best.get(state).map(|&a| usize::from(a))
    }

    /// The greedy action index of every row (for const code that cannot
    /// call [`QTable::greedy`]).
    pub(crate) const fn greedy_indices(&self) -> &[u8; S] {
        &self.best
    }

    /// `max_a Q(state, a)`, read through the cache.
    pub fn max_value(&self, state: usize) -> Option<V> {
        let best = usize::from(*self.best.get(state)?);
        self.q.get(state)?.get(best).copied()
    }

    /// `Q(state, action)`.
    pub fn value(&self, state: usize, action: impl Action) -> Option<V> {
        self.q.get(state)?.get(action.index()).copied()
    }

    /// All `N` values of row `state`, by action index.
    pub fn row(&self, state: usize) -> Option<&[V; N]> {
        self.q.get(state)
    }

    /// The raw bits of `Q(state, action)`, as an exported table stores them.
    pub fn bits(&self, state: usize, action: impl Action) -> Option<V::Bits> {
        self.value(state, action).map(QValue::to_bits)
    }

    /// `Q(state, action)` as `f64`, for JSON export and comparisons.
    pub fn value_f64(&self, state: usize, action: impl Action) -> Option<f64> {
        self.value(state, action).map(QValue::to_f64)
    }

    /// Stores `Q(state, action) = value` and keeps the greedy cache exact.
    /// Only a drop of the current best's value costs a rescan of the row.
    #[cfg(any(feature = "learning", test))]
    pub(crate) fn set(&mut self, state: usize, action: impl Action, value: V) -> Option<()> {
        let row = self.q.get_mut(state)?;
        let best = self.best.get_mut(state)?;
        let a = action.index();
        let slot = row.get_mut(a)?;
        let old = *slot;
        *slot = value;
        let b = usize::from(*best);
        if a == b {
            if value < old {
                self.rescan(state);
            }
        } else {
            let best_value = *row.get(b)?;
            if value > best_value || (value == best_value && a < b) {
                // `a` < N <= 256 (a row's columns are counted in a byte).
                *best = a as u8;
            }
        }
        Some(())
    }

    /// Makes `action` the greedy action of `state`: its value and the greedy one's change places,
    /// and a tie with a lower column is broken one step up ([`QValue::next_up`]). The row keeps
    /// its values otherwise. `false` (the row unchanged after the swap) if `action` cannot lead:
    /// past the row's columns, or tied with a lower column at the top of the range.
    #[cfg(any(feature = "learning", test))]
    pub fn promote(&mut self, state: usize, column: usize) -> bool {
        let (Some(greedy), a) = (self.greedy_index(state), column) else { return false };
        let (Some(best), Some(value)) = (self.value(state, Column(greedy)), self.value(state, Column(a)))
        else {
            return false;
        };
        if a == greedy {
            return true;
        }
        // The old greedy takes the lower value first, so the row's best is never lowered.
        let _ = self.set(state, Column(greedy), value);
        let _ = self.set(state, Column(a), best);
        if self.greedy_index(state) != Some(a) {
            let _ = self.set(state, Column(a), best.next_up());
        }
        self.greedy_index(state) == Some(a)
    }

    /// Recomputes the greedy action of `state` by a full argmax.
    fn rescan(&mut self, state: usize) {
        if let (Some(row), Some(best)) = (self.q.get(state), self.best.get_mut(state)) {
            *best = argmax(row);
        }
    }
}

impl<V: QValue, const S: usize, const N: usize> Default for QTable<V, S, N> {
    fn default() -> Self {
        Self::new()
    }
}

/// The lowest index of the largest value: the runtime argmax of every
/// table (the `const` constructors below apply the same rule to raw bits).
fn argmax<V: QValue, const N: usize>(row: &[V; N]) -> u8 {
    let Some(&first) = row.first() else { return 0 };
    let mut best = 0u8;
    let mut best_value = first;
    for (a, &v) in (0u8..).zip(row.iter()) {
        if v > best_value {
            (best, best_value) = raise(a, v);
        }
    }
    best
}

/// A new maximum in [`argmax`]: out of line and cold, so the scan compiles
/// to a compare and a branch per value (8 instructions on a Cortex-M0)
/// instead of two conditional moves (12); a rescan happens on every drop of
/// a row's best value, so that is ~130 instructions less each time.
#[cold]
#[inline(never)]
fn raise<V>(a: u8, v: V) -> (u8, V) {
    (a, v)
}

/// `const` constructors from raw bits, for an exported `q_table.rs`
/// (`pub const Q_BITS: [[i32; 32]; 21]`) compiled into firmware.
macro_rules! impl_from_bits {
    ($Fixed:ident, $Le:ident, $bits:ty, $name:ident) => {
        impl<Frac: $Le, const S: usize, const N: usize> QTable<$Fixed<Frac>, S, N> {
            /// The table with these raw values, greedy cache included,
            /// evaluable at compile time: `const T: QTable<I8F24, 21> =
            /// QTable::from_bits(&Q_BITS);` (`from_bits_i16` for the
            /// 16-bit formats, e.g. I4F12).
            pub const fn $name(bits: &[[$bits; N]; S]) -> Self {
                let mut q = [[$Fixed::<Frac>::ZERO; N]; S];
                let mut best = [0u8; S];
                let mut rows_in: &[[$bits; N]] = bits;
                let mut rows_out: &mut [[$Fixed<Frac>; N]] = &mut q;
                let mut best_out: &mut [u8] = &mut best;
                while let ([row_in, rest_in @ ..], [row_out, rest_out @ ..], [b, rest_b @ ..]) =
                    (rows_in, rows_out, best_out)
                {
                    let mut vals_in: &[$bits] = row_in;
                    let mut vals_out: &mut [$Fixed<Frac>] = row_out;
                    let mut a = 0u8;
                    let mut best_bits = <$bits>::MIN;
                    while let ([v, more_in @ ..], [slot, more_out @ ..]) = (vals_in, vals_out) {
                        *slot = $Fixed::from_bits(*v);
                        if a == 0 || *v > best_bits {
                            *b = a;
                            best_bits = *v;
                        }
                        a += 1;
                        vals_in = more_in;
                        vals_out = more_out;
                    }
                    rows_in = rest_in;
                    rows_out = rest_out;
                    best_out = rest_b;
                }
                QTable { q, best }
            }
        }
    };
}

impl_from_bits!(FixedI32, LeEqU32, i32, from_bits);
impl_from_bits!(FixedI16, LeEqU16, i16, from_bits_i16);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::value::I8F24;

    fn w(i: usize) -> Window {
        Window::from_index(i).unwrap()
    }

    #[test]
    fn const_table_from_bits_finds_greedy_windows() {
        const BITS: [[i32; ACTIONS]; 3] = {
            let mut bits = [[0i32; ACTIONS]; 3];
            bits[0][3] = 100; // HUMAN "11000"
            bits[1][7] = 5;
            bits[1][9] = 5; // tie: lowest index wins
            bits[2] = [-1; ACTIONS];
            bits
        };
        const T: QTable<I8F24, 3> = QTable::from_bits(&BITS);
        assert_eq!(T.greedy(0), Some(Window::HUMAN));
        assert_eq!(T.greedy(1), Some(w(7)));
        assert_eq!(T.greedy(2), Some(w(0)));
        assert_eq!(T.greedy(3), None);
        assert_eq!(T.bits(1, w(9)), Some(5));
        assert_eq!(T.value_f64(0, Window::HUMAN), Some(100.0 / 16_777_216.0));
        assert_eq!(T, QTable::from_values(T.q));
    }

    /// Promoting swaps the two values (the row's others untouched), breaks a tie with a lower
    /// column one LSB up, and refuses a column past the row or a tie it cannot break.
    #[test]
    fn promote_swaps_and_breaks_ties() {
        let v = I8F24::from_f64;
        let mut t: QTable<I8F24, 2> = QTable::new();
        for (a, x) in [(3, 2.0), (5, 1.0), (9, 0.5)] {
            t.set(0, w(a), v(x));
        }
        assert!(t.promote(0, 9));
        assert_eq!(
            (t.greedy(0), t.value(0, w(9)), t.value(0, w(3))),
            (Some(w(9)), Some(v(2.0)), Some(v(0.5)))
        );
        assert_eq!(t.value(0, w(5)), Some(v(1.0)));
        assert!(t.promote(0, 9), "already greedy");
        // Row 1: all zero, so column 4 ties column 0 and is lifted one LSB.
        assert!(t.promote(1, 4));
        assert_eq!((t.greedy(1), t.bits(1, w(4)), t.bits(1, w(0))), (Some(w(4)), Some(1), Some(0)));
        assert!(!t.promote(1, ACTIONS) && !t.promote(2, 0));
        let mut top: QTable<I8F24, 1> = QTable::from_values([[I8F24::MAX; ACTIONS]]);
        assert!(!top.promote(0, 1), "a tie at the top of the range cannot be broken");
        let mut f: QTable<f64, 1> = QTable::new();
        assert!(f.promote(0, 31) && f.greedy(0) == Some(w(31)) && f.value(0, w(31)) > Some(0.0));
    }

    #[test]
    fn cache_follows_rises_and_drops() {
        let mut t = QTable::<f64, 2>::new();
        t.set(0, w(5), 1.0).unwrap();
        assert_eq!(t.greedy(0), Some(w(5)));
        t.set(0, w(2), 1.0).unwrap();
        assert_eq!(t.greedy(0), Some(w(2)), "equal value at lower index takes over");
        t.set(0, w(9), 1.0).unwrap();
        assert_eq!(t.greedy(0), Some(w(2)), "equal value at higher index does not");
        t.set(0, w(2), -1.0).unwrap();
        assert_eq!(t.greedy(0), Some(w(5)), "drop of the best rescans");
        assert_eq!(t.max_value(0), Some(1.0));
        assert_eq!(t.set(2, w(0), 1.0), None);
        assert_eq!(t.greedy(1), Some(w(0)));
    }
}
