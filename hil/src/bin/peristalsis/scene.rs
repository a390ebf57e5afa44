//! Where a scene comes from: the built-in paper scene, a TOML file, `--set` overrides.

use anyhow::Result;
use clap::Args;
use plant::Scene;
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
