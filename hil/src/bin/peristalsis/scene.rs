//! Where a scene comes from: the built-in paper scene, a TOML file, `--set` overrides.

use anyhow::Result;
use clap::Args;
use hil::table::Provenance;
use plant::{Family, Scene};
use std::path::{Path, PathBuf};

/// Where the scene comes from: the built-in paper scene, a file, overrides.
#[derive(Args)]
pub struct SceneArgs {
    /// Scene file (TOML); keys it leaves out keep the built-in default.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// Override one scene key, e.g. --set k_s=200 (repeatable; all applied, then checked together).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

impl SceneArgs {
    /// The scene these arguments name.
    pub fn load(&self) -> Result<Scene> {
        load(self.scene.as_deref(), &self.set)
    }
}

/// The scene of `file` (or the built-in one) with `set` applied, then validated once.
pub fn load(file: Option<&Path>, set: &[String]) -> Result<Scene> {
    let scene = match file {
        Some(path) => Scene::from_file(path)?,
        None => Scene::default(),
    };
    Ok(scene.with_overrides(set)?)
}

/// What to train on: the scene (a file with a `[family]` table is a family)
/// with `set` applied; without a `[family]` the bolus starts anywhere on the
/// tube unless `fixed_start` (the paper's own setting). A `--set` of a key
/// that has a range fixes that key; `fixed_start` fixes the start.
pub fn family(file: Option<&Path>, set: &[String], fixed_start: bool) -> Result<Family> {
    let family = match file {
        Some(path) => Family::from_file(path)?,
        None => Family::fixed(Scene::default()),
    };
    let has_ranges = !family.ranges().is_empty();
    let family = family.with_overrides(set)?;
    let base = family.base().clone();
    let mut ranges: Vec<(&str, f64, f64)> = family.ranges().iter().map(|r| (r.key, r.lo, r.hi)).collect();
    if fixed_start {
        ranges.retain(|r| r.0 != "bolus_z0");
    } else if !has_ranges {
        ranges = vec![("bolus_z0", 0.0, base.length)];
    }
    Ok(Family::new(base, &ranges)?.with_faults(family.fault_draws().to_vec())?)
}

/// The scene a command on a trained table runs on: `file` if given, else the
/// table's own base scene (from its provenance; the built-in scene for a
/// table without one), then `set` applied. Each `--set` is printed on
/// stderr, with a warning when it leaves the scenes the table was trained on.
pub fn for_table(file: Option<&Path>, set: &[String], provenance: Option<&Provenance>) -> Result<Scene> {
    let mut scene = match (file, provenance) {
        (Some(path), _) => Scene::from_file(path)?,
        (None, Some(p)) => p.scene.clone(),
        (None, None) => Scene::default(),
    };
    for assignment in set {
        let before = scene.clone();
        scene = scene.with_override(assignment)?;
        eprintln!("scene: --set {assignment} applied on the table's scene");
        if let Some(p) = provenance {
            let new = p.untrained_keys(&scene);
            let old = p.untrained_keys(&before);
            for key in new.iter().filter(|k| !old.contains(k)) {
                eprintln!(
                    "warning: --set {assignment}: the table was not trained on this {key} (trained: {})",
                    p.family.get(key).map_or_else(
                        || format!("{key} = {}", scene_value(&p.scene, key)),
                        |[lo, hi]| format!("{key} in [{lo}, {hi}]")
                    )
                );
            }
        }
    }
    Ok(scene)
}

fn scene_value(scene: &Scene, key: &str) -> String {
    serde_json::to_value(scene).ok().and_then(|v| v.get(key).map(|x| x.to_string())).unwrap_or_default()
}
