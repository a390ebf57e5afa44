//! `VecPlant`: N plants stepped in one call (the vector environment's Rust
//! side). Each slot is what `OesophagusEnv` holds for one sub-env: the start
//! of its episode, the plant now and the controller's `Tracker` of the
//! paper's state space (the "ring" observation); a step takes N window
//! actions and gives back numpy arrays. Every slot is stepped exactly as
//! `Plant.step` steps one plant, so the trajectories are the single env's,
//! bit for bit. With several threads the slots are stepped on rayon's pool,
//! the GIL released.

use crate::{bad_window, int_of, window_of, BlowUpError, PyPlant};
use controller::{SensorWord, StateSpace, Tracker, Window};
use numpy::{IntoPyArray, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods};
use plant::{Oesophagus, Plant as _};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;
use rayon::prelude::*;

/// One sub-env: its episode's start, the plant now and its reading.
struct Slot {
    start: Oesophagus,
    now: Oesophagus,
    tracker: Tracker,
    /// The tracker's row of the last sensor word (the "ring" observation).
    row: usize,
    /// The last sensor word.
    sensor: SensorWord,
    /// The last step's dz (0 after a reset).
    reward: f64,
    /// The actuator word held over the last step; None right after a reset.
    actuator: Option<controller::ActuatorWord>,
    /// A blow-up of the last step.
    error: Option<String>,
}

impl Slot {
    fn of(plant: &PyPlant, rings: u32) -> Slot {
        let tracker = Tracker::new(StateSpace::paper(rings).expect("a plant's ring count has a paper space"));
        let mut slot = Slot {
            start: plant.start.clone(),
            now: plant.start.clone(),
            tracker,
            row: 0,
            sensor: SensorWord::NONE,
            reward: 0.0,
            actuator: None,
            error: None,
        };
        slot.reset();
        slot
    }

    /// Back to the start, as `OesophagusEnv.reset` after its plant is chosen.
    fn reset(&mut self) {
        self.now = self.start.clone();
        self.tracker.reset();
        self.observe(self.now.sense());
        self.reward = 0.0;
        self.actuator = None;
        self.error = None;
    }

    fn observe(&mut self, sensor: SensorWord) {
        self.row = self.tracker.observe(sensor);
        self.sensor = sensor;
    }

    /// One control step under `window`, as `Plant.step` then `OesophagusEnv._observe` (the
    /// word kept is the plant's `sense()` now, which the step's outcome is).
    fn step(&mut self, window: Window) {
        let actuator = window.actuate(self.sensor, self.now.scene().rings);
        match self.now.step(actuator) {
            Ok(outcome) => {
                self.observe(outcome.sensor);
                self.reward = outcome.dz;
                self.actuator = Some(actuator);
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    fn over(&self) -> bool {
        self.now.steps_done() >= u64::from(self.now.scene().steps)
    }
}

/// N oesophagi of one ring count, stepped together.
#[pyclass(module = "peristalsis_gym._plant", name = "VecPlant")]
pub(crate) struct VecPlant {
    slots: Vec<Slot>,
    rings: u32,
    /// None: step on this thread; else rayon's pool of that many threads.
    pool: Option<rayon::ThreadPool>,
}

/// A bit plane as a u64 (a tube of at most 64 rings; below 64, an i64 too).
fn low64(words: &[u32]) -> u64 {
    words.iter().take(2).enumerate().fold(0, |acc, (i, &w)| acc | u64::from(w) << (32 * i))
}

#[pymethods]
impl VecPlant {
    /// One slot per plant (each starts at its plant's start; the plants are
    /// copied), stepped on `threads` threads (1: this thread; 0: rayon's
    /// default, one per core).
    #[new]
    #[pyo3(signature = (plants, threads=1))]
    fn new(plants: Vec<PyRef<'_, PyPlant>>, threads: usize) -> PyResult<VecPlant> {
        let first = plants.first().ok_or_else(|| {
            PyValueError::new_err("num_envs = 0: a vector environment needs at least one plant")
        })?;
        let rings = first.now.scene().rings;
        let pool = match threads {
            1 => None,
            n => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| PyValueError::new_err(format!("threads = {threads}: {e}")))?,
            ),
        };
        let mut vec = VecPlant { slots: Vec::with_capacity(plants.len()), rings, pool };
        for (i, plant) in plants.iter().enumerate() {
            vec.check_rings(i, plant)?;
            vec.slots.push(Slot::of(plant, rings));
        }
        Ok(vec)
    }

    /// Slot `i` starts an episode of `plant` (copied), at its start.
    fn set(&mut self, i: usize, plant: PyRef<'_, PyPlant>) -> PyResult<()> {
        self.check_rings(i, &plant)?;
        let rings = self.rings;
        *self.slot(i)? = Slot::of(&plant, rings);
        Ok(())
    }

    /// One control step of every slot not in `skip` (a bool per slot: a slot
    /// just reset keeps its start), slot i under window `actions[i]`. Returns
    /// what [`Self::arrays`] returns (with `word`). A blow-up raises `BlowUpError` naming the slot.
    #[pyo3(signature = (actions, skip, word=false))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, i64>,
        skip: PyReadonlyArray1<'py, bool>,
        word: bool,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let n = self.slots.len();
        if actions.len() != n {
            return Err(PyValueError::new_err(format!(
                "actions: {} of them for num_envs = {n} (one window index per sub-env)",
                actions.len()
            )));
        }
        let (actions, skip) = (actions.as_slice()?, skip.as_slice()?);
        if skip.len() != n {
            return Err(PyValueError::new_err(format!("skip: {} flags for num_envs = {n}", skip.len())));
        }
        let mut windows = Vec::with_capacity(n);
        for (i, &a) in actions.iter().enumerate() {
            let w = window_of(a).map_err(|_| {
                PyValueError::new_err(format!("actions[{i}] = {a}: {}", bad_window(a).value(py)))
            })?;
            if !skip[i] && self.slots[i].over() {
                return Err(pyo3::exceptions::PyRuntimeError::new_err(format!(
                    "sub-env {i}: the episode is over (truncated): reset it first"
                )));
            }
            windows.push(w);
        }
        let slots = &mut self.slots;
        let pool = &self.pool;
        py.detach(|| {
            let each = |(slot, (w, &skip)): (&mut Slot, (&Window, &bool))| {
                if !skip {
                    slot.step(*w);
                }
            };
            match pool {
                None => slots.iter_mut().zip(windows.iter().zip(skip)).for_each(each),
                Some(pool) => {
                    pool.install(|| slots.par_iter_mut().zip(windows.par_iter().zip(skip)).for_each(each))
                }
            }
        });
        if let Some((i, e)) =
            self.slots.iter_mut().enumerate().find_map(|(i, s)| s.error.take().map(|e| (i, e)))
        {
            return Err(BlowUpError::new_err(format!("sub-env {i}: {e}")));
        }
        self.arrays(py, word)
    }

    /// Every slot now: (the observation, `word` for the fire planes as an
    /// (N, rings) int8 array, else the rows; rewards; truncated; firing ring
    /// (-1 for none); dwell; bolus_z; distance; steps_done; whether an
    /// actuator word was held (not right after a reset); then the sensor,
    /// ahead and actuator words, int64 arrays on a tube of fewer than 64 rings,
    /// else lists of ints).
    #[pyo3(signature = (word=false))]
    fn arrays<'py>(&self, py: Python<'py>, word: bool) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let s = &self.slots;
        let obs = if word {
            let rings = self.rings as usize;
            let mut bits = vec![0i8; s.len() * rings];
            for (slot, row) in s.iter().zip(bits.chunks_mut(rings.max(1))) {
                for ring in slot.sensor.rings().filter(|&r| (r as usize) < rings) {
                    row[ring as usize] = 1;
                }
            }
            bits.into_pyarray(py).reshape([s.len(), rings])?.into_any()
        } else {
            s.iter().map(|x| x.row as i64).collect::<Vec<_>>().into_pyarray(py).into_any()
        };
        let f64s = |f: &dyn Fn(&Slot) -> f64| s.iter().map(f).collect::<Vec<_>>().into_pyarray(py);
        let i64s = |f: &dyn Fn(&Slot) -> i64| s.iter().map(f).collect::<Vec<_>>().into_pyarray(py);
        let bools = |f: &dyn Fn(&Slot) -> bool| s.iter().map(f).collect::<Vec<_>>().into_pyarray(py);
        let words = |f: &dyn Fn(&Slot) -> Vec<u32>| -> PyResult<Bound<'py, PyAny>> {
            if self.rings < 64 {
                Ok(s.iter().map(|x| low64(&f(x)) as i64).collect::<Vec<_>>().into_pyarray(py).into_any())
            } else {
                let ints = s.iter().map(|x| int_of(py, &f(x))).collect::<PyResult<Vec<_>>>()?;
                Ok(pyo3::types::PyList::new(py, ints)?.into_any())
            }
        };
        let items: Vec<Bound<'py, PyAny>> = vec![
            obs,
            f64s(&|x| x.reward).into_any(),
            bools(&|x| x.over()).into_any(),
            i64s(&|x| x.tracker.ring().map_or(-1, i64::from)).into_any(),
            i64s(&|x| i64::from(x.tracker.dwell())).into_any(),
            f64s(&|x| x.now.bolus_z()).into_any(),
            f64s(&|x| x.now.bolus_z() - x.start.bolus_z()).into_any(),
            i64s(&|x| x.now.steps_done() as i64).into_any(),
            bools(&|x| x.actuator.is_some()).into_any(),
            words(&|x| x.sensor.fire_words().to_vec())?,
            words(&|x| x.sensor.ahead_words().to_vec())?,
            words(&|x| x.actuator.map_or_else(Vec::new, |a| a.words().to_vec()))?,
        ];
        pyo3::types::PyTuple::new(py, items)
    }

    /// A copy of slot `i`'s plant (its start and its state now), e.g. to render it.
    fn plant(&self, i: usize) -> PyResult<PyPlant> {
        let slot = self.slots.get(i).ok_or_else(|| self.bad_index(i))?;
        Ok(PyPlant { start: slot.start.clone(), now: slot.now.clone() })
    }

    /// Rings of every plant's tube.
    #[getter]
    fn rings(&self) -> u32 {
        self.rings
    }

    /// Threads stepping the slots (1: the caller's).
    #[getter]
    fn threads(&self) -> usize {
        self.pool.as_ref().map_or(1, rayon::ThreadPool::current_num_threads)
    }

    fn __len__(&self) -> usize {
        self.slots.len()
    }

    fn __repr__(&self) -> String {
        format!("VecPlant(num_envs={}, rings={}, threads={})", self.slots.len(), self.rings, self.threads())
    }
}

impl VecPlant {
    fn bad_index(&self, i: usize) -> PyErr {
        PyIndexError::new_err(format!(
            "sub-env {i}: there are {} (0 to {})",
            self.slots.len(),
            self.slots.len() - 1
        ))
    }

    fn slot(&mut self, i: usize) -> PyResult<&mut Slot> {
        let err = self.bad_index(i);
        self.slots.get_mut(i).ok_or(err)
    }

    fn check_rings(&self, i: usize, plant: &PyPlant) -> PyResult<()> {
        let rings = plant.now.scene().rings;
        if rings != self.rings {
            return Err(PyValueError::new_err(format!(
                "scene key `rings` = {rings} (sub-env {i}): must be {}, as every sub-env's",
                self.rings
            )));
        }
        Ok(())
    }
}
