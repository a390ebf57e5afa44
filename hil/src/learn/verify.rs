//! `peristalsis verify`: the fixed-point controller reproduces the f64
//! learner's policy.
//!
//! (1) The exported const table (its raw bits) picks the same window as the
//! f64 table in every state; states whose two best f64 values are closer
//! than one fixed-point step are listed (there, rounding alone may decide).
//! (2) Lockstep: the fixed learner decides (epsilon-greedy) and the f64
//! learner follows on the same transitions; the largest |Q difference| and
//! the share of states whose greedy windows agree, over training.

use crate::learn::{Lockstep, Tables};
use crate::table::state_names;
use controller::{Muscle, Window};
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

/// The exported fixed-point table against its f64 twin, row by row (either controller).
pub fn check_tables(tables: &Tables) -> TableCheck {
    match tables {
        Tables::Central(c) => {
            let windows: Vec<Window> = (0..Window::COUNT).filter_map(Window::from_index).collect();
            let rows = (0..c.space.count()).map(|s| Row {
                fixed: windows.iter().map(|&w| c.fixed.value_f64(s, w).unwrap_or(0.0)).collect(),
                float: windows.iter().map(|&w| c.float.value_f64(s, w).unwrap_or(0.0)).collect(),
                fixed_best: c.fixed.greedy(s).map(|w| w.to_string()).unwrap_or_default(),
                float_best: c.float.greedy(s).map(|w| w.to_string()).unwrap_or_default(),
            });
            check_rows(state_names(c.space), rows)
        }
        Tables::Local(l) => {
            let muscle = |m: Option<Muscle>| m.unwrap_or_default().name().to_string();
            let rows = (0..l.space.count()).map(|s| Row {
                fixed: Muscle::ALL.iter().map(|&m| l.fixed.value_f64(s, m).unwrap_or(0.0)).collect(),
                float: Muscle::ALL.iter().map(|&m| l.float.value_f64(s, m).unwrap_or(0.0)).collect(),
                fixed_best: muscle(l.fixed.greedy_muscle(s)),
                float_best: muscle(l.float.greedy_muscle(s)),
            });
            check_rows(crate::table::node_names(l.space), rows)
        }
    }
}

/// One row of both tables: values by action and the greedy action's name.
struct Row {
    fixed: Vec<f64>,
    float: Vec<f64>,
    fixed_best: String,
    float_best: String,
}

fn check_rows(names: Vec<String>, rows: impl Iterator<Item = Row>) -> TableCheck {
    let mut states = Vec::new();
    let mut max_q_difference = 0.0f64;
    for (name, row) in names.iter().zip(rows) {
        for (a, b) in row.fixed.iter().zip(&row.float) {
            max_q_difference = max_q_difference.max((a - b).abs());
        }
        let mut values = row.float.clone();
        values.sort_by(|a, b| b.total_cmp(a));
        let float_gap = match values.as_slice() {
            [a, b, ..] => a - b,
            _ => f64::INFINITY,
        };
        states.push(StateCheck {
            state: name.clone(),
            agree: row.fixed_best == row.float_best,
            fixed: row.fixed_best,
            float: row.float_best,
            float_gap,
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
        "(1) exported const table (I8F24 bits) vs f64 table: greedy action (window, or node muscle) agrees in {}/{} states; largest |Q difference| {:.3e} ({:.1} LSB)\n",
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
