//! `VecPlant`: N plants stepped in one call (the vector environment's Rust
//! side). Each slot is what `OesophagusEnv` holds for one sub-env: the start
//! of its episode, the plant now and the controller's `Tracker` of the
//! paper's state space (the "ring" observation); a step takes N window
//! actions and gives back numpy arrays. Every slot is stepped exactly as
//! `Plant.step` steps one plant, so the trajectories are the single env's,
//! bit for bit. With several threads the slots are stepped on rayon's pool,
//! the GIL released.

use crate::{bad_window, space_of, window_of, BlowUpError, PyPlant};
use controller::{ActuatorWord, SensorWord, Tracker, Window};
use numpy::PyArrayMethods;
use plant::{Oesophagus, Plant as _, StepOutcome};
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
    /// The last sensor word (the plant's `sense()` now) and the last step's dz (0 after a
    /// reset), written in place by `step_into` (a word is a few hundred bytes: no copies).
    outcome: StepOutcome,
    /// The actuator word held over the last step, and whether there was one (not right after a reset).
    actuator: ActuatorWord,
    stepped: bool,
    /// A blow-up of the last step.
    error: Option<String>,
}

impl Slot {
    fn of(plant: &PyPlant, rings: u32) -> PyResult<Slot> {
        // The paper's space (at most 32 rings): a longer tube is refused as `Tracker(rings)` refuses it.
        let tracker = Tracker::new(space_of(rings, "paper", &[])?);
        let mut slot = Slot {
            start: plant.start.clone(),
            now: plant.start.clone(),
            tracker,
            row: 0,
            outcome: StepOutcome { sensor: SensorWord::NONE, dz: 0.0 },
            actuator: ActuatorWord::RELAXED,
            stepped: false,
            error: None,
        };
        slot.started();
        Ok(slot)
    }

    /// The reading at the start, as `OesophagusEnv.reset` after its plant is chosen.
    fn started(&mut self) {
        self.tracker.reset();
        self.outcome = StepOutcome { sensor: self.now.sense(), dz: 0.0 };
        self.row = self.tracker.observe(&self.outcome.sensor);
        self.stepped = false;
        self.error = None;
    }

    /// One control step under `window`, as `Plant.step` then `OesophagusEnv._observe` (the
    /// word read is the plant's `sense()` now, which the step's outcome is).
    fn step(&mut self, window: Window) {
        self.actuator = ActuatorWord::RELAXED;
        window.actuate_into(&self.outcome.sensor, self.now.scene().rings, &mut self.actuator);
        match self.now.step_into(&self.actuator, &mut self.outcome) {
            Ok(()) => {
                self.row = self.tracker.observe(&self.outcome.sensor);
                self.stepped = true;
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

/// A bit plane's first 64 rings as a u64 (all of a tube of the paper's state space, at most 32).
fn low64(words: &[u32]) -> u64 {
    words.iter().take(2).enumerate().fold(0, |acc, (i, &w)| acc | u64::from(w) << (32 * i))
}

/// The `n` items of a 1-d numpy array of `T`, copied; an error naming `what` otherwise. (No
/// `PyReadonlyArray`: its borrow tracking costs a microsecond a call, a twentieth of a step of 16.)
fn items<T: numpy::Element + Copy>(array: &Bound<'_, PyAny>, what: &str, n: usize) -> PyResult<Vec<T>> {
    let bad = |why: &str| PyValueError::new_err(format!("{what}: {why}"));
    let array = array
        .cast::<numpy::PyArray1<T>>()
        .map_err(|_| bad(&format!("must be a 1-d numpy array of {}", std::any::type_name::<T>())))?;
    // SAFETY: the GIL is held from here until the items are copied, so no Python code changes the
    // array meanwhile, and no other Rust reference to its data exists.
    let slice = unsafe { array.as_slice() }.map_err(|_| bad("must be contiguous"))?;
    if slice.len() != n {
        return Err(bad(&format!("{} of them for num_envs = {n} (one per sub-env)", slice.len())));
    }
    Ok(slice.to_vec())
}

/// `data` as a (rows, columns) numpy array.
fn shaped<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    data: Vec<T>,
    rows: usize,
    columns: usize,
) -> PyResult<Bound<'py, PyAny>> {
    // A numpy-owned array, filled: cheaper than handing numpy the Vec (a capsule object more).
    // SAFETY: the new array is C-contiguous, uninitialised and ours alone until every item is written.
    let array = unsafe { numpy::PyArray2::<T>::new(py, [rows, columns], false) };
    unsafe { array.as_slice_mut() }
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?
        .copy_from_slice(&data);
    Ok(array.into_any())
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
            vec.slots.push(Slot::of(plant, rings)?);
        }
        Ok(vec)
    }

    /// Slot `i` starts an episode of `plant` (copied), at its start.
    fn set(&mut self, i: usize, plant: PyRef<'_, PyPlant>) -> PyResult<()> {
        self.check_rings(i, &plant)?;
        let rings = self.rings;
        *self.slot(i)? = Slot::of(&plant, rings)?;
        Ok(())
    }

    /// One control step of every slot not in `skip` (None, or a bool array, one per slot: a
    /// slot just reset keeps its start), slot i under window `actions[i]` (an int64 array). Returns
    /// what [`Self::arrays`] returns (with `word`). A blow-up raises `BlowUpError` naming the slot.
    #[pyo3(signature = (actions, skip=None, word=false))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        skip: Option<&Bound<'py, PyAny>>,
        word: bool,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let n = self.slots.len();
        let skip = match skip {
            Some(s) => items::<bool>(s, "skip", n)?,
            None => vec![false; n],
        };
        let mut windows = Vec::with_capacity(n);
        for (i, a) in items::<i64>(actions, "actions", n)?.into_iter().enumerate() {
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
                None => slots.iter_mut().zip(windows.iter().zip(&skip)).for_each(each),
                Some(pool) => {
                    // One contiguous share of the slots a thread (a task a slot costs more than it gains).
                    let share = n.div_ceil(pool.current_num_threads());
                    pool.install(|| {
                        slots
                            .par_iter_mut()
                            .zip(windows.par_iter().zip(&skip))
                            .with_min_len(share)
                            .for_each(each)
                    })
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

    /// Every slot now, packed in few arrays (one allocation each, the Python side takes row views):
    /// `(obs, floats, ints, flags, any_truncated)`. `obs` is the fire planes as an (N, rings)
    /// int8 array with `word`, else None (the rows are `ints[0]`); `floats` (3, N) float64: reward,
    /// bolus_z, distance; `ints` (7, N) int64: the tracker's row, firing ring (-1 for none), dwell,
    /// steps_done, then the sensor, ahead and actuator words (a tube of at most 32 rings, the paper's
    /// state space's); `flags` (4, N) bool:
    /// truncated, stepped (an actuator word was held: not right after a reset), all True, all False.
    #[pyo3(signature = (word=false))]
    fn arrays<'py>(&self, py: Python<'py>, word: bool) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let s = &self.slots;
        let n = s.len();
        let obs = if word {
            let rings = self.rings as usize;
            let mut bits = vec![0i8; n * rings];
            for (slot, row) in s.iter().zip(bits.chunks_mut(rings.max(1))) {
                for ring in slot.outcome.sensor.rings().filter(|&r| (r as usize) < rings) {
                    row[ring as usize] = 1;
                }
            }
            shaped(py, bits, n, rings)?
        } else {
            py.None().into_bound(py)
        };
        let mut floats = vec![0.0f64; 3 * n];
        let mut ints = vec![0i64; 7 * n];
        let mut flags = vec![false; 4 * n];
        let mut any_truncated = false;
        for (i, x) in s.iter().enumerate() {
            let z = x.now.bolus_z();
            floats[i] = x.outcome.dz;
            floats[n + i] = z;
            floats[2 * n + i] = z - x.start.bolus_z();
            ints[i] = x.row as i64;
            ints[n + i] = x.tracker.ring().map_or(-1, i64::from);
            ints[2 * n + i] = i64::from(x.tracker.dwell());
            ints[3 * n + i] = x.now.steps_done() as i64;
            ints[4 * n + i] = low64(x.outcome.sensor.fire_words()) as i64;
            ints[5 * n + i] = low64(x.outcome.sensor.ahead_words()) as i64;
            ints[6 * n + i] = if x.stepped { low64(x.actuator.words()) as i64 } else { 0 };
            let over = x.over();
            any_truncated |= over;
            flags[i] = over;
            flags[n + i] = x.stepped;
            flags[2 * n + i] = true;
        }
        let items: [Bound<'py, PyAny>; 5] = [
            obs,
            shaped(py, floats, 3, n)?,
            shaped(py, ints, 7, n)?,
            shaped(py, flags, 4, n)?,
            pyo3::types::PyBool::new(py, any_truncated).to_owned().into_any(),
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
