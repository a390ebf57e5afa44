//! The one Q-learning rule, for every value type:
//! `Q(s,a) += alpha [r + gamma max_a' Q(s',a') - Q(s,a)]`.

use crate::settings::Params;
use crate::table::{Action, QTable};
use crate::value::QValue;

impl<V: QValue, const S: usize, const N: usize> QTable<V, S, N> {
    /// One Bellman update of `Q(state, action)` after reward `reward` led to
    /// `next`. The max over `next` is read before the write, so `next ==
    /// state` is the textbook update. Fixed types saturate at every
    /// operation and round each product to nearest, so the result is within
    /// one LSB of the exact rule applied to the stored numbers. Returns the
    /// new value, `None` (table unchanged) if a row is out of range.
    pub fn update(
        &mut self,
        state: usize,
        action: impl Action,
        reward: V,
        next: usize,
        params: &Params<V>,
    ) -> Option<V> {
        let next_max = self.max_value(next)?;
        self.update_toward(state, action, reward.add(params.gamma.mul(next_max)), params.alpha)
    }

    /// Moves `Q(state, action)` a share `alpha` of the way to `target`:
    /// `Q += alpha (target - Q)`, the step every rule ends with (the one-step
    /// rule's target is `r + gamma max Q(next)`, a segment's its discounted
    /// sum plus the discounted next value). Returns the new value, `None`
    /// (table unchanged) if the row is out of range.
    pub fn update_toward(&mut self, state: usize, action: impl Action, target: V, alpha: V) -> Option<V> {
        let old = self.value(state, action)?;
        let new = old.add(alpha.mul(target.sub(old)));
        self.set(state, action, new)?;
        Some(new)
    }
}

/// The learning rate of [`crate::Rate::Visits`] for an entry updated
/// `visited` times before: `max(alpha, C/(C+n))` (one 32-bit division on
/// target; on the M0, a table for n < 256). The central and the local
/// learner count their entries, this is their one rate.
pub(crate) fn visit_rate<V: QValue>(alpha: V, visited: u16) -> V {
    let c = crate::settings::VISIT_HALF_LIFE;
    let own = V::ratio(c, u32::from(c) + u32::from(visited));
    if own > alpha {
        own
    } else {
        alpha
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::value::{I4F12, I8F24};
    use crate::window::Window;

    fn w(i: usize) -> Window {
        Window::from_index(i).unwrap()
    }

    /// Sets `Q(state, action)` through the rule itself: with alpha = 1 and
    /// gamma = 0 one update stores the reward.
    fn put<V: QValue, const S: usize>(t: &mut QTable<V, S>, state: usize, action: Window, v: V) {
        let p = Params { alpha: V::from_f64(1.0), gamma: V::ZERO };
        t.update(state, action, v, 0, &p).unwrap();
    }

    #[test]
    fn f64_update_is_the_formula() {
        let mut t = QTable::<f64, 3>::new();
        put(&mut t, 0, w(3), 0.5);
        put(&mut t, 1, w(7), 1.0);
        put(&mut t, 1, w(8), -2.0);
        let p = Params::from_f64(0.8, 0.9);
        let got = t.update(0, w(3), 0.01, 1, &p).unwrap();
        let want = 0.5 + 0.8 * (0.01 + 0.9 * 1.0 - 0.5);
        assert!((got - want).abs() < 1e-15, "{got} vs {want}");
        assert_eq!(t.value(0, w(3)), Some(got));
        // Self-transition: the max over the row is read before the write.
        let got = t.update(1, w(7), -0.02, 1, &p).unwrap();
        let want = 1.0 + 0.8 * (-0.02 + 0.9 * 1.0 - 1.0);
        assert!((got - want).abs() < 1e-15);
        assert_eq!(t.update(3, w(0), 0.0, 0, &p), None);
        assert_eq!(t.update(0, w(0), 0.0, 3, &p), None);
    }

    /// The exact rule evaluated in f64 on the fixed numbers actually stored.
    fn exact<V: QValue>(q: V, r: V, next_max: V, p: &Params<V>) -> f64 {
        let (a, g) = (p.alpha.to_f64(), p.gamma.to_f64());
        q.to_f64() + a * (r.to_f64() + g * next_max.to_f64() - q.to_f64())
    }

    fn fixed_update_within_one_lsb<V: QValue>(lsb: f64, cases: &[(f64, f64, f64, f64, f64)]) {
        for &(q0, r, next, alpha, gamma) in cases {
            let mut t = QTable::<V, 2>::new();
            put(&mut t, 0, w(1), V::from_f64(q0));
            put(&mut t, 1, w(4), V::from_f64(next));
            let p = Params::<V>::from_f64(alpha, gamma);
            let (q, rr, m) = (t.value(0, w(1)).unwrap(), V::from_f64(r), t.max_value(1).unwrap());
            let want = exact(q, rr, m, &p);
            let got = t.update(0, w(1), rr, 1, &p).unwrap().to_f64();
            assert!((got - want).abs() <= lsb, "q0 {q0} r {r}: got {got}, exact {want}, lsb {lsb}");
        }
    }

    #[test]
    fn fixed_update_is_the_formula_within_one_lsb() {
        let cases = [
            (0.5, 0.01, 1.0, 0.8, 0.9),
            (0.0, 1e-4, 0.0, 0.1, 0.99),
            (-0.3, -0.04, 0.25, 0.8, 0.9),
            (4.5, 0.05, 4.9, 0.1, 0.99),
            (0.123456, 0.0321, -0.777, 0.3, 0.95),
        ];
        fixed_update_within_one_lsb::<I8F24>(I8F24::DELTA.to_num(), &cases);
        fixed_update_within_one_lsb::<I4F12>(I4F12::DELTA.to_num(), &cases);
        // Hand-checked bits: 0.5 + 0.8 (0.01 + 0.9 - 0.5) = 0.828.
        let mut t = QTable::<I8F24, 2>::new();
        put(&mut t, 0, w(1), I8F24::from_num(0.5));
        put(&mut t, 1, w(4), I8F24::ONE);
        let got = t.update(0, w(1), I8F24::from_num(0.01), 1, &Params::from_f64(0.8, 0.9)).unwrap();
        assert!((got.to_num::<f64>() - 0.828).abs() < 3.0 * I8F24::DELTA.to_num::<f64>());
    }

    #[test]
    fn fixed_update_saturates_at_the_range_ends() {
        let p = Params::<I8F24>::from_f64(0.8, 0.99);
        let mut t = QTable::<I8F24, 1>::new();
        for _ in 0..100 {
            t.update(0, w(2), I8F24::MAX, 0, &p).unwrap();
        }
        assert_eq!(t.value(0, w(2)), Some(I8F24::MAX), "climbs to MAX, never wraps negative");
        assert_eq!(t.greedy(0), Some(w(2)));
        // Q = MAX, then reward MIN with gamma 0: `r - Q` would be -256, so it
        // saturates at MIN and the result is MAX + 0.8 MIN ~ 25.6, not a wrap.
        let p0 = Params::<I8F24>::from_f64(0.8, 0.0);
        let got = t.update(0, w(2), I8F24::MIN, 0, &p0).unwrap();
        assert_eq!(got, QValue::add(I8F24::MAX, QValue::mul(p0.alpha, I8F24::MIN)));
        assert!(got > I8F24::from_num(25) && got < I8F24::from_num(26));
        let mut t = QTable::<I4F12, 1>::new();
        let p = Params::<I4F12>::from_f64(1.0, 0.0);
        t.update(0, w(0), I4F12::MIN, 0, &p).unwrap();
        t.update(0, w(0), I4F12::MIN, 0, &p).unwrap();
        assert_eq!(t.value(0, w(0)), Some(I4F12::MIN));
        assert_eq!(t.greedy(0), Some(w(1)));
    }
}
