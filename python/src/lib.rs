//! The plant for Python: one `Plant` class (reset, sense, step) over the
//! `plant` crate's `Oesophagus`, stepped the way `hil::run_episode` steps it
//! (the window around the firing ring becomes the actuator word, held for the
//! control step), and one `Tracker` class, the controller's own reading of
//! sensor words into firing ring, dwell and table row, so Python never
//! decodes a word itself. The Gymnasium environment itself is Python
//! (`peristalsis_gym/env.py`); this module stays a thin door.

use controller::{ActuatorWord, SensorWord, StateSpace, Tracker, Window, WINDOW_LEN};
use plant::{Oesophagus, Plant as _, Scene, SCENE_KEYS};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;

pyo3::create_exception!(
    _plant,
    BlowUpError,
    PyRuntimeError,
    "The plant blew up (non-finite or exploded values); it stays stopped until reset."
);

/// The message for an action index outside the 2^M windows.
fn bad_window(window: i64) -> PyErr {
    PyValueError::new_err(format!(
        "window = {window}: must be 0 to {} (bit d is a(i-2+d): [1 1 0 0 0] is {})",
        Window::COUNT - 1,
        Window::HUMAN.index()
    ))
}

fn window_of(index: i64) -> PyResult<Window> {
    usize::try_from(index).ok().and_then(Window::from_index).ok_or_else(|| bad_window(index))
}

/// One oesophagus: the converged start of its scene and the plant now.
#[pyclass(module = "peristalsis_gym._plant", name = "Plant")]
struct PyPlant {
    start: Oesophagus,
    now: Oesophagus,
}

#[pymethods]
impl PyPlant {
    /// The plant of a scene: the default (the paper's Table 1) or a TOML scene
    /// file, then `overrides` ("key=value", as the CLI's `--set`). The tube
    /// starts relaxed around the bolus at rest (the converged equilibrium).
    #[new]
    #[pyo3(signature = (scene=None, overrides=Vec::new()))]
    fn new(scene: Option<PathBuf>, overrides: Vec<String>) -> PyResult<PyPlant> {
        let base = match &scene {
            Some(path) => Scene::from_file(path),
            None => Ok(Scene::default()),
        };
        let scene = base
            .and_then(|s| s.with_overrides(&overrides))
            .map_err(|e| PyValueError::new_err(with_causes(&e)))?;
        let start = Oesophagus::new(&scene).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(PyPlant { now: start.clone(), start })
    }

    /// Back to the start of the episode; returns the sensor word there.
    fn reset(&mut self) -> u32 {
        self.now = self.start.clone();
        self.now.sense().bits()
    }

    /// The sensor word now: bit k set when ring k fires (at most one bit).
    fn sense(&self) -> u32 {
        self.now.sense().bits()
    }

    /// The firing ring now, or None when no neuron fires.
    fn firing_ring(&self) -> Option<u32> {
        self.now.sense().ring()
    }

    /// One control step under `window` (0..32, bit d = a(i-2+d)) around the
    /// ring firing now. Returns (sensor word after the step, the bolus's axial
    /// step dz, the actuator word that was held).
    fn step(&mut self, window: i64) -> PyResult<(u32, f64, u32)> {
        let window = window_of(window)?;
        let actuator = window.actuate(self.now.sense(), self.now.scene().rings);
        self.step_word(actuator)
    }

    /// One control step with the absolute rings of `actuator` contracting
    /// (bit k = ring k). Returns what [`Self::step`] returns.
    fn step_actuator(&mut self, actuator: i64) -> PyResult<(u32, f64, u32)> {
        let rings = self.now.scene().rings;
        let top = (1u64 << rings) - 1;
        match u64::try_from(actuator).ok().filter(|&a| a <= top).and_then(|a| u32::try_from(a).ok()) {
            Some(bits) => self.step_word(ActuatorWord::from_bits(bits)),
            None => Err(PyValueError::new_err(format!(
                "actuator = {actuator}: must be 0 to {top} (one bit per ring of {rings})"
            ))),
        }
    }

    /// Rings of the tube (sensor and actuator bits).
    #[getter]
    fn rings(&self) -> u32 {
        self.now.scene().rings
    }

    /// Control steps in one episode (the scene's `steps`).
    #[getter]
    fn steps(&self) -> u32 {
        self.now.scene().steps
    }

    /// Control steps taken since the start.
    #[getter]
    fn steps_done(&self) -> u64 {
        self.now.steps_done()
    }

    /// The bolus centre's axial position now, unwrapped.
    #[getter]
    fn bolus_z(&self) -> f64 {
        self.now.bolus_z()
    }

    /// The bolus's axial displacement since the start (the CLI's `final_dz` at the end).
    #[getter]
    fn distance(&self) -> f64 {
        self.now.bolus_z() - self.start.bolus_z()
    }

    /// Each bolus's axial displacement since the start, in `[[bolus]]` table
    /// order (one for a scene without tables; `distance` is their mean).
    #[getter]
    fn bolus_dz(&self) -> Vec<f64> {
        (0..self.now.bolus_count()).map(|i| self.now.bolus_z_of(i) - self.start.bolus_z_of(i)).collect()
    }

    /// Every bead of every bolus now, as (bolus, diameter, x, y, z), z unwrapped.
    #[getter]
    fn beads(&self) -> Vec<(usize, f64, f64, f64, f64)> {
        let beads = self.now.beads();
        beads.iter().map(|b| (b.bolus, b.diameter, b.position.x, b.position.y, b.position.z)).collect()
    }

    /// The control period dt.
    #[getter]
    fn dt(&self) -> f64 {
        self.now.scene().dt
    }

    /// The plant's scene as TOML (every key; with `unsafe_step = "substep"`, the substeps it runs).
    #[getter]
    fn scene_toml(&self) -> String {
        self.now.scene().to_toml()
    }

    fn __repr__(&self) -> String {
        let s = self.now.scene();
        format!(
            "Plant(rings={}, steps={}, bolus_z0={}, steps_done={})",
            s.rings,
            s.steps,
            s.bolus_z0,
            self.now.steps_done()
        )
    }
}

impl PyPlant {
    fn step_word(&mut self, actuator: ActuatorWord) -> PyResult<(u32, f64, u32)> {
        let outcome = self.now.step(actuator).map_err(|e| BlowUpError::new_err(e.to_string()))?;
        Ok((outcome.sensor.bits(), outcome.dz, actuator.bits()))
    }
}

/// An error and its causes, as the CLI prints them (`scene file F: why`).
fn with_causes(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut cause = error.source();
    while let Some(e) = cause {
        text += &format!(": {e}");
        cause = e.source();
    }
    text
}

/// The controller's reading of the sensor words of an episode: the firing
/// ring, its dwell and the table row of a state space (`controller::Tracker`).
#[pyclass(module = "peristalsis_gym._plant", name = "Tracker")]
struct PyTracker {
    tracker: Tracker,
}

/// The state space `kind` (the `controller::StateSpace` constructor of that
/// name) with dwell `edges` on `rings` rings.
fn space_of(rings: u32, kind: &str, edges: &[u16]) -> PyResult<StateSpace> {
    let space = match kind {
        "paper" if edges.is_empty() => StateSpace::paper(rings),
        "paper" => return Err(PyValueError::new_err("kind = \"paper\" takes no edges")),
        "dwell" => StateSpace::dwell(rings, edges),
        "shared" => StateSpace::shared(rings, edges),
        "shared_side" => StateSpace::shared_side(rings, edges),
        _ => {
            return Err(PyValueError::new_err(format!(
                "kind = {kind:?}: must be one of paper, dwell, shared, shared_side"
            )))
        }
    };
    space.ok_or_else(|| {
        PyValueError::new_err(format!(
            "no {kind} state space on {rings} rings with edges {edges:?} (1 to 32 rings, at least 3 for \
             shared_side; at most 7 edges, strictly increasing from 2)"
        ))
    })
}

#[pymethods]
impl PyTracker {
    /// A tracker of the state space `kind` ("paper", the default: one row per
    /// ring plus "none"; "dwell", "shared", "shared_side") with dwell `edges`
    /// on a tube of `rings` rings, at the start of an episode.
    #[new]
    #[pyo3(signature = (rings, kind="paper", edges=Vec::new()))]
    fn new(rings: u32, kind: &str, edges: Vec<u16>) -> PyResult<PyTracker> {
        Ok(PyTracker { tracker: Tracker::new(space_of(rings, kind, &edges)?) })
    }

    /// Reads this step's sensor word; returns its table row. A word that
    /// does not fit the tube (a bus fault) reads as "none", as in the controller.
    fn observe(&mut self, word: i64) -> PyResult<usize> {
        let sensor = u32::try_from(word)
            .map_err(|_| PyValueError::new_err(format!("word = {word}: a sensor word is 32 bits")))?;
        Ok(self.tracker.observe(SensorWord::from_bits(sensor).unwrap_or(SensorWord::NONE)))
    }

    /// Forgets the history (start of an episode).
    fn reset(&mut self) {
        self.tracker.reset();
    }

    /// The firing ring of the last word, or None (no ring fires, or a word that does not fit).
    #[getter]
    fn ring(&self) -> Option<u32> {
        self.tracker.ring()
    }

    /// Consecutive steps the ring has fired (1 on the first, at most 65535); 0 when none fires.
    #[getter]
    fn dwell(&self) -> u16 {
        self.tracker.dwell()
    }

    /// Table rows of the state space.
    #[getter]
    fn rows(&self) -> usize {
        self.tracker.space().count()
    }

    /// The row of "none" (the last).
    #[getter]
    fn none_row(&self) -> usize {
        self.tracker.space().none_index()
    }

    /// Row names in row order ("dwell 0", .., "none": the table file's `states`).
    #[getter]
    fn names(&self) -> Vec<String> {
        let space = self.tracker.space();
        (0..space.count()).filter_map(|s| space.decode(s)).map(|s| s.to_string()).collect()
    }

    /// Row labels in row order, by the dwell range each covers ("dwell 1", "dwell 2-7", "none").
    #[getter]
    fn labels(&self) -> Vec<String> {
        let space = self.tracker.space();
        (0..space.count()).filter_map(|s| space.label(s)).map(|l| l.to_string()).collect()
    }

    fn __repr__(&self) -> String {
        format!("Tracker(rows={}, ring={:?}, dwell={})", self.rows(), self.ring(), self.dwell())
    }
}

/// A window's paper notation, a(i-2) first: `window_notation(3) == "11000"`.
#[pyfunction]
fn window_notation(window: i64) -> PyResult<String> {
    Ok(window_of(window)?.to_string())
}

/// The action index of a window in the paper's notation: `window_index("11000") == 3`.
#[pyfunction]
fn window_index(notation: &str) -> PyResult<usize> {
    Window::parse(notation)
        .map(Window::index)
        .map_err(|e| PyValueError::new_err(format!("window `{notation}`: {e}")))
}

#[pymodule]
fn _plant(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPlant>()?;
    m.add_class::<PyTracker>()?;
    m.add_function(wrap_pyfunction!(window_notation, m)?)?;
    m.add_function(wrap_pyfunction!(window_index, m)?)?;
    m.add("BlowUpError", m.py().get_type::<BlowUpError>())?;
    m.add("HUMAN_WINDOW", Window::HUMAN.index())?;
    m.add("WINDOWS", Window::COUNT)?;
    m.add("WINDOW_LEN", WINDOW_LEN)?;
    m.add("SCENE_KEYS", SCENE_KEYS.to_vec())?;
    Ok(())
}
