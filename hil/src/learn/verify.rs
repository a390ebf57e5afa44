//! `peristalsis verify`: the fixed-point controller reproduces the f64
//! learner's policy.
//!
//! (1) The exported const table (its raw bits) picks the same window as the
//! f64 table in every state; states whose two best f64 values are closer
//! than one fixed-point step are listed (there, rounding alone may decide).
//! (2) Lockstep: the fixed learner decides (epsilon-greedy) and the f64
//! learner follows on the same transitions; the largest |Q difference| and
//! the share of states whose greedy windows agree, over training.

use crate::learn::{FixedTable, FloatTable, Lockstep};
use crate::table::state_names;
use controller::{StateSpace, Window};
use serde::Serialize;

/// One fixed-point step of the exported format (2^-24).
pub const LSB: f64 = 1.0 / (1u64 << crate::table::FRAC_BITS) as f64;

/// One state of check (1).
#[derive(Clone, Debug, Serialize)]
pub struct StateCheck {
    /// State name.
    pub state: String,
    /// Greedy window of the fixed (exported) table.
    pub fixed: String,
    /// Greedy window of the f64 table.
    pub float: String,
    /// Best minus second-best f64 value.
    pub float_gap: f64,
    /// Whether the two pick the same window.
    pub agree: bool,
}

/// Check (1) over all states.
#[derive(Clone, Debug, Serialize)]
pub struct TableCheck {
    /// Per state.
    pub states: Vec<StateCheck>,
    /// States whose greedy windows agree.
    pub agreeing: usize,
    /// States whose two best f64 values differ by less than one LSB.
    pub near_ties: Vec<String>,
    /// States that disagree.
    pub disagreeing: Vec<String>,
    /// Largest |Q_fixed - Q_float| over the table.
    pub max_q_difference: f64,
    /// One fixed-point step.
    pub lsb: f64,
}

/// Compares the greedy windows of `fixed` and `float` in every state of `space`.
pub fn check_tables(space: StateSpace, fixed: &FixedTable, float: &FloatTable) -> TableCheck {
    let names = state_names(space);
    let mut states = Vec::new();
    let mut max_q_difference = 0.0f64;
    for (s, name) in names.iter().enumerate() {
        let mut values: Vec<f64> =
            (0..Window::COUNT).filter_map(|a| float.value_f64(s, Window::from_index(a)?)).collect();
        for a in 0..Window::COUNT {
            if let Some(w) = Window::from_index(a) {
                let d = (fixed.value_f64(s, w).unwrap_or(0.0) - float.value_f64(s, w).unwrap_or(0.0)).abs();
                max_q_difference = max_q_difference.max(d);
            }
        }
        values.sort_by(|a, b| b.total_cmp(a));
        let float_gap = match values.as_slice() {
            [a, b, ..] => a - b,
            _ => f64::INFINITY,
        };
        let (fw, dw) = (fixed.greedy(s), float.greedy(s));
        states.push(StateCheck {
            state: name.clone(),
            fixed: fw.map(|w| w.to_string()).unwrap_or_default(),
            float: dw.map(|w| w.to_string()).unwrap_or_default(),
            float_gap,
            agree: fw == dw,
        });
    }
    TableCheck {
        agreeing: states.iter().filter(|s| s.agree).count(),
        near_ties: states.iter().filter(|s| s.float_gap < LSB).map(|s| s.state.clone()).collect(),
        disagreeing: states.iter().filter(|s| !s.agree).map(|s| s.state.clone()).collect(),
        states,
        max_q_difference,
        lsb: LSB,
    }
}

/// Text report of both checks.
pub fn report(check: &TableCheck, lockstep: &[Lockstep]) -> String {
    let mut out = format!(
        "(1) exported const table (I8F24 bits) vs f64 table: greedy window agrees in {}/{} states; largest |Q difference| {:.3e} ({:.1} LSB)\n",
        check.agreeing,
        check.states.len(),
        check.max_q_difference,
        check.max_q_difference / LSB
    );
    out += "    state              fixed  f64    f64 best - second\n";
    for s in &check.states {
        out += &format!(
            "    {:<18} {}  {}  {:.3e}{}\n",
            s.state,
            s.fixed,
            s.float,
            s.float_gap,
            if !s.agree {
                "  DIFFERENT"
            } else if s.float_gap < LSB {
                "  < 1 LSB"
            } else {
                ""
            }
        );
    }
    out += &format!(
        "    near ties (best two f64 values < 1 LSB = {:.2e} apart): {}\n",
        LSB,
        if check.near_ties.is_empty() {
            "no state".to_string()
        } else {
            check.near_ties.iter().map(|s| format!("\"{s}\"")).collect::<Vec<_>>().join(", ")
                + " (an unvisited row is all zeros: an exact tie)"
        }
    );
    out += "(2) lockstep (fixed learner decides, f64 learner follows the same transitions)\n";
    out += "    episode   max |Q_fixed - Q_f64|   greedy agree (all states)   (visited states)\n";
    for l in lockstep {
        out += &format!(
            "    {:>7}   {:.3e} ({:>6.1} LSB)    {:>6.1}%                     {:>6.1}% of {}\n",
            l.episode,
            l.max_q_difference,
            l.max_q_difference / LSB,
            100.0 * l.greedy_agreement,
            100.0 * l.visited_agreement,
            l.visited_states
        );
    }
    out
}
