//! Work-precision of the plant: bolus trajectory error against wall time per
//! episode, for a sweep of substeps, per integrator, against a fine reference.
//!
//! The diagram drives the plant open loop, by a travelling contraction wave
//! scheduled in time ([`Wave`]). Under a sensor-driven policy which neuron
//! fires first changes with the step, so the error of a closed-loop episode
//! does not converge (it did not: 0.36 RMS between the two finest
//! references on stiff contact); nor does it with fixed rings held (0.77 RMS
//! on stiff contact: the bolus coasts round the tube).

use super::chart::{color, loglog, Series};
use super::ReportError;
use super::{bar, cell, sci, time_per_call, write_csv, Options};
use crate::{run_episode, FixedPolicy};
use controller::{ActuatorWord, Window};
use plant::{Integrator, Oesophagus, Scene};
use std::fmt::Write as _;
use std::path::PathBuf;

/// The bolus z after every control step under the human window, or the
/// blow-up / refusal that stopped it.
pub fn trajectory(scene: &Scene) -> Result<Vec<f64>, ReportError> {
    let start = Oesophagus::new(scene)?;
    Ok(run_from(&start)?)
}

/// [`trajectory`] from a built start state.
pub fn run_from(start: &Oesophagus) -> Result<Vec<f64>, plant::BlowUp> {
    let mut plant = start.clone();
    let mut human = FixedPolicy::Window(Window::HUMAN).on(plant.scene().rings);
    let mut z = Vec::with_capacity(plant.scene().steps as usize);
    run_episode(&mut plant, &mut human, |moment| {
        if moment.step.is_some() {
            z.push(moment.plant.bolus_position().z);
        }
    })?;
    Ok(z)
}

/// Control steps the open-loop wave takes to advance one ring: slow enough
/// that the bolus rides it (locked to the wave, a stable motion, so the
/// error converges; rings held fixed leave the bolus coasting round the
/// periodic tube, where where it stops changes with the step).
pub const WAVE_STEPS_PER_RING: u32 = 30;

/// The open-loop driver: a travelling wave, the two rings behind a front
/// that starts at the ring firing at the start (where the human window
/// contracts first) and advances one ring every [`WAVE_STEPS_PER_RING`]
/// control steps. A schedule in time, never the sensors.
#[derive(Clone, Copy, Debug)]
pub struct Wave {
    first: u32,
    rings: u32,
}

impl Wave {
    /// The wave of `start` (front at its firing ring, ring 0 if none fires).
    pub fn of(start: &Oesophagus) -> Wave {
        Wave { first: start.sense().ring().unwrap_or(0), rings: start.scene().rings }
    }

    /// The rings contracting during control step `step`.
    pub fn word(self, step: u32) -> ActuatorWord {
        let front = self.first + step / WAVE_STEPS_PER_RING;
        [1, 2]
            .into_iter()
            .fold(ActuatorWord::RELAXED, |w, behind| w.with((front + self.rings - behind) % self.rings))
    }
}

/// The bolus z after every control step under `wave`.
pub fn run_open_loop(start: &Oesophagus, wave: Wave) -> Result<Vec<f64>, plant::BlowUp> {
    let mut plant = start.clone();
    let steps = plant.scene().steps;
    let mut z = Vec::with_capacity(steps as usize);
    for t in 0..steps {
        plant.step(wave.word(t))?;
        z.push(plant.bolus_position().z);
    }
    Ok(z)
}

/// [`run_open_loop`] of `scene` with its [`Wave`].
pub fn open_loop_trajectory(scene: &Scene) -> Result<Vec<f64>, ReportError> {
    let start = Oesophagus::new(scene)?;
    Ok(run_open_loop(&start, Wave::of(&start))?)
}

/// RMS of the difference and the final difference of two trajectories.
pub fn errors(run: &[f64], reference: &[f64]) -> (f64, f64) {
    let n = run.len().min(reference.len()).max(1);
    let rms = (run.iter().zip(reference).map(|(a, b)| (a - b) * (a - b)).sum::<f64>() / n as f64).sqrt();
    let last = match (run.last(), reference.last()) {
        (Some(a), Some(b)) => (a - b).abs(),
        _ => f64::NAN,
    };
    (rms, last)
}

/// One point of the diagram.
#[derive(Clone, Debug)]
pub struct Point {
    pub integrator: Integrator,
    pub substeps: u32,
    pub seconds: f64,
    pub rms: f64,
    pub last: f64,
    pub status: String,
}

/// A row of `numerics-work-precision.csv` (empty cells: no value).
#[derive(serde::Serialize)]
struct WorkPrecisionRow {
    scene: &'static str,
    integrator: &'static str,
    substeps: u32,
    physics_dt: Option<f64>,
    ms_per_episode: Option<f64>,
    rms_error: Option<f64>,
    final_error: Option<f64>,
    status: String,
}

fn name(i: Integrator) -> &'static str {
    match i {
        Integrator::Verlet => "verlet",
        Integrator::TetherExact => "tether_exact",
    }
}

/// The sweep of one scene.
pub fn sweep(
    options: &Options,
    label: &str,
    scene: &Scene,
    substeps: &[u32],
    reference_substeps: u32,
) -> Result<(Vec<Point>, f64), ReportError> {
    let with = |integrator: Integrator, n: u32| Scene {
        integrator,
        substeps: n,
        unsafe_step: plant::UnsafeStep::Allow,
        ..scene.clone()
    };
    let integrators = [Integrator::Verlet, Integrator::TetherExact];
    let progress =
        bar(options, (integrators.len() * substeps.len() + 2) as u64, &format!("work-precision {label}"));
    let reference = open_loop_trajectory(&with(Integrator::Verlet, reference_substeps))?;
    progress.inc(1);
    // The reference's own error: against half its substeps.
    let half = open_loop_trajectory(&with(Integrator::Verlet, reference_substeps / 2))?;
    let reference_error = errors(&half, &reference).0;
    progress.inc(1);
    let mut points = Vec::new();
    for integrator in integrators {
        for &n in substeps {
            let s = with(integrator, n);
            let start = Oesophagus::new(&s)?;
            let wave = Wave::of(&start);
            let point = match run_open_loop(&start, wave) {
                Ok(z) => {
                    let (rms, last) = errors(&z, &reference);
                    let min = if options.quick { 0.02 } else { 0.2 };
                    let seconds = time_per_call(min, 1000, || {
                        let _ = std::hint::black_box(run_open_loop(&start, wave));
                    });
                    Point { integrator, substeps: n, seconds, rms, last, status: "ok".into() }
                }
                Err(e) => Point {
                    integrator,
                    substeps: n,
                    seconds: f64::NAN,
                    rms: f64::NAN,
                    last: f64::NAN,
                    status: e.to_string(),
                },
            };
            points.push(point);
            progress.inc(1);
        }
    }
    progress.finish_and_clear();
    Ok((points, reference_error))
}

/// Rows of the "which method wins where" table for one scene: per RMS
/// error level, the fewest substeps of each integrator that reach it (each
/// does one force evaluation a substep), with the wall time measured there.
fn who_wins(label: &str, points: &[Point], reference_error: f64) -> String {
    let mut rows = String::new();
    for level in [1e-2, 1e-3, 1e-4, 1e-5] {
        if level < 10.0 * reference_error {
            continue;
        }
        let fewest = |integrator: Integrator| {
            points
                .iter()
                .filter(|p| p.integrator == integrator && p.status == "ok" && p.rms <= level)
                .min_by_key(|p| p.substeps)
        };
        let (v, t) = (fewest(Integrator::Verlet), fewest(Integrator::TetherExact));
        let substeps = |p: Option<&Point>| p.map_or("-".to_string(), |p| p.substeps.to_string());
        let ms = |p: Option<&Point>| p.map_or("-".to_string(), |p| sci(p.seconds * 1e3));
        let verdict = match (v, t) {
            (Some(a), Some(b)) if a.substeps == b.substeps => "tie in substeps: Verlet (cheaper substep)",
            (Some(a), Some(b)) if a.substeps < b.substeps => "verlet",
            (Some(_), Some(_)) | (None, Some(_)) => "tether_exact",
            (Some(_), None) => "verlet",
            (None, None) => "neither reaches it",
        };
        let _ = writeln!(
            rows,
            "| {label} | {} | {} ({} ms) | {} ({} ms) | {verdict} |",
            sci(level),
            substeps(v),
            ms(v),
            substeps(t),
            ms(t)
        );
    }
    rows
}

/// The section: the default scene, stiff tethers and two stiff contacts.
pub fn section(options: &Options, files: &mut Vec<PathBuf>) -> Result<String, ReportError> {
    let (substeps, reference): (Vec<u32>, u32) =
        if options.quick { (vec![1, 2, 4, 8], 256) } else { (vec![1, 2, 4, 8, 16, 32, 64, 128], 4096) };
    let mut md = String::new();
    let _ = writeln!(md, "## Error against run time: the plant's integrators\n");
    let _ = writeln!(
        md,
        "The bolus trajectory (z after every control step) open loop: a travelling wave, the two rings behind a \
         front that starts at the firing ring (where the human window [1 1 0 0 0] contracts first) and advances one \
         ring every {WAVE_STEPS_PER_RING} control steps; the bolus rides it. A schedule in time, so the error \
         converges with the step (a sensor-driven window changes which neuron fires first with the step, and its \
         error did not; rings held fixed leave the bolus coasting round the tube, and neither did that). \
         A sweep of physics substeps per control period, against velocity Verlet at {reference} substeps. \
         Error: RMS over the episode of the bolus position difference (filled dots, solid), and the final-position \
         difference (crosses, thin). Run time: wall time per episode (best of three batches). \
         Runs use `unsafe_step = \"allow\"`, so steps beyond the safe step are shown too; a run stopped by \
         blow-up detection has no point and is listed.\n"
    );
    let mut csv = Vec::new();
    let cases = [
        ("default", "default", Scene::default()),
        ("stiff tethers (k_s = 2e3)", "stiff-tethers", Scene { k_s: 2e3, ..Scene::default() }),
        ("stiff contact (k_n = 3e3)", "stiff-contact-3e3", Scene { k_n: 3e3, ..Scene::default() }),
        ("stiff contact (k_n = 1e5)", "stiff-contact", Scene { k_n: 1e5, ..Scene::default() }),
    ];
    let mut winners = String::from(
        "| scene | RMS error at most | verlet: substeps (ms/episode) | tether_exact: substeps (ms/episode) | \
         wins |\n|---|---|---|---|---|\n",
    );
    for (label, short, scene) in &cases {
        let (points, reference_error) = sweep(options, label, scene, &substeps, reference)?;
        let _ = writeln!(md, "### Scene: {label}\n");
        let file = format!("numerics-work-precision-{short}.svg");
        let mut series = Vec::new();
        for (j, integrator) in [Integrator::Verlet, Integrator::TetherExact].into_iter().enumerate() {
            let mine: Vec<&Point> =
                points.iter().filter(|p| p.integrator == integrator && p.status == "ok").collect();
            series.push(Series {
                label: format!("{} RMS", name(integrator)),
                color: color(j),
                points: mine.iter().map(|p| (p.seconds * 1e3, p.rms)).collect(),
                line: true,
                secondary: false,
            });
            series.push(Series {
                label: format!("{} final", name(integrator)),
                color: color(j),
                points: mine.iter().map(|p| (p.seconds * 1e3, p.last)).collect(),
                line: true,
                secondary: true,
            });
        }
        loglog(
            &options.out.join(&file),
            &format!("Work-precision, {label}"),
            "wall time per episode (ms)",
            "bolus z error",
            &series,
            false,
        )?;
        files.push(options.out.join(&file));
        let _ = writeln!(md, "![work-precision {label}]({file})\n");
        let _ = writeln!(md, "| integrator | substeps | h | ms/episode | RMS error | final error | status |\n|---|---|---|---|---|---|---|");
        for p in &points {
            let h = scene.dt / f64::from(p.substeps);
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} |",
                name(p.integrator),
                p.substeps,
                sci(h),
                sci(p.seconds * 1e3),
                sci(p.rms),
                sci(p.last),
                p.status
            );
            csv.push(WorkPrecisionRow {
                scene: label,
                integrator: name(p.integrator),
                substeps: p.substeps,
                physics_dt: cell(h),
                ms_per_episode: cell(p.seconds * 1e3),
                rms_error: cell(p.rms),
                final_error: cell(p.last),
                status: p.status.clone(),
            });
        }
        let _ = writeln!(
            md,
            "\nReference check: Verlet at {} vs {reference} substeps differs by {} RMS.\n",
            reference / 2,
            sci(reference_error)
        );
        // Observed order from the two finest stable Verlet points.
        let order = |integrator: Integrator| -> Option<f64> {
            let ok: Vec<&Point> = points
                .iter()
                .filter(|p| p.integrator == integrator && p.status == "ok" && p.rms > 10.0 * reference_error)
                .collect();
            let (a, b) = (ok.get(ok.len().checked_sub(2)?)?, ok.last()?);
            Some((a.rms / b.rms).ln() / (f64::from(b.substeps) / f64::from(a.substeps)).ln())
        };
        for integrator in [Integrator::Verlet, Integrator::TetherExact] {
            let cheapest = points
                .iter()
                .filter(|p| p.integrator == integrator && p.status == "ok" && p.rms <= 1e-3)
                .min_by(|a, b| a.seconds.total_cmp(&b.seconds));
            if let Some(p) = cheapest {
                let _ = writeln!(
                    md,
                    "- {}: RMS error <= 1e-3 costs {} ms per episode at the least ({} substeps).",
                    name(integrator),
                    sci(p.seconds * 1e3),
                    p.substeps
                );
            }
            if let Some(o) = order(integrator) {
                let _ = writeln!(md, "- {}: observed order {:.2} (from the two finest points above the reference's own error).", name(integrator), o);
            }
        }
        md.push('\n');
        winners += &who_wins(label, &points, reference_error);
    }
    let _ = writeln!(
        md,
        "### Which method wins where\n\nFor each error level, the fewest substeps of each method that reach it \
         (one force evaluation a substep each; a Verlet substep costs fewer instructions, see below), with the \
         wall time of that run (noisy on a shared machine, so not what decides); levels below 10 x the \
         reference's own error are left out:\n\n{winners}"
    );
    write_csv(&options.out, "numerics-work-precision.csv", csv, files)?;
    let _ = writeln!(
        md,
        "**Default: velocity Verlet; it wins wherever both methods need the same substeps, which is nearly \
         everywhere.** Open loop, the references converge (the finest two differ by ~1e-6 RMS on the default, \
         stiff-tether and k_n = 3e3 scenes in the full sweep), so the errors mean something. On the paper scene \
         and on k_n = 3e3 the two methods have about the same error at the same substeps (the tether is not what \
         limits accuracy) and a Verlet substep is cheaper (6.4 M against 11.4 M instructions per default \
         episode, `scripts/bench-instructions.sh [--set integrator=tether_exact]`); `tether_exact` wins only \
         where its slightly smaller error lets it halve the substeps (the paper scene at RMS 1e-4 in the full \
         sweep: 32 substeps against 64). Both converge at \
         about first order, not second: the contact damping sees the half-step velocity (as LAMMPS's `fix nve` \
         with `gran/hertz/history` does). On stiff tethers the split method is far worse at every affordable \
         step (its kicks resonate with the fast tether rotation). Verlet is also exactly what LAMMPS integrates, \
         so the plant stays cross-checked step for step against LAMMPS (to ~1e-15). `tether_exact` stays \
         available (`integrator = \"tether_exact\"`): it is stable at steps where Verlet is not on stiff \
         tethers (see the step check below), for exploratory runs, not for accuracy.\n\n\
         **Stiff contact.** At k_n = 3e3 the step check refuses 1 substep at the paper's dt and asks for 2; run \
         anyway (`unsafe_step = \"allow\"`) Verlet is stable at 1 substep, with an error (RMS ~0.12) close to \
         2 substeps' (~0.09), and both are more than ten times the default scene's error at 1 substep: RMS 1e-2 takes 8 \
         substeps with either method. A stiff-contact integrator that pays off is therefore not offered: \
         sub-cycling only the bolus contact (contact at h/2, tethers and contraction at h) still evaluates the \
         contact, 44% of the default step's instructions (callgrind, k_n = 0 against the default, in the \
         cost table below), twice, so it costs at least 1.44 substeps rather than 2 (28% saved, not half), for \
         an error that stays at the 2-substep level, far above 1e-2; an implicit contact step costs more than \
         one contact evaluation per pair. At k_n = 1e5 even the open-loop reference does not converge (the two \
         finest differ by ~0.2 RMS): the motion itself is sensitive there, so no method's error means anything; \
         the scene stays to show it. A symplectic Euler is not offered: with the second half-kick fused into \
         the next step it is the same position sequence as Verlet shifted by half a kick, and no cheaper.\n\nData: `numerics-work-precision.csv`.\n"
    );
    Ok(md)
}
