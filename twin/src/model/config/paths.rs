//! Every value of [`TwinConfig`] by a dotted path: `joints.spring2_n_mm_per_rad`,
//! `carcass.viscera_semi_axes_mm.2` (an array's element by its index), `sim.contact`. A
//! parameter is then data — a sweep's axis, a line in a report — instead of a field access.
//!
//! Generic through serde, so a new field has its path without a line here: the config goes
//! to a `serde_json::Value`, the leaf is read or replaced there, and the config comes back
//! through its own `Deserialize` and [`TwinConfig::validate`].

use std::fmt;

use serde::de::{Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_json::Value;
use thiserror::Error;

use super::{ConfigError, TwinConfig};

/// The value at a path: every leaf of the configuration is a number or a flag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConfigValue {
    /// A number; an integer field (`sim.max_substep_ns`) takes a whole one.
    Number(f64),
    /// A flag (`sim.contact`).
    Bool(bool),
}

impl fmt::Display for ConfigValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Number(x) => write!(f, "{x}"),
            Self::Bool(b) => write!(f, "{b}"),
        }
    }
}

impl From<f64> for ConfigValue {
    fn from(x: f64) -> Self {
        Self::Number(x)
    }
}

impl From<bool> for ConfigValue {
    fn from(b: bool) -> Self {
        Self::Bool(b)
    }
}

/// Why a path names no value, or a value cannot be set there.
#[derive(Debug, Error)]
pub enum PathError {
    /// A segment names no key of its section.
    #[error(
        "unknown key `{key}` in config path `{path}`: {}",
        key_hint(.section, .suggestion.as_deref(), .keys)
    )]
    UnknownKey {
        /// The whole path.
        path: String,
        /// The segment that names nothing.
        key: String,
        /// The section it was looked up in (`""` for the top level).
        section: String,
        /// The key it probably meant, if one is close.
        suggestion: Option<String>,
        /// The keys of that section, in declaration order.
        keys: Vec<String>,
    },
    /// The path names a section (or an array), not a value.
    #[error(
        "config path `{path}` names a section, not a value: add one of its keys ({})",
        .keys.join(", ")
    )]
    Section {
        /// The path.
        path: String,
        /// The keys (or indices) under it, in declaration order.
        keys: Vec<String>,
    },
    /// The path goes on past a value.
    #[error("config path `{path}` goes on past the value `{value}`: end it there")]
    PastValue {
        /// The whole path.
        path: String,
        /// The value's own path.
        value: String,
    },
    /// An array's segment that is not one of its indices.
    #[error(
        "config path `{path}`: `{index}` is not an index of `{array}`, which has {len} values: use 0 to {}",
        .len.saturating_sub(1)
    )]
    Index {
        /// The whole path.
        path: String,
        /// The array's path.
        array: String,
        /// The segment given as its index.
        index: String,
        /// The array's length.
        len: usize,
    },
    /// The value's kind does not fit the field: a number for a flag, a flag for a number, a
    /// fraction or a negative number for an integer field.
    #[error("config path `{path}` takes {expected}, not {value}")]
    Type {
        /// The path.
        path: String,
        /// What the field takes.
        expected: &'static str,
        /// What was given.
        value: ConfigValue,
    },
    /// NaN or an infinity: no field takes one.
    #[error("config path `{path}` takes a finite number, not {value}")]
    NotFinite {
        /// The path.
        path: String,
        /// What was given.
        value: f64,
    },
    /// The config with the value fails [`TwinConfig::validate`]; the reason gives the bound.
    #[error("cannot set `{path}` to {value}: {source}")]
    Invalid {
        /// The path.
        path: String,
        /// What was given.
        value: ConfigValue,
        /// The validation's verdict (it may name another field the value contradicts).
        source: ConfigError,
    },
    /// serde refused the configuration with the value (a number too large for its field's
    /// type; a non-finite number elsewhere in the config, which JSON cannot carry back).
    #[error("cannot set `{path}` to {value}: {message}")]
    Refused {
        /// The path.
        path: String,
        /// What was given.
        value: ConfigValue,
        /// serde_json's message.
        message: String,
    },
    /// The path names a leaf that is neither a number nor a flag.
    #[error("config path `{path}` holds neither a number nor a flag: set it in a config file")]
    Unsupported {
        /// The path.
        path: String,
    },
}

/// "did you mean …?", or the keys to pick from when none is close.
fn key_hint(section: &str, suggestion: Option<&str>, keys: &[String]) -> String {
    match suggestion {
        Some(s) => format!("did you mean `{s}`?"),
        None if section.is_empty() => format!("the top-level keys are {}", keys.join(", ")),
        None => format!("the keys of `{section}` are {}", keys.join(", ")),
    }
}

impl TwinConfig {
    /// Every leaf's dotted path, in declaration order: one per number or flag, an array's
    /// elements as `name.0`, `name.1`, …. Every one is accepted by [`Self::get_path`] and
    /// [`Self::with_path`].
    pub fn paths() -> Vec<String> {
        // `Value` sorts its maps (serde_json's `preserve_order` would reorder every map in
        // the workspace, the JSON Schema's too), so the order is read back from the JSON text,
        // where serde writes the fields as declared; the values are never read from the text
        // (serde_json parses floats to within an ulp only). Plain numbers and flags write as
        // JSON, and serde_json reads its own text: neither can fail.
        let text = serde_json::to_string(&Self::default()).expect("a TwinConfig writes as JSON");
        let Leaves(paths) = serde_json::from_str(&text).expect("serde_json reads its own JSON");
        paths
    }

    /// The value at `path`. A non-finite number (which JSON cannot hold) reads as NaN, an
    /// integer above 2^53 to the nearest `f64`.
    pub fn get_path(&self, path: &str) -> Result<ConfigValue, PathError> {
        let mut root = self.json();
        match leaf(&mut root, path)? {
            Value::Bool(b) => Ok(ConfigValue::Bool(*b)),
            Value::Number(n) => Ok(ConfigValue::Number(n.as_f64().unwrap_or(f64::NAN))),
            Value::Null => Ok(ConfigValue::Number(f64::NAN)),
            _ => Err(PathError::Unsupported { path: path.into() }),
        }
    }

    /// A copy with `path` set to `value`, validated as a whole ([`Self::validate`]).
    ///
    /// ```
    /// use twin::model::{ConfigValue, TwinConfig};
    ///
    /// let cfg = TwinConfig::default();
    /// let stiff = cfg.with_path("joints.spring2_n_mm_per_rad", 25.0.into()).unwrap();
    /// assert_eq!(stiff.joints.spring2_n_mm_per_rad, 25.0);
    /// assert_eq!(stiff.get_path("sim.contact").unwrap(), ConfigValue::Bool(true));
    /// let typo = cfg.get_path("joints.sprng2_n_mm_per_rad").unwrap_err();
    /// assert!(typo.to_string().contains("did you mean `spring2_n_mm_per_rad`?"));
    /// ```
    pub fn with_path(&self, path: &str, value: ConfigValue) -> Result<TwinConfig, PathError> {
        let mut root = self.json();
        let slot = leaf(&mut root, path)?;
        *slot = replacement(path, slot, value)?;
        let cfg: TwinConfig = serde_json::from_value(root).map_err(|e| PathError::Refused {
            path: path.into(),
            value,
            message: e.to_string(),
        })?;
        cfg.validate().map_err(|source| PathError::Invalid {
            path: path.into(),
            value,
            source,
        })?;
        Ok(cfg)
    }

    /// The config as JSON. Plain numbers and flags (a non-finite one as `null`) in structs
    /// and arrays: writing them cannot fail.
    fn json(&self) -> Value {
        serde_json::to_value(self).expect("a TwinConfig writes as JSON")
    }
}

/// The leaf `path` names in `root`.
fn leaf<'v>(root: &'v mut Value, path: &str) -> Result<&'v mut Value, PathError> {
    let segments: Vec<&str> = path.split('.').collect();
    let mut node = root;
    for (i, &seg) in segments.iter().enumerate() {
        let parent = segments[..i].join(".");
        node = match node {
            Value::Object(map) => match map.get_mut(seg) {
                Some(next) => next,
                None => {
                    let keys = keys_under(&parent);
                    return Err(PathError::UnknownKey {
                        path: path.into(),
                        key: seg.into(),
                        suggestion: closest(seg, &keys).map(str::to_owned),
                        section: parent,
                        keys,
                    });
                }
            },
            Value::Array(items) => {
                let len = items.len();
                match seg.parse::<usize>().ok().and_then(|i| items.get_mut(i)) {
                    Some(next) => next,
                    None => {
                        return Err(PathError::Index {
                            path: path.into(),
                            array: parent,
                            index: seg.into(),
                            len,
                        });
                    }
                }
            }
            _ => {
                return Err(PathError::PastValue {
                    path: path.into(),
                    value: parent,
                });
            }
        };
    }
    match node {
        Value::Object(_) => Err(PathError::Section {
            path: path.into(),
            keys: keys_under(path),
        }),
        Value::Array(items) => Err(PathError::Section {
            path: path.into(),
            keys: (0..items.len()).map(|i| i.to_string()).collect(),
        }),
        _ => Ok(node),
    }
}

/// What replaces `old` at `path` when `value` is set: the same kind of JSON value, or why not.
/// An integer field here is a count (`sim.max_substep_ns`, u64); one holding a negative
/// number would be signed and takes any whole number.
fn replacement(path: &str, old: &Value, value: ConfigValue) -> Result<Value, PathError> {
    let wrong = |expected| PathError::Type {
        path: path.into(),
        expected,
        value,
    };
    let whole = old.as_f64().filter(|_| !old.is_f64());
    let expected = match whole {
        Some(n) if n < 0.0 => "a whole number",
        Some(_) => "a whole number ≥ 0",
        None => "a number",
    };
    match (old, value) {
        (Value::Bool(_), ConfigValue::Bool(b)) => Ok(Value::Bool(b)),
        (Value::Bool(_), ConfigValue::Number(_)) => Err(wrong("true or false")),
        (Value::Number(_) | Value::Null, ConfigValue::Bool(_)) => Err(wrong(expected)),
        (Value::Number(_) | Value::Null, ConfigValue::Number(x)) if !x.is_finite() => {
            Err(PathError::NotFinite {
                path: path.into(),
                value: x,
            })
        }
        (Value::Number(_), ConfigValue::Number(x)) if whole.is_some() => {
            // 2^64 and -2^63 are exact as f64; within them a whole x converts exactly.
            let in_range = match whole {
                Some(n) if n < 0.0 => (-(2f64.powi(63))..2f64.powi(63)).contains(&x),
                _ => (0.0..2f64.powi(64)).contains(&x),
            };
            if x.fract() != 0.0 || !in_range {
                Err(wrong(expected))
            } else if x < 0.0 {
                Ok(Value::from(x as i64))
            } else {
                Ok(Value::from(x as u64))
            }
        }
        (Value::Number(_) | Value::Null, ConfigValue::Number(x)) => Ok(Value::from(x)),
        _ => Err(PathError::Unsupported { path: path.into() }),
    }
}

/// The keys directly under the section `prefix` (`""` for the top level), in declaration order.
fn keys_under(prefix: &str) -> Vec<String> {
    let mut keys: Vec<String> = Vec::new();
    for p in TwinConfig::paths() {
        let rest = if prefix.is_empty() {
            Some(p.as_str())
        } else {
            p.strip_prefix(prefix).and_then(|r| r.strip_prefix('.'))
        };
        if let Some(key) = rest.and_then(|r| r.split('.').next())
            && !keys.iter().any(|k| k == key)
        {
            keys.push(key.to_owned());
        }
    }
    keys
}

/// The key `word` was probably meant to be: one it begins (a name without its unit,
/// `spring2` for `spring2_n_mm_per_rad`), else the nearest by edit distance within a third
/// of its length — the harness's rule for scenario keys.
fn closest<'a>(word: &str, keys: &'a [String]) -> Option<&'a str> {
    if word.len() >= 3
        && let Some(k) = keys
            .iter()
            .filter(|k| k.starts_with(word))
            .min_by_key(|k| k.len())
    {
        return Some(k);
    }
    let budget = (word.chars().count() / 3).max(2);
    keys.iter()
        .map(|k| (strsim::levenshtein(word, k), k))
        .filter(|(d, _)| *d <= budget)
        .min_by_key(|(d, _)| *d)
        .map(|(_, k)| k.as_str())
}

/// The leaf paths under one JSON node, relative to it, in the order of the text (`""` for
/// the node itself when it is a leaf).
struct Leaves(Vec<String>);

impl<'de> Deserialize<'de> for Leaves {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(LeavesVisitor)
    }
}

struct LeavesVisitor;

impl LeavesVisitor {
    fn leaf<E>(self) -> Result<Leaves, E> {
        Ok(Leaves(vec![String::new()]))
    }
}

fn under(key: &str, sub: Vec<String>) -> impl Iterator<Item = String> {
    sub.into_iter().map(move |s| {
        if s.is_empty() {
            key.to_owned()
        } else {
            format!("{key}.{s}")
        }
    })
}

impl<'de> Visitor<'de> for LeavesVisitor {
    type Value = Leaves;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a configuration")
    }

    fn visit_bool<E>(self, _: bool) -> Result<Leaves, E> {
        self.leaf()
    }

    fn visit_i64<E>(self, _: i64) -> Result<Leaves, E> {
        self.leaf()
    }

    fn visit_u64<E>(self, _: u64) -> Result<Leaves, E> {
        self.leaf()
    }

    fn visit_f64<E>(self, _: f64) -> Result<Leaves, E> {
        self.leaf()
    }

    fn visit_str<E>(self, _: &str) -> Result<Leaves, E> {
        self.leaf()
    }

    /// A non-finite float, which serde_json writes as `null`.
    fn visit_unit<E>(self) -> Result<Leaves, E> {
        self.leaf()
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Leaves, A::Error> {
        let mut paths = Vec::new();
        while let Some((key, Leaves(sub))) = map.next_entry::<String, Leaves>()? {
            paths.extend(under(&key, sub));
        }
        Ok(Leaves(paths))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Leaves, A::Error> {
        let mut paths = Vec::new();
        let mut i = 0usize;
        while let Some(Leaves(sub)) = seq.next_element::<Leaves>()? {
            paths.extend(under(&i.to_string(), sub));
            i += 1;
        }
        Ok(Leaves(paths))
    }
}
