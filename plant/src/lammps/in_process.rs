//! The LAMMPS plant: a deck run in this process through LAMMPS's C library, one control step at
//! a time, behind the same [`Plant`] bus as the native oesophagus.
//!
//! What it does each control step is what `driver.py` does from Python, word by word:
//!
//! - **Sense**: one `compute reduce/chunk` sums sqrt(x^2 + y^2) - radius over each ring's sense
//!   group or atom IDs (chunks numbered once), divided by its atom count; one
//!   `compute com` of the bolus group (of each group of the coupling's `boluses`, whose mean is
//!   the plant's position) gives its unwrapped z. Both are global values that LAMMPS reduces
//!   over all ranks, so under MPI every rank sees the same word and the same reward.
//! - **Actuate** with the project's zero-order hold: the deck's `fix addforce` acts on the group
//!   `contract`, redefined as the union of the contracting rings' muscles when the word changes.
//!   The control period then runs as `run substeps pre no post no`, which keeps the force array
//!   of the last step (tethers and contact keep their values, as in the native plant). Only the
//!   contraction changes, before the period's first half-kick: that half-kick's share of the
//!   change, (dt/2) dF/m at the current positions, is given with LAMMPS's `velocity ... set
//!   ... sum yes` on the rings switched on (+) and off (-); from the next force evaluation on
//!   `fix addforce` applies the new word. The first period sets up from scratch (`pre yes`,
//!   all at rest, the new word included).
//!
//! Lossless against the native plant to round-off (sums in another order), see the tests.

use super::coupling::Coupling;
use super::library::{api, c_string, Api, Handle, OPENED, STYLE_GLOBAL, TYPE_VECTOR};
use super::LammpsError;
use crate::oesophagus::{BlowUp, Cause, StepOutcome};
use crate::plant::Plant;
use controller::{ActuatorWord, SensorWord};
use std::ffi::{c_char, c_int};
use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

/// `LMP_SIZE_VECTOR` of library.h.
const SIZE_VECTOR: c_int = 3;
/// The names this plant adds to a deck (computes, variables, one group) start with it.
const PREFIX: &str = "peri";

/// Loading a deck changes the process's working directory (decks name their files relative to
/// it): one load at a time.
static CWD: Mutex<()> = Mutex::new(());

/// Wall time of a LAMMPS plant's control steps: inside LAMMPS's `run` and in total.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timing {
    /// Seconds inside the `run` commands.
    pub run_seconds: f64,
    /// Seconds in [`Plant::step`] altogether (run, sensing, actuation).
    pub step_seconds: f64,
    /// Control steps timed.
    pub steps: u64,
}

/// A LAMMPS instance running a coupled deck (see the module docs).
pub struct LammpsPlant {
    api: &'static Api,
    handle: Handle,
    coupling: Coupling,
    /// The coupling's faulty neurons, as the sensing rule takes them.
    neurons: crate::NeuronFaults,
    /// Atoms in each ring's sense group.
    counts: Vec<f64>,
    /// The word of the last period; `None` before the first.
    held: Option<ActuatorWord>,
    sensor: SensorWord,
    bolus_z: f64,
    /// Every bolus's z (one: `[bolus_z]`).
    boluses_z: Vec<f64>,
    steps_done: u64,
    /// LAMMPS's time step (one substep).
    dt: f64,
    rank: i32,
    ranks: i32,
    timing: Timing,
}

impl std::fmt::Debug for LammpsPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LammpsPlant")
            .field("deck", &self.coupling.deck)
            .field("rank", &self.rank)
            .field("ranks", &self.ranks)
            .field("steps_done", &self.steps_done)
            .finish_non_exhaustive()
    }
}

fn invalid(text: impl Into<String>) -> LammpsError {
    LammpsError::Invalid(text.into())
}

/// The rank of this process in its MPI job as the launcher tells it (Open MPI, MPICH, Slurm),
/// before any LAMMPS instance exists; 0 outside MPI.
pub fn launcher_rank() -> u32 {
    ["OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK", "SLURM_PROCID"]
        .iter()
        .find_map(|v| std::env::var(v).ok()?.parse().ok())
        .unwrap_or(0)
}

impl LammpsPlant {
    /// Opens LAMMPS on `coupling`'s deck (run in the deck's folder), adds the sensing computes and
    /// sets up (`run 0`). LAMMPS writes its log to `log` (none if `None`), never to the screen.
    ///
    /// LAMMPS as Debian builds it has no C++ exceptions: an error in the deck ends the process
    /// with the message in the log. The groups and variables the coupling names are checked
    /// first, so a wrong name is an error here instead.
    pub fn open(coupling: &Coupling, log: Option<&Path>) -> Result<LammpsPlant, LammpsError> {
        coupling.validate()?;
        let api = api().map_err(LammpsError::Library)?;
        let deck = coupling
            .deck
            .canonicalize()
            .map_err(|source| LammpsError::Io { path: coupling.deck.clone(), source })?;
        let log = log.map_or_else(|| "none".to_string(), |p| p.display().to_string());
        let args: Vec<std::ffi::CString> = ["peristalsis", "-log", &log, "-screen", "none", "-nocite"]
            .iter()
            .map(|a| c_string(a))
            .collect::<Result<_, _>>()?;
        let mut argv: Vec<*mut c_char> = args.iter().map(|a| a.as_ptr().cast_mut()).collect();
        // SAFETY: argv holds argc valid C strings that outlive the call; LAMMPS copies them.
        let handle =
            unsafe { (api.open_no_mpi)(argv.len() as c_int, argv.as_mut_ptr(), std::ptr::null_mut()) };
        if handle.is_null() {
            return Err(invalid("lammps_open_no_mpi returned no instance"));
        }
        OPENED.store(true, std::sync::atomic::Ordering::SeqCst);
        let mut plant = LammpsPlant {
            api,
            handle,
            coupling: coupling.clone(),
            neurons: coupling.neurons(),
            counts: Vec::new(),
            held: None,
            sensor: SensorWord::NONE,
            bolus_z: 0.0,
            boluses_z: Vec::new(),
            steps_done: 0,
            dt: 0.0,
            rank: 0,
            ranks: 1,
            timing: Timing::default(),
        };
        plant.rank = plant.setting("world_rank");
        plant.ranks = plant.setting("world_size");
        plant.load(&deck)?;
        plant.couple()?;
        Ok(plant)
    }

    /// Runs the deck from its own folder.
    fn load(&mut self, deck: &Path) -> Result<(), LammpsError> {
        let dir = deck.parent().unwrap_or(Path::new("/"));
        let path = c_string(&deck.display().to_string())?;
        let _guard = CWD.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        let back = std::env::current_dir().map_err(|source| LammpsError::Io { path: ".".into(), source })?;
        std::env::set_current_dir(dir)
            .map_err(|source| LammpsError::Io { path: dir.to_path_buf(), source })?;
        // SAFETY: a live handle and a valid C string.
        unsafe { (self.api.file)(self.handle, path.as_ptr()) };
        let restored = std::env::set_current_dir(&back);
        restored.map_err(|source| LammpsError::Io { path: back, source })
    }

    /// The coupling's commands, the checks of its names, the sensing computes and the set-up.
    fn couple(&mut self) -> Result<(), LammpsError> {
        let coupling = self.coupling.clone();
        for command in &coupling.commands {
            self.command(command)?;
        }
        let rings = &coupling.ring;
        let mut groups = vec![("bolus", coupling.bolus.as_str()), ("contract", coupling.contract.as_str())];
        groups.extend(coupling.boluses.iter().map(|b| ("boluses", b.as_str())));
        groups.extend(
            rings
                .iter()
                .filter(|r| r.ids.is_empty())
                .flat_map(|r| [("ring sense", r.sense.as_str()), ("ring contract", r.contract.as_str())]),
        );
        for (field, group) in groups {
            if !self.has_id("group", group)? {
                return Err(invalid(format!("coupling {field} = {group:?}: no such group in the deck")));
            }
        }
        for name in coupling.force.iter().filter(|v| !v.is_empty()) {
            if !self.has_id("variable", name)? {
                return Err(invalid(format!("coupling force = {name:?}: no such variable in the deck")));
            }
        }
        let dt = self.global_f64("dt")?;
        self.dt = dt;
        // Each atom's chunk: its ring's number from 1 (0: in no ring).
        let member = |r: &super::coupling::RingGroups| match r.id_range() {
            Some((lo, hi)) => format!("(id>={lo})*(id<={hi})"),
            None => format!("gmask({})", r.sense),
        };
        let chunk: Vec<String> =
            rings.iter().enumerate().map(|(k, r)| format!("{}*{}", k + 1, member(r))).collect();
        let mut setup = vec![
            format!("variable {PREFIX}_radial atom sqrt(x*x+y*y)-{:?}", coupling.radius),
            format!("variable {PREFIX}_ring atom {}", chunk.join("+")),
            format!("compute {PREFIX}_rings all chunk/atom v_{PREFIX}_ring nchunk once ids once compress no"),
            format!("compute {PREFIX}_sense all reduce/chunk {PREFIX}_rings sum v_{PREFIX}_radial"),
            format!("variable {PREFIX}_one atom 1"),
            format!("compute {PREFIX}_counts all reduce/chunk {PREFIX}_rings sum v_{PREFIX}_one"),
            format!("compute {PREFIX}_bolus {} com", coupling.bolus),
            format!("group {PREFIX}_kick empty"),
        ];
        for (i, group) in coupling.boluses.iter().enumerate() {
            setup.push(format!("compute {PREFIX}_bolus{i} {group} com"));
        }
        for (sign, name) in [(1.0, "on"), (-1.0, "off")] {
            for (axis, force) in ["x", "y", "z"].iter().zip(&coupling.force) {
                if !force.is_empty() {
                    let kick = sign * 0.5 * dt;
                    setup.push(format!("variable {PREFIX}_{name}_{axis} atom {kick:?}*v_{force}/mass"));
                }
            }
        }
        setup.push(format!("group {} clear", coupling.contract));
        setup.push("run 0 post no".into());
        self.commands(&setup)?;
        let size = self.compute_ptr(&format!("{PREFIX}_sense"), SIZE_VECTOR)?.cast::<c_int>();
        // SAFETY: LAMMPS returns a pointer to the compute's vector length (an int) or null.
        let size = unsafe { size.as_ref() }.copied().unwrap_or(0);
        if size as usize != rings.len() {
            return Err(invalid(format!(
                "coupling: the sense groups make {size} chunks, expected one per ring ({}); a sense group must not overlap another",
                rings.len()
            )));
        }
        self.counts = self.compute_vector(&format!("{PREFIX}_counts"), rings.len())?.to_vec();
        if let Some(k) = self.counts.iter().position(|&n| n < 1.0) {
            let r = &rings[k];
            let what = if r.ids.is_empty() {
                format!("sense group {:?}", r.sense)
            } else {
                format!("ids {:?}", r.ids)
            };
            return Err(invalid(format!("coupling ring {k}: {what} holds no atoms")));
        }
        if let Some(ring) = self.measure()? {
            return Err(invalid(format!("ring {ring}: the displacement at the start is not finite")));
        }
        Ok(())
    }

    fn setting(&self, name: &str) -> i32 {
        let Ok(name) = c_string(name) else { return -1 };
        // SAFETY: a live handle and a valid C string.
        unsafe { (self.api.extract_setting)(self.handle, name.as_ptr()) }
    }

    fn has_id(&self, category: &str, name: &str) -> Result<bool, LammpsError> {
        let (c, n) = (c_string(category)?, c_string(name)?);
        // SAFETY: a live handle and valid C strings.
        Ok(unsafe { (self.api.has_id)(self.handle, c.as_ptr(), n.as_ptr()) } == 1)
    }

    fn global_f64(&self, name: &str) -> Result<f64, LammpsError> {
        let c = c_string(name)?;
        // SAFETY: a live handle; "dt" is a double in LAMMPS (extract_global's documented type).
        let p = unsafe { (self.api.extract_global)(self.handle, c.as_ptr()) }.cast::<f64>();
        // SAFETY: null or a pointer to LAMMPS's double.
        unsafe { p.as_ref() }.copied().ok_or_else(|| invalid(format!("LAMMPS has no global {name}")))
    }

    fn compute_ptr(&self, name: &str, kind: c_int) -> Result<*mut std::ffi::c_void, LammpsError> {
        let c = c_string(name)?;
        // SAFETY: a live handle and a valid C string.
        let p = unsafe { (self.api.extract_compute)(self.handle, c.as_ptr(), STYLE_GLOBAL, kind) };
        if p.is_null() {
            return Err(invalid(format!("LAMMPS compute {name} has no global vector")));
        }
        Ok(p)
    }

    /// The global vector of compute `name`, `len` values (computed now if not current).
    fn compute_vector(&self, name: &str, len: usize) -> Result<&[f64], LammpsError> {
        let p = self.compute_ptr(name, TYPE_VECTOR)?.cast::<f64>();
        // SAFETY: LAMMPS's compute vector holds at least `len` doubles (checked at set-up) and is
        // not touched until the next command, before which the slice is dropped.
        Ok(unsafe { std::slice::from_raw_parts(p, len) })
    }

    fn command(&mut self, text: &str) -> Result<(), LammpsError> {
        let c = c_string(text)?;
        // SAFETY: a live handle and a valid C string.
        let done = unsafe { (self.api.command)(self.handle, c.as_ptr()) };
        if done.is_null() && !text.trim().is_empty() && !text.trim_start().starts_with('#') {
            return Err(LammpsError::Failed {
                command: text.into(),
                status: "LAMMPS".into(),
                message: "the command was not executed".into(),
            });
        }
        Ok(())
    }

    fn commands(&mut self, lines: &[String]) -> Result<(), LammpsError> {
        let c = c_string(&lines.join("\n"))?;
        // SAFETY: a live handle and a valid C string.
        unsafe { (self.api.commands_string)(self.handle, c.as_ptr()) };
        Ok(())
    }

    /// Reads the sensor word and the bolus position from the computes; `Some(ring)` when a
    /// ring's displacement is not finite.
    fn measure(&mut self) -> Result<Option<usize>, LammpsError> {
        let rings = self.counts.len();
        let sums = self.compute_vector(&format!("{PREFIX}_sense"), rings)?;
        let displacements: Vec<f64> = sums.iter().zip(&self.counts).map(|(s, n)| s / n).collect();
        self.boluses_z.clear();
        if self.coupling.boluses.is_empty() {
            let z = self.compute_vector(&format!("{PREFIX}_bolus"), 3)?[2];
            self.boluses_z.push(z);
        }
        for i in 0..self.coupling.boluses.len() {
            let z = self.compute_vector(&format!("{PREFIX}_bolus{i}"), 3)?[2];
            self.boluses_z.push(z);
        }
        self.sensor = crate::sensor_word(
            &displacements,
            self.coupling.threshold,
            self.coupling.sensor,
            self.coupling.sensing,
            &self.neurons,
        );
        // The mean as the native plant takes it (one bolus: its z, exactly).
        self.bolus_z = match self.boluses_z.as_slice() {
            [one] => *one,
            all => all.iter().sum::<f64>() / all.len() as f64,
        };
        Ok(displacements.iter().position(|d| !d.is_finite()))
    }

    /// The union of the muscles of `word`'s rings (their groups, or their atom IDs), as group
    /// commands on `group`.
    fn group_commands(&self, group: &str, word: ActuatorWord, out: &mut Vec<String>) {
        let mut members: Vec<&str> = Vec::new();
        for (k, r) in self.coupling.ring.iter().enumerate() {
            let muscle = if r.ids.is_empty() { r.contract.as_str() } else { r.ids.as_str() };
            if word.contracts(k as u32) && !members.contains(&muscle) {
                members.push(muscle);
            }
        }
        out.push(format!("group {group} clear"));
        if !members.is_empty() {
            // Every ring has the same form (Coupling::validate).
            let how = if self.coupling.ring[0].ids.is_empty() { "union" } else { "id" };
            out.push(format!("group {group} {how} {}", members.join(" ")));
        }
    }

    /// The half-kick's share of switching `word`'s rings on (`on`) or off, as commands.
    fn kick_commands(&self, word: ActuatorWord, name: &str, out: &mut Vec<String>) {
        if word == ActuatorWord::RELAXED {
            return;
        }
        let group = format!("{PREFIX}_kick");
        self.group_commands(&group, word, out);
        let v: Vec<String> = ["x", "y", "z"]
            .iter()
            .zip(&self.coupling.force)
            .map(|(axis, f)| if f.is_empty() { "NULL".into() } else { format!("v_{PREFIX}_{name}_{axis}") })
            .collect();
        out.push(format!("velocity {group} set {} sum yes units box", v.join(" ")));
    }

    fn blow_up(&self, cause: Cause) -> BlowUp {
        BlowUp {
            step: self.steps_done,
            substep: 0,
            substeps: self.coupling.substeps,
            time: self.steps_done as f64 * self.dt * f64::from(self.coupling.substeps),
            cause,
        }
    }

    /// This process's rank in LAMMPS's MPI world (0 without MPI).
    pub fn rank(&self) -> i32 {
        self.rank
    }

    /// Ranks LAMMPS decomposes the domain over.
    pub fn ranks(&self) -> i32 {
        self.ranks
    }

    /// Time spent so far in [`Plant::step`], and inside LAMMPS's `run` of it.
    pub fn timing(&self) -> Timing {
        self.timing
    }

    /// LAMMPS's version date (e.g. 20210929).
    pub fn version(&self) -> i32 {
        // SAFETY: a live handle.
        unsafe { (self.api.version)(self.handle) }
    }

    /// The coupling this plant runs.
    pub fn coupling(&self) -> &Coupling {
        &self.coupling
    }
}

impl Plant for LammpsPlant {
    fn rings(&self) -> u32 {
        self.coupling.ring.len() as u32
    }

    fn steps(&self) -> u32 {
        self.coupling.steps
    }

    fn steps_done(&self) -> u64 {
        self.steps_done
    }

    fn sense(&self) -> SensorWord {
        self.sensor
    }

    fn step(&mut self, actuator: &ActuatorWord) -> Result<StepOutcome, BlowUp> {
        let actuator = *actuator;
        let clock = Instant::now();
        let mut lines = Vec::new();
        let pre = match self.held {
            None => {
                self.group_commands(&self.coupling.contract, actuator, &mut lines);
                "yes"
            }
            Some(held) if held != actuator => {
                let on = actuator.minus(&held);
                let off = held.minus(&actuator);
                self.kick_commands(on, "on", &mut lines);
                self.kick_commands(off, "off", &mut lines);
                self.group_commands(&self.coupling.contract, actuator, &mut lines);
                "no"
            }
            Some(_) => "no",
        };
        self.held = Some(actuator);
        self.steps_done += 1;
        // The commands are built here and hold no NUL, so they cannot fail to be passed on;
        // LAMMPS itself ends the process on an error.
        if !lines.is_empty() {
            self.commands(&lines).map_err(|_| self.blow_up(Cause::BolusNotFinite))?;
        }
        let run = format!("run {} pre {pre} post no", self.coupling.substeps);
        let inside = Instant::now();
        self.command(&run).map_err(|_| self.blow_up(Cause::BolusNotFinite))?;
        self.timing.run_seconds += inside.elapsed().as_secs_f64();
        let before = std::mem::take(&mut self.boluses_z);
        let measured = self.measure();
        self.timing.step_seconds += clock.elapsed().as_secs_f64();
        self.timing.steps += 1;
        if !self.bolus_z.is_finite() {
            return Err(self.blow_up(Cause::BolusNotFinite));
        }
        match measured {
            Ok(None) => {}
            // LAMMPS reports a ring's mean only: the particle is not known.
            Ok(Some(ring)) => return Err(self.blow_up(Cause::MembraneNotFinite { ring, particle: 0 })),
            Err(_) => return Err(self.blow_up(Cause::BolusNotFinite)),
        }
        // The mean of the boluses' steps, as the native plant's (one: the bolus's step).
        let dz = match (before.as_slice(), self.boluses_z.as_slice()) {
            ([z0], [z]) => z - z0,
            (z0, z) => z.iter().zip(z0).map(|(a, b)| a - b).sum::<f64>() / z.len() as f64,
        };
        Ok(StepOutcome { sensor: self.sensor, dz })
    }

    fn bolus_z(&self) -> f64 {
        self.bolus_z
    }

    fn bolus_count(&self) -> usize {
        self.boluses_z.len()
    }

    fn bolus_z_of(&self, i: usize) -> f64 {
        self.boluses_z.get(i).copied().unwrap_or(f64::NAN)
    }
}

impl Drop for LammpsPlant {
    fn drop(&mut self) {
        // SAFETY: the handle is live and closed once.
        unsafe { (self.api.close)(self.handle) };
    }
}
