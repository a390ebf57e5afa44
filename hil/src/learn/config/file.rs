//! Learner settings files: TOML, or the `settings` of a `train` summary.json.

use super::{Config, ConfigError, ConfigFileError, Overrides, SETTINGS};
use std::path::Path;

/// The largest settings file read.
const MAX_FILE_BYTES: u64 = 1 << 20;

impl Config {
    /// Reads learner settings from a TOML file (the keys of [`SETTINGS`] and `name`; the ones
    /// left out come from the configuration `name`, by default the default one) or from a
    /// `summary.json` of `train` (its `settings` object; any other `.json` is read as the settings
    /// themselves). Each key is set as given (`alpha` does not set `alpha_end`, as a flag does).
    /// The ranges are checked by [`Config::validate`].
    pub fn from_file(path: &Path) -> Result<Config, ConfigFileError> {
        let path_buf = || path.to_path_buf();
        let syntax = |why: String| ConfigFileError::Syntax { path: path_buf(), why };
        let text = plant::capped::read_to_string(path, MAX_FILE_BYTES)
            .map_err(|cause| ConfigFileError::Read { path: path_buf(), cause })?;
        let mut given: toml::Table = if path.extension().is_some_and(|e| e == "json") {
            let mut value: serde_json::Value =
                serde_json::from_str(&text).map_err(|e| syntax(e.to_string()))?;
            let settings = match value.get_mut("settings") {
                Some(settings) => settings.take(),
                None => value,
            };
            serde_json::from_value(settings).map_err(|_| syntax("expected a table of settings".into()))?
        } else {
            toml::from_str(&text).map_err(|e| syntax(e.to_string()))?
        };
        let name = match given.remove("name") {
            None => None,
            Some(toml::Value::String(name)) => Some(name),
            Some(_) => return Err(syntax("`name` must be a string".into())),
        };
        let overrides = Overrides::from_table(&given).map_err(|cause| match cause {
            ConfigError::UnknownSetting { key, .. } => ConfigFileError::UnknownKey { path: path_buf(), key },
            cause => ConfigFileError::Value { path: path_buf(), cause },
        })?;
        // Settings added after files were first written may be left out.
        let every = SETTINGS.iter().all(|s| s.optional || given.contains_key(s.key));
        let base = match name.as_deref().map(Config::named) {
            None => Config::default_config(),
            Some(Some(base)) => base,
            // A complete file (a summary's settings) of a configuration of its own: a setting it
            // leaves out was added after it was written, and takes its own default, not the
            // default configuration's.
            Some(None) if every => {
                let mut table = given.clone();
                table.insert("name".into(), toml::Value::String(name.clone().unwrap_or_default()));
                toml::Value::Table(table).try_into::<Config>().map_err(|e| syntax(e.to_string()))?
            }
            Some(None) => {
                return Err(ConfigFileError::UnknownBase { path: path_buf(), name: name.unwrap_or_default() })
            }
        };
        let mut config = base.clone();
        overrides.set(&mut config);
        if let Some(name) = name {
            config.name = name;
        }
        // As with the flags: a named configuration with other settings than its own (episodes
        // aside) is marked custom.
        let differs = Config { name: base.name.clone(), episodes: base.episodes, ..config.clone() } != base;
        if Config::named(&config.name).is_some() && differs {
            config.name = format!("{}+custom", config.name);
        }
        Ok(config)
    }
}
