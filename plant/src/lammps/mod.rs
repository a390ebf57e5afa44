//! LAMMPS export of a scene (data file + input deck) for the independent check of the physics.
//!
//! [`export`] writes, into one directory:
//!
//! - `data.lammps`: every atom at its tether point (the spring rest position) and every bead
//!   of every bolus, all coordinates at full (round-trip) precision; `atom_style sphere`, type
//!   1 = membrane (diameter `thickness`), type k + 2 = bead k in bolus order (one rigid bolus:
//!   type 2, diameter `bolus_diameter`), masses set with `set type T mass` (not through a
//!   density). With bonded beads `atom_style hybrid sphere bond` and a `Bonds` section
//!   (`bond_style harmonic`, K = k_b / 2, r0 = spacing; each bond's type pair excluded from the
//!   pair lists, which ignore `special_bonds` in LAMMPS 20210929).
//! - `start.lammps`: `set atom ID x .. y .. z .. vx .. vy .. vz ..` for every atom, moving
//!   them from the anchors to the plant's start state. `fix spring/self` takes its rest
//!   positions from the atoms when it is defined, so the deck reads the data file, defines the
//!   fix, and only then includes this file.
//! - `in.lammps`: the deck. `units lj`, box `f f p` (periodic in z with period `length`),
//!   `pair_style gran/hertz/history k_n 0 gamma_n 0 0 0` (Hertz normal force, no tangential
//!   part), membrane-membrane pairs excluded, `fix spring/self k_s xyz` on the membrane
//!   (with `k_s` faults: a group `stiff<i>` of the rings of each other stiffness and its own
//!   `fix spring/self`, the scene's `k_s` on the rest, group `tethered`),
//!   `fix nve` (velocity Verlet), timestep = `scene.physics_dt()`, and the contraction as
//!   `fix addforce` on the group `contract`: F = -(f_c/n) (x, y, 0)/sqrt(x^2+y^2).
//!   - [`Actuation::Fixed`]: the group holds the word's rings all episode, one
//!     `run steps*substeps`, and `fix print` writes the bolus's unwrapped z every control
//!     period to `trajectory.txt` (a column per bolus: the mean of its beads). The word
//!     acts from the first half-kick (the run's setup computes the forces), which is the
//!     plant's zero-order hold.
//!   - [`Actuation::Window`]: the deck stops before any run; `driver.py` (Debian's
//!     `python3-lammps`) reads it, then each control step reads the positions, finds the
//!     firing ring as the plant does, redefines `contract` from the window and runs one
//!     control period with `run substeps post no`: `pre yes` when the word changed (forces
//!     recomputed before the first half-kick: zero-order hold), `pre no` when it did not (the
//!     forces of the last step are kept, as the plant keeps them; see [`Options`]).
//!
//! Run it with [`run`] (or by hand: `cd DIR && lmp -in in.lammps`, or
//! `/usr/bin/python3 DIR/driver.py`), read the trajectory back with [`read_trajectory`].
//! LAMMPS comes from `scripts/install-lammps.sh`.
//!
//! The exported start is the plant's state (positions and velocities); it reproduces the plant
//! exactly when `start` is fresh from [`Oesophagus::new`] (the plant's force state at a later
//! step also depends on the velocities its last force call saw, which a deck cannot carry).

use crate::oesophagus::Oesophagus;
use controller::{ActuatorWord, Window};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

mod agreement;
mod coupling;
mod files;
mod in_process;
mod library;
pub use agreement::{Agreement, AgreementError, PlantRun};
pub use coupling::{Coupling, CouplingError, CouplingFault, FieldError, RingGroups};
use files::{data_file, deck, driver, exportable, start_file};
pub use in_process::{launcher_rank, LammpsPlant, Timing};
pub use library::{finalize_mpi, library_available, LibraryError, NulInText};

/// The Python driver for window policies; [`export`] fills in its parameters.
const DRIVER_TEMPLATE: &str = include_str!("../../lammps/driver.py");
/// The line of [`DRIVER_TEMPLATE`] replaced by the parameters.
const DRIVER_PARAMS: &str = "# @PARAMS@";

/// What to tell someone whose machine lacks LAMMPS.
pub const INSTALL_HINT: &str = "LAMMPS is not installed: run `bash scripts/install-lammps.sh` (Debian packages lammps and python3-lammps)";

/// Where scripts/install-lammps.sh puts the `liblammps.so` symlink python3-lammps needs.
pub const DEFAULT_LIBDIR: &str = "/usr/local/lib/peristalsis-lammps";

/// Which muscles contract during the exported episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Actuation {
    /// One absolute word held all episode (no coupling: one `run`).
    Fixed(ActuatorWord),
    /// A window around the firing ring, decided each control step (coupled through Python).
    Window(Window),
}

/// Knobs of the export that are not part of the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Options {
    /// Window driver only: start every control period with `run substeps pre yes post no`
    /// (forces recomputed at the current velocity each period) instead of only when the word
    /// changes. The plant recomputes only on a change, so this departs from it through the
    /// contact damping (a diagnostic of that convention; off by default).
    pub setup_every_step: bool,
}

/// The files an export wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Export {
    /// The directory holding everything; decks and driver use paths relative to it.
    pub dir: PathBuf,
    /// The LAMMPS input deck (for a window policy: the setup the driver reads).
    pub input: PathBuf,
    /// The Python driver, for [`Actuation::Window`].
    pub driver: Option<PathBuf>,
    /// Where the run writes the bolus trajectory (see [`read_trajectory`]).
    pub trajectory: PathBuf,
    /// Where LAMMPS writes its log.
    pub log: PathBuf,
    /// Control steps in the episode (the trajectory has `steps + 1` entries).
    pub steps: u32,
}

/// What one LAMMPS run gave.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// The (first) bolus's unwrapped z at the start and after every control step (`steps + 1` values).
    pub trajectory: Vec<f64>,
    /// Every bolus's centre (the mean of its beads'), unwrapped z, as `trajectory`; bolus by bolus.
    pub boluses: Vec<Vec<f64>>,
    /// Wall time of the whole process (LAMMPS start-up, reading, runs; Python too for a driver).
    pub wall_seconds: f64,
    /// Sum of LAMMPS's own "Loop time" over the runs in the log (the time stepping alone).
    pub loop_seconds: Option<f64>,
}

/// Why an export or a run failed.
#[derive(Debug, thiserror::Error)]
pub enum LammpsError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("export: {0}")]
    Invalid(String),
    /// The program ran, and said LAMMPS is missing (`reason`: its words).
    #[error("{INSTALL_HINT} (cannot start `{program}`: {reason})")]
    NotInstalled { program: String, reason: String },
    /// The program is not there.
    #[error("{INSTALL_HINT} (cannot start `{program}`)")]
    NotStarted {
        program: String,
        #[source]
        source: std::io::Error,
    },
    /// The LAMMPS library did not load (the same for the whole process).
    #[error("{INSTALL_HINT}")]
    Library(#[source] &'static LibraryError),
    #[error(transparent)]
    Coupling(#[from] CouplingError),
    /// The coupling given to [`LammpsPlant::open`] is out of range.
    #[error("coupling")]
    CouplingField(#[from] FieldError),
    #[error(transparent)]
    Nul(#[from] NulInText),
    #[error("`{command}` failed ({status}): {message}")]
    Failed { command: String, status: String, message: String },
    #[error("trajectory {path}, line {line}: {reason}")]
    Trajectory { path: PathBuf, line: usize, reason: String },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> LammpsError + '_ {
    move |source| LammpsError::Io { path: path.to_path_buf(), source }
}

/// A number LAMMPS (strtod) and Python read back as exactly this double (shortest round trip).
fn num(v: f64) -> String {
    format!("{v:?}")
}

/// Writes the LAMMPS export of the plant `start` (its scene and its start
/// state) into `dir` (created if needed). Only exact from a fresh
/// `Oesophagus::new`.
pub fn export(start: &Oesophagus, actuation: &Actuation, dir: &Path) -> Result<Export, LammpsError> {
    export_with(start, actuation, dir, &Options::default())
}

/// Checks that `start` can be run by LAMMPS, writes its data and start files
/// into `dir`, and returns the writer of the deck's other files. The plant's
/// own scene is used: validated when it was built, and with the substeps it
/// really runs (unsafe_step = "substep" may have raised them).
fn deck_writer<'a>(
    start: &Oesophagus,
    dir: &'a Path,
) -> Result<impl Fn(&str, &str) -> Result<PathBuf, LammpsError> + 'a, LammpsError> {
    let scene = start.scene();
    exportable(scene)?;
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let write = move |name: &str, text: &str| -> Result<PathBuf, LammpsError> {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(io(&path))?;
        Ok(path)
    };
    write("data.lammps", &data_file(scene, start))?;
    write("start.lammps", &start_file(scene, start))?;
    Ok(write)
}

/// [`export`] with non-default [`Options`].
pub fn export_with(
    start: &Oesophagus,
    actuation: &Actuation,
    dir: &Path,
    options: &Options,
) -> Result<Export, LammpsError> {
    let scene = start.scene();
    let write = deck_writer(start, dir)?;
    let input = write("in.lammps", &deck(scene, actuation))?;
    let driver = match actuation {
        Actuation::Fixed(_) => None,
        Actuation::Window(window) => {
            let path = write("driver.py", &driver(scene, *window, options))?;
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                let _ = std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755));
            }
            Some(path)
        }
    };
    Ok(Export {
        dir: dir.to_path_buf(),
        input,
        driver,
        trajectory: dir.join("trajectory.txt"),
        log: dir.join("log.lammps"),
        steps: scene.steps,
    })
}

/// Writes the project's own deck of the plant `start` (as for a window policy: no `run`) and its
/// generated coupling into `dir`; returns the coupling file's path, for [`LammpsPlant::open`]
/// through [`Coupling::read`]. Only exact from a fresh `Oesophagus::new`.
pub fn export_coupled(start: &Oesophagus, dir: &Path) -> Result<PathBuf, LammpsError> {
    let scene = start.scene();
    let write = deck_writer(start, dir)?;
    write("in.lammps", &deck(scene, &Actuation::Window(Window::HUMAN)))?;
    write("coupling.toml", &Coupling::for_export(scene).to_toml())
}

/// The LAMMPS plant of `start` (the project's own deck and coupling, written into `dir`; its
/// log there too).
pub fn open_export(start: &Oesophagus, dir: &Path) -> Result<LammpsPlant, LammpsError> {
    let path = export_coupled(start, dir)?;
    let coupling = Coupling::read(&path)?;
    LammpsPlant::open(&coupling, Some(&dir.join("log.lammps")))
}

/// Reads a trajectory file ("step z.." lines, one z per bolus, `#` comments): per control
/// step, every bolus's z.
pub fn read_trajectory(path: &Path) -> Result<Vec<Vec<f64>>, LammpsError> {
    // One short line per control step: 4 GiB holds the longest episode (10^8 steps).
    let text = crate::capped::read_to_string(path, 4 << 30).map_err(|e| io(path)(e.into()))?;
    let bad =
        |line: usize, reason: String| LammpsError::Trajectory { path: path.to_path_buf(), line, reason };
    let mut out: Vec<Vec<f64>> = Vec::new();
    let mut last_step: Option<u64> = None;
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut fields = line.split_whitespace();
        let step = fields.next().unwrap_or_default();
        let zs: Vec<&str> = fields.collect();
        if zs.is_empty() || out.first().is_some_and(|first| first.len() != zs.len()) {
            let want = out.first().map_or("one or more".into(), |f| f.len().to_string());
            return Err(bad(i + 1, format!("expected `step` and {want} z, got `{line}`")));
        }
        let step: u64 = step.parse().map_err(|e| bad(i + 1, format!("step `{step}`: {e}")))?;
        if last_step.is_some_and(|s| step <= s) {
            return Err(bad(i + 1, format!("step {step} does not follow step {}", last_step.unwrap_or(0))));
        }
        let mut row = Vec::with_capacity(zs.len());
        for z in zs {
            let z: f64 = z.parse().map_err(|e| bad(i + 1, format!("z `{z}`: {e}")))?;
            if !z.is_finite() {
                return Err(bad(i + 1, format!("z = {z}: the run blew up")));
            }
            row.push(z);
        }
        last_step = Some(step);
        out.push(row);
    }
    Ok(out)
}

/// Whether `lmp` can be started (`lmp -h`).
pub fn lmp_available() -> bool {
    Command::new(lmp_program()).arg("-h").output().map(|o| o.status.success()).unwrap_or(false)
}

/// The LAMMPS binary: `$PERISTALSIS_LMP`, else `lmp`.
fn lmp_program() -> String {
    std::env::var("PERISTALSIS_LMP").unwrap_or_else(|_| "lmp".into())
}

/// The Python for the driver: `$PERISTALSIS_PYTHON`, else Debian's `/usr/bin/python3`, which
/// sees python3-lammps (a pyenv or venv `python3` first on PATH may not).
fn python_program() -> String {
    std::env::var("PERISTALSIS_PYTHON").unwrap_or_else(|_| {
        if Path::new("/usr/bin/python3").exists() {
            "/usr/bin/python3".into()
        } else {
            "python3".into()
        }
    })
}

/// Runs an export (LAMMPS alone, or the Python driver) in its directory and reads the result.
pub fn run(export: &Export) -> Result<Run, LammpsError> {
    run_on(export, 1)
}

/// [`run`] on `ranks` MPI ranks: a fixed word's deck under `mpirun -np
/// ranks lmp` (`$PERISTALSIS_MPIRUN`, else `mpirun`) when `ranks > 1`. The
/// window driver runs on one rank (refused otherwise).
pub fn run_on(export: &Export, ranks: u32) -> Result<Run, LammpsError> {
    let _ = std::fs::remove_file(&export.trajectory);
    let mut command = match &export.driver {
        None if ranks > 1 => {
            let mut c = Command::new(std::env::var("PERISTALSIS_MPIRUN").unwrap_or_else(|_| "mpirun".into()));
            c.args(["--allow-run-as-root", "--oversubscribe", "-np", &ranks.to_string(), &lmp_program()]);
            c.args(["-in", "in.lammps", "-log", "log.lammps", "-screen", "none", "-nocite"]);
            c
        }
        None => {
            let mut c = Command::new(lmp_program());
            c.args(["-in", "in.lammps", "-log", "log.lammps", "-screen", "none", "-nocite"]);
            c
        }
        Some(_) if ranks > 1 => {
            return Err(LammpsError::Invalid(format!(
                "ranks = {ranks}: the window driver runs on 1 rank (the in-process plant runs on several)"
            )))
        }
        Some(driver) => {
            let mut c = Command::new(python_program());
            c.arg(driver.file_name().unwrap_or(driver.as_os_str()));
            let libdir = std::env::var("PERISTALSIS_LAMMPS_LIBDIR").unwrap_or_else(|_| DEFAULT_LIBDIR.into());
            if Path::new(&libdir).join("liblammps.so").exists() {
                let path = match std::env::var("LD_LIBRARY_PATH") {
                    Ok(p) if !p.is_empty() => format!("{libdir}:{p}"),
                    _ => libdir,
                };
                c.env("LD_LIBRARY_PATH", path);
            }
            c
        }
    };
    command.current_dir(&export.dir);
    // Debian's LAMMPS links Open MPI, whose default transport probing costs ~0.25 s per start;
    // one process needs only ob1. (Ignored by other MPIs; an explicit setting wins.)
    if std::env::var_os("OMPI_MCA_pml").is_none() {
        command.env("OMPI_MCA_pml", "ob1");
    }
    let shown = format!("{:?}", command);
    let started = Instant::now();
    let output = command.output().map_err(|e| {
        let program = command.get_program().to_string_lossy().into_owned();
        if e.kind() == std::io::ErrorKind::NotFound {
            LammpsError::NotStarted { program, source: e }
        } else {
            LammpsError::Io { path: PathBuf::from(program), source: e }
        }
    })?;
    let wall_seconds = started.elapsed().as_secs_f64();
    let log = crate::capped::read_to_string(&export.log, 256 << 20).unwrap_or_default();
    if !output.status.success() || !export.trajectory.exists() {
        let mut message: Vec<&str> = log.lines().filter(|l| l.contains("ERROR")).collect();
        let stderr = String::from_utf8_lossy(&output.stderr);
        if message.is_empty() {
            message = stderr.lines().rev().take(12).collect::<Vec<_>>().into_iter().rev().collect();
        }
        if stderr.contains("No module named 'lammps'") || stderr.contains("liblammps") {
            return Err(LammpsError::NotInstalled { program: shown, reason: message.join(" | ") });
        }
        return Err(LammpsError::Failed {
            command: shown,
            status: output.status.to_string(),
            message: message.join(" | "),
        });
    }
    let rows = read_trajectory(&export.trajectory)?;
    if rows.len() != export.steps as usize + 1 {
        return Err(LammpsError::Trajectory {
            path: export.trajectory.clone(),
            line: 0,
            reason: format!("{} entries, expected steps + 1 = {}", rows.len(), export.steps + 1),
        });
    }
    let count = rows.first().map_or(0, Vec::len);
    let boluses: Vec<Vec<f64>> = (0..count).map(|i| rows.iter().map(|r| r[i]).collect()).collect();
    let trajectory = boluses.first().cloned().unwrap_or_default();
    Ok(Run { trajectory, boluses, wall_seconds, loop_seconds: loop_seconds(&log) })
}

/// Sum of "Loop time of T on P procs for N steps" over a LAMMPS log.
fn loop_seconds(log: &str) -> Option<f64> {
    let times: Vec<f64> = log
        .lines()
        .filter_map(|l| l.strip_prefix("Loop time of "))
        .filter_map(|rest| rest.split_whitespace().next()?.parse().ok())
        .collect();
    (!times.is_empty()).then(|| times.iter().sum())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    #[test]
    fn export_writes_exact_numbers_and_the_fix_before_the_start() {
        let scene = Scene::default();
        let plant = Oesophagus::new(&scene).unwrap();
        let dir = std::env::temp_dir().join(format!("plant-lammps-unit-{}", std::process::id()));
        let e = export(&plant, &Actuation::Fixed(ActuatorWord::from_bits(0b11 << 8)), &dir).unwrap();
        let deck = std::fs::read_to_string(&e.input).unwrap();
        assert!(deck.find("spring/self").unwrap() < deck.find("include start.lammps").unwrap());
        assert!(deck.contains("group contract id 193:216 217:240"));
        assert!(deck.contains("pair_style gran/hertz/history 1000.0 0.0 1.0 0.0 0.0 0"));
        // One rigid bolus: the deck of before several boluses, no bonds, one bolus type.
        assert!(deck.contains("atom_style sphere\n") && !deck.contains("bond") && !deck.contains("bolus1"));
        let data = std::fs::read_to_string(dir.join("data.lammps")).unwrap();
        assert!(data.contains("481 atoms\n2 atom types\n") && !data.contains("Bonds"));
        let start = std::fs::read_to_string(dir.join("start.lammps")).unwrap();
        let first = start.lines().nth(1).unwrap();
        let x: f64 = first.split_whitespace().nth(4).unwrap().parse().unwrap();
        assert_eq!(x, plant.membrane_positions()[0].x);
        assert!(e.driver.is_none());
        let w = export(&plant, &Actuation::Window(Window::HUMAN), &dir).unwrap();
        let py = std::fs::read_to_string(w.driver.unwrap()).unwrap();
        assert!(py.contains("WINDOW_BITS = (0, 1)") && !py.contains(DRIVER_PARAMS));
        std::fs::write(&e.trajectory, "# step zu\n0 4.2\n1 4.25\n").unwrap();
        assert_eq!(read_trajectory(&e.trajectory).unwrap(), vec![vec![4.2], vec![4.25]]);
        std::fs::write(&e.trajectory, "0 4.2\n0 4.3\n").unwrap();
        assert!(read_trajectory(&e.trajectory).is_err());
        std::fs::write(&e.trajectory, "0 4.2 7.5\n1 4.3\n").unwrap();
        assert!(read_trajectory(&e.trajectory).is_err());
        assert_eq!(
            loop_seconds("x\nLoop time of 0.5 on 1 procs for 4 steps\nLoop time of 0.25 on 1 procs"),
            Some(0.75)
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
