//! The learning local controller (`learning` feature): every node's
//! decisions update the one shared table through the one rule
//! ([`QTable::update_toward`]), in ring order, one after another.
//!
//! The reward is the one the bus carries (the scene's bolus step), the same
//! for every node, as a neuromodulator reaches every ring: the controller
//! knows no bolus, only neurons, so it cannot tell which bolus a node
//! touches. A node decides when a neuron fires in its reach; under the
//! segment rules it holds its decision while its row stays and is updated
//! once when the row changes (its reward summed with the discount meanwhile),
//! under the one-step rule every step. A node whose reach empties closes its
//! decision into "none", whose value stays 0 (no node decides there).

use super::reach::Reach;
use super::{Muscle, NodeSpace};
use crate::bus::{set_bits, ActuatorWord, SensorWord, BUS_WORDS};
use crate::explore::choose_index;
use crate::settings::{Bootstrap, Epsilon, Exploration, Params, Rate};
use crate::table::QTable;
use crate::value::QValue;
use rand_core::RngCore;

/// A node's open decision.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
struct Decision<V> {
    row: u16,
    muscle: Muscle,
    /// Sum of gamma^k r_k since it was taken.
    sum: V,
    /// gamma^k for the next reward.
    discount: V,
}

/// How a node's decisions are updated: the rule of an [`Exploration`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
enum NodeRule {
    /// Each decision is updated on the next step, from the next row's best value.
    OneStep,
    /// Held while the node's row stays, updated once when it changes.
    Segments(Bootstrap, Rate),
}

/// The one shared node table with every node's open decision, for a tube
/// of at most `R` rings.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct NodeLearner<V, const S: usize, const R: usize> {
    table: QTable<V, S, 2>,
    reach: Reach<R>,
    rule: NodeRule,
    decisions: [Decision<V>; R],
    /// Nodes with an open decision.
    open: [u32; BUS_WORDS],
    open_words: usize,
    /// Updates so far of each (row, muscle), for `Rate::Visits`.
    visits: [[u16; 2]; S],
    actuator: ActuatorWord,
}

/// Where a step's decisions come from.
enum Choice<'a, R: ?Sized> {
    /// Epsilon-greedy, one draw per decision.
    Explore(Epsilon, &'a mut R),
    /// The muscles of another learner's actuator word (a shadow learner).
    Follow(&'a ActuatorWord),
}

impl<V: QValue, const S: usize, const R: usize> NodeLearner<V, S, R> {
    /// A learner over `space` starting from `table`, updated by the rule of
    /// `exploration` (per step: the one-step rule; `Segments`: per node).
    /// `None` if the space has more rows than `S`, the tube more rings than
    /// `R`, or the exploration holds random windows (a central notion).
    pub fn new(space: NodeSpace, table: QTable<V, S, 2>, exploration: Exploration) -> Option<Self> {
        let rule = match exploration {
            Exploration::PerStep => NodeRule::OneStep,
            Exploration::Segments(bootstrap, rate) => NodeRule::Segments(bootstrap, rate),
            Exploration::HoldWhileRingFires | Exploration::HoldFor(_) => return None,
        };
        if space.count() > S {
            return None;
        }
        let closed = Decision { row: 0, muscle: Muscle::Relax, sum: V::ZERO, discount: V::ONE };
        Some(NodeLearner {
            table,
            reach: Reach::new(space)?,
            rule,
            decisions: [closed; R],
            open: [0; BUS_WORDS],
            open_words: 0,
            visits: [[0; 2]; S],
            actuator: ActuatorWord::RELAXED,
        })
    }

    /// The shared table.
    pub fn table(&self) -> &QTable<V, S, 2> {
        &self.table
    }

    /// The node space.
    pub const fn space(&self) -> &NodeSpace {
        self.reach.space()
    }

    /// Starts an episode: forgets every dwell and every open decision (the table stays).
    pub fn reset(&mut self) {
        self.reach.reset();
        self.open = [0; BUS_WORDS];
        self.open_words = 0;
        self.actuator = ActuatorWord::RELAXED;
    }

    /// One learning step: `reward` (the bus's, for the step since the last
    /// call; ignored on an episode's first) reaches every open decision,
    /// then every node in reach decides (epsilon-greedy, one `u32` per new
    /// decision) and the decisions that end are updated.
    pub fn learn_step<G: RngCore + ?Sized>(
        &mut self,
        sensor: &SensorWord,
        reward: V,
        params: &Params<V>,
        epsilon: Epsilon,
        rng: &mut G,
    ) -> &ActuatorWord {
        self.step_with(sensor, reward, params, Choice::Explore(epsilon, rng))
    }

    /// A learning step that takes each node's muscle from `actuator` (the
    /// acting learner's word for the same sensor word) instead of choosing:
    /// the f64 reference beside the fixed-point learner. Draws nothing.
    pub fn follow_step(
        &mut self,
        sensor: &SensorWord,
        reward: V,
        params: &Params<V>,
        actuator: &ActuatorWord,
    ) -> &ActuatorWord {
        self.step_with::<NoRng>(sensor, reward, params, Choice::Follow(actuator))
    }

    /// A greedy step: learns nothing, closes every open decision unscored.
    pub fn greedy_step(&mut self, sensor: &SensorWord) -> &ActuatorWord {
        self.open_words = 0;
        self.open = [0; BUS_WORDS];
        self.reach.observe(sensor);
        self.actuator.set_low(0);
        for node in set_bits(self.reach.near()) {
            let row = self.reach.row(node);
            if self.greedy(row).contracts() {
                self.actuator.set(node);
            }
        }
        &self.actuator
    }

    /// Ends an episode: the last reward reaches every open decision, which
    /// is updated from the best value of its node's row in `sensor` (the
    /// time limit is not terminal), then resets.
    pub fn end_episode(&mut self, sensor: &SensorWord, reward: V, params: &Params<V>) {
        self.reach.observe(sensor);
        let words = self.open_words;
        let open = self.open;
        for node in set_bits(open.get(..words).unwrap_or(&[])) {
            let row = self.reach.row(node);
            if let Some(mut d) = self.decisions.get(node as usize).copied() {
                accrue(&mut d, reward, params);
                let next = self.table.max_value(row).unwrap_or(V::ZERO);
                self.close(d, next, params);
            }
        }
        self.reset();
    }

    fn greedy(&self, row: usize) -> Muscle {
        self.table.greedy_index(row).and_then(Muscle::from_index).unwrap_or_default()
    }

    /// Updates decision `d` toward `sum + discount * next`.
    fn close(&mut self, d: Decision<V>, next: V, params: &Params<V>) {
        let row = usize::from(d.row);
        let target = d.sum.add(d.discount.mul(next));
        let alpha = match self.rule {
            NodeRule::Segments(_, Rate::Visits) => {
                match self.visits.get_mut(row).and_then(|r| r.get_mut(d.muscle as usize)) {
                    Some(n) => {
                        let visited = *n;
                        *n = n.saturating_add(1);
                        crate::rule::visit_rate(params.alpha, visited)
                    }
                    None => params.alpha,
                }
            }
            _ => params.alpha,
        };
        // Rows come from the reach, which stays below count() <= S.
        let _ = self.table.update_toward(row, d.muscle, target, alpha);
    }

    fn step_with<G: RngCore + ?Sized>(
        &mut self,
        sensor: &SensorWord,
        reward: V,
        params: &Params<V>,
        mut choice: Choice<'_, G>,
    ) -> &ActuatorWord {
        self.reach.observe(sensor);
        let none = self.space().none_index();
        let near = self.reach.near();
        let words = self.open_words.max(near.len());
        let mut visit = [0u32; BUS_WORDS];
        for (w, slot) in visit.iter_mut().enumerate().take(words) {
            *slot = self.open.get(w).copied().unwrap_or(0) | near.get(w).copied().unwrap_or(0);
        }
        let previous = self.open;
        self.open = [0; BUS_WORDS];
        self.open_words = 0;
        self.actuator.set_low(0);
        for node in set_bits(visit.get(..words).unwrap_or(&[])) {
            let row = self.reach.row(node);
            let was_open = previous.get((node / 32) as usize).is_some_and(|w| (w >> (node % 32)) & 1 == 1);
            let mut held = None;
            if was_open {
                if let Some(d) = self.decisions.get_mut(node as usize) {
                    accrue(d, reward, params);
                    held = Some(*d);
                }
            }
            let muscle = match (self.rule, held) {
                (NodeRule::Segments(..), Some(d)) if usize::from(d.row) == row => {
                    self.keep(node, d);
                    d.muscle
                }
                (rule, held) => {
                    if let (NodeRule::OneStep, Some(d)) = (rule, held) {
                        // The one-step rule: updated before this step's choice, as the central one.
                        let next = self.table.max_value(row).unwrap_or(V::ZERO);
                        self.close(d, next, params);
                    }
                    let muscle =
                        if row == none { Muscle::Relax } else { self.decide(node, row, &mut choice) };
                    if let (NodeRule::Segments(bootstrap, _), Some(d)) = (rule, held) {
                        let next = match bootstrap {
                            Bootstrap::Sarsa => self.table.value(row, muscle),
                            Bootstrap::Max => self.table.max_value(row),
                        };
                        self.close(d, next.unwrap_or(V::ZERO), params);
                    }
                    if row != none {
                        // Rows are below count() <= MAX_NODE_ROWS (241): they fit a u16.
                        let d = Decision { row: row as u16, muscle, sum: V::ZERO, discount: V::ONE };
                        self.keep(node, d);
                    }
                    muscle
                }
            };
            if muscle.contracts() {
                self.actuator.set(node);
            }
        }
        &self.actuator
    }

    /// Node `node`'s decision in row `row`.
    fn decide<G: RngCore + ?Sized>(&mut self, node: u32, row: usize, choice: &mut Choice<'_, G>) -> Muscle {
        match choice {
            Choice::Follow(actuator) => Muscle::from_bool(actuator.contracts(node)),
            Choice::Explore(epsilon, rng) => match choose_index(*epsilon, Muscle::COUNT, *rng) {
                Some(index) => Muscle::from_index(index).unwrap_or_default(),
                None => self.greedy(row),
            },
        }
    }

    /// `d` is node `node`'s open decision.
    fn keep(&mut self, node: u32, d: Decision<V>) {
        if let Some(slot) = self.decisions.get_mut(node as usize) {
            *slot = d;
        }
        let w = (node / 32) as usize;
        if let Some(bits) = self.open.get_mut(w) {
            *bits |= 1 << (node % 32);
            self.open_words = self.open_words.max(w + 1);
        }
    }
}

/// The reward of the step just ended joins decision `d`'s discounted sum.
fn accrue<V: QValue>(d: &mut Decision<V>, reward: V, params: &Params<V>) {
    d.sum = d.sum.add(d.discount.mul(reward));
    d.discount = d.discount.mul(params.gamma);
}

/// The follower draws nothing: a type for its unused RNG.
struct NoRng;

impl RngCore for NoRng {
    fn next_u32(&mut self) -> u32 {
        0
    }
    fn next_u64(&mut self) -> u64 {
        0
    }
    fn fill_bytes(&mut self, dest: &mut [u8]) {
        dest.fill(0);
    }
}
