//! What a training run trains and ships: the central window table or the
//! local node table, each the fixed-point table with its f64 twin, and what
//! the evaluations ask of either (a greedy episode, the lockstep, the names).

use super::{greedy_dz, FixedTable, FloatTable, Lockstep, TrainError};
use crate::sil::{run_episode, BusController};
use controller::{
    DefaultFixed, Muscle, NodePolicy, NodeSpace, QTable, SensorWord, StateSpace, Step, Window, MAX_NODE_ROWS,
    MAX_RINGS,
};
use plant::{BlowUp, Oesophagus};
use std::collections::BTreeMap;

/// The fixed-point node table (every node of a local controller runs it).
pub type NodeFixed = QTable<DefaultFixed, MAX_NODE_ROWS, { Muscle::COUNT }>;
/// Its f64 twin.
pub type NodeFloat = QTable<f64, MAX_NODE_ROWS, { Muscle::COUNT }>;

/// The central controller's tables.
#[derive(Clone, Debug, PartialEq)]
pub struct Central {
    /// The rows.
    pub space: StateSpace,
    /// The fixed-point table (exported, run on target).
    pub fixed: Box<FixedTable>,
    /// The f64 reference trained in lockstep.
    pub float: Box<FloatTable>,
}

/// The local controller's tables: one node table for every ring.
#[derive(Clone, Debug, PartialEq)]
pub struct Local {
    /// The node rows (on the tube trained on; rows do not depend on it).
    pub space: NodeSpace,
    /// The fixed-point node table.
    pub fixed: Box<NodeFixed>,
    /// The f64 reference trained in lockstep.
    pub float: Box<NodeFloat>,
}

/// The tables of either controller.
#[derive(Clone, Debug, PartialEq)]
pub enum Tables {
    /// One table, a window around the firing neuron.
    Central(Central),
    /// A node in every ring.
    Local(Local),
}

impl Tables {
    /// Which controller runs these tables.
    pub fn kind(&self) -> super::ControllerKind {
        match self {
            Tables::Central(_) => super::ControllerKind::Central,
            Tables::Local(_) => super::ControllerKind::Local,
        }
    }

    /// What a `Setup` names for these tables: the state space (a local table's: the one its node
    /// rows come from) and the topology.
    pub fn setup(&self) -> (StateSpace, controller::Topology) {
        match self {
            Tables::Central(c) => (c.space, controller::Topology::Central),
            Tables::Local(l) => (*l.space.central(), controller::Topology::Local),
        }
    }

    /// The central tables, if these are.
    pub fn central(&self) -> Option<&Central> {
        match self {
            Tables::Central(c) => Some(c),
            Tables::Local(_) => None,
        }
    }

    /// The local tables, if these are.
    pub fn local(&self) -> Option<&Local> {
        match self {
            Tables::Local(l) => Some(l),
            Tables::Central(_) => None,
        }
    }

    /// Whether the fixed-point tables (what ships) are the same, rows and values.
    pub fn same_fixed(&self, other: &Tables) -> bool {
        match (self, other) {
            (Tables::Central(a), Tables::Central(b)) => a.space == b.space && a.fixed == b.fixed,
            (Tables::Local(a), Tables::Local(b)) => a.space == b.space && a.fixed == b.fixed,
            _ => false,
        }
    }

    /// Rows in use.
    pub fn rows(&self) -> usize {
        match self {
            Tables::Central(c) => c.space.count(),
            Tables::Local(l) => l.space.count(),
        }
    }

    /// Columns per row: the 32 windows, or a node's two muscles.
    pub fn actions(&self) -> usize {
        match self {
            Tables::Central(_) => Window::COUNT,
            Tables::Local(_) => Muscle::COUNT,
        }
    }

    /// The greedy column of every row in use, in the fixed-point table (what ships).
    pub fn greedy_columns(&self) -> Vec<usize> {
        let greedy = |row| match self {
            Tables::Central(c) => c.fixed.greedy_index(row),
            Tables::Local(l) => l.fixed.greedy_index(row),
        };
        (0..self.rows()).map(|row| greedy(row).unwrap_or_default()).collect()
    }

    /// Makes `column` the greedy action of `row` in the fixed-point table and its f64 twin alike
    /// ([`QTable::promote`]); `false` if either cannot.
    pub fn promote(&mut self, row: usize, column: usize) -> bool {
        match self {
            Tables::Central(c) => c.fixed.promote(row, column) & c.float.promote(row, column),
            Tables::Local(l) => l.fixed.promote(row, column) & l.float.promote(row, column),
        }
    }

    /// The dwell bucket of row `row` (0: the neuron has just started firing), `None` for a row
    /// without one ("none", or a space without dwell edges).
    pub fn dwell_bucket(&self, row: usize) -> Option<usize> {
        use controller::{NodeState, State};
        match self {
            Tables::Central(c) => match c.space.decode(row)? {
                State::RingDwell { bucket, .. }
                | State::Dwell { bucket }
                | State::DwellSide { bucket, .. } => Some(usize::from(bucket)),
                State::None | State::Ring(_) | State::AnyRing => None,
            },
            Tables::Local(l) => match l.space.decode(row)? {
                NodeState::Near { bucket, .. } if l.space.central().buckets() > 1 => {
                    Some(usize::from(bucket))
                }
                _ => None,
            },
        }
    }

    /// The name of column `column`: a window ("11000") or a muscle ("contract").
    pub fn action_name(&self, column: usize) -> String {
        match self {
            Tables::Central(_) => Window::from_index(column).map(|w| w.to_string()),
            Tables::Local(_) => Muscle::from_index(column).map(|m| m.name().to_string()),
        }
        .unwrap_or_default()
    }

    /// Final dz of one greedy episode of the fixed-point table from `start` (a local table on
    /// whatever tube `start` has).
    pub fn greedy_dz(&self, start: &Oesophagus) -> Result<f64, TrainError> {
        match self {
            Tables::Central(c) => greedy_dz(start, c.space, &c.fixed),
            Tables::Local(l) => {
                let mut plant = start.clone();
                let mut nodes = NodeGreedy::new(l.space, &l.fixed, start.scene().rings)?;
                Ok(run_episode(&mut plant, &mut nodes, |_| {})?.final_dz)
            }
        }
    }

    /// One greedy episode of the fixed-point table from `start`, `observe` seeing every moment
    /// (the map `train` draws).
    pub fn greedy_watched(
        &self,
        start: &Oesophagus,
        observe: impl FnMut(crate::sil::Moment<'_>),
    ) -> Result<(), TrainError> {
        let mut plant = start.clone();
        match self {
            Tables::Central(c) => {
                let mut greedy = super::Greedy::new(c.space, &c.fixed)
                    .ok_or(TrainError::SpaceTooLarge { rows: c.space.count() })?;
                run_episode(&mut plant, &mut greedy, observe)?;
            }
            Tables::Local(l) => {
                let mut nodes = NodeGreedy::new(l.space, &l.fixed, start.scene().rings)?;
                run_episode(&mut plant, &mut nodes, observe)?;
            }
        }
        Ok(())
    }

    /// The row names, in row order.
    pub fn state_names(&self) -> Vec<String> {
        match self {
            Tables::Central(c) => crate::table::state_names(c.space),
            Tables::Local(l) => crate::table::node_names(l.space),
        }
    }

    /// The greedy action per row name: a window ("11000") or a muscle ("contract").
    pub fn policy_map(&self) -> BTreeMap<String, String> {
        match self {
            Tables::Central(c) => crate::table::policy_map(c.space, &c.fixed),
            Tables::Local(l) => crate::table::node_names(l.space)
                .into_iter()
                .enumerate()
                .map(|(row, name)| (name, l.fixed.greedy_muscle(row).unwrap_or_default().name().to_string()))
                .collect(),
        }
    }

    /// The greedy policy as windows per central row name: a central table's own, or the five
    /// muscles of a local table's nodes around one firing neuron (the node with it at offset d
    /// gives window bit 2 - d), the central policy the nodes act as under `"max"` sensing.
    pub fn window_policy(&self) -> BTreeMap<String, String> {
        let Tables::Local(l) = self else { return self.policy_map() };
        let central = l.space.central();
        (0..central.none_index())
            .filter_map(|row| {
                let name = central.decode(row)?.to_string();
                let window: String = (0..controller::WINDOW_LEN)
                    .map(|bit| {
                        // Window bit `bit` is the node at offset d = 2 - bit: pattern bit 4 - bit.
                        let pattern = 1u32 << (controller::WINDOW_LEN - 1 - bit);
                        let side = if central.has_side() && row >= central.buckets() {
                            controller::Side::Ahead
                        } else {
                            controller::Side::Behind
                        };
                        let node = l.space.row(pattern, row % central.buckets(), side);
                        if node.and_then(|r| l.fixed.greedy_muscle(r)).is_some_and(Muscle::contracts) {
                            '1'
                        } else {
                            '0'
                        }
                    })
                    .collect();
                Some((name, window))
            })
            .collect()
    }

    /// The human rule's action in every row, as [`Tables::policy_map`] names them: the human
    /// window, or for a node whether the human window around a neuron of its reach covers it.
    pub fn human_policy(&self) -> Vec<String> {
        match self {
            Tables::Central(c) => vec![Window::HUMAN.to_string(); c.space.count()],
            Tables::Local(l) => {
                let human = [Window::HUMAN; controller::MAX_STATES];
                (0..l.space.count())
                    .map(|row| l.space.central_muscle(row, &human).unwrap_or_default().name().to_string())
                    .collect()
            }
        }
    }

    /// The row labels (the dwell range each covers), in row order.
    pub fn state_labels(&self) -> Vec<String> {
        match self {
            Tables::Central(c) => crate::table::state_labels(c.space),
            Tables::Local(l) => crate::table::node_labels(l.space),
        }
    }

    /// Largest Q difference and greedy agreement of the fixed and the f64 table (`visits`: per
    /// row, for the visited share).
    pub fn lockstep(&self, episode: u32, visits: &[u64]) -> Lockstep {
        match self {
            Tables::Central(c) => super::compare(episode, c.space, &c.fixed, &c.float, visits),
            Tables::Local(l) => {
                let pairs = (0..l.space.count()).map(|s| {
                    let d = Muscle::ALL.iter().fold(0.0f64, |d, &m| {
                        d.max(
                            (l.fixed.value_f64(s, m).unwrap_or(0.0) - l.float.value_f64(s, m).unwrap_or(0.0))
                                .abs(),
                        )
                    });
                    (d, l.fixed.greedy_index(s) == l.float.greedy_index(s))
                });
                Lockstep::of(episode, pairs, visits)
            }
        }
    }
}

/// A node table on the controller side of the bus, every node acting greedily.
pub struct NodeGreedy {
    policy: Box<NodePolicy<MAX_NODE_ROWS, { MAX_RINGS as usize }>>,
}

impl NodeGreedy {
    /// The greedy nodes of `table` (rows of `space`) on a tube of `rings` rings.
    pub fn new(space: NodeSpace, table: &NodeFixed, rings: u32) -> Result<NodeGreedy, TrainError> {
        let space = space.on(rings).ok_or(TrainError::LocalRings { rings })?;
        let policy = NodePolicy::from_table(space, table).ok_or(TrainError::LocalRings { rings })?;
        Ok(NodeGreedy { policy: Box::new(policy) })
    }

    /// The greedy nodes acting as the central `windows` would ([`NodePolicy::from_central`]).
    pub fn from_central(space: NodeSpace, windows: &[Window]) -> Option<NodeGreedy> {
        NodePolicy::from_central(space, windows).map(|p| NodeGreedy { policy: Box::new(p) })
    }
}

impl BusController for NodeGreedy {
    type Error = BlowUp;

    fn step(&mut self, sensor: &SensorWord, _reward: f64) -> Result<Step, BlowUp> {
        Ok(Step::nodes(*self.policy.step(sensor), false))
    }

    fn end(&mut self, _sensor: SensorWord, _reward: f64) -> Result<(), BlowUp> {
        self.policy.reset();
        Ok(())
    }
}
