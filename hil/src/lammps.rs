//! LAMMPS from the tool's side: a scene's deck written as a whole
//! (`peristalsis lammps`), the native plant checked against LAMMPS on it,
//! and LAMMPS opened in process as the plant of a run (`--plant lammps`).
//! The check is the cross-check tests' own comparison
//! ([`plant::lammps::Agreement`]) with a verdict, so a disagreement fails the
//! command as it fails a test.

use crate::output::{OutputError, Results};
use plant::lammps::{
    Actuation, Agreement, AgreementError, Coupling, Export, LammpsError, LammpsPlant, PlantRun,
};
use plant::{BlowUp, Oesophagus};
use std::path::{Path, PathBuf};

/// The largest per-step |z| difference the cross-check tests allow on
/// a moving bolus (measured: below 5e-11 over 400 steps).
pub const DEFAULT_TOLERANCE: f64 = 1e-9;

/// The plant against LAMMPS on one exported deck.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CrossCheck {
    /// Every bolus, every control step.
    pub agreement: Agreement,
    /// The largest per-step |z| difference allowed.
    pub tolerance: f64,
    /// Wall time of the plant's stepping.
    pub plant_seconds: f64,
    /// Wall time of the LAMMPS process (start-up included).
    pub lammps_wall_seconds: f64,
    /// LAMMPS's own loop time, from its log.
    pub lammps_loop_seconds: Option<f64>,
}

/// Why an export or a cross-check did not give a verdict.
#[derive(Debug, thiserror::Error)]
pub enum LammpsRunError {
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Lammps(#[from] LammpsError),
    #[error("the plant blew up")]
    Plant(#[from] BlowUp),
    #[error("LAMMPS's trajectory does not match the scene")]
    Agreement(#[from] AgreementError),
    #[error("--tolerance {0}: must be a positive number")]
    Tolerance(f64),
    #[error("--coupling {}: {coupling} rings, but the scene (and the controller) has {scene}; set --set rings={coupling}", path.display())]
    CouplingRings { path: PathBuf, coupling: usize, scene: usize },
}

/// The LAMMPS plant of `start`: its own export, in a scratch folder of this
/// process, or the deck a coupling file names. Returns the folder to remove
/// when the run is over.
pub fn open_plant(
    start: &Oesophagus,
    coupling: Option<&Path>,
) -> Result<(LammpsPlant, PathBuf), LammpsRunError> {
    let dir = std::env::temp_dir().join(format!("peristalsis-lammps-{}", std::process::id()));
    let plant = match coupling {
        Some(path) => {
            let coupling = Coupling::read(path).map_err(LammpsError::from)?;
            let scene = start.scene().rings as usize;
            if coupling.ring.len() != scene {
                return Err(LammpsRunError::CouplingRings {
                    path: path.to_path_buf(),
                    coupling: coupling.ring.len(),
                    scene,
                });
            }
            std::fs::create_dir_all(&dir).map_err(|cause| OutputError::Io { path: dir.clone(), cause })?;
            LammpsPlant::open(&coupling, Some(&dir.join("log.lammps")))?
        }
        None => plant::lammps::open_export(start, &dir)?,
    };
    Ok((plant, dir))
}

impl CrossCheck {
    /// Runs LAMMPS on `files` (exported from `start` under `actuation`) and the
    /// plant from `start`, and compares every bolus at every control step.
    pub fn run(
        start: &Oesophagus,
        actuation: &Actuation,
        files: &Export,
        tolerance: f64,
    ) -> Result<CrossCheck, LammpsRunError> {
        if !(tolerance > 0.0 && tolerance.is_finite()) {
            return Err(LammpsRunError::Tolerance(tolerance));
        }
        let lammps = plant::lammps::run(files)?;
        let plant = PlantRun::of(start, actuation)?;
        Ok(CrossCheck {
            agreement: Agreement::of_boluses(&plant.boluses, &lammps.boluses)?,
            tolerance,
            plant_seconds: plant.seconds,
            lammps_wall_seconds: lammps.wall_seconds,
            lammps_loop_seconds: lammps.loop_seconds,
        })
    }

    /// Whether every bolus stayed within the tolerance at every step.
    pub fn agrees(&self) -> bool {
        self.agreement.max_step_abs <= self.tolerance
    }
}

/// Exports the deck into `out` as a whole: into `out`'s stage, then
/// committed ([`Results`]), so a kill or a full disk leaves the previous
/// deck, never a data file of one scene with the input of another.
pub fn export_committed(
    start: &Oesophagus,
    actuation: &Actuation,
    out: &Path,
) -> Result<Export, LammpsRunError> {
    let mut results = Results::open(out)?;
    let stage = results.staging();
    let staged = plant::lammps::export(start, actuation, &stage)?;
    let listed = std::fs::read_dir(&stage)
        .and_then(|entries| entries.map(|e| e.map(|e| PathBuf::from(e.file_name()))).collect());
    let mut names: Vec<PathBuf> = listed.map_err(|cause| OutputError::Io { path: stage.clone(), cause })?;
    names.sort();
    for name in &names {
        results.adopt(name)?;
    }
    results.commit()?;
    let moved = |p: &Path| out.join(p.strip_prefix(&stage).unwrap_or(p));
    Ok(Export {
        dir: out.to_path_buf(),
        input: moved(&staged.input),
        driver: staged.driver.as_deref().map(moved),
        trajectory: moved(&staged.trajectory),
        log: moved(&staged.log),
        steps: staged.steps,
    })
}
