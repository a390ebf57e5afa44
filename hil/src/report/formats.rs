//! The controller's number formats against the f64 learner, in lockstep on
//! the same transitions: Q error and greedy agreement against ns per step
//! and bytes of table.

use super::chart::{color, loglog, Series};
use super::ReportError;
use super::{bar, sci, time_per_call, write_csv, Options};
use crate::learn::driver::{run_planned, Learner};
use crate::learn::EpisodePlan;
use crate::sil::BusController;
use controller::rand_core::SeedableRng;
use controller::{
    Controller, Epsilon, Params, QTable, QValue, SensorWord, StateSpace, Step, Window, I16F16, I4F12, I8F24,
    MAX_STATES,
};
use plant::{BlowUp, Oesophagus, Scene};
use std::fmt::Write as _;
use std::path::PathBuf;

/// One transition the acting (f64) learner went through.
#[derive(Clone, Copy)]
struct Transition {
    sensor: SensorWord,
    reward: f64,
    window: Window,
    end: bool,
    alpha: f64,
}

/// The acting f64 learner on the bus, recording every transition it goes
/// through and the rows it visits.
struct Recorder {
    controller: Box<Controller<f64, MAX_STATES>>,
    rng: rand_pcg::Pcg32,
    plan: EpisodePlan,
    transitions: Vec<Transition>,
    visited: Vec<bool>,
}

impl Recorder {
    fn new(space: StateSpace) -> Option<Recorder> {
        Some(Recorder {
            controller: Box::new(Controller::new(space, QTable::new())?),
            rng: rand_pcg::Pcg32::seed_from_u64(1),
            plan: EpisodePlan {
                alpha: 0.0,
                gamma: 0.0,
                epsilon: Epsilon::ZERO,
                exploration: controller::Exploration::PerStep,
            },
            transitions: Vec::new(),
            visited: vec![false; space.count()],
        })
    }
}

impl Learner for Recorder {
    fn begin(&mut self, _episode: u32, plan: Option<EpisodePlan>) -> Result<(), BlowUp> {
        if let Some(plan) = plan {
            self.plan = plan;
        }
        Ok(())
    }
}

impl BusController for Recorder {
    type Error = BlowUp;

    fn step(&mut self, sensor: &SensorWord, reward: f64) -> Result<Step, BlowUp> {
        let params = self.plan.params::<f64>();
        let step = self.controller.learn_step_with(
            *sensor,
            reward,
            &params,
            self.plan.epsilon,
            self.plan.exploration,
            &mut self.rng,
        );
        if let Some(v) = self.visited.get_mut(step.state) {
            *v = true;
        }
        let alpha = self.plan.alpha;
        self.transitions.push(Transition { sensor: *sensor, reward, window: step.window, end: false, alpha });
        Ok(step)
    }

    fn end(&mut self, sensor: SensorWord, reward: f64) -> Result<(), BlowUp> {
        self.controller.end_episode(sensor, reward, &self.plan.params());
        let alpha = self.plan.alpha;
        self.transitions.push(Transition { sensor, reward, window: Window::default(), end: true, alpha });
        Ok(())
    }
}

/// A learner fed the recorded transitions (boxed: tables are large).
fn replay<V: QValue>(
    space: StateSpace,
    transitions: &[Transition],
    gamma: f64,
) -> Box<Controller<V, MAX_STATES>> {
    let mut c =
        Box::new(Controller::<V, MAX_STATES>::new(space, QTable::new()).unwrap_or_else(|| unreachable!()));
    let mut alpha = f64::NAN;
    let mut params = Params::<V>::from_f64(0.5, gamma);
    for t in transitions {
        if t.alpha != alpha {
            alpha = t.alpha;
            params = Params::<V>::from_f64(alpha, gamma);
        }
        if t.end {
            c.end_episode(t.sensor, V::from_f64(t.reward), &params);
        } else {
            c.follow_step(t.sensor, V::from_f64(t.reward), &params, t.window);
        }
    }
    c
}

/// A row of `numerics-formats.csv`.
#[derive(serde::Serialize)]
struct FormatRow {
    format: &'static str,
    lsb: f64,
    bytes_per_value: usize,
    table_bytes: usize,
    ns_per_step: f64,
    max_q_error: f64,
    rms_q_error: f64,
    greedy_agreement: f64,
}

/// One format's result.
pub struct FormatResult {
    pub name: &'static str,
    pub bytes_per_value: usize,
    pub table_bytes: usize,
    pub ns_per_step: f64,
    pub max_q_error: f64,
    pub rms_q_error: f64,
    pub agreement: f64,
    pub lsb: f64,
}

#[allow(clippy::too_many_arguments)]
fn measure<V: QValue>(
    name: &'static str,
    lsb: f64,
    space: StateSpace,
    transitions: &[Transition],
    gamma: f64,
    reference: &QTable<f64, MAX_STATES>,
    visited: &[bool],
    quick: bool,
) -> FormatResult {
    let table = *replay::<V>(space, transitions, gamma).table();
    let ns = time_per_call(if quick { 0.01 } else { 0.1 }, 1000, || {
        std::hint::black_box(replay::<V>(space, transitions, gamma));
    }) / transitions.len().max(1) as f64
        * 1e9;
    let (mut max, mut sum, mut count, mut agree, mut rows) = (0.0f64, 0.0, 0usize, 0usize, 0usize);
    for s in (0..space.count()).filter(|&s| visited.get(s).copied().unwrap_or(false)) {
        rows += 1;
        for w in (0..Window::COUNT).filter_map(Window::from_index) {
            let d = table.value_f64(s, w).unwrap_or(0.0) - reference.value_f64(s, w).unwrap_or(0.0);
            max = max.max(d.abs());
            sum += d * d;
            count += 1;
        }
        agree += usize::from(table.greedy(s) == reference.greedy(s));
    }
    let size = std::mem::size_of::<V>();
    FormatResult {
        name,
        bytes_per_value: size,
        table_bytes: space.count() * Window::COUNT * size,
        ns_per_step: ns,
        max_q_error: max,
        rms_q_error: (sum / count.max(1) as f64).sqrt(),
        agreement: agree as f64 / rows.max(1) as f64,
        lsb,
    }
}

/// The section.
pub fn section(options: &Options, files: &mut Vec<PathBuf>) -> Result<String, ReportError> {
    let mut config =
        crate::learn::Config::named("paper").unwrap_or_else(crate::learn::Config::default_config);
    config.episodes = if options.quick { 40 } else { 1000 };
    let scene = Scene::default();
    let space = config.validate(scene.rings)?;
    let start = Oesophagus::new(&scene)?;
    // The f64 learner acts (epsilon-greedy); every format follows its transitions.
    let mut acting = Recorder::new(space).ok_or(ReportError::SpaceTooLarge { rows: space.count() })?;
    let progress = bar(options, u64::from(config.episodes), "formats: training (f64 acts)");
    for episode in 0..config.episodes {
        run_planned(&config, episode, true, &mut start.clone(), &mut acting, |_| {})?;
        progress.inc(1);
    }
    progress.finish_and_clear();
    let Recorder { controller: acting, transitions, visited, .. } = acting;
    let reference = replay::<f64>(space, &transitions, config.gamma);
    if reference.table() != acting.table() {
        return Err(ReportError::Replay);
    }
    let reference = *reference.table();
    let q = options.quick;
    let g = config.gamma;
    let results = [
        measure::<f64>("f64 (reference)", 0.0, space, &transitions, g, &reference, &visited, q),
        measure::<f32>("f32", f64::from(f32::EPSILON), space, &transitions, g, &reference, &visited, q),
        measure::<I8F24>("I8F24 (default)", 2f64.powi(-24), space, &transitions, g, &reference, &visited, q),
        measure::<I16F16>("I16F16", 2f64.powi(-16), space, &transitions, g, &reference, &visited, q),
        measure::<I4F12>("I4F12", 2f64.powi(-12), space, &transitions, g, &reference, &visited, q),
    ];
    let mut md = String::new();
    let _ = writeln!(md, "## Error against run time: the controller's number formats\n");
    let _ = writeln!(
        md,
        "The f64 learner trains {} episodes of the paper configuration (alpha {}, gamma {}, epsilon 1 -> 0 over {:.0}%) on the \
         default scene and acts; every format follows the very same {} transitions (`Controller::follow_step`). Q error: \
         over the {} visited states, all 32 windows; agreement: share of visited states whose greedy windows agree with \
         f64. Time: replaying all transitions through one learner, per step (host CPU; the fixed formats are what a \
         Cortex-M without FPU runs, where floats would be soft-float). Bytes: the table of the {} states used.\n",
        config.episodes,
        config.alpha,
        config.gamma,
        config.decay * 100.0,
        transitions.len(),
        visited.iter().filter(|&&v| v).count(),
        space.count()
    );
    let _ = writeln!(md, "| format | LSB | bytes/value | table bytes | ns/step | max Q error | RMS Q error | greedy agreement |\n|---|---|---|---|---|---|---|---|");
    for r in &results {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.1} | {} | {} | {:.1}% |",
            r.name,
            sci(r.lsb),
            r.bytes_per_value,
            r.table_bytes,
            r.ns_per_step,
            sci(r.max_q_error),
            sci(r.rms_q_error),
            100.0 * r.agreement
        );
    }
    let rows = results.iter().map(|r| FormatRow {
        format: r.name,
        lsb: r.lsb,
        bytes_per_value: r.bytes_per_value,
        table_bytes: r.table_bytes,
        ns_per_step: r.ns_per_step,
        max_q_error: r.max_q_error,
        rms_q_error: r.rms_q_error,
        greedy_agreement: r.agreement,
    });
    write_csv(&options.out, "numerics-formats.csv", rows, files)?;
    let series: Vec<Series> = results
        .iter()
        .skip(1)
        .enumerate()
        .map(|(i, r)| Series {
            label: format!("{} ({} B table, {:.0}% agree)", r.name, r.table_bytes, 100.0 * r.agreement),
            color: color(i),
            points: vec![(r.ns_per_step, r.max_q_error.max(1e-12))],
            line: false,
            secondary: false,
        })
        .collect();
    let file = "numerics-formats.svg";
    loglog(
        &options.out.join(file),
        "Q error against time per step, lockstep with f64",
        "ns per learning step (host)",
        "max |Q - Q_f64| over visited states",
        &series,
        false,
    )?;
    files.push(options.out.join(file));
    let _ = writeln!(md, "\n![formats]({file})\n");
    let _ = writeln!(
        md,
        "I8F24 is the controller's default: its error stays at a few LSB of 2^-24 while I16F16 loses the small rewards \
         (alpha x dz below its LSB of 1.5e-5 rounds away) and I4F12 (2 bytes, range +-8) loses more; all fixed formats \
         cost about the same per step on the host. Data: `numerics-formats.csv`.\n"
    );
    Ok(md)
}
