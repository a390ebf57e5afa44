//! Stability: the step check's estimate against the observed limit, the
//! stiff and extreme scenes, and what leaving a term out saves.

use super::chart::{color, loglog, Series};
use super::work_precision::{run_from, trajectory};
use super::ReportError;
use super::{bar, cell, sci, time_per_call, write_csv, Options};
use crate::sil::policy::{FixedController, FixedPolicy};
use crate::sil::{run_episode, BusController};
use controller::{ActuatorWord, SensorWord, Step, Window};
use plant::{BlowUp, Oesophagus, Scene, StepEstimate, UnsafeStep};
use std::fmt::Write as _;
use std::path::PathBuf;

/// `scene` with `key=value` overrides applied.
pub fn scene_with(overrides: &[&str]) -> Result<Scene, plant::SceneError> {
    Scene::default().with_overrides(overrides)
}

/// The fewest substeps (up to `cap`) with which an episode under the human
/// window runs with no blow-up detected (`unsafe_step = "allow"`); `None`
/// if even `cap` blows up. Doubling, then bisection.
pub fn observed_substeps(scene: &Scene, cap: u32) -> Option<u32> {
    let ok =
        |n: u32| trajectory(&Scene { substeps: n, unsafe_step: UnsafeStep::Allow, ..scene.clone() }).is_ok();
    let mut hi = 1;
    while !ok(hi) {
        if hi >= cap {
            return None;
        }
        hi = (hi * 2).min(cap);
    }
    let mut lo = hi / 2; // fails (or 0)
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if ok(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// What happened to one scene.
#[derive(Clone, Debug)]
pub enum Outcome {
    /// Ran the whole episode; relative energy spread over its relaxed second half.
    Stable { substeps: u32, energy_spread: f64, final_dz: f64, silent_steps: u32 },
    /// Refused by the step check.
    Refused(String),
    /// Stopped by blow-up detection.
    Stopped(String),
    /// Could not be built for another reason (scene key, equilibrium).
    Invalid(String),
}

impl Outcome {
    pub fn label(&self) -> String {
        match self {
            Outcome::Stable { substeps, energy_spread, final_dz, silent_steps } => format!(
                "stable, {substeps} substeps, final dz {}, energy spread {} (relaxed half), {silent_steps} steps without a firing neuron",
                sci(*final_dz),
                sci(*energy_spread)
            ),
            Outcome::Refused(e) => format!("refused: {e}"),
            Outcome::Stopped(e) => format!("stopped: {e}"),
            Outcome::Invalid(e) => format!("invalid: {e}"),
        }
    }
    pub fn kind(&self) -> &'static str {
        match self {
            Outcome::Stable { .. } => "stable",
            Outcome::Refused(_) => "refused",
            Outcome::Stopped(_) => "stopped",
            Outcome::Invalid(_) => "invalid",
        }
    }
}

/// Runs `scene`: the human window for the first half of the episode, then
/// nothing contracts; never yields a non-finite number.
pub fn outcome(scene: &Scene) -> Outcome {
    let mut plant = match Oesophagus::new(scene) {
        Ok(p) => p,
        Err(e @ (plant::PlantError::UnsafeStep { .. } | plant::PlantError::SubstepsBeyondCap { .. })) => {
            return Outcome::Refused(e.to_string())
        }
        Err(e) => return Outcome::Invalid(e.to_string()),
    };
    let half = scene.steps / 2;
    let mut controller = HumanThenRelaxed {
        human: FixedPolicy::Window(Window::HUMAN).on(scene.rings),
        relaxed: FixedPolicy::Rings(ActuatorWord::RELAXED).on(scene.rings),
        left: half,
    };
    let (mut lo, mut hi, mut sum, mut count, mut done) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0u32, 0u32);
    let summary = run_episode(&mut plant, &mut controller, |moment| {
        if moment.step.is_none() {
            return;
        }
        // The energy of the relaxed half: a tube left alone keeps it.
        if done >= half {
            let e = moment.plant.energy().total();
            lo = lo.min(e);
            hi = hi.max(e);
            sum += e;
            count += 1;
        }
        done += 1;
    });
    let summary = match summary {
        Ok(summary) => summary,
        Err(e) => return Outcome::Stopped(e.to_string()),
    };
    let mean = sum / f64::from(count.max(1));
    let spread = if mean > 0.0 { (hi - lo) / mean } else { 0.0 };
    let final_dz = summary.final_dz;
    assert!(final_dz.is_finite() && spread.is_finite(), "a finite result is guaranteed by blow-up detection");
    Outcome::Stable {
        substeps: plant.scene().substeps,
        energy_spread: spread,
        final_dz,
        silent_steps: summary.steps_without_firing,
    }
}

/// The human window for the first `left` steps, nothing after.
struct HumanThenRelaxed {
    human: FixedController,
    relaxed: FixedController,
    left: u32,
}

impl BusController for HumanThenRelaxed {
    type Error = BlowUp;

    fn step(&mut self, sensor: &SensorWord, reward: f64) -> Result<Step, BlowUp> {
        if self.left == 0 {
            return self.relaxed.step(sensor, reward);
        }
        self.left -= 1;
        self.human.step(sensor, reward)
    }
}

/// The extreme cases: (group, overrides).
pub fn extreme_cases() -> Vec<(&'static str, Vec<String>)> {
    let mut cases = Vec::new();
    for v in ["1e1", "1e2", "1e3", "1e4", "1e5", "1e6"] {
        cases.push(("k_n", vec![format!("k_n={v}")]));
    }
    for v in ["1e1", "1e2", "1e3", "1e4", "1e5", "1e6"] {
        cases.push(("k_s", vec![format!("k_s={v}")]));
    }
    for v in ["0", "1", "20", "100", "1000"] {
        cases.push(("f_c", vec![format!("f_c={v}")]));
    }
    for v in ["0.5", "1.2", "1.6", "2.5", "4", "6", "7.5"] {
        cases.push(("bolus_diameter", vec![format!("bolus_diameter={v}")]));
    }
    for v in ["0.1", "1", "12", "100", "1000"] {
        cases.push(("bolus_mass", vec![format!("bolus_mass={v}")]));
    }
    for v in ["0", "1", "10", "100"] {
        cases.push(("gamma_n", vec![format!("gamma_n={v}")]));
    }
    for v in ["0", "7.8", "7.95", "0.05"] {
        cases.push(("bolus_z0 (periodic boundary)", vec![format!("bolus_z0={v}")]));
    }
    cases
}

/// The section.
pub fn section(options: &Options, files: &mut Vec<PathBuf>) -> Result<String, ReportError> {
    let mut md = String::new();
    let _ = writeln!(md, "## Stability: the step check\n");
    let _ = writeln!(
        md,
        "`Oesophagus::new` estimates the critical step from the scene (`plant::stability`): the membrane \
         frequency sqrt((k_s + k_c)/m) with the Hertz stiffness k_c = 1.5 k_n sqrt(R_eff delta) at the largest \
         overlap the scene can reach (the ring's static balance around the bolus with the contraction's push doubled), \
         the bolus against all the contacts it can have, contact damping, and the Hertz contact duration. The safe step \
         is {} x the stability limit and at most a tenth of the contact duration. `unsafe_step` decides: `refuse` \
         (default, an error naming the limit), `substep` (raise substeps, said in `peristalsis scene` and the plant's \
         step check) or `allow`. Observed: the fewest substeps with which an episode under the human window runs with \
         no blow-up detected.\n",
        plant::stability::SAFETY
    );
    let mut cases: Vec<(String, Scene)> = vec![("default".into(), Scene::default())];
    let list: &[&str] = if options.quick {
        &["k_s=1e5", "k_n=1e5", "bolus_mass=0.1"]
    } else {
        &[
            "k_s=1e4",
            "k_s=1e5",
            "k_s=1e6",
            "k_n=1e4",
            "k_n=1e5",
            "k_n=1e6",
            "bolus_mass=0.1",
            "bolus_mass=1",
            "gamma_n=100",
            "k_s=1e5 integrator=tether_exact",
            "k_n=1e5 integrator=tether_exact",
        ]
    };
    for o in list {
        let parts: Vec<&str> = o.split(' ').collect();
        cases.push((o.to_string(), scene_with(&parts)?));
    }
    let steps = if options.quick { 100 } else { 400 };
    let progress = bar(options, cases.len() as u64, "critical step: observed");
    let _ = writeln!(md, "| scene | limit | critical step (estimate) | safe step | substeps needed | observed fewest substeps | observed critical step | estimate / observed |\n|---|---|---|---|---|---|---|---|");
    let mut csv = Vec::new();
    let mut points = Vec::new();
    for (label, scene) in &cases {
        let scene = Scene { steps, ..scene.clone() };
        let e = StepEstimate::of(&scene);
        let observed = observed_substeps(&scene, 4096);
        let observed_step = observed.map_or(f64::NAN, |n| scene.dt / f64::from(n));
        // The largest step that ran lies in (dt / observed, dt / (observed - 1)).
        let observed_limit =
            observed.map_or(f64::NAN, |n| if n > 1 { scene.dt / f64::from(n - 1) } else { f64::INFINITY });
        let _ = writeln!(
            md,
            "| {label} | {} | {} | {} | {} | {} | {} | {} |",
            e.limit,
            sci(e.critical_step),
            sci(e.safe_step),
            e.substeps_needed(scene.dt),
            observed.map_or("> 4096".into(), |n| n.to_string()),
            if observed == Some(1) {
                format!("> {}", sci(scene.dt))
            } else {
                format!("{} .. {}", sci(observed_step), sci(observed_limit))
            },
            if observed == Some(1) { "-".into() } else { sci(e.critical_step / observed_limit) }
        );
        csv.push(CriticalStepRow {
            scene: label.clone(),
            limit: e.limit.to_string(),
            critical_step_estimate: cell(e.critical_step),
            safe_step: cell(e.safe_step),
            substeps_needed: e.substeps_needed(scene.dt),
            observed_substeps: observed.unwrap_or(0),
            observed_critical_step: cell(observed_limit),
        });
        if observed.is_some_and(|n| n > 1) {
            points.push((label.clone(), e.critical_step, observed_limit));
        }
        progress.inc(1);
    }
    progress.finish_and_clear();
    write_csv(&options.out, "numerics-critical-step.csv", csv, files)?;
    let series: Vec<Series> = points
        .iter()
        .enumerate()
        .map(|(i, (label, est, obs))| Series {
            label: label.clone(),
            color: color(i),
            points: vec![(*obs, *est)],
            line: false,
            secondary: false,
        })
        .collect();
    let file = "numerics-critical-step.svg";
    loglog(
        &options.out.join(file),
        "Critical step: estimate against observed (below y = x: conservative)",
        "observed critical step (smallest step seen to blow up)",
        "estimated critical step",
        &series,
        true,
    )?;
    files.push(options.out.join(file));
    let _ = writeln!(md, "\n![critical step]({file})\n\nData: `numerics-critical-step.csv`.\n");

    // Extreme cases.
    let _ = writeln!(md, "### Stiff and extreme scenes\n");
    let _ = writeln!(
        md,
        "Each from the default scene with one key changed, {steps} control steps: the human window for the first half, \
         then nothing contracts (energy spread: (max - min) / mean of kinetic + spring + contact energy over that relaxed \
         half; with gamma_n > 0 it includes the physical damping loss). Each is run as the scene says (`refuse`, the \
         default) and with `unsafe_step = \"substep\"`. The same cases are tests (`plant/tests/extreme.rs`). \
         No case gives a non-finite number: each is stable, refused or stopped with the step and cause.\n"
    );
    let _ = writeln!(
        md,
        "| key | scene | as given (refuse) | with unsafe_step = \"substep\" |\n|---|---|---|---|"
    );
    let mut csv = Vec::new();
    let cases = extreme_cases();
    let progress = bar(options, cases.len() as u64, "extreme scenes");
    for (group, overrides) in &cases {
        let mut o: Vec<&str> = overrides.iter().map(String::as_str).collect();
        let steps_key = format!("steps={steps}");
        o.push(&steps_key);
        let (a, b) = match scene_with(&o) {
            Ok(scene) => (outcome(&scene), outcome(&Scene { unsafe_step: UnsafeStep::Substep, ..scene })),
            Err(e) => (Outcome::Invalid(e.to_string()), Outcome::Invalid(e.to_string())),
        };
        let _ = writeln!(md, "| {group} | {} | {} | {} |", overrides.join(" "), a.label(), b.label());
        csv.push(ExtremeRow {
            key: group.to_string(),
            overrides: overrides.join(" "),
            refuse_kind: a.kind(),
            refuse: a.label(),
            substep_kind: b.kind(),
            substep: b.label(),
        });
        progress.inc(1);
    }
    progress.finish_and_clear();
    write_csv(&options.out, "numerics-extreme.csv", csv, files)?;
    let _ = writeln!(
        md,
        "\nA stop that happens at the same step whatever the substeps (the large boluses, f_c = 1000) is the model's \
         physics, not the integrator: membrane particles do not interact with each other, so a bolus much wider than \
         the tube can squeeze out between them, and a strong contraction pulls a ring's particles through the axis. \
         Blow-up detection reports it instead of integrating on. Data: `numerics-extreme.csv`.\n"
    );
    Ok(md)
}

/// What a scene without a term saves.
pub fn cost_section(options: &Options, files: &mut Vec<PathBuf>) -> Result<String, ReportError> {
    let mut md = String::new();
    let _ = writeln!(md, "## Terms a scene does not need are not computed\n");
    let _ = writeln!(
        md,
        "The force pass adds contraction only while a ring contracts and f_c > 0, the damped contact kernel only when \
         gamma_n > 0 (else an undamped one with no velocity terms), and no contact at all when k_n = 0. A unit test \
         (`plant/src/oesophagus.rs`, `terms_a_scene_lacks_are_never_evaluated`) counts kernel invocations and checks \
         that each left-out term is never evaluated. Wall time per episode (human window, or `rings:8,9` without contact):\n"
    );
    let cases: [(&str, &[&str], bool); 4] = [
        ("default (paper scene)", &[], true),
        ("no contraction (f_c = 0)", &["f_c=0"], true),
        ("no damping (gamma_n = 0)", &["gamma_n=0"], true),
        ("no contact (k_n = 0)", &["k_n=0"], false),
    ];
    let _ = writeln!(md, "| scene | ms per episode | vs default |\n|---|---|---|");
    let mut csv = Vec::new();
    let mut base = f64::NAN;
    for (label, o, window) in cases {
        let scene = scene_with(o)?;
        let start = Oesophagus::new(&scene)?;
        let fixed = crate::FixedPolicy::Rings(controller::ActuatorWord::RELAXED.with(8).with(9));
        let seconds = time_per_call(if options.quick { 0.02 } else { 0.3 }, 2000, || {
            if window {
                let _ = std::hint::black_box(run_from(&start));
            } else {
                let mut p = start.clone();
                let _ = std::hint::black_box(crate::run_episode(&mut p, &mut fixed.on(scene.rings), |_| {}));
            }
        });
        if base.is_nan() {
            base = seconds;
        }
        let _ = writeln!(md, "| {label} | {:.3} | {:.2} |", seconds * 1e3, seconds / base);
        csv.push(CostRow { scene: label, ms_per_episode: seconds * 1e3 });
    }
    write_csv(&options.out, "numerics-cost.csv", csv, files)?;
    let _ = writeln!(md, "\nData: `numerics-cost.csv`. Instruction counts (callgrind, noise-free) are in `docs/numerics.md`.\n");
    Ok(md)
}

/// A row of `numerics-critical-step.csv` (empty cells: no value).
#[derive(serde::Serialize)]
struct CriticalStepRow {
    scene: String,
    limit: String,
    critical_step_estimate: Option<f64>,
    safe_step: Option<f64>,
    substeps_needed: u64,
    /// 0: none up to 4096 ran.
    observed_substeps: u32,
    observed_critical_step: Option<f64>,
}

/// A row of `numerics-extreme.csv`.
#[derive(serde::Serialize)]
struct ExtremeRow {
    key: String,
    overrides: String,
    refuse_kind: &'static str,
    refuse: String,
    substep_kind: &'static str,
    substep: String,
}

/// A row of `numerics-cost.csv`.
#[derive(serde::Serialize)]
struct CostRow {
    scene: &'static str,
    ms_per_episode: f64,
}
