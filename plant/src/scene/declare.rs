//! What a scene key's declaration says, and the macro that turns the one
//! list of declarations (`keys.rs`) into the [`Scene`](super::Scene) struct,
//! its default, the key table [`KEYS`](super::KEYS) and the access by name.
//!
//! Everything else that lists keys (the file reader, validation, families,
//! the fuzz, the README's table) reads [`KEYS`](super::KEYS), so adding a key
//! is one declaration plus the code that uses its value.

/// The top of every real key (and the bottom of the positive ones), in the
/// paper's reduced units, where its scenes live near 1: far outside it the
/// sums of the step lose every digit of the physics.
pub(super) const MAGNITUDE: (f64, f64) = (1e-9, 1e9);

/// The most rings of a plant driven open loop (without the bus): a tube
/// far longer than any bench, small enough that a mistaken value is caught.
pub const MAX_OPEN_LOOP_RINGS: u32 = 65_536;

/// One scene key, as declared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Key {
    /// The TOML key and `--set` name (the field's name).
    pub name: &'static str,
    /// The values it takes on its own (constraints between keys are
    /// [`Scene::validate`](super::Scene::validate)'s code).
    pub range: Range,
    /// Whether a family's `[family]` table may vary it (real keys only).
    pub family: bool,
    /// How the scene fuzz (`hil::fuzz`) varies it.
    pub fuzz: Fuzz,
    /// One line of help (the field's first doc line).
    pub help: &'static str,
}

/// What values a key takes. Validation checks the kinds in the order of
/// [`Range::pass`] and, within one, the keys in file order, so the key an
/// error names when several are out does not depend on how they were given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Range {
    /// A real in 1e-9 ..= 1e9.
    Positive,
    /// A real in 0 ..= 1e9.
    NonNegative,
    /// The ring count: a window's span up to the bus words' capacity,
    /// [`controller::MAX_RINGS`] (an open-loop plant: up to [`MAX_OPEN_LOOP_RINGS`]).
    Rings,
    /// A whole number in `lo ..= hi`.
    Count(u32, u32),
    /// The bolus start: a real in `[0, length)` (checked after the geometry).
    Start,
    /// One of these TOML strings.
    Word(&'static [&'static str]),
}

/// How the scene fuzz draws a key (the chances are the fuzz's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fuzz {
    /// Drawn together with the other geometry keys, so the tube stays coherent.
    Geometry,
    /// Now and then: the default times 10^(spread (2u - 1)), u uniform in [0, 1).
    Decades(f64),
    /// Now and then: a whole number uniform in `lo ..= hi`.
    Count(u32, u32),
    /// Always: a whole number in `1 ..= n` (the fuzz's episodes are short).
    Short(u32),
    /// Now and then: this word.
    Word(&'static str),
    /// Set by each run (the fuzz runs every scene under each word).
    EachRun,
    /// Left at its default (only far out of range now and then, as every key).
    Default,
}

/// A key's value, as [`Scene::value`](super::Scene::value) reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// A real (TOML float; an integer is read as one).
    Real(f64),
    /// A whole number (TOML integer).
    Count(u32),
    /// A word (TOML string).
    Word(&'static str),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(v) => write!(f, "{v}"),
            Value::Count(v) => write!(f, "{v}"),
            Value::Word(w) => write!(f, "{w:?}"),
        }
    }
}

impl Range {
    /// When validation checks this kind: reals, then counts, then (after the
    /// geometry between keys, pass 3) the start; `None`: words, which the
    /// reader already checked.
    pub(super) fn pass(&self) -> Option<u8> {
        match self {
            Range::Positive => Some(0),
            Range::NonNegative => Some(1),
            Range::Rings | Range::Count(..) => Some(2),
            Range::Start => Some(4),
            Range::Word(_) => None,
        }
    }

    /// Whether a value of this range is a TOML string.
    pub fn is_word(&self) -> bool {
        matches!(self, Range::Word(_))
    }

    /// The range as the README's table states it.
    pub fn describe(&self) -> String {
        let (lo, hi) = MAGNITUDE;
        match self {
            Range::Positive => format!("{lo:e} to {hi:e}"),
            Range::NonNegative => format!("0 to {hi:e}"),
            Range::Rings => format!(
                "{} to {} (open loop: {})",
                controller::WINDOW_LEN,
                controller::MAX_RINGS,
                MAX_OPEN_LOOP_RINGS
            ),
            Range::Count(lo, hi) => format!("{lo} to {hi}"),
            Range::Start => "[0, length)".to_string(),
            Range::Word(words) => words.iter().map(|w| format!("`{w}`")).collect::<Vec<_>>().join(", "),
        }
    }
}

/// A field type a scene key can have.
pub(super) trait KeyValue {
    /// The value, for validation and the key table.
    fn value(&self) -> Value;
    /// The field itself when it is real (what a family varies).
    fn real_mut(&mut self) -> Option<&mut f64> {
        None
    }
}

impl KeyValue for f64 {
    fn value(&self) -> Value {
        Value::Real(*self)
    }
    fn real_mut(&mut self) -> Option<&mut f64> {
        Some(self)
    }
}

impl KeyValue for u32 {
    fn value(&self) -> Value {
        Value::Count(*self)
    }
}

/// Declares the scene: for each key its field (doc comment first line = the
/// key's help), type, default, [`Range`], whether a family may vary it, and
/// its [`Fuzz`]; then its `tables` (fields that are TOML tables, not keys:
/// the `[[bolus]]` tables, declared in `bolus.rs`). Generates the struct,
/// `Default`, `KEYS`, `Scene::value` and `Scene::real_mut`.
macro_rules! declare_scene {
    (
        $(#[$meta:meta])*
        pub struct Scene {
            $(
                #[doc = $help:literal]
                $(#[$field_meta:meta])*
                $field:ident: $ty:ty = $default:expr, $range:expr, family: $family:literal, fuzz: $fuzz:expr;
            )*
            tables {
                $(
                    $(#[$table_meta:meta])*
                    $table:ident: $table_ty:ty = $table_default:expr;
                )*
            }
        }
    ) => {
        $(#[$meta])*
        pub struct Scene {
            $(
                #[doc = $help]
                $(#[$field_meta])*
                pub $field: $ty,
            )*
            $(
                $(#[$table_meta])*
                pub $table: $table_ty,
            )*
        }

        // By hand, for `clone_from`: field by field, so a scene's tables keep their buffers
        // (training draws a scene per episode into one, without allocating).
        impl Clone for Scene {
            fn clone(&self) -> Self {
                Scene { $($field: self.$field.clone(),)* $($table: self.$table.clone(),)* }
            }

            fn clone_from(&mut self, source: &Self) {
                $(self.$field.clone_from(&source.$field);)*
                $(self.$table.clone_from(&source.$table);)*
            }
        }

        impl Default for Scene {
            fn default() -> Self {
                Scene { $($field: $default,)* $($table: $table_default,)* }
            }
        }

        /// Every scene key's declaration, in file order.
        pub const KEYS: &[Key] = &[
            $(Key {
                name: stringify!($field),
                range: $range,
                family: $family,
                fuzz: $fuzz,
                help: $help.trim_ascii(),
            },)*
        ];

        impl Scene {
            /// The value of the key named `key` (`None`: no such key).
            pub fn value(&self, key: &str) -> Option<Value> {
                match key {
                    $(stringify!($field) => Some(KeyValue::value(&self.$field)),)*
                    _ => None,
                }
            }

            /// Every key's value, in file order (as [`KEYS`]).
            pub(super) fn values(&self) -> [Value; KEYS.len()] {
                [$(KeyValue::value(&self.$field),)*]
            }

            /// The real-valued field named `key` (`None`: not a real key).
            pub(crate) fn real_mut(&mut self, key: &str) -> Option<&mut f64> {
                match key {
                    $(stringify!($field) => KeyValue::real_mut(&mut self.$field),)*
                    _ => None,
                }
            }
        }
    };
}
pub(super) use declare_scene;
