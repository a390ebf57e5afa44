//! The named configurations: data (`named.toml`), read once, in the serde form of [`Config`]
//! that summaries and table files use.

use super::Config;
use std::sync::OnceLock;

/// The file's shape: the configurations in order.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Named {
    config: Vec<Config>,
}

/// The named configurations, in order (read at the first use; a unit test reads every one).
fn all() -> &'static [Config] {
    static NAMED: OnceLock<Vec<Config>> = OnceLock::new();
    NAMED.get_or_init(|| match toml::from_str::<Named>(include_str!("named.toml")) {
        Ok(named) => named.config,
        // Built-in data, read by `named_configurations_read_validate_and_are_unique` in every test run.
        Err(e) => panic!("named.toml: {e}"),
    })
}

/// The names of the configurations, in order; the first is the default.
pub fn config_names() -> &'static [&'static str] {
    static NAMES: OnceLock<Vec<&'static str>> = OnceLock::new();
    NAMES.get_or_init(|| all().iter().map(|c| c.name.as_str()).collect())
}

/// The configuration called `name`.
pub(super) fn named(name: &str) -> Option<Config> {
    all().iter().find(|c| c.name == name).cloned()
}

/// The first configuration.
pub(super) fn default_config() -> Config {
    all()[0].clone()
}
