//! The control loop: sensor word (and reward) in, actuator word out.

use crate::bus::{ActuatorWord, SensorWord};
use crate::state::{StateSpace, Tracker};
use crate::table::{QTable, ACTIONS};
use crate::value::QValue;
use crate::window::Window;

/// What one control step decided.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Step {
    /// The table row of this step's sensor word.
    pub state: usize,
    /// The window acted on.
    pub window: Window,
    /// The rings that contract during the next plant step.
    pub actuator: ActuatorWord,
    /// Whether the window was a random (exploring) draw.
    pub explored: bool,
}

impl Step {
    /// The `state` of a local controller's step: no one row decided it (each
    /// node has its own), so it names none (`u16::MAX`, as `Act` carries it).
    pub const NODES: usize = u16::MAX as usize;

    /// A local controller's step: its actuator word, whether it explored.
    pub const fn nodes(actuator: ActuatorWord, explored: bool) -> Step {
        Step { state: Step::NODES, window: Window::EMPTY, actuator, explored }
    }
}

/// A Q-table controller with `S` rows, of which its [`StateSpace`] uses
/// `space.count() <= S`.
///
/// Each step maps the sensor word to a row, picks a window and turns it
/// into the actuator word. While learning, it remembers the previous row
/// and window, so the reward that arrives with the next sensor word updates
/// them (one decision and one update per step, as in the paper).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Controller<V, const S: usize> {
    pub(crate) table: QTable<V, S>,
    pub(crate) tracker: Tracker,
    /// The row and window of the last decision, which the next reward
    /// credits (a learning build's `learn` module reads it).
    pub(crate) previous: Option<(usize, Window)>,
    /// The random window being held and the decisions it has left
    /// (`Exploration::HoldWhileRingFires` / `HoldFor`).
    pub(crate) held: Option<(Window, u16)>,
    /// The open segment of the segment rules (`Exploration::Segments`).
    pub(crate) segment: Option<Segment<V>>,
    /// Updates so far of each (row, window), for `Rate::Visits` (saturating;
    /// kept across episodes, cleared with the table).
    pub(crate) visits: [[u16; ACTIONS]; S],
    /// The last step, and what its actuator word was placed from, the
    /// tracker's ring and the window: a decision held on the same ring (most
    /// steps) keeps the same word.
    placed: Placed,
}

/// The last step, with the ring and window its actuator word was placed from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
struct Placed {
    ring: Option<u32>,
    window: Window,
    step: Step,
}

impl Placed {
    /// What [`Window::around`] gives for no ring: nothing contracts.
    const NONE: Placed = Placed {
        ring: None,
        window: Window::HUMAN,
        step: Step { state: 0, window: Window::HUMAN, actuator: ActuatorWord::RELAXED, explored: false },
    };
}

/// A decision held while its table row stays the same, with the discounted
/// sum of the rewards it has earned so far.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub(crate) struct Segment<V> {
    /// The row the decision was taken in.
    pub(crate) row: usize,
    /// The window decided.
    pub(crate) window: Window,
    /// Whether it was a random draw.
    pub(crate) explored: bool,
    /// Sum of gamma^k r_k over the segment's steps so far.
    pub(crate) sum: V,
    /// gamma^k for the next reward.
    pub(crate) discount: V,
    /// The learning rate its update will take.
    pub(crate) rate: crate::settings::Rate,
}

impl<V: QValue, const S: usize> Controller<V, S> {
    /// A controller over `space` acting on `table`; `None` if the space has
    /// more rows than the table.
    pub fn new(space: StateSpace, table: QTable<V, S>) -> Option<Self> {
        (space.count() <= S).then_some(Controller {
            table,
            tracker: Tracker::new(space),
            previous: None,
            held: None,
            segment: None,
            visits: [[0; ACTIONS]; S],
            placed: Placed::NONE,
        })
    }

    /// The same controller with every (row, window) entry counted as updated
    /// `n` times already: the prior of a warm start's table, so that under
    /// [`crate::Rate::Visits`] an entry's first update takes the rate
    /// `max(alpha, C/(C+n))` instead of the whole target (`n = 0`: a fresh
    /// controller's counts).
    pub fn with_prior_visits(mut self, n: u16) -> Self {
        self.visits = [[n; ACTIONS]; S];
        self
    }

    /// The update count of every (row, window) entry so far (saturating at
    /// `u16::MAX`): what [`Rate::Visits`](crate::Rate::Visits) reads, for a
    /// run that continues this one ([`Controller::with_visits`]).
    pub fn visits(&self) -> &[[u16; ACTIONS]; S] {
        &self.visits
    }

    /// The same controller with these update counts (a continued run's: its
    /// entries keep the rates they had reached).
    pub fn with_visits(mut self, visits: &[[u16; ACTIONS]; S]) -> Self {
        self.visits = *visits;
        self
    }

    /// Sets `Q(row, action) = value` and the entry's update count; `None`,
    /// nothing changed, for an entry outside the space.
    #[cfg(feature = "learning")]
    pub fn load(&mut self, row: usize, action: usize, value: V, visits: u16) -> Option<()> {
        let window = Window::from_index(action).filter(|_| row < self.tracker.space().count())?;
        *self.visits.get_mut(row)?.get_mut(action)? = visits;
        self.table.set(row, window, value)
    }

    /// Starts over in place on `space` with a zero table: what
    /// [`Controller::new`] with [`QTable::new`] makes, without building (and
    /// moving) a second table. False, and nothing changed, if the space has
    /// more rows than the table.
    pub fn renew(&mut self, space: StateSpace) -> bool {
        if space.count() > S {
            return false;
        }
        self.table.clear();
        self.tracker = Tracker::new(space);
        self.previous = None;
        self.held = None;
        self.segment = None;
        self.visits = [[0; ACTIONS]; S];
        self.placed = Placed::NONE;
        true
    }

    /// The Q-table (greedy windows, values, raw bits for export).
    pub fn table(&self) -> &QTable<V, S> {
        &self.table
    }

    /// The state space (row count, names of rows).
    pub fn space(&self) -> &StateSpace {
        self.tracker.space()
    }

    /// Starts an episode: forgets the dwell history and the pending update.
    pub fn reset(&mut self) {
        self.tracker.reset();
        self.previous = None;
        self.held = None;
        self.segment = None;
    }

    /// Acts greedily on `sensor` (O(1): the cached best window of the row).
    /// Learns nothing; the step is still remembered, so a following
    /// learning step (`learning` feature) credits it.
    pub fn greedy_step(&mut self, sensor: SensorWord) -> Step {
        *self.greedy_step_in(&sensor)
    }

    /// [`Controller::greedy_step`], the step held here (a step's actuator
    /// word is a few hundred bytes: a firmware reads it where it lies).
    pub fn greedy_step_in(&mut self, sensor: &SensorWord) -> &Step {
        let state = self.tracker.observe(sensor);
        let window = self.table.greedy(state).unwrap_or_default();
        self.held = None;
        self.segment = None;
        self.act(state, window, false);
        &self.placed.step
    }

    /// The last step taken (the learning steps' answer).
    #[cfg(feature = "learning")]
    pub(crate) fn last(&self) -> &Step {
        &self.placed.step
    }

    /// The step that acts on `window` in row `state`, for the sensor word the
    /// tracker has just observed: the window placed around its ring (the
    /// tracker's decode, so the word is not decoded twice), or the last
    /// word again when ring and window are the last ones (the tube, and so
    /// the placing, changes only with `renew`, which forgets it).
    pub(crate) fn act(&mut self, state: usize, window: Window, explored: bool) {
        self.previous = Some((state, window));
        let ring = self.tracker.ring();
        if self.placed.ring != ring || self.placed.window != window {
            self.placed.step.actuator = window.around(ring, self.tracker.space().rings());
            (self.placed.ring, self.placed.window) = (ring, window);
        }
        let step = &mut self.placed.step;
        (step.state, step.window, step.explored) = (state, window, explored);
    }
}
