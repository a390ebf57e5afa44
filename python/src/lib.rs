//! The plant for Python: one `Plant` class (reset, sense, step) over the
//! `plant` crate's `Oesophagus`, stepped the way `hil::run_episode` steps it
//! (the window around the firing ring becomes the actuator word, held for the
//! control step), and one `Tracker` class, the controller's own reading of
//! sensor words into firing ring, dwell and table row, so Python never
//! decodes a word itself; `VecPlant` (`vec.rs`) is N of both stepped in one
//! call, under the vector environment. The Gymnasium environments themselves
//! are Python (`peristalsis_gym/env.py`, `vector.py`); this module stays a
//! thin door.
//!
//! Words in Python are plain ints of any width (bit k = ring k): a sensor
//! word is its fire plane (`sense`, the first item of `step`: every firing
//! ring's bit, several under `sensing = "peaks"` or `"threshold"`) and its
//! ahead plane (`ahead`: the firing rings with the bolus ahead of their
//! centre, for `sensor = "side"`); `Tracker.observe` takes both.

use controller::{words_for, ActuatorWord, SensorWord, StateSpace, Tracker, Window, WINDOW_LEN};
use plant::{Family, Oesophagus, Plant as _, Scene, SCENE_KEYS};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;

mod vec;

pyo3::create_exception!(
    _plant,
    BlowUpError,
    PyRuntimeError,
    "The plant blew up (non-finite or exploded values); it stays stopped until reset."
);

/// The message for an action index outside the 2^M windows.
pub(crate) fn bad_window(window: i64) -> PyErr {
    PyValueError::new_err(format!(
        "window = {window}: must be 0 to {} (bit d is a(i-2+d): [1 1 0 0 0] is {})",
        Window::COUNT - 1,
        Window::HUMAN.index()
    ))
}

pub(crate) fn window_of(index: i64) -> PyResult<Window> {
    usize::try_from(index).ok().and_then(Window::from_index).ok_or_else(|| bad_window(index))
}

/// A bit plane (32-ring words, ring 0 first) as a Python int: bit k = ring k.
pub(crate) fn int_of<'py>(py: Python<'py>, words: &[u32]) -> PyResult<Bound<'py, PyAny>> {
    let mut acc = 0u32.into_pyobject(py)?.into_any();
    for &w in words.iter().rev() {
        acc = acc.lshift(32)?.bitor(w)?;
    }
    Ok(acc)
}

/// A Python int as the 32-ring words of a tube of `rings` rings; an error
/// naming `what` for a negative int or one with a bit past the tube.
fn words_of(value: &Bound<'_, PyAny>, rings: u32, what: &str) -> PyResult<Vec<u32>> {
    let bad =
        || PyValueError::new_err(format!("{what} = {value}: must be 0 to 2**{rings} - 1 (one bit per ring)"));
    if value.lt(0).map_err(|_| bad())? {
        return Err(bad());
    }
    let bits: u64 = value.call_method0("bit_length").and_then(|b| b.extract()).map_err(|_| bad())?;
    if bits > u64::from(rings) {
        return Err(bad());
    }
    (0..words_for(rings))
        .map(|i| value.rshift(32 * i)?.bitand(u32::MAX)?.extract::<u32>())
        .collect::<PyResult<Vec<u32>>>()
        .map_err(|_| bad())
}

/// Whether `overrides` set the bolus's start (then a random start does not draw it).
fn gives_start(overrides: &[String]) -> bool {
    overrides.iter().any(|o| o.split('=').next().is_some_and(|k| k.trim() == "bolus_z0"))
}

/// One oesophagus: the converged start of its scene and the plant now.
#[pyclass(module = "peristalsis_gym._plant", name = "Plant")]
pub(crate) struct PyPlant {
    pub(crate) start: Oesophagus,
    pub(crate) now: Oesophagus,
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

    /// The plant of one scene drawn from a family: the scene file's `[family]`
    /// ranges (and fault draws), with `overrides` applied to its base (a key
    /// given a value is not drawn); with `random_start` and no ranges of its
    /// own, the bolus anywhere on the tube (as `train` draws starts) unless
    /// `overrides` give `bolus_z0`. The
    /// draw is `Family::draw` with a Pcg32 seeded by `seed`, so a seed
    /// fully determines the scene.
    #[staticmethod]
    #[pyo3(signature = (scene, overrides, seed, random_start=false))]
    fn drawn(
        scene: Option<PathBuf>,
        overrides: Vec<String>,
        seed: u64,
        random_start: bool,
    ) -> PyResult<PyPlant> {
        use rand_pcg::rand_core::SeedableRng;
        let family = match &scene {
            Some(path) => Family::from_file(path),
            None => Ok(Family::fixed(Scene::default())),
        };
        let bad = |e: plant::SceneError| PyValueError::new_err(with_causes(&e));
        let mut family = family.and_then(|f| f.with_overrides(&overrides)).map_err(bad)?;
        if random_start && family.ranges().is_empty() {
            family = Family::random_start(family.base().clone())
                .with_faults(family.fault_draws().to_vec())
                .map_err(bad)?;
        }
        let scene = family.draw(&mut rand_pcg::Pcg32::seed_from_u64(seed));
        let start = Oesophagus::new(&scene).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(PyPlant { now: start.clone(), start })
    }

    /// Whether [`Self::drawn`] draws (the family has ranges or fault draws):
    /// `False` when every seed gives the same scene.
    #[staticmethod]
    #[pyo3(signature = (scene, overrides, random_start=false))]
    fn draws(scene: Option<PathBuf>, overrides: Vec<String>, random_start: bool) -> PyResult<bool> {
        let family = match &scene {
            Some(path) => Family::from_file(path),
            None => Ok(Family::fixed(Scene::default())),
        };
        let family = family
            .and_then(|f| f.with_overrides(&overrides))
            .map_err(|e| PyValueError::new_err(with_causes(&e)))?;
        Ok(!family.is_fixed() || (random_start && family.ranges().is_empty() && !gives_start(&overrides)))
    }

    /// Back to the start of the episode; returns the sensor word's fire plane there.
    fn reset<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.now = self.start.clone();
        self.sense(py)
    }

    /// The sensor word's fire plane now: bit k set when ring k fires (at most
    /// one bit under the paper's `sensing = "max"`, several under `"peaks"`
    /// or `"threshold"`).
    fn sense<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        int_of(py, self.now.sense().fire_words())
    }

    /// The sensor word's ahead plane now: bit k set when ring k fires with
    /// the bolus ahead of its centre (ring k + 1 bulges more than ring k - 1;
    /// a side sensor only, `sensor = "side"`).
    fn ahead<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        int_of(py, self.now.sense().ahead_words())
    }

    /// The lowest firing ring now (the firing ring under `"max"`), or None when no neuron fires.
    fn firing_ring(&self) -> Option<u32> {
        self.now.sense().ring()
    }

    /// Every firing ring now, ascending.
    fn firing_rings(&self) -> Vec<u32> {
        self.now.sense().rings().collect()
    }

    /// One control step under `window` (0..32, bit d = a(i-2+d)) around
    /// every ring firing now (the union of the windows). Returns (the sensor
    /// word's fire plane after the step, the bolus's axial step dz, the
    /// actuator word that was held).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        window: i64,
    ) -> PyResult<(Bound<'py, PyAny>, f64, Bound<'py, PyAny>)> {
        let window = window_of(window)?;
        let actuator = window.actuate(self.now.sense(), self.now.scene().rings);
        self.step_word(py, actuator)
    }

    /// One control step with the absolute rings of `actuator` contracting
    /// (bit k = ring k). Returns what [`Self::step`] returns.
    fn step_actuator<'py>(
        &mut self,
        py: Python<'py>,
        actuator: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, f64, Bound<'py, PyAny>)> {
        let words = words_of(actuator, self.now.scene().rings, "actuator")?;
        let word = ActuatorWord::from_words(&words)
            .ok_or_else(|| PyValueError::new_err(format!("actuator = {actuator}: wider than the bus")))?;
        self.step_word(py, word)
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

    /// Membrane particle positions now, ring-major (ring k's are rows `k * particles_per_ring` on),
    /// as an (N, 3) float64 array of x, y, z.
    #[getter]
    fn membrane<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let flat: Vec<f64> = self.now.membrane_positions().iter().flat_map(|p| [p.x, p.y, p.z]).collect();
        let n = flat.len() / 3;
        numpy::PyArrayMethods::reshape(&numpy::IntoPyArray::into_pyarray(flat, py), [n, 3])
    }

    /// The rings contracting over the last step, ascending.
    #[getter]
    fn contracting(&self) -> Vec<u32> {
        self.now.contracting().iter().collect()
    }

    /// The tube's length L (periodic in z) and its rest radius R.
    #[getter]
    fn geometry(&self) -> (f64, f64) {
        (self.now.scene().length, self.now.scene().radius)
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
    fn step_word<'py>(
        &mut self,
        py: Python<'py>,
        actuator: ActuatorWord,
    ) -> PyResult<(Bound<'py, PyAny>, f64, Bound<'py, PyAny>)> {
        let outcome = self.now.step(actuator).map_err(|e| BlowUpError::new_err(e.to_string()))?;
        Ok((int_of(py, outcome.sensor.fire_words())?, outcome.dz, int_of(py, actuator.words())?))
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
pub(crate) fn space_of(rings: u32, kind: &str, edges: &[u16]) -> PyResult<StateSpace> {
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
            "no {kind} state space on {rings} rings with edges {edges:?} (1 to 32 rings for paper and \
             dwell, to {} for shared and shared_side, at least 3 for shared_side; at most 7 edges, strictly \
             increasing from 2)",
            controller::MAX_RINGS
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

    /// Reads this step's sensor word, its fire plane `word` and ahead plane
    /// `ahead` (`Plant.sense`, `Plant.ahead`); returns its table row. A word
    /// that does not fit the tube (a bus fault), an ahead bit without its
    /// fire bit, or several firing rings (a central state space reads one)
    /// reads as "none", as in the controller.
    #[pyo3(signature = (word, ahead=None))]
    fn observe(&mut self, word: &Bound<'_, PyAny>, ahead: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
        let rings = self.tracker.space().rings();
        let wide = rings.max(controller::MAX_RINGS);
        let fire = words_of(word, wide, "word")?;
        let ahead = match ahead {
            Some(a) => words_of(a, wide, "ahead")?,
            None => vec![0; fire.len()],
        };
        let sensor = SensorWord::from_planes(&fire, &ahead).unwrap_or(SensorWord::NONE);
        Ok(self.tracker.observe(sensor))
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
    m.add_class::<vec::VecPlant>()?;
    m.add_function(wrap_pyfunction!(window_notation, m)?)?;
    m.add_function(wrap_pyfunction!(window_index, m)?)?;
    m.add("BlowUpError", m.py().get_type::<BlowUpError>())?;
    m.add("HUMAN_WINDOW", Window::HUMAN.index())?;
    m.add("WINDOWS", Window::COUNT)?;
    m.add("WINDOW_LEN", WINDOW_LEN)?;
    m.add("SCENE_KEYS", SCENE_KEYS.to_vec())?;
    Ok(())
}
