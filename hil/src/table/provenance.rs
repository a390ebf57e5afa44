//! Where a table comes from: the scenes it was trained on and the build, kept
//! in `q_table.json` so a later run can say whether a scene lies in what
//! the table was trained on.

use plant::{Family, FaultDraw, Scene};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Where a table comes from: the scenes it was trained on and the build.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The base scene, every key (the whole scene when `family` is empty).
    pub scene: Scene,
    /// The family's uniform ranges, key -> [lo, hi] (empty: the one scene).
    pub family: BTreeMap<String, [f64; 2]>,
    /// The faults the family drew per episode (none: left out, as in older tables).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<FaultDraw>,
    /// The `hil` crate version that trained it.
    pub crate_version: String,
    /// The git commit it was built from (`-dirty` with uncommitted changes; "unknown" outside git).
    pub git_commit: String,
}

impl Provenance {
    /// The provenance of a table trained on `family` by this build.
    pub fn of(family: &Family) -> Provenance {
        Provenance {
            scene: family.base().clone(),
            family: family.ranges().iter().map(|r| (r.key.to_string(), [r.lo, r.hi])).collect(),
            faults: family.fault_draws().to_vec(),
            crate_version: env!("CARGO_PKG_VERSION").to_string(),
            git_commit: env!("PERISTALSIS_GIT_COMMIT").to_string(),
        }
    }

    /// The family trained on, rebuilt.
    pub fn family(&self) -> Result<Family, plant::SceneError> {
        let ranges: Vec<(&str, f64, f64)> =
            self.family.iter().map(|(k, [lo, hi])| (k.as_str(), *lo, *hi)).collect();
        Family::new(self.scene.clone(), &ranges)?.with_faults(self.faults.clone())
    }

    /// Whether `scene` lies in the trained family: every key equal to the
    /// base scene's or inside its range. Returns the keys that do not.
    pub fn untrained_keys(&self, scene: &Scene) -> Vec<String> {
        let (ours, theirs) = (scene_keys(&self.scene), scene_keys(scene));
        theirs
            .iter()
            .filter(|(key, value)| {
                let inside = self
                    .family
                    .get(key.as_str())
                    .is_some_and(|[lo, hi]| value.as_f64().is_some_and(|v| (*lo..=*hi).contains(&v)));
                ours.get(key.as_str()) != Some(value) && !inside
            })
            .map(|(key, _)| key.clone())
            .collect()
    }
}

fn scene_keys(scene: &Scene) -> BTreeMap<String, serde_json::Value> {
    serde_json::to_value(scene)
        .ok()
        .and_then(|v| v.as_object().map(|o| o.iter().map(|(k, v)| (k.clone(), v.clone())).collect()))
        .unwrap_or_default()
}
