//! Scene families: a base [`Scene`] plus uniform ranges for some of its
//! keys, so training and test episodes can be drawn from a distribution
//! (random starts, a range of tissues) instead of one fixed scene.

use crate::scene::{
    self, BolusSpec, FamilyError, Fault, FaultDraw, Scene, SceneError, UnsafeStep, FAMILY_KEYS, FAMILY_TABLE,
    FAULTS_KEY,
};
use controller::rand_core::RngCore;
use std::path::Path;

/// The most ranges a family holds (one per key), so checking every corner stays cheap.
const MAX_RANGES: usize = FAMILY_KEYS.len();

/// One key of a [`Family`], drawn uniformly from `lo ..= hi`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeyRange {
    /// The scene key (one of [`FAMILY_KEYS`]).
    pub key: &'static str,
    /// Lower end.
    pub lo: f64,
    /// Upper end (`lo == hi` fixes the key).
    pub hi: f64,
}

/// A distribution of scenes: a base scene and uniform ranges for some of its keys.
///
/// Training draws one scene per episode; a test set draws its own from
/// another seed. The scene file spells it as the base keys plus a table:
///
/// ```toml
/// k_n = 1000
/// [family]
/// bolus_z0 = [0.0, 8.0]
/// k_s = [60.0, 150.0]
/// ```
///
/// The tube is periodic, so `bolus_z0` may range up to `length` itself: a
/// draw at `length` is the start at 0. Every range is checked at all its
/// corners (each key at either end, the others at theirs), and every scene
/// constraint is monotone in each key, so every draw is a valid scene; with
/// `unsafe_step = "refuse"` each corner must also pass the step check.
///
/// On a scene with `[[bolus]]` tables, `bolus_z0 = [0, length]` (the only
/// range it takes there) draws every bolus's start, each uniformly over its
/// own cell: the tube between the middles of the gaps to its neighbours
/// (shrunk by [`CELL_SHARE`]), so boluses never overlap; one bolus alone
/// starts anywhere. One `u64` a bolus, in table order, after the ranges.
///
/// A family may draw faults per episode: `faults = [{ ring = [0, 19],
/// neuron = "silent" }, { ring = [0, 19], muscle = 0.5 }]` in `[family]`
/// adds to each draw's `faults` one fault of each entry's kind on a ring
/// uniform over its range (one `u64` an entry, in order, after the boluses').
/// With `k_s` draws (`{ ring = [0, 19], k_s = 3.0 }`, a stiff segment
/// anywhere) the step check of every corner is made with the draws at the
/// stiffest ring they can make (every stiffening draw that may meet a ring
/// on it, times its fixed `k_s` faults) and again at the softest.
#[derive(Clone, Debug, PartialEq)]
pub struct Family {
    base: Scene,
    ranges: Vec<KeyRange>,
    faults: Vec<FaultDraw>,
}

impl Family {
    /// A family of one scene (no ranges).
    pub fn fixed(base: Scene) -> Family {
        Family { base, ranges: Vec::new(), faults: Vec::new() }
    }

    /// `base` with the bolus starting anywhere on the tube: `bolus_z0` over `[0, length]`.
    pub fn random_start(base: Scene) -> Family {
        let length = base.length;
        let ranges = vec![KeyRange { key: "bolus_z0", lo: 0.0, hi: length }];
        Family { base, ranges, faults: Vec::new() }
    }

    /// `base` with `ranges` (key, lo, hi), checked as the file's are. A key
    /// given twice keeps its last range.
    pub fn new(base: Scene, ranges: &[(&str, f64, f64)]) -> Result<Family, SceneError> {
        base.validate()?;
        let mut kept: Vec<KeyRange> = Vec::new();
        for &(name, lo, hi) in ranges {
            let range = KeyRange::checked(name, lo, hi)?;
            kept.retain(|r| r.key != range.key);
            kept.push(range);
        }
        // File order, so a family's draws do not depend on how its ranges were listed.
        kept.sort_by_key(|r| FAMILY_KEYS.iter().position(|k| *k == r.key));
        let family = Family { base, ranges: kept, faults: Vec::new() };
        family.check_corners()?;
        Ok(family)
    }

    /// Parses a scene file with an optional `[family]` table (without one,
    /// the family of that single scene).
    pub fn from_toml_str(text: &str) -> Result<Family, SceneError> {
        let mut table = scene::parse_table(text)?;
        let mut ranges = match table.remove(FAMILY_TABLE) {
            None => toml::Table::new(),
            Some(toml::Value::Table(t)) => t,
            Some(other) => {
                return Err(SceneError::Family {
                    key: FAMILY_TABLE.to_string(),
                    reason: FamilyError::NotATable(other),
                })
            }
        };
        let draws = ranges.remove(FAULTS_KEY).map(fault_draws).transpose()?.unwrap_or_default();
        let base = Scene::default().with_table(table)?;
        let mut parsed = Vec::with_capacity(ranges.len());
        for (key, value) in &ranges {
            let bad = |reason: FamilyError| SceneError::Family { key: key.clone(), reason };
            let ends = match value {
                toml::Value::Array(a) if a.len() == 2 => {
                    a.iter()
                        .map(number)
                        .collect::<Option<Vec<f64>>>()
                        .ok_or_else(|| bad(FamilyError::NotNumbers(value.clone(), key.clone())))?
                }
                _ => return Err(bad(FamilyError::NotARange(value.clone()))),
            };
            if let [lo, hi] = ends[..] {
                parsed.push((key.as_str(), lo, hi));
            }
        }
        Family::new(base, &parsed)?.with_faults(draws)
    }

    /// This family drawing `draws` too, each checked against the tube and the other faults.
    pub fn with_faults(mut self, draws: Vec<FaultDraw>) -> Result<Family, SceneError> {
        for (index, draw) in draws.iter().enumerate() {
            let [lo, hi] = draw.ring;
            let refuse = |reason| SceneError::Family {
                key: FAULTS_KEY.to_string(),
                reason: FamilyError::Fault { index, lo, hi, reason },
            };
            draw.check(self.base.rings).map_err(refuse)?;
            FaultDraw::check_apart(&draws, &self.base.faults, index).map_err(refuse)?;
        }
        self.faults = draws;
        if self.faults.iter().any(|d| d.k_s.is_some()) {
            // The draws change the tethers: every corner again, at the stiffest and softest draw.
            self.check_corners()?;
        }
        Ok(self)
    }

    /// The draws' `k_s` faults placed where they make one ring the stiffest
    /// (`stiff`) or the softest the family can draw: on the ring whose
    /// fixed `k_s` faults and the draws that may fall on it and stiffen it
    /// (soften it) multiply to the extreme; the ring, and those draws there.
    fn extreme_stiffness(&self, stiff: bool) -> (u32, Vec<Fault>) {
        let counts = |f: f64| if stiff { f > 1.0 } else { f < 1.0 };
        let on = |ring: u32| {
            let draws: Vec<Fault> = self
                .faults
                .iter()
                .filter(|d| d.k_s.is_some_and(counts) && (d.ring[0]..=d.ring[1]).contains(&ring))
                .map(|d| d.at(ring))
                .collect();
            let fixed = self.base.faults.iter().filter(|f| f.ring == ring).filter_map(|f| f.k_s);
            let factor = fixed.chain(draws.iter().filter_map(|d| d.k_s)).product::<f64>();
            (factor, ring, draws)
        };
        let extreme = (0..self.base.rings).map(on).reduce(|best, this| {
            let better = if stiff { this.0 > best.0 } else { this.0 < best.0 };
            if better {
                this
            } else {
                best
            }
        });
        extreme.map_or((0, Vec::new()), |(_, ring, draws)| (ring, draws))
    }

    /// This family with `set` ("key=value", as `--set`) applied to its base:
    /// a key given a value is no longer drawn (its range is dropped); the
    /// other ranges and the fault draws stay.
    pub fn with_overrides<S: AsRef<str>>(self, set: &[S]) -> Result<Family, SceneError> {
        let base = self.base.with_overrides(set)?;
        let given: Vec<&str> =
            set.iter().map(|a| a.as_ref().split('=').next().unwrap_or("").trim()).collect();
        let ranges: Vec<(&str, f64, f64)> =
            self.ranges.iter().filter(|r| !given.contains(&r.key)).map(|r| (r.key, r.lo, r.hi)).collect();
        Family::new(base, &ranges)?.with_faults(self.faults)
    }

    /// The faults each draw adds.
    pub fn fault_draws(&self) -> &[FaultDraw] {
        &self.faults
    }

    /// Reads a scene file with an optional `[family]` table.
    pub fn from_file(path: &Path) -> Result<Family, SceneError> {
        let text = scene::read_capped(path)?;
        Family::from_toml_str(&text).map_err(|e| scene::in_file(path, e))
    }

    /// The scene every draw starts from (its keys outside the ranges are every draw's).
    pub fn base(&self) -> &Scene {
        &self.base
    }

    /// The ranges, in file order.
    pub fn ranges(&self) -> &[KeyRange] {
        &self.ranges
    }

    /// Whether every draw is the base scene (a fault draw adds to it, even on a fixed ring).
    pub fn is_fixed(&self) -> bool {
        self.ranges.iter().all(|r| r.lo == r.hi) && self.faults.is_empty()
    }

    /// One scene: each range in file order takes one `u64` from `rng`, so
    /// the draws are determined by the RNG's seed.
    pub fn draw<R: RngCore + ?Sized>(&self, rng: &mut R) -> Scene {
        let mut scene = self.base.clone();
        self.draw_into(rng, &mut scene);
        scene
    }

    /// [`Self::draw`] into `scene`, in its buffers (training draws every episode's scene into one).
    pub fn draw_into<R: RngCore + ?Sized>(&self, rng: &mut R, scene: &mut Scene) {
        scene.clone_from(&self.base);
        for range in &self.ranges {
            // 53 random bits: u uniform in [0, 1).
            let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
            let v = (range.lo + u * (range.hi - range.lo)).clamp(range.lo, range.hi);
            if let Some(field) = scene.real_mut(range.key) {
                *field = v;
            }
        }
        scene.bolus_z0 = wrap_start(scene.bolus_z0, scene.length);
        if !scene.bolus.is_empty() && self.ranges.iter().any(|r| r.key == "bolus_z0") {
            draw_cells(scene, self.base.bolus_specs(), rng);
        }
        for draw in &self.faults {
            let [lo, hi] = draw.ring;
            let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
            let ring = (f64::from(lo) + (u * f64::from(hi - lo + 1)).floor()) as u32;
            scene.faults.push(draw.at(ring.min(hi)));
        }
    }

    /// The family as a scene file: every base key, then the `[family]` table.
    pub fn to_toml(&self) -> String {
        let mut text = self.base.to_toml();
        if !self.ranges.is_empty() || !self.faults.is_empty() {
            text.push_str(&format!("\n[{FAMILY_TABLE}]\n"));
            for r in &self.ranges {
                text.push_str(&format!("{} = [{:?}, {:?}]\n", r.key, r.lo, r.hi));
            }
        }
        if !self.faults.is_empty() {
            let value = toml::Value::try_from(&self.faults).map(|v| v.to_string()).unwrap_or_default();
            text.push_str(&format!("{FAULTS_KEY} = {value}\n"));
        }
        text
    }

    /// Every corner of the ranges is a valid scene (see the type's doc);
    /// with `[[bolus]]` tables a start range covers the tube.
    fn check_corners(&self) -> Result<(), SceneError> {
        if let Some(r) = self.ranges.iter().find(|r| r.key == "bolus_z0" && !self.base.bolus.is_empty()) {
            if r.lo != 0.0 || r.hi != self.base.length {
                return Err(SceneError::Family {
                    key: "bolus_z0".to_string(),
                    reason: FamilyError::BolusCells { lo: r.lo, hi: r.hi, length: self.base.length },
                });
            }
        }
        // The step check of each corner, and with `k_s` draws of each at the
        // stiffest and at the softest ring the draws can make.
        let mut draws = vec![(String::new(), Vec::new())];
        if self.faults.iter().any(|d| d.k_s.is_some()) {
            draws.clear();
            for (stiff, name) in [(true, "stiffest"), (false, "softest")] {
                let (ring, faults) = self.extreme_stiffness(stiff);
                let drawn = format!(" (the `faults` k_s draws at their {name}, all on ring {ring})");
                draws.push((drawn, faults));
            }
        }
        let n = self.ranges.len().min(MAX_RANGES);
        for corner in 0u32..(1 << n) {
            let mut scene = self.base.clone();
            for (i, r) in self.ranges.iter().enumerate() {
                if let Some(field) = scene.real_mut(r.key) {
                    *field = if corner >> i & 1 == 1 { r.hi } else { r.lo };
                }
            }
            let at = || {
                self.ranges
                    .iter()
                    .enumerate()
                    .map(|(i, r)| format!("{} = {}", r.key, if corner >> i & 1 == 1 { r.hi } else { r.lo }))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            if scene.bolus_z0 > scene.length {
                return Err(SceneError::Family {
                    key: "bolus_z0".to_string(),
                    reason: FamilyError::StartPastEnd(at()),
                });
            }
            let mut check = scene.clone();
            check.bolus_z0 = wrap_start(check.bolus_z0, check.length);
            if let Err(e) = check.validate() {
                let key = match &e {
                    SceneError::OutOfRange { key, .. } => key.to_string(),
                    _ => "family".to_string(),
                };
                let reason = FamilyError::Corner { error: Box::new(e), at: at() };
                return Err(SceneError::Family { key, reason });
            }
            if check.unsafe_step == UnsafeStep::Refuse {
                for (drawn, faults) in &draws {
                    let mut check = check.clone();
                    check.faults.extend(faults.iter().cloned());
                    let estimate = crate::stability::StepEstimate::of(&check);
                    if estimate.substeps_needed(check.dt) > u64::from(check.substeps) {
                        return Err(SceneError::Family {
                            key: "family".to_string(),
                            reason: FamilyError::UnsafeCorner {
                                at: format!("{}{drawn}", at()),
                                step: check.physics_dt(),
                                safe: estimate.safe_step,
                            },
                        });
                    }
                }
            }
        }
        Ok(())
    }
}

impl KeyRange {
    /// A range of a known key with finite ends, `lo <= hi`.
    fn checked(name: &str, lo: f64, hi: f64) -> Result<KeyRange, SceneError> {
        let bad = |reason: FamilyError| SceneError::Family { key: name.to_string(), reason };
        let key = match scene::key(name) {
            Some(key) if key.family => key.name,
            Some(_) => return Err(bad(FamilyError::Fixed)),
            None => return Err(bad(FamilyError::Unknown)),
        };
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(bad(FamilyError::NotFinite(lo, hi)));
        }
        if lo > hi {
            return Err(bad(FamilyError::Reversed(lo, hi)));
        }
        Ok(KeyRange { key, lo, hi })
    }
}

/// The share of the half-gap to a neighbour a bolus's cell spans (below 1:
/// the round-off of a draw at the cell's edge cannot make two boluses touch).
pub const CELL_SHARE: f64 = 0.999;

/// Draws every bolus's `z0` of `scene` over its cell (see [`Family`]); `specs` are the
/// boluses as they were before the draw (the base scene's). Without allocating: the
/// neighbours are found by scanning (a scene has a few boluses).
fn draw_cells<R: RngCore + ?Sized>(
    scene: &mut Scene,
    specs: impl Iterator<Item = BolusSpec> + Clone,
    rng: &mut R,
) {
    let length = scene.length;
    let count = specs.clone().count();
    let boluses = || specs.clone().enumerate();
    // Around the tube in z0 order, ties in table order: a bolus's neighbours behind and ahead.
    let before = |(i, a): &(usize, BolusSpec), (j, b): &(usize, BolusSpec)| {
        a.z0.total_cmp(&b.z0).then(i.cmp(j)).is_lt()
    };
    let first = |bolus: Option<(usize, BolusSpec)>, b| match bolus {
        Some(a) if before(&a, &b) => Some(a),
        _ => Some(b),
    };
    let last = |bolus: Option<(usize, BolusSpec)>, b| match bolus {
        Some(a) if before(&b, &a) => Some(a),
        _ => Some(b),
    };
    let ahead_of = |a: &(usize, BolusSpec)| {
        let next = boluses().filter(|b| before(a, b)).fold(None, first);
        next.or_else(|| boluses().fold(None, first)).unwrap_or(*a)
    };
    let behind_of = |a: &(usize, BolusSpec)| {
        let previous = boluses().filter(|b| before(b, a)).fold(None, last);
        previous.or_else(|| boluses().fold(None, last)).unwrap_or(*a)
    };
    // The free length from bolus `a` to its neighbour ahead `b`.
    let gap = |(_, a): &(usize, BolusSpec), (_, b): &(usize, BolusSpec)| {
        (b.z0 - a.z0).rem_euclid(length) - 0.5 * (a.span() + b.span())
    };
    // One draw per bolus, in table order.
    for bolus in boluses() {
        let (i, spec) = bolus;
        let (lo, hi) = if count == 1 {
            (0.0, length)
        } else {
            let (behind, ahead) = (gap(&behind_of(&bolus), &bolus), gap(&bolus, &ahead_of(&bolus)));
            (spec.z0 - 0.5 * CELL_SHARE * behind, spec.z0 + 0.5 * CELL_SHARE * ahead)
        };
        let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        let z = (lo + u * (hi - lo)).rem_euclid(length);
        if let Some(table) = scene.bolus.get_mut(i) {
            // rem_euclid may round up to `length` itself: that is the start at 0.
            table.z0 = Some(if z >= length { 0.0 } else { z });
        }
    }
}

/// A start on the periodic tube: `length` itself is 0.
fn wrap_start(z: f64, length: f64) -> f64 {
    if z >= length {
        z - length
    } else {
        z
    }
}

/// A TOML number as f64 (integers too: `k_s = [60, 150]`).
fn number(value: &toml::Value) -> Option<f64> {
    match value {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// The `[family]` table's `faults`: an array of fault tables with ring ranges.
fn fault_draws(value: toml::Value) -> Result<Vec<FaultDraw>, SceneError> {
    value.try_into().map_err(|e: toml::de::Error| SceneError::Family {
        key: FAULTS_KEY.to_string(),
        reason: FamilyError::FaultTables(e.message().to_string()),
    })
}
