//! The machinery behind the one declaration of the learner settings (`settings!` in
//! `config/mod.rs`): each setting's type knows how it is read from a TOML or JSON value and
//! whether it lies in its declared [`Range`]; the macro writes `Config`, `Overrides`, the
//! help table and the per-key reader from the list.

use super::kinds::{ControllerKind, RolloutRows, ScheduleKind, StateKind, Update};

/// The values a setting may take, checked by [`super::Config::validate`] and shown in its help
/// and its errors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Range {
    /// Whole numbers `lo ..= hi`.
    Whole(u64, u64),
    /// Reals in [0, 1].
    Unit,
    /// Reals in (0, 1].
    OpenUnit,
    /// Finite reals above 0.
    Positive,
    /// One of the spellings given.
    Spelled(&'static str),
}

impl std::fmt::Display for Range {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Range::Whole(lo, hi) => write!(f, "{lo} ..= {hi}"),
            Range::Unit => f.write_str("in [0, 1]"),
            Range::OpenUnit => f.write_str("in (0, 1]"),
            Range::Positive => f.write_str("finite and > 0"),
            Range::Spelled(spellings) => f.write_str(spellings),
        }
    }
}

/// One declared setting, as the help table and the flags see it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Declared {
    /// The key (TOML, JSON, `key=value`); the flag is `--key` with hyphens.
    pub key: &'static str,
    /// What it means.
    pub help: &'static str,
    /// What it takes.
    pub range: Range,
    /// Whether a settings file may leave it out without a named base (settings added after
    /// files were first written; their default is the type's).
    pub optional: bool,
}

impl Declared {
    /// The help line with what the setting takes.
    pub fn expected(&self) -> String {
        match self.range {
            Range::Spelled(spellings) => format!("{}: {spellings}", self.help),
            range => format!("{}, {range}", self.help),
        }
    }
}

/// A type a learner setting can have.
pub trait Setting: Sized {
    /// The value an override gives (the setting itself; `f64` for an optional `f64`).
    type Given: Clone + PartialEq + std::fmt::Debug;
    /// Reads a given value; the message says why not (the key is added by the caller).
    fn read(value: &toml::Value) -> Result<Self::Given, ValueError>;
    /// The setting a given value makes.
    fn given(given: Self::Given) -> Self;
    /// Whether the value lies in `range`.
    fn within(&self, range: Range) -> bool;
    /// The value as an error shows it.
    fn shown(&self) -> String;
}

/// Why a value given is none of its setting's.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ValueError {
    /// Not a value of the setting's type.
    #[error("{}", .0.message().trim())]
    Type(Box<toml::de::Error>),
    /// A word of no known spelling.
    #[error(transparent)]
    Word(Box<super::ConfigError>),
    /// Neither a spelling nor a table.
    #[error("expected a spelling: {0}")]
    NotWord(String),
}

/// A value of a plain serde type.
fn plain<T: serde::de::DeserializeOwned>(value: &toml::Value) -> Result<T, ValueError> {
    value.clone().try_into().map_err(|e| ValueError::Type(Box::new(e)))
}

fn whole(value: u64, range: Range) -> bool {
    match range {
        Range::Whole(lo, hi) => (lo..=hi).contains(&value),
        _ => true,
    }
}

/// A setting whose override is the value itself, shown as it displays: `itself!(type, |value|
/// read, |x, range| within)`.
macro_rules! itself {
    ($ty:ty, |$value:ident| $read:expr, |$x:ident, $range:ident| $within:expr) => {
        impl Setting for $ty {
            type Given = $ty;
            fn read($value: &toml::Value) -> Result<$ty, ValueError> {
                $read
            }
            fn given(given: $ty) -> $ty {
                given
            }
            fn within(&self, $range: Range) -> bool {
                let $x = self;
                $within
            }
            fn shown(&self) -> String {
                self.to_string()
            }
        }
    };
}

itself!(u32, |value| plain(value), |x, range| whole(u64::from(*x), range));
itself!(u16, |value| plain(value), |x, range| whole(u64::from(*x), range));
itself!(f64, |value| plain(value), |x, range| match range {
    Range::Unit => x.is_finite() && (0.0..=1.0).contains(x),
    Range::OpenUnit => x.is_finite() && *x > 0.0 && *x <= 1.0,
    Range::Positive => x.is_finite() && *x > 0.0,
    Range::Whole(..) | Range::Spelled(_) => true,
});
// Word settings: any spelling is in range (the reader refused the others).
itself!(StateKind, |value| word(value, StateKind::parse, super::kinds::STATE_SPELLINGS), |_x, _range| true);
itself!(Update, |value| word(value, Update::parse, &spellings::<Update>()), |_x, _range| true);
itself!(
    ControllerKind,
    |value| word(value, ControllerKind::parse, &spellings::<ControllerKind>()),
    |_x, _range| true
);
itself!(RolloutRows, |value| word(value, RolloutRows::parse, &spellings::<RolloutRows>()), |_x, _range| true);
itself!(
    ScheduleKind,
    |value| word(value, ScheduleKind::parse, &spellings::<ScheduleKind>()),
    |_x, _range| true
);

/// The spellings of a word setting, as an error lists them.
fn spellings<T: strum::VariantNames>() -> String {
    T::VARIANTS.join(" | ")
}

/// An optional number: unset is always in range (a rule that needs it says so itself).
impl Setting for Option<f64> {
    type Given = f64;
    fn read(value: &toml::Value) -> Result<f64, ValueError> {
        plain(value)
    }
    fn given(given: f64) -> Option<f64> {
        Some(given)
    }
    fn within(&self, range: Range) -> bool {
        self.is_none_or(|x| x.within(range))
    }
    fn shown(&self) -> String {
        self.map_or("none".to_string(), |x| x.to_string())
    }
}

/// A word setting: its spelling, or (a state) its serde table as `summary.json` writes it.
fn word<T: serde::de::DeserializeOwned>(
    value: &toml::Value,
    parse: impl Fn(&str) -> Result<T, super::ConfigError>,
    spellings: &str,
) -> Result<T, ValueError> {
    match value {
        toml::Value::String(text) => parse(text).map_err(|e| ValueError::Word(Box::new(e))),
        toml::Value::Table(_) => plain(value),
        _ => Err(ValueError::NotWord(spellings.into())),
    }
}

/// Writes, from the one list of settings: the [`super::Config`] struct, [`super::Overrides`]
/// (every setting optional), [`super::SETTINGS`] (keys, help, ranges), reading one key of a
/// table into overrides, layering overrides, and the range check of every setting.
macro_rules! settings {
    ($(
        $(#[$attr:meta])*
        $key:ident: $ty:ty, $range:expr, optional = $optional:literal, $help:literal;
    )*) => {
        /// A learner configuration: the state encoding, the Bellman parameters and the
        /// per-episode schedules. Exploration: epsilon falls linearly from `epsilon_start` at
        /// episode 0 to 0 at `decay * episodes`, and stays 0 (greedy, still learning) after;
        /// the learning rate goes linearly from `alpha` at episode 0 to `alpha_end` at the last.
        #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct Config {
            /// The configuration's name (`paper`, `shared`, ...; `NAME+custom` after overrides).
            pub name: String,
            $(
                #[doc = $help]
                $(#[$attr])*
                pub $key: $ty,
            )*
        }

        /// Overrides of a configuration's settings, one type for every place they are given:
        /// `train`'s and `sweep`'s flags, a sweep's `[learner]` table, `screen`'s KEY=VALUE,
        /// read by [`Overrides::from_table`]; unset fields keep the configuration's.
        #[derive(Clone, Debug, Default, PartialEq)]
        pub struct Overrides {
            $(
                #[doc = $help]
                pub $key: Option<<$ty as $crate::learn::config::declare::Setting>::Given>,
            )*
        }

        /// Every learner setting (`name` aside), in the order of [`Config`]'s fields.
        pub const SETTINGS: &[$crate::learn::config::declare::Declared] = &[$(
            $crate::learn::config::declare::Declared {
                key: stringify!($key),
                help: $help,
                range: $range,
                optional: $optional,
            },
        )*];

        impl Overrides {
            /// Reads `value` as setting `key`: `None` when `key` is no setting.
            fn read(&mut self, key: &str, value: &toml::Value) -> Option<Result<(), $crate::learn::config::ValueError>> {
                use $crate::learn::config::declare::Setting;
                match key {
                    $(stringify!($key) => Some(<$ty>::read(value).map(|v| self.$key = Some(v))),)*
                    _ => None,
                }
            }

            /// These overrides, with `under`'s wherever these leave a field unset (the
            /// command line over a file).
            pub fn over(self, under: Overrides) -> Overrides {
                Overrides { $($key: self.$key.or(under.$key),)* }
            }

            /// Sets every field these give, as given.
            fn set(&self, config: &mut Config) {
                use $crate::learn::config::declare::Setting;
                $(
                    if let Some(v) = &self.$key {
                        config.$key = <$ty>::given(v.clone());
                    }
                )*
            }
        }

        impl Config {
            /// The first setting outside its declared range.
            fn out_of_range(&self) -> Option<(&'static str, String, $crate::learn::config::declare::Range)> {
                use $crate::learn::config::declare::Setting;
                $(
                    if !self.$key.within($range) {
                        return Some((stringify!($key), self.$key.shown(), $range));
                    }
                )*
                None
            }
        }
    };
}

pub(super) use settings;
