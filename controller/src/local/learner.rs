//! The learning local controller (`learning` feature): every node's
//! decisions update the one shared table through the one rule
//! ([`QTable::update_toward`]). A step's decisions are taken together: every
//! node's reward first, then the new decisions (one draw says whether the
//! step explores, then one per exploring node), then the updates, in ring order.
//!
//! The reward is the one the bus carries (the scene's bolus step), the same
//! for every node, as a neuromodulator reaches every ring: the controller
//! knows no bolus, only neurons, so it cannot tell which bolus a node
//! touches. A node decides when a neuron fires in its reach; under the
//! segment rules it holds its decision while its row stays and is updated
//! once when the row changes (its reward summed with the discount meanwhile),
//! under the one-step rule every step. A node whose reach empties (the bolus
//! moved on) bootstraps from a neighbour that still sees a firing neuron: the
//! reward is the tube's, so every node's values estimate the same return, and
//! the node that pushed the bolus away is not credited with a tube at rest.
//! No node decides in "none", whose values stay 0.

use super::reach::{wrap, Reach};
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

impl NodeRule {
    /// The rule of `exploration`; `None` for one that holds random windows (a central notion).
    const fn of(exploration: Exploration) -> Option<NodeRule> {
        match exploration {
            Exploration::PerStep => Some(NodeRule::OneStep),
            Exploration::Segments(bootstrap, rate) => Some(NodeRule::Segments(bootstrap, rate)),
            Exploration::HoldWhileRingFires | Exploration::HoldFor(_) => None,
        }
    }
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
    /// Updates so far of each (row, muscle), saturating: `Rate::Visits`'s counts.
    visits: [[u16; 2]; S],
    actuator: ActuatorWord,
    /// Whether the last step's decisions explored.
    explored: bool,
}

/// Where a step's decisions come from.
enum Choice<'a, R: ?Sized> {
    /// Epsilon-greedy for the whole step (one draw), then one draw per exploring decision.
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
        let rule = NodeRule::of(exploration)?;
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
            explored: false,
        })
    }

    /// The same learner with every (row, muscle) entry counted as updated `n`
    /// times already: a warm start's prior for [`crate::Rate::Visits`], as
    /// [`crate::Controller::with_prior_visits`].
    pub fn with_prior_visits(mut self, n: u16) -> Self {
        self.visits = [[n; 2]; S];
        self
    }

    /// Starts afresh, in place (a firmware's `Setup`: the learner is most of
    /// its RAM): `space`'s tube, `table`, no visits, the rule of
    /// `exploration`. `false` (nothing changed) where [`NodeLearner::new`]
    /// gives `None`.
    pub fn renew(&mut self, space: NodeSpace, table: &QTable<V, S, 2>, exploration: Exploration) -> bool {
        let Some(rule) = NodeRule::of(exploration) else { return false };
        if space.count() > S || !self.reach.retube(space) {
            return false;
        }
        self.table = *table;
        self.rule = rule;
        self.visits = [[0; 2]; S];
        self.reset();
        true
    }

    /// Updates from now on by the rule of `exploration`; `false` (nothing
    /// changed) for one that holds random windows.
    pub fn set_exploration(&mut self, exploration: Exploration) -> bool {
        let Some(rule) = NodeRule::of(exploration) else { return false };
        self.rule = rule;
        true
    }

    /// Whether the last step's decisions were exploring draws.
    pub const fn explored(&self) -> bool {
        self.explored
    }

    /// The shared table.
    pub fn table(&self) -> &QTable<V, S, 2> {
        &self.table
    }

    /// The node space.
    pub const fn space(&self) -> &NodeSpace {
        self.reach.space()
    }

    /// Updates so far of row `row`'s decisions (both muscles, each count saturating at `u16::MAX`).
    pub fn updates(&self, row: usize) -> u32 {
        self.visits.get(row).map_or(0, |&[relax, contract]| u32::from(relax) + u32::from(contract))
    }

    /// Starts an episode: forgets every dwell and every open decision (the table stays).
    pub fn reset(&mut self) {
        self.reach.reset();
        self.explored = false;
        self.open = [0; BUS_WORDS];
        self.open_words = 0;
        self.actuator = ActuatorWord::RELAXED;
    }

    /// One learning step: `reward` (the bus's, for the step since the last
    /// call; ignored on an episode's first) reaches every open decision,
    /// then every node whose row changed decides (one `u32` says whether the
    /// step explores, then one per exploring node) and the decisions that
    /// end are updated.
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
        self.explored = false;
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
            if let Some(mut d) = self.decisions.get(node as usize).copied() {
                accrue(&mut d, reward, params);
                let next = self.next_value(node, Bootstrap::Max, (&[0; BUS_WORDS], &[0; BUS_WORDS]));
                self.close(d, next, params);
            }
        }
        self.reset();
    }

    fn greedy(&self, row: usize) -> Muscle {
        self.table.greedy_muscle(row).unwrap_or_default()
    }

    /// Updates decision `d` toward `sum + discount * next`.
    fn close(&mut self, d: Decision<V>, next: V, params: &Params<V>) {
        let row = usize::from(d.row);
        let target = d.sum.add(d.discount.mul(next));
        let slot = self.visits.get_mut(row).and_then(|r| r.get_mut(d.muscle as usize));
        let visited = slot.map_or(0, |n| {
            let before = *n;
            *n = n.saturating_add(1);
            before
        });
        let alpha = match self.rule {
            NodeRule::Segments(_, Rate::Visits) => crate::rule::visit_rate(params.alpha, visited),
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
        // The step's decisions are taken together: first every node's reward and hold, then (the
        // one-step rule) the updates, the new decisions, and (the segment rules, whose SARSA
        // target is the next decision) the updates.
        let (mut closing, mut deciding) = ([0u32; BUS_WORDS], [0u32; BUS_WORDS]);
        for node in set_bits(visit.get(..words).unwrap_or(&[])) {
            let row = self.reach.row(node);
            if has(&previous, node) {
                if let Some(d) = self.decisions.get_mut(node as usize) {
                    accrue(d, reward, params);
                    let d = *d;
                    if matches!(self.rule, NodeRule::Segments(..)) && usize::from(d.row) == row {
                        self.keep(node, d);
                        continue;
                    }
                    // It stays in `decisions` until it is updated, before the new one is kept.
                    mark(&mut closing, node);
                }
            }
            if row != none {
                mark(&mut deciding, node);
            }
        }
        let mut chosen = [0u32; BUS_WORDS];
        if self.rule == NodeRule::OneStep {
            self.close_all(&closing, words, params, (&[0; BUS_WORDS], &chosen));
        }
        // One draw per step that takes decisions says whether they explore: the nodes explore
        // together, as one window does (a node alone trying its muscle among greedy neighbours
        // learns what the others' noise hides).
        let deciding_any = deciding.iter().take(words).any(|&w| w != 0);
        let exploring = match &mut choice {
            Choice::Explore(epsilon, rng) if deciding_any => choose_index(*epsilon, 1, *rng).is_some(),
            _ => false,
        };
        self.explored = exploring;
        for node in set_bits(deciding.get(..words).unwrap_or(&[])) {
            let row = self.reach.row(node);
            if self.decide(node, row, exploring, &mut choice).contracts() {
                mark(&mut chosen, node);
            }
        }
        if self.rule != NodeRule::OneStep {
            self.close_all(&closing, words, params, (&deciding, &chosen));
        }
        for node in set_bits(deciding.get(..words).unwrap_or(&[])) {
            // Rows are below count() <= MAX_NODE_ROWS (497): they fit a u16.
            let row = self.reach.row(node) as u16;
            let muscle = Muscle::from_bool(has(&chosen, node));
            self.keep(node, Decision { row, muscle, sum: V::ZERO, discount: V::ONE });
        }
        for node in set_bits(self.open.get(..self.open_words).unwrap_or(&[])) {
            if self.decisions.get(node as usize).is_some_and(|d| d.muscle.contracts()) {
                self.actuator.set(node);
            }
        }
        &self.actuator
    }

    /// Updates every decision of `closing` (a plane of `words` words; each still in `decisions`)
    /// from what its node sees now; `taken` are this step's new decisions, not yet kept: the
    /// nodes that decided and, of those, the ones that contract.
    fn close_all(&mut self, closing: &[u32; BUS_WORDS], words: usize, params: &Params<V>, taken: Taken<'_>) {
        for node in set_bits(closing.get(..words).unwrap_or(&[])) {
            if let Some(d) = self.decisions.get(node as usize).copied() {
                let next = self.next_value(node, self.bootstrap(), taken);
                self.close(d, next, params);
            }
        }
    }

    /// Node `m`'s open decision's muscle: this step's new one if it decided (`taken`), else the
    /// one it keeps; `None` without one.
    fn open_muscle(&self, m: u32, (decided, contract): Taken<'_>) -> Option<Muscle> {
        if has(decided, m) {
            return Some(Muscle::from_bool(has(contract, m)));
        }
        self.decisions.get(m as usize).filter(|_| has(&self.open, m)).map(|d| d.muscle)
    }

    /// What the segment rules bootstrap from (the one-step rule: the best value).
    fn bootstrap(&self) -> Bootstrap {
        match self.rule {
            NodeRule::Segments(bootstrap, _) => bootstrap,
            NodeRule::OneStep => Bootstrap::Max,
        }
    }

    /// The value a closing decision of node `node` bootstraps from: its row's (SARSA: its open
    /// decision's) value now. A node whose reach has emptied hands over to a neighbour that still
    /// sees a firing neuron (ring + 1, else ring - 1): the reward is the tube's, so any node's
    /// value estimates the same return, and a node that leaves the bolus behind it is not
    /// credited with the return of a tube at rest (0) for having moved it. Nothing firing near
    /// either: 0.
    fn next_value(&self, node: u32, bootstrap: Bootstrap, taken: Taken<'_>) -> V {
        let rings = self.space().rings();
        let none = self.space().none_index();
        for m in [node, wrap(node, 1, rings), wrap(node, -1, rings)] {
            let row = self.reach.row(m);
            if row == none {
                continue;
            }
            let value = match (bootstrap, self.open_muscle(m, taken)) {
                (Bootstrap::Sarsa, Some(muscle)) => self.table.value(row, muscle),
                _ => self.table.max_value(row),
            };
            return value.unwrap_or(V::ZERO);
        }
        V::ZERO
    }

    /// Node `node`'s decision in row `row`: its own random muscle (one draw) on an exploring
    /// step, else its greedy one; a follower's from the acting learner's word.
    fn decide<G: RngCore + ?Sized>(
        &mut self,
        node: u32,
        row: usize,
        exploring: bool,
        choice: &mut Choice<'_, G>,
    ) -> Muscle {
        match choice {
            Choice::Follow(actuator) => Muscle::from_bool(actuator.contracts(node)),
            Choice::Explore(_, rng) if exploring => Muscle::from_bool(rng.next_u32() & 1 == 1),
            Choice::Explore(..) => self.greedy(row),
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

/// A step's new decisions before they are kept: the nodes that decided, and those that contract.
type Taken<'a> = (&'a [u32; BUS_WORDS], &'a [u32; BUS_WORDS]);

/// Whether node `node` is in `plane`.
fn has(plane: &[u32; BUS_WORDS], node: u32) -> bool {
    plane.get((node / 32) as usize).is_some_and(|w| (w >> (node % 32)) & 1 == 1)
}

/// Puts node `node` in `plane`.
fn mark(plane: &mut [u32; BUS_WORDS], node: u32) {
    if let Some(w) = plane.get_mut((node / 32) as usize) {
        *w |= 1 << (node % 32);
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
