//! The plant for Python: one `Plant` class (reset, sense, step) over the
//! `plant` crate's `Oesophagus`, stepped the way `hil::run_episode` steps it
//! (the window around the firing ring becomes the actuator word, held for the
//! control step). The Gymnasium environment itself is Python
//! (`peristalsis_gym/env.py`); this module stays a thin door.

use controller::{ActuatorWord, Window, WINDOW_LEN};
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
    m.add_function(wrap_pyfunction!(window_notation, m)?)?;
    m.add_function(wrap_pyfunction!(window_index, m)?)?;
    m.add("BlowUpError", m.py().get_type::<BlowUpError>())?;
    m.add("HUMAN_WINDOW", Window::HUMAN.index())?;
    m.add("WINDOWS", Window::COUNT)?;
    m.add("WINDOW_LEN", WINDOW_LEN)?;
    m.add("SCENE_KEYS", SCENE_KEYS.to_vec())?;
    Ok(())
}
