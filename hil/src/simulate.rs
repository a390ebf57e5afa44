//! `peristalsis simulate`: one episode under a policy (fixed, a table, a
//! replay), watched only as asked (trajectory, ParaView series, pictures,
//! map: nothing is copied for what was not asked), and its report. On the
//! native plant or on LAMMPS in process.

use crate::motility::{EpisodeRecord, Meter, Motility};
use crate::output::dump::{Dump, Failure, StopOnFailure, Stopped};
use crate::output::OutputError;
use crate::sil::choice::Choice;
use crate::viz::picture::{animate_tube, draw_tube, Snapshot};
use crate::viz::vtk::VtkSeries;
use crate::{lammps, run_episode};
use plant::{BlowUp, Oesophagus, Plant, Scene};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What to write of the episode, besides its report.
#[derive(Clone, Debug)]
pub struct Watch {
    /// An extended-XYZ trajectory.
    pub dump: Option<PathBuf>,
    /// A ParaView series (a folder).
    pub vtk: Option<PathBuf>,
    /// An animated SVG of the tube.
    pub animate: Option<PathBuf>,
    /// With `dump`, `vtk` and `animate`: every Nth control step (the start always).
    pub every: u64,
    /// The tube at `snapshots` moments, evenly spaced, as SVG.
    pub picture: Option<PathBuf>,
    pub snapshots: u32,
    /// The spatiotemporal map, as SVG.
    pub map: Option<PathBuf>,
    /// Runs of the episode from the same start (for timing); only the first is watched.
    pub repeat: u32,
}

impl Default for Watch {
    fn default() -> Self {
        Watch {
            dump: None,
            vtk: None,
            animate: None,
            every: 1,
            picture: None,
            snapshots: 5,
            map: None,
            repeat: 1,
        }
    }
}

/// Why an episode gave no report.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    #[error(transparent)]
    Plant(#[from] BlowUp),
    /// A file of `flag` could not be written.
    #[error("{flag}")]
    Output {
        flag: &'static str,
        #[source]
        source: OutputError,
    },
    /// The episode stopped early at a failed write of `flag`.
    #[error("{flag}")]
    Stopped {
        flag: &'static str,
        #[source]
        source: Stopped<BlowUp>,
    },
    #[error(transparent)]
    Lammps(#[from] lammps::LammpsRunError),
    #[error("--dump, --picture, --map, --vtk, --animate and --repeat need --plant native (LAMMPS writes its own dumps from the deck)")]
    LammpsWatch,
}

fn output(flag: &'static str) -> impl FnOnce(OutputError) -> SimulateError {
    move |source| SimulateError::Output { flag, source }
}

/// The start's residual forces (an exact static start has none).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Residual {
    pub membrane_max: f64,
    pub bolus: f64,
}

/// The episode in SI, for a scene with `[units]`.
#[derive(Clone, Debug, Serialize)]
pub struct InSi {
    pub final_dz_m: f64,
    pub bolus_dz_m: Vec<f64>,
    pub episode_time_s: f64,
    pub motility: Motility,
}

/// The files written, for the report's text.
#[derive(Clone, Debug, Default)]
pub struct Written {
    pub dump: Option<PathBuf>,
    pub picture: Option<PathBuf>,
    pub map: Option<PathBuf>,
    pub vtk: Option<PathBuf>,
    /// The animation and its frame count.
    pub animation: Option<(PathBuf, usize)>,
}

/// What any plant's episode gives, native or LAMMPS.
#[derive(Clone, Debug, Serialize)]
pub struct Outcome {
    pub policy: String,
    /// The boluses' mean axial distance.
    pub final_dz: f64,
    /// Each bolus's axial distance.
    pub bolus_dz: Vec<f64>,
    pub steps: u32,
    pub steps_without_firing: u32,
    pub max_firing: u32,
    pub mean_reward: f64,
    /// The first bolus's z at the end.
    pub final_bolus_z: f64,
}

impl Outcome {
    fn of(
        policy: &Choice,
        summary: &crate::EpisodeSummary,
        bolus_dz: Vec<f64>,
        final_bolus_z: f64,
    ) -> Outcome {
        Outcome {
            policy: policy.to_string(),
            final_dz: summary.final_dz,
            bolus_dz,
            steps: summary.steps,
            steps_without_firing: summary.steps_without_firing,
            max_firing: summary.max_firing,
            mean_reward: summary.mean_reward,
            final_bolus_z,
        }
    }

    /// The lines both reports print: the policy, then (after `final_dz`'s own line) the steps.
    fn lines(
        &self,
        f: &mut std::fmt::Formatter<'_>,
        final_dz: std::fmt::Arguments<'_>,
        steps: std::fmt::Arguments<'_>,
    ) -> std::fmt::Result {
        writeln!(f, "policy            {}", self.policy)?;
        writeln!(f, "final_dz          {:.9}  {final_dz}", self.final_dz)?;
        if self.bolus_dz.len() > 1 {
            let each: Vec<String> = self.bolus_dz.iter().map(|dz| format!("{dz:.9}")).collect();
            writeln!(f, "bolus_dz          {} (final_dz is their mean)", each.join(" "))?;
        }
        writeln!(f, "steps             {} {steps}", self.steps)?;
        writeln!(f, "no neuron fired   {} steps", self.steps_without_firing)?;
        if self.max_firing > 1 {
            writeln!(f, "most firing       {} at once", self.max_firing)?;
        }
        Ok(())
    }
}

/// One native episode: what `simulate --json` prints.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    #[serde(flatten)]
    pub episode: Outcome,
    /// The first bolus's z at the start (not printed in JSON).
    #[serde(skip)]
    pub start_bolus_z: f64,
    pub wall_seconds: f64,
    pub episode_seconds: f64,
    pub repeat: u32,
    pub setup_seconds: f64,
    pub start_residual_force: Residual,
    pub step_check: String,
    pub motility: Motility,
    /// The plant's own scene (with `unsafe_step = "substep"`, the substeps it runs).
    pub scene: Scene,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub si: Option<InSi>,
    #[serde(skip)]
    pub written: Written,
}

/// Runs `policy` on `start` (built in `setup_seconds`) and writes what `watch` asks for.
pub fn run(
    policy: &Choice,
    start: &Oesophagus,
    setup_seconds: f64,
    watch: &Watch,
) -> Result<Report, SimulateError> {
    let scene = start.scene().clone();
    let mut dump = watch
        .dump
        .as_deref()
        .map(|p| Dump::create(p, watch.every.max(1)))
        .transpose()
        .map_err(output("--dump"))?;
    let moments: Vec<u64> = match watch.picture {
        Some(_) => {
            let (last, k) = (u64::from(scene.steps), u64::from(watch.snapshots));
            (0..k).map(|i| if k == 1 { last } else { i * last / (k - 1) }).collect()
        }
        None => Vec::new(),
    };
    let mut snapshots = Vec::new();
    let mut vtk = watch.vtk.as_deref().map(VtkSeries::create).transpose().map_err(output("--vtk"))?;
    let mut frames = Vec::new();
    // The wave metrics are always measured (in memory of the tube's size); the map's record
    // (of the episode's length) only for a map.
    let mut meter = Meter::new(start);
    let mut map = watch.map.as_ref().map(|_| EpisodeRecord::new(start));
    // A failed dump or VTK write stops the episode at the next control step.
    let failure = Failure::default();

    let clock = Instant::now();
    let mut plant = start.clone();
    let mut controller = StopOnFailure::new(policy.controller(), &failure);
    let mut summary = run_episode(&mut plant, &mut controller, |moment| {
        let (p, word) = (moment.plant, moment.actuator());
        if let Some(dump) = dump.as_mut().filter(|_| !failure.failed()) {
            failure.record(dump.frame(p, word));
        }
        meter.record(p, word);
        if let Some(map) = map.as_mut() {
            map.record(p, word);
        }
        if moments.contains(&p.steps_done()) {
            snapshots.push(Snapshot::of(p, word));
        }
        if p.steps_done() % watch.every.max(1) == 0 {
            if let Some(series) = vtk.as_mut().filter(|_| !failure.failed()) {
                failure.record(series.write_frame(p, word));
            }
            if watch.animate.is_some() {
                frames.push(Snapshot::of(p, word));
            }
        }
    })
    .map_err(|e| match e {
        Stopped::Controller(blow_up) => SimulateError::Plant(blow_up),
        stopped => SimulateError::Stopped {
            flag: if watch.dump.is_some() { "--dump" } else { "--vtk" },
            source: stopped,
        },
    })?;
    for _ in 1..watch.repeat {
        plant = start.clone();
        summary = run_episode(&mut plant, &mut policy.controller(), |_| {})?;
    }
    let wall_seconds = clock.elapsed().as_secs_f64();
    let mut written = Written::default();
    if let Some(dump) = dump {
        written.dump = Some(dump.finish().map_err(output("--dump"))?);
    }
    if let Some(path) = &watch.picture {
        draw_tube(path, &snapshots, &plant).map_err(output("--picture"))?;
        written.picture = Some(path.clone());
    }
    if let (Some(path), Some(map)) = (&watch.map, &map) {
        crate::viz::map::draw_map(path, map, &policy.to_string()).map_err(output("--map"))?;
        written.map = Some(path.clone());
    }
    written.vtk = vtk.map(VtkSeries::finish).transpose().map_err(output("--vtk"))?;
    if let Some(path) = &watch.animate {
        animate_tube(path, &frames, &plant).map_err(output("--animate"))?;
        written.animation = Some((path.clone(), frames.len()));
    }

    let motility = meter.motility();
    let bolus_dz: Vec<f64> =
        (0..plant.bolus_count()).map(|i| plant.bolus_z_of(i) - start.bolus_z_of(i)).collect();
    let si = scene.units.as_ref().map(|units| InSi {
        final_dz_m: summary.final_dz * units.length,
        bolus_dz_m: bolus_dz.iter().map(|dz| dz * units.length).collect(),
        episode_time_s: f64::from(summary.steps) * scene.dt * units.time,
        motility: motility.in_si(units),
    });
    let (membrane_max, bolus) = start.residual_forces();
    Ok(Report {
        episode: Outcome::of(policy, &summary, bolus_dz, plant.bolus_position().z),
        start_bolus_z: start.bolus_position().z,
        wall_seconds,
        episode_seconds: wall_seconds / f64::from(watch.repeat.max(1)),
        repeat: watch.repeat,
        setup_seconds,
        start_residual_force: Residual { membrane_max, bolus },
        step_check: start.step_check().to_string(),
        motility,
        si,
        scene,
        written,
    })
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (scene, e) = (&self.scene, &self.episode);
        let moved = format_args!("(bolus z {:.6} -> {:.6})", self.start_bolus_z, e.final_bolus_z);
        e.lines(f, moved, format_args!("x dt {} ({} substeps)", scene.dt, scene.substeps))?;
        let r = self.start_residual_force;
        writeln!(f, "start residual    {:.2e} (membrane, max) {:.2e} (bolus)", r.membrane_max, r.bolus)?;
        writeln!(f, "step check        {}", self.step_check)?;
        writeln!(f, "motility          {}", self.motility)?;
        if let Some(si) = &self.si {
            writeln!(f, "in SI             final_dz {:.4} m over {:.3} s", si.final_dz_m, si.episode_time_s)?;
            writeln!(f, "motility (SI)     {} (m/s, s, Pa)", si.motility)?;
        }
        write!(
            f,
            "wall time         {:.3} ms per episode ({} run(s)), setup {:.3} ms",
            self.episode_seconds * 1e3,
            self.repeat,
            self.setup_seconds * 1e3
        )?;
        let w = &self.written;
        let files =
            [("trajectory", &w.dump), ("picture", &w.picture), ("map", &w.map), ("ParaView series", &w.vtk)];
        for (what, path) in files {
            if let Some(path) = path {
                write!(f, "\n{what:<18}{}", path.display())?;
            }
        }
        if let Some((path, frames)) = &w.animation {
            write!(f, "\nanimation         {} ({frames} frames)", path.display())?;
        }
        Ok(())
    }
}

/// One episode on LAMMPS in process: what `simulate --plant lammps --json` prints.
#[derive(Clone, Debug, Serialize)]
pub struct LammpsReport {
    #[serde(flatten)]
    pub episode: Outcome,
    pub plant: &'static str,
    pub lammps_version: i32,
    pub ranks: i32,
    pub coupling: Option<PathBuf>,
    pub wall_seconds: f64,
    pub setup_seconds: f64,
    pub step_seconds: f64,
    pub run_seconds_per_step: f64,
    pub coupling_seconds_per_step: f64,
    pub coupling_share: f64,
    /// This process's MPI rank (rank 0 reports).
    #[serde(skip)]
    pub rank: i32,
}

/// Runs `policy` on LAMMPS (the export of `start`, or the deck of `coupling`);
/// under MPI every rank runs it and gets a report, which rank 0 prints.
pub fn run_lammps(
    policy: &Choice,
    start: &Oesophagus,
    coupling: Option<&Path>,
    watch: &Watch,
) -> Result<LammpsReport, SimulateError> {
    let watched = [&watch.dump, &watch.picture, &watch.map, &watch.vtk, &watch.animate];
    if watched.iter().any(|w| w.is_some()) || watch.repeat != 1 {
        return Err(SimulateError::LammpsWatch);
    }
    let setup = Instant::now();
    let (mut plant, dir) = lammps::open_plant(start, coupling)?;
    let setup_seconds = setup.elapsed().as_secs_f64();
    let z0: Vec<f64> = (0..plant.bolus_count()).map(|i| plant.bolus_z_of(i)).collect();
    let clock = Instant::now();
    let summary = run_episode(&mut plant, &mut policy.controller(), |_| {})?;
    let wall_seconds = clock.elapsed().as_secs_f64();
    let (timing, rank, ranks, version) = (plant.timing(), plant.rank(), plant.ranks(), plant.version());
    let final_bolus_z = plant.bolus_z();
    let bolus_dz: Vec<f64> = z0.iter().enumerate().map(|(i, z)| plant.bolus_z_of(i) - z).collect();
    drop(plant);
    let _ = std::fs::remove_dir_all(&dir);
    plant::lammps::finalize_mpi();
    let per_step = |s: f64| s / timing.steps.max(1) as f64;
    let outside = timing.step_seconds - timing.run_seconds;
    Ok(LammpsReport {
        episode: Outcome::of(policy, &summary, bolus_dz, final_bolus_z),
        plant: "lammps",
        lammps_version: version,
        ranks,
        coupling: coupling.map(Path::to_path_buf),
        wall_seconds,
        setup_seconds,
        step_seconds: per_step(timing.step_seconds),
        run_seconds_per_step: per_step(timing.run_seconds),
        coupling_seconds_per_step: per_step(outside),
        coupling_share: outside / timing.step_seconds.max(f64::MIN_POSITIVE),
        rank,
    })
}

impl std::fmt::Display for LammpsReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let e = &self.episode;
        writeln!(f, "plant             LAMMPS {} in process, {} rank(s)", self.lammps_version, self.ranks)?;
        e.lines(f, format_args!("(bolus z -> {:.6})", e.final_bolus_z), format_args!("control steps"))?;
        write!(
            f,
            "time              {:.1} us per control step: {:.1} us in LAMMPS `run`, {:.1} us coupling ({:.1}%); set-up {:.1} ms",
            1e6 * self.step_seconds,
            1e6 * self.run_seconds_per_step,
            1e6 * self.coupling_seconds_per_step,
            100.0 * self.coupling_share,
            1e3 * self.setup_seconds
        )
    }
}
