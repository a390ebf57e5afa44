//! Wave metrics of an episode, the figures motility research reads off a
//! manometry trace: how fast the contraction front travels, how long a ring
//! stays contracted, the highest wall pressure, and whether and how steadily
//! each bolus is carried along. One record of the episode ([`EpisodeRecord`])
//! feeds both these figures and the spatiotemporal map (`viz::map`), so the
//! two cannot disagree about what happened; a [`Meter`] takes the same
//! moments without keeping them, for episodes of any length, and
//! [`Motility::of`] a record is that meter fed from the record.

use controller::ActuatorWord;
use plant::Oesophagus;
use serde::Serialize;

/// What an episode did, copied out of the plant step by step: what the map
/// draws and the metrics measure.
#[derive(Clone, Debug)]
pub struct EpisodeRecord {
    pub(crate) dt: f64,
    pub(crate) rings: usize,
    pub(crate) spacing: f64,
    pub(crate) length: f64,
    pub(crate) radius: f64,
    /// Per applied step, each ring's mean outward radial displacement after it.
    pub(crate) load: Vec<Vec<f64>>,
    /// Per applied step, each ring's actuator bit.
    pub(crate) contracting: Vec<Vec<bool>>,
    /// Per applied step, each ring's normal contact force after it
    /// ([`Oesophagus::ring_contact_forces`]).
    pub(crate) contact: Vec<Vec<f64>>,
    /// Per moment (the start, then every step), each bolus's centre z, unwrapped.
    pub(crate) bolus_z: Vec<Vec<f64>>,
    /// The scene's faults (the map frames their rings).
    pub(crate) faults: Vec<plant::Fault>,
    /// The scene's units (the map's axes then read in SI).
    pub(crate) units: Option<plant::Units>,
}

impl EpisodeRecord {
    /// An empty record of `plant`'s scene; [`EpisodeRecord::record`] every moment.
    pub fn new(plant: &Oesophagus) -> EpisodeRecord {
        let scene = plant.scene();
        let empty = EpisodeRecord::empty(scene.dt, scene.rings as usize, scene.length, scene.radius);
        EpisodeRecord { faults: scene.faults.clone(), units: scene.units, ..empty }
    }

    /// An empty record of a tube of `rings` rings, `length` long, of wall radius `radius`.
    pub(crate) fn empty(dt: f64, rings: usize, length: f64, radius: f64) -> EpisodeRecord {
        EpisodeRecord {
            dt,
            rings,
            spacing: length / rings.max(1) as f64,
            length,
            radius,
            load: Vec::new(),
            contracting: Vec::new(),
            contact: Vec::new(),
            bolus_z: Vec::new(),
            faults: Vec::new(),
            units: None,
        }
    }

    /// The moment `plant` is at: the start (no step yet) or after a step of `word`.
    pub fn record(&mut self, plant: &Oesophagus, word: ActuatorWord) {
        if plant.steps_done() > 0 {
            self.load.push(plant.ring_displacements());
            self.contracting.push((0..self.rings).map(|k| word.contracts(k as u32)).collect());
            self.contact.push(plant.ring_contact_forces());
        }
        self.bolus_z.push((0..plant.bolus_count()).map(|i| plant.bolus_z_of(i)).collect());
    }

    /// Steps recorded.
    pub fn steps(&self) -> usize {
        self.load.len().max(self.contracting.len())
    }
}

/// The wave metrics of one episode. Times are in the scene's reduced time
/// (control steps x `dt`), lengths in its length units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Motility {
    /// Speed of the contraction front (length / time, positive aboral, i.e.
    /// towards +z): the least-squares slope of onset position against onset
    /// time over the first wave, where a ring's onset is the first step its
    /// muscle bit is on (time = that step's start, step index x dt; position
    /// = the ring's centre, (k + 1/2) x spacing). Taken in time order, each
    /// onset's position is moved by whole tube lengths to the image nearest
    /// the previous one, so a wave crossing the periodic seam stays one line.
    /// `None` with fewer than two onsets or all at one time.
    pub front_velocity: Option<f64>,
    /// Mean over the rings that contracted of each ring's mean contraction
    /// (a maximal run of consecutive steps with its bit on; one still on at
    /// the end counts as far as it went) length, in time (steps x dt).
    /// `None` when no ring contracted.
    pub contraction_duration: Option<f64>,
    /// The largest wall pressure over rings and steps: a ring's normal
    /// contact force from the boluses over its wall's area 2 pi R x spacing
    /// (force / length^2 in reduced units), after every step. 0 when no
    /// bolus touched the wall.
    pub max_wall_pressure: f64,
    /// Per bolus, the first moment (time) its unwrapped centre is one tube
    /// length ahead of where it started; `None` if it never was.
    pub transit_time: Vec<Option<f64>>,
    /// Per bolus, the share of steps in which its centre z increased; `None`
    /// for an episode without steps.
    pub forward_share: Vec<Option<f64>>,
}

impl Motility {
    /// The same metrics in SI, by the scene's `units`: velocity in m/s,
    /// times in s, pressure in Pa (the shares are pure numbers).
    pub fn in_si(&self, units: &plant::Units) -> Motility {
        let time = |t: Option<f64>| t.map(|t| t * units.time);
        Motility {
            front_velocity: self.front_velocity.map(|v| v * units.velocity()),
            contraction_duration: time(self.contraction_duration),
            max_wall_pressure: self.max_wall_pressure * units.pressure(),
            transit_time: self.transit_time.iter().map(|&t| time(t)).collect(),
            forward_share: self.forward_share.clone(),
        }
    }

    /// The metrics of the episode `record` (fed to a [`Meter`] moment by moment).
    pub fn of(record: &EpisodeRecord) -> Motility {
        let mut meter = Meter::empty(record.dt, record.rings, record.length, record.radius);
        let steps = record.contracting.len().max(record.contact.len());
        for s in 0..=steps {
            if s > 0 {
                let on = record.contracting.get(s - 1).map_or(&[][..], Vec::as_slice);
                let contact = record.contact.get(s - 1).map_or(&[][..], Vec::as_slice);
                meter.step(|k| on.get(k).copied().unwrap_or(false), contact);
            }
            if let Some(z) = record.bolus_z.get(s) {
                meter.moment(z);
            }
        }
        meter.motility()
    }
}

/// The metrics measured as the episode runs, in memory of the tube's size (not the episode's
/// length): `simulate` meters episodes of any length without keeping them.
#[derive(Clone, Debug)]
pub struct Meter {
    dt: f64,
    spacing: f64,
    length: f64,
    radius: f64,
    /// Steps applied so far; whether the first moment (the boluses' start) was seen.
    steps: usize,
    started: bool,
    /// Per ring: the step of its first onset, its runs, its steps on, its bit at the last step.
    first_onset: Vec<Option<usize>>,
    runs: Vec<usize>,
    on: Vec<usize>,
    was: Vec<bool>,
    /// The largest ring contact force so far.
    max_force: f64,
    /// Per bolus: its first and latest centre z, the moment it was one length ahead, its
    /// forward moves; and the moves (moment to moment) seen.
    start_z: Vec<f64>,
    last_z: Vec<f64>,
    transit: Vec<Option<usize>>,
    forward: Vec<usize>,
    moves: usize,
}

impl Meter {
    /// A meter of `plant`'s scene; [`Meter::record`] every moment.
    pub fn new(plant: &Oesophagus) -> Meter {
        let scene = plant.scene();
        Meter::empty(scene.dt, scene.rings as usize, scene.length, scene.radius)
    }

    fn empty(dt: f64, rings: usize, length: f64, radius: f64) -> Meter {
        Meter {
            dt,
            spacing: length / rings.max(1) as f64,
            length,
            radius,
            steps: 0,
            started: false,
            first_onset: vec![None; rings],
            runs: vec![0; rings],
            on: vec![0; rings],
            was: vec![false; rings],
            max_force: 0.0,
            start_z: Vec::new(),
            last_z: Vec::new(),
            transit: Vec::new(),
            forward: Vec::new(),
            moves: 0,
        }
    }

    /// The moment `plant` is at: the start (no step yet) or after a step of `word`
    /// (as [`EpisodeRecord::record`]).
    pub fn record(&mut self, plant: &Oesophagus, word: ActuatorWord) {
        if plant.steps_done() > 0 {
            self.step(|k| word.contracts(k as u32), &plant.ring_contact_forces());
        }
        let z: Vec<f64> = (0..plant.bolus_count()).map(|i| plant.bolus_z_of(i)).collect();
        self.moment(&z);
    }

    /// One applied step: which rings it contracted, each ring's contact force after it.
    fn step(&mut self, contracts: impl Fn(usize) -> bool, contact: &[f64]) {
        for k in 0..self.was.len() {
            let now = contracts(k);
            if now && !self.was[k] {
                self.runs[k] += 1;
                self.first_onset[k].get_or_insert(self.steps);
            }
            self.on[k] += usize::from(now);
            self.was[k] = now;
        }
        let force = contact.iter().copied().filter(|f| f.is_finite()).fold(0.0, f64::max);
        self.max_force = self.max_force.max(force);
        self.steps += 1;
    }

    /// A moment's bolus centres (unwrapped z); the first moment fixes the boluses.
    fn moment(&mut self, z: &[f64]) {
        if !self.started {
            self.started = true;
            self.start_z = z.to_vec();
            self.last_z = z.to_vec();
            self.transit = vec![None; z.len()];
            self.forward = vec![0; z.len()];
            return;
        }
        self.moves += 1;
        for (i, &z) in z.iter().enumerate().take(self.last_z.len()) {
            self.forward[i] += usize::from(z > self.last_z[i]);
            if self.transit[i].is_none() && z - self.start_z[i] >= self.length {
                self.transit[i] = Some(self.moves);
            }
            self.last_z[i] = z;
        }
    }

    /// The metrics of the moments seen so far.
    pub fn motility(&self) -> Motility {
        let mut onsets: Vec<(usize, usize)> =
            self.first_onset.iter().enumerate().filter_map(|(k, s)| s.map(|s| (s, k))).collect();
        onsets.sort_unstable();
        // Each onset moved by whole lengths to the image nearest the previous one's.
        let mut points: Vec<(f64, f64)> = Vec::with_capacity(onsets.len());
        for &(s, k) in &onsets {
            let mut z = (k as f64 + 0.5) * self.spacing;
            if let Some(&(_, previous)) = points.last() {
                z += self.length * ((previous - z) / self.length).round();
            }
            points.push((s as f64 * self.dt, z));
        }
        let per_ring: Vec<f64> = (self.runs.iter().zip(&self.on))
            .filter(|(&runs, _)| runs > 0)
            .map(|(&runs, &on)| on as f64 / runs as f64 * self.dt)
            .collect();
        let area = 2.0 * std::f64::consts::PI * self.radius * self.spacing;
        Motility {
            front_velocity: slope(&points),
            contraction_duration: (!per_ring.is_empty())
                .then(|| per_ring.iter().sum::<f64>() / per_ring.len() as f64),
            max_wall_pressure: if area > 0.0 { self.max_force / area } else { 0.0 },
            transit_time: self.transit.iter().map(|m| m.map(|m| m as f64 * self.dt)).collect(),
            forward_share: self
                .forward
                .iter()
                .map(|&f| (self.moves > 0).then(|| f as f64 / self.moves as f64))
                .collect(),
        }
    }
}

/// The least-squares slope of `points` (x, y); `None` unless two x differ.
fn slope(points: &[(f64, f64)]) -> Option<f64> {
    let &(x0, _) = points.first()?;
    if points.iter().all(|&(x, _)| x == x0) {
        return None;
    }
    let n = points.len() as f64;
    let (sx, sy) = points.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let (sxy, sxx) = points
        .iter()
        .fold((0.0, 0.0), |(sxy, sxx), (x, y)| (sxy + (x - mx) * (y - my), sxx + (x - mx) * (x - mx)));
    Some(sxy / sxx)
}

/// Means of [`Motility`] over episodes of one policy (a seed study's seeds): each figure over
/// the episodes that have it (`None` when none has), so a run without a front does not count
/// as a front of speed 0.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MotilityMeans {
    /// Episodes averaged.
    pub episodes: usize,
    /// Mean [`Motility::front_velocity`] (length / time).
    pub front_velocity: Option<f64>,
    /// Mean [`Motility::contraction_duration`] (time).
    pub contraction_duration: Option<f64>,
    /// Mean [`Motility::forward_share`] over episodes and boluses.
    pub forward_share: Option<f64>,
}

impl MotilityMeans {
    /// The means of `episodes`.
    pub fn of<'a>(episodes: impl IntoIterator<Item = &'a Motility>) -> MotilityMeans {
        let episodes: Vec<&Motility> = episodes.into_iter().collect();
        let mean =
            |values: Vec<f64>| (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64);
        MotilityMeans {
            episodes: episodes.len(),
            front_velocity: mean(episodes.iter().filter_map(|m| m.front_velocity).collect()),
            contraction_duration: mean(episodes.iter().filter_map(|m| m.contraction_duration).collect()),
            forward_share: mean(
                episodes.iter().flat_map(|m| m.forward_share.iter().flatten().copied()).collect(),
            ),
        }
    }
}

impl std::fmt::Display for MotilityMeans {
    /// One line: front speed, contraction length, forward share, over how many episodes.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let or_none = |x: Option<f64>| x.map_or("none".into(), |v| format!("{v:.3}"));
        write!(
            f,
            "front velocity {}, contraction {}, forward share {} (mean of {} episode(s))",
            or_none(self.front_velocity),
            or_none(self.contraction_duration),
            or_none(self.forward_share),
            self.episodes
        )
    }
}

impl std::fmt::Display for Motility {
    /// One line: front speed, contraction length, pressure, each bolus's transit and forward share.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let or_none =
            |x: Option<f64>, precision: usize| x.map_or("none".into(), |v| format!("{v:.precision$}"));
        let transit: Vec<String> = self.transit_time.iter().map(|t| or_none(*t, 2)).collect();
        let forward: Vec<String> =
            self.forward_share.iter().map(|s| or_none(s.map(|s| 100.0 * s), 1)).collect();
        write!(
            f,
            "front velocity {}, contraction {}, max wall pressure {:.4}, transit {}, forward {}%",
            or_none(self.front_velocity, 3),
            or_none(self.contraction_duration, 3),
            self.max_wall_pressure,
            transit.join(" "),
            forward.join("% ")
        )
    }
}

#[cfg(test)]
mod tests {
    use super::{EpisodeRecord, Motility};

    const DT: f64 = 0.25;

    /// A tube of 10 rings, 8 long (spacing 0.8), radius 1, over `steps` steps at rest.
    fn record(steps: usize, boluses: &[Vec<f64>]) -> EpisodeRecord {
        let mut r = EpisodeRecord::empty(DT, 10, 8.0, 1.0);
        r.load = vec![vec![0.0; 10]; steps];
        r.contracting = vec![vec![false; 10]; steps];
        r.contact = vec![vec![0.0; 10]; steps];
        r.bolus_z = (0..=steps).map(|m| boluses.iter().map(|b| b[m]).collect()).collect();
        r
    }

    fn close(got: Option<f64>, want: f64) {
        assert!(got.is_some_and(|g| (g - want).abs() < 1e-12), "got {got:?}, want {want}");
    }

    fn on(r: &mut EpisodeRecord, ring: usize, steps: std::ops::Range<usize>) {
        for s in steps {
            r.contracting[s][ring] = true;
        }
    }

    #[test]
    fn a_wave_one_ring_every_two_steps_runs_at_spacing_over_two_dt() {
        // Onset of ring k at step 2k, each ring on for 3 steps.
        let mut r = record(20, &[]);
        for k in 0..6 {
            on(&mut r, k, 2 * k..2 * k + 3);
        }
        let m = Motility::of(&r);
        close(m.front_velocity, 0.8 / (2.0 * DT));
        close(m.contraction_duration, 3.0 * DT);
        // A later second wave (ring 0 again) changes no onset.
        on(&mut r, 0, 15..16);
        close(Motility::of(&r).front_velocity, 1.6);
        // Every ring in turn, one every 10 steps, each on for 4: spacing / (10 dt).
        let mut r = record(100, &[]);
        (0..10).for_each(|k| on(&mut r, k, 10 * k..10 * k + 4));
        let m = Motility::of(&r);
        close(m.front_velocity, 0.8 / (10.0 * DT));
        close(m.contraction_duration, 4.0 * DT);
    }

    #[test]
    fn a_wave_across_the_periodic_seam_is_one_line() {
        // Rings 8, 9, 0, 1 at steps 0, 2, 4, 6: onward through z = 0, not back.
        let mut r = record(10, &[]);
        for (i, k) in [8, 9, 0, 1].into_iter().enumerate() {
            on(&mut r, k, 2 * i..2 * i + 1);
        }
        close(Motility::of(&r).front_velocity, 1.6);
        // The retrograde wave runs back.
        let mut r = record(10, &[]);
        for (i, k) in [1, 0, 9, 8].into_iter().enumerate() {
            on(&mut r, k, 2 * i..2 * i + 1);
        }
        close(Motility::of(&r).front_velocity, -1.6);
    }

    #[test]
    fn durations_average_each_rings_runs_then_the_rings() {
        let mut r = record(10, &[]);
        on(&mut r, 0, 0..3);
        on(&mut r, 0, 5..6); // ring 0: runs of 3 and 1, mean 2
        on(&mut r, 4, 6..10); // ring 4: one run of 4, still on at the end
        close(Motility::of(&r).contraction_duration, 3.0 * DT);
    }

    #[test]
    fn nothing_contracting_or_all_at_once_has_no_front() {
        let r = record(5, &[]);
        let m = Motility::of(&r);
        assert_eq!((m.front_velocity, m.contraction_duration, m.max_wall_pressure), (None, None, 0.0));
        let mut r = record(5, &[]);
        (0..10).for_each(|k| on(&mut r, k, 1..3));
        assert_eq!(Motility::of(&r).front_velocity, None);
        let mut r = record(5, &[]);
        on(&mut r, 3, 0..5);
        assert_eq!(Motility::of(&r).front_velocity, None, "one ring is no front");
    }

    #[test]
    fn the_wall_pressure_is_the_largest_ring_force_over_the_wall_area() {
        let mut r = record(4, &[]);
        let area = 2.0 * std::f64::consts::PI * 1.0 * 0.8;
        r.contact[2][7] = 5.0 * area;
        r.contact[1][3] = 2.0 * area;
        r.contact[3][0] = -9.0 * area; // a pull (damping) is no pressure
        assert!((Motility::of(&r).max_wall_pressure - 5.0).abs() < 1e-12);
    }

    #[test]
    fn transit_and_forward_share_per_bolus() {
        // Bolus 1 moves 1 a step: one length (8) after 8 steps. Bolus 2
        // goes forward 0.5, back 0.25 in turn: never a length.
        let steps = 12;
        let first: Vec<f64> = (0..=steps).map(|m| 3.0 + m as f64).collect();
        let second: Vec<f64> =
            (0..=steps).map(|m| 0.25 * (m / 2) as f64 + if m % 2 == 1 { 0.5 } else { 0.0 }).collect();
        let m = Motility::of(&record(steps, &[first, second]));
        assert_eq!(m.transit_time, vec![Some(8.0 * DT), None]);
        assert_eq!(m.forward_share, vec![Some(1.0), Some(0.5)]);
        let still = Motility::of(&record(0, &[vec![1.0]]));
        assert_eq!((still.transit_time, still.forward_share), (vec![None], vec![None]));
    }

    #[test]
    fn means_skip_the_episodes_without_a_figure() {
        let mut wave = record(20, &[(0..=20).map(|m| m as f64).collect()]);
        for k in 0..6 {
            on(&mut wave, k, 2 * k..2 * k + 3);
        }
        let still = record(20, &[vec![0.0; 21]]);
        let (a, b) = (Motility::of(&wave), Motility::of(&still));
        let means = super::MotilityMeans::of([&a, &b]);
        assert_eq!(means.episodes, 2);
        close(means.front_velocity, 1.6);
        close(means.contraction_duration, 3.0 * DT);
        close(means.forward_share, 0.5);
        let none = super::MotilityMeans::of([]);
        assert_eq!((none.episodes, none.front_velocity, none.forward_share), (0, None, None));
    }

    #[test]
    fn the_metrics_serialize_with_nulls() {
        let m = Motility::of(&record(0, &[vec![1.0]]));
        let json = serde_json::to_value(&m).unwrap();
        assert_eq!(
            json,
            serde_json::json!({"front_velocity": null, "contraction_duration": null, "max_wall_pressure": 0.0,
                "transit_time": [null], "forward_share": [null]})
        );
    }
}
