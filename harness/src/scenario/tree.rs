//! An untyped, located view of the YAML document, used only to turn the location of a serde
//! error into a key path (`steps[3].grasp.stroke_mm`) and to word its hint.
//!
//! serde errors carry a line and column but no path; walking this tree to the last node that
//! starts at or before the error location recovers the path without wrapping the deserializer.

use std::fmt;

use serde::de::{self, Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_saphyr::Location;

use super::error::ErrorKind;
use super::model::{STEP_KINDS, did_you_mean};
use super::raw::Sp;

#[derive(Debug)]
pub(crate) enum Node {
    Map(Vec<(Sp<Node>, Sp<Node>)>),
    Seq(Vec<Sp<Node>>),
    Scalar(String),
}

impl<'de> Deserialize<'de> for Node {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NodeVisitor)
    }
}

struct NodeVisitor;

impl<'de> Visitor<'de> for NodeVisitor {
    type Value = Node;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("any YAML node")
    }

    fn visit_bool<E: de::Error>(self, v: bool) -> Result<Node, E> {
        Ok(Node::Scalar(v.to_string()))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Node, E> {
        Ok(Node::Scalar(v.to_string()))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Node, E> {
        Ok(Node::Scalar(v.to_string()))
    }
    fn visit_i128<E: de::Error>(self, v: i128) -> Result<Node, E> {
        Ok(Node::Scalar(v.to_string()))
    }
    fn visit_u128<E: de::Error>(self, v: u128) -> Result<Node, E> {
        Ok(Node::Scalar(v.to_string()))
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Node, E> {
        Ok(Node::Scalar(v.to_string()))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Node, E> {
        Ok(Node::Scalar(v.to_owned()))
    }
    fn visit_bytes<E: de::Error>(self, _: &[u8]) -> Result<Node, E> {
        Ok(Node::Scalar(String::new()))
    }
    fn visit_unit<E: de::Error>(self) -> Result<Node, E> {
        Ok(Node::Scalar(String::new()))
    }
    fn visit_none<E: de::Error>(self) -> Result<Node, E> {
        Ok(Node::Scalar(String::new()))
    }
    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Node, D::Error> {
        Node::deserialize(d)
    }
    fn visit_newtype_struct<D: Deserializer<'de>>(self, d: D) -> Result<Node, D::Error> {
        Node::deserialize(d)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Node, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element::<Sp<Node>>()? {
            items.push(item);
        }
        Ok(Node::Seq(items))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Node, A::Error> {
        let mut entries = Vec::new();
        while let Some(entry) = map.next_entry::<Sp<Node>, Sp<Node>>()? {
            entries.push(entry);
        }
        Ok(Node::Map(entries))
    }
}

pub(crate) fn parse(text: &str) -> Result<Sp<Node>, serde_saphyr::Error> {
    // Duplicate keys are the typed parse's to report, with a key path found in this tree.
    let mut options = super::options();
    options.duplicate_keys = serde_saphyr::options::DuplicateKeyPolicy::FirstWins;
    serde_saphyr::from_str_with_options(text, options)
}

fn before(a: Location, b: Location) -> bool {
    (a.line(), a.column()) <= (b.line(), b.column())
}

/// One step of a key path.
enum Seg {
    Key(String),
    Index(usize),
}

/// The key path down to the last node starting at or before `loc`, with whether the final
/// node reached is a mapping.
fn path_to(root: &Sp<Node>, loc: Location) -> Vec<(Seg, bool)> {
    let mut out = Vec::new();
    let mut node = root;
    loop {
        match &node.value {
            Node::Map(entries) => {
                let Some((k, v)) = entries.iter().rev().find(|(k, _)| before(k.loc, loc)) else {
                    return out;
                };
                let key = match &k.value {
                    Node::Scalar(s) => s.clone(),
                    _ => "?".to_owned(),
                };
                out.push((Seg::Key(key), matches!(v.value, Node::Map(_))));
                if !before(v.loc, loc) {
                    return out;
                }
                node = v;
            }
            Node::Seq(items) => {
                let Some((i, item)) = items
                    .iter()
                    .enumerate()
                    .rev()
                    .find(|(_, it)| before(it.loc, loc))
                else {
                    return out;
                };
                out.push((Seg::Index(i), matches!(item.value, Node::Map(_))));
                node = item;
            }
            Node::Scalar(_) => return out,
        }
    }
}

fn render(path: &[(Seg, bool)]) -> String {
    let mut s = String::new();
    for (seg, _) in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Backticked words of a serde message: for "unknown field `x`, expected one of `a`, `b`",
/// `["x", "a", "b"]`.
fn backticked(message: &str) -> Vec<&str> {
    message.split('`').skip(1).step_by(2).collect()
}

fn list(words: &[&str]) -> String {
    words
        .iter()
        .map(|w| format!("`{w}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What [`classify`] tells of an error: its kind, key path, message and hint.
type Classified = (ErrorKind, String, String, Option<String>);

/// Kind, key path and hint for a serde error at `loc` with `message`.
pub(crate) fn classify(root: &Sp<Node>, loc: Location, message: &str) -> Classified {
    if let Node::Scalar(_) = root.value {
        return (
            ErrorKind::MissingKey,
            String::new(),
            "a scenario is a mapping, and this file has none".to_owned(),
            Some(
                "start with `name:`, `description:`, `carcass: cherry-valley-duck` and `steps:`"
                    .to_owned(),
            ),
        );
    }
    let path = path_to(root, loc);
    let words = backticked(message);
    if message.starts_with("unknown field") {
        return unknown_field(&path, &words);
    }
    if message.starts_with("unknown variant") {
        return unknown_variant(&path, &words);
    }
    if let Some(rest) = message.strip_prefix("duplicate mapping key: ") {
        let key = rest.split(',').next().unwrap_or(rest);
        return (
            ErrorKind::Syntax,
            render(&path),
            format!("duplicate key `{key}`"),
            Some("each key may appear only once in a mapping; delete one of them".to_owned()),
        );
    }
    if message.starts_with("missing field") {
        return missing_field(path, &words);
    }
    wrong_type(&path, message)
}

/// Whether `path` is a step or a step's kind (`steps[3]`, `steps[3].grasp`).
fn is_step(path: &[(Seg, bool)]) -> bool {
    matches!(path, [(Seg::Key(k), _), (Seg::Index(_), _), ..] if k == "steps") && path.len() <= 3
}

/// "did you mean `x`? " for `unknown` among `allowed`, or nothing.
fn suggestion(unknown: &str, allowed: &[&str]) -> String {
    match did_you_mean(unknown, allowed.iter().copied()) {
        Some(s) => format!("did you mean `{s}`? "),
        None => String::new(),
    }
}

/// `words` are the unknown key, then the allowed ones.
fn unknown_field(path: &[(Seg, bool)], words: &[&str]) -> Classified {
    let (unknown, allowed) = words.split_first().map_or(("", &[][..]), |(u, a)| (*u, a));
    let mut hint = suggestion(unknown, allowed);
    hint.push_str(&format!("allowed keys here: {}", list(allowed)));
    let message = format!("unknown key `{unknown}`");
    (ErrorKind::UnknownKey, render(path), message, Some(hint))
}

/// `words` are the unknown value, then the allowed ones; a step kind is told apart.
fn unknown_variant(path: &[(Seg, bool)], words: &[&str]) -> Classified {
    let (unknown, allowed) = words.split_first().map_or(("", &[][..]), |(u, a)| (*u, a));
    let step = is_step(path) && allowed.contains(&"expect_fault");
    let mut hint = suggestion(unknown, allowed);
    if step {
        hint.push_str(&format!("step kinds are: {}", STEP_KINDS.join(", ")));
        let message = format!("unknown step kind `{unknown}`");
        return (ErrorKind::UnknownStep, render(path), message, Some(hint));
    }
    hint.push_str(&format!("allowed values: {}", list(allowed)));
    let message = format!("unknown value `{unknown}`");
    (ErrorKind::WrongType, render(path), message, Some(hint))
}

/// The key path is that of the mapping missing the key, the first of `words`.
fn missing_field(mut path: Vec<(Seg, bool)>, words: &[&str]) -> Classified {
    while path.last().is_some_and(|(_, is_map)| !is_map) {
        path.pop();
    }
    let field = words.first().copied().unwrap_or("?");
    (
        ErrorKind::MissingKey,
        render(&path),
        format!("missing key `{field}`"),
        Some(format!("add `{field}: …` here")),
    )
}

/// A value of the wrong type (or a step that is not a one-key mapping), with a hint of what
/// to write instead.
fn wrong_type(path: &[(Seg, bool)], message: &str) -> Classified {
    let step_shape = is_step(path) && (message.contains("enum") || message.contains("variant"));
    let hint = if step_shape {
        format!(
            "write each step as a one-key mapping such as `- wait: {{ for_s: 0.5 }}`; step kinds are: {}",
            STEP_KINDS.join(", ")
        )
    } else if message.contains("f64") || message.contains("floating point") {
        "write a number, e.g. `7.5`".to_owned()
    } else if message.contains("u64") || message.contains("u32") || message.contains("integer") {
        "write a whole number, e.g. `3`".to_owned()
    } else if message.contains("array") || message.contains("sequence") {
        "write a list, e.g. `[7.0, 8.0]`".to_owned()
    } else if message.contains("bool") {
        "write `true` or `false`".to_owned()
    } else if message.contains("struct") || message.contains("map") {
        "write a mapping, e.g. `{ key: value }`".to_owned()
    } else {
        "see scenarios/scenario.schema.json for what this key takes".to_owned()
    };
    let message = if step_shape {
        "a step must be a one-key mapping".to_owned()
    } else if message.starts_with("invalid floating point") {
        "expected a number".to_owned()
    } else {
        message.to_owned()
    };
    (ErrorKind::WrongType, render(path), message, Some(hint))
}
