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
use super::text::shown;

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

/// `visit_*` methods that keep a number or a bool as the text it reads as.
macro_rules! scalars_as_text {
    ($($visit:ident: $t:ty),*) => {
        $(fn $visit<E: de::Error>(self, v: $t) -> Result<Node, E> {
            Ok(Node::Scalar(v.to_string()))
        })*
    };
}

impl<'de> Visitor<'de> for NodeVisitor {
    type Value = Node;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("any YAML node")
    }

    scalars_as_text!(
        visit_bool: bool,
        visit_i64: i64,
        visit_u64: u64,
        visit_i128: i128,
        visit_u128: u128,
        visit_f64: f64
    );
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

/// The untyped tree of `text`, under the loader's limits. Duplicate keys are kept (the typed
/// parse reports them, with a key path found here) and numbers that are not finite are kept
/// as text (the typed parse or the validator reports them, with their key path).
pub(crate) fn parse(text: &str) -> Result<Sp<Node>, serde_saphyr::Error> {
    serde_saphyr::from_str_with_options(text, tree_options(super::options()))
}

/// As [`parse`], also taking merge keys and tags, only to find the key path of an error
/// about them.
fn parse_lenient(text: &str) -> Option<Sp<Node>> {
    let mut options = tree_options(super::options());
    options.merge_keys = serde_saphyr::options::MergeKeyPolicy::AsOrdinary;
    options.reject_unsupported_tags = false;
    serde_saphyr::from_str_with_options(text, options).ok()
}

fn tree_options(mut options: serde_saphyr::Options) -> serde_saphyr::Options {
    options.duplicate_keys = serde_saphyr::options::DuplicateKeyPolicy::PassThrough;
    options.non_finite_float_policy = serde_saphyr::options::NonFiniteFloatPolicy::AsString;
    options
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
                    Node::Scalar(s) => shown(s),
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

fn list(words: &[&str]) -> String {
    words
        .iter()
        .map(|w| format!("`{w}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What [`classify`] tells of an error: its kind, key path, message and hint.
type Classified = (ErrorKind, String, String, Option<String>);

/// Kind, key path and hint for the typed parse's error `e` at `loc` with `message`, in
/// `text`, whose tree is `root`.
pub(crate) fn classify(
    root: &Sp<Node>,
    text: &str,
    e: &serde_saphyr::Error,
    loc: Location,
    message: &str,
) -> Classified {
    if !matches!(root.value, Node::Map(_)) {
        let has = match root.value {
            Node::Seq(_) => "a list",
            _ => "none",
        };
        return (
            ErrorKind::MissingKey,
            String::new(),
            format!("a scenario is a mapping, and this file has {has}"),
            Some(
                "start with `name:`, `description:`, `carcass: cherry-valley-duck` and `steps:`"
                    .to_owned(),
            ),
        );
    }
    let path = path_to(root, loc);
    if let Some(c) = scalar_error(e, &path, scalar_at(text, loc)) {
        return c;
    }
    match inner(e) {
        serde_saphyr::Error::SerdeUnknownField {
            field, expected, ..
        } => return unknown_field(&path, field, expected),
        serde_saphyr::Error::SerdeUnknownVariant {
            variant, expected, ..
        } => return unknown_variant(&path, variant, expected),
        serde_saphyr::Error::SerdeMissingField { field, .. } => {
            return missing_field(path, field);
        }
        _ => {}
    }
    if let serde_saphyr::Error::DuplicateMappingKey { .. } = inner(e) {
        let key = match path.last() {
            Some((Seg::Key(k), _)) => k.clone(),
            _ => "?".to_owned(),
        };
        return (
            ErrorKind::Syntax,
            render(&path),
            format!("duplicate key `{key}`"),
            Some("each key may appear only once in a mapping; delete one of them".to_owned()),
        );
    }
    wrong_type(&path, message)
}

/// The error itself, out of its snippet and alias wrappers.
fn inner(e: &serde_saphyr::Error) -> &serde_saphyr::Error {
    let mut e = e.without_snippet();
    while let serde_saphyr::Error::AliasError { error, .. } = e {
        e = error.without_snippet();
    }
    e
}

/// The text of the scalar at `loc`: its span, or up to the next delimiter.
fn scalar_at(text: &str, loc: Location) -> &str {
    let Some(start) = loc.span().byte_offset().map(|b| b as usize) else {
        return "";
    };
    let rest = text.get(start..).unwrap_or_default();
    let len = loc
        .span()
        .byte_len()
        .map(|l| l as usize)
        .filter(|l| *l > 0)
        .unwrap_or_else(|| rest.find([',', '}', ']', '\n', '#']).unwrap_or(rest.len()));
    rest.get(..len).unwrap_or(rest).trim()
}

/// Errors about a scalar that serde-saphyr tells apart by kind: numbers that do not fit their
/// type, YAML 1.1 booleans, YAML 1.1 digit separators.
fn scalar_error(e: &serde_saphyr::Error, path: &[(Seg, bool)], scalar: &str) -> Option<Classified> {
    use serde_saphyr::Error as E;
    let (kind, message, help) = match inner(e) {
        E::InvalidScalar { ty, .. } => number(ty, scalar)?,
        E::InvalidBooleanStrict { .. } => (
            ErrorKind::WrongType,
            format!("`{}` is not a boolean", shown(scalar)),
            "write `true` or `false`: YAML 1.2 (and so editors) reads `yes`, `no`, `on`, `off`, \
             `y` and `n` as strings"
                .to_owned(),
        ),
        E::QuotingRequired { value, .. } => (
            ErrorKind::WrongType,
            format!(
                "`{}` is a number or a boolean in YAML, not text",
                shown(value)
            ),
            format!("quote it if you mean text: `\"{}\"`", shown(value)),
        ),
        E::NullIntoString { .. } => (
            ErrorKind::WrongType,
            "an empty value (`null`) where text is needed".to_owned(),
            "write the text, in quotes if it looks like a number".to_owned(),
        ),
        E::NumericUnderscoresDisabled { .. } => (
            ErrorKind::InvalidNumber,
            format!("`{}` has a digit separator", shown(scalar)),
            "write the number without `_`: YAML 1.2 numbers have none".to_owned(),
        ),
        _ => return None,
    };
    Some((kind, render(path), message, Some(help)))
}

/// A scalar that did not parse as the number type `ty` wants: why, if it is a number at all.
fn number(ty: &str, scalar: &str) -> Option<(ErrorKind, String, String)> {
    let shown = shown(scalar);
    let float = scalar.parse::<f64>().ok();
    if matches!(ty, "f64" | "f32" | "floating point") {
        let f = float.filter(|f| f.is_infinite())?;
        return Some((
            ErrorKind::InvalidNumber,
            format!("`{shown}` overflows a 64-bit float (it would be {f})"),
            "write a finite number within the key's range (see the schema)".to_owned(),
        ));
    }
    let max = match ty {
        "u64" => u64::MAX.to_string(),
        "u32" => u32::MAX.to_string(),
        "u16" => u16::MAX.to_string(),
        "u8" => u8::MAX.to_string(),
        _ => return None,
    };
    let whole = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let digits = scalar.strip_prefix('+').unwrap_or(scalar);
    let message = if let Some(d) = scalar.strip_prefix('-').filter(|d| whole(d)) {
        format!("`-{d}` is negative")
    } else if whole(digits) {
        format!("`{shown}` is larger than {max}, the largest `{ty}`")
    } else if float.is_some() || scalar.starts_with('.') {
        format!("`{shown}` is not a whole number")
    } else {
        return None;
    };
    let help = format!("write a whole number from 0 to {max}");
    Some((ErrorKind::InvalidNumber, message, help))
}

/// A message and hint for an error of the untyped parse: YAML that is broken, or past the
/// loader's limits (the key path, where one can be found, comes with it).
pub(crate) fn classify_syntax(text: &str, e: &serde_saphyr::Error, message: &str) -> Classified {
    use serde_saphyr::Error as E;
    let path_of =
        |loc: Location| parse_lenient(text).map_or(String::new(), |t| render(&path_to(&t, loc)));
    if message.contains("recursion limit exceeded") {
        return too_large(format!("nested too deeply: limit {}", super::MAX_DEPTH));
    }
    match inner(e) {
        E::Budget { breach, .. } => limit(breach),
        E::AliasReplayLimitExceeded { .. }
        | E::AliasExpansionLimitExceeded { .. }
        | E::AliasReplayStackDepthExceeded { .. } => too_large(format!(
            "too large: its aliases expand past {} YAML nodes, limit {}",
            super::MAX_NODES,
            super::MAX_NODES
        )),
        E::MergeKeyNotAllowed { location } => (
            ErrorKind::Syntax,
            path_of(*location),
            "merge keys (`<<`) are not supported".to_owned(),
            Some(
                "merge keys are YAML 1.1; write the keys out (anchors and aliases work)".to_owned(),
            ),
        ),
        E::UnsupportedTag { tag, location } => (
            ErrorKind::Syntax,
            path_of(*location),
            format!("tag `{}` is not supported", shown(tag)),
            Some(
                "drop the tag: scenario files are plain YAML (editors and JSON have no tags)"
                    .to_owned(),
            ),
        ),
        _ => (
            ErrorKind::Syntax,
            String::new(),
            message.to_owned(),
            Some(syntax_hint(message).to_owned()),
        ),
    }
}

fn too_large(message: String) -> Classified {
    let help = format!(
        "a scenario is a few hundred YAML nodes; the limits are {} nodes, {} levels of nesting \
         and {} bytes (README, \"Writing scenarios\")",
        super::MAX_NODES,
        super::MAX_DEPTH,
        recorder::files::SCENARIO_MAX_BYTES
    );
    (ErrorKind::TooLarge, String::new(), message, Some(help))
}

/// A breach of the loader's budget.
fn limit(breach: &serde_saphyr::budget::BudgetBreach) -> Classified {
    use serde_saphyr::budget::BudgetBreach as B;
    too_large(match breach {
        B::Nodes { nodes } => format!("too large: {nodes} nodes, limit {}", super::MAX_NODES),
        B::Depth { depth } => format!(
            "nested too deeply: depth {depth}, limit {}",
            super::MAX_DEPTH
        ),
        B::Events { events } => format!(
            "too large: {events} YAML events, limit {}",
            super::MAX_EVENTS
        ),
        B::Aliases { aliases } => {
            format!("too many aliases: {aliases}, limit {}", super::MAX_ALIASES)
        }
        B::Anchors { anchors } => {
            format!("too many anchors: {anchors}, limit {}", super::MAX_ALIASES)
        }
        B::AliasAnchorRatio { aliases, anchors } => {
            format!("too many aliases for its anchors: {aliases} aliases of {anchors} anchors")
        }
        B::ScalarBytes { total_scalar_bytes } => format!(
            "too large: {total_scalar_bytes} bytes of text, limit {}",
            recorder::files::SCENARIO_MAX_BYTES
        ),
        B::Documents { documents } => {
            format!("{documents} YAML documents: a scenario file holds one")
        }
        other => format!("too large: {other:?}"),
    })
}

fn syntax_hint(message: &str) -> &'static str {
    if message.contains("flow mapping") || message.contains("flow sequence") {
        "a `{ … }` or `[ … ]` opened at or before this point is not closed"
    } else if message.contains("tabs") || message.contains(" tab ") {
        "YAML indents with spaces, not tabs"
    } else if message.contains("multiple YAML documents") {
        "a scenario file holds one YAML document: remove the `---` and what follows, or split the file"
    } else if message.contains("unclosed quote") {
        "the quote opened here is not closed"
    } else if message.contains("BOM") {
        "a byte-order mark may only start the file; delete the invisible U+FEFF here"
    } else {
        "the file is not valid YAML; check indentation, colons and brackets"
    }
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

/// The key `unknown` where `allowed` are.
fn unknown_field(path: &[(Seg, bool)], unknown: &str, allowed: &[&str]) -> Classified {
    let mut hint = suggestion(unknown, allowed);
    hint.push_str(&format!("allowed keys here: {}", list(allowed)));
    let message = format!("unknown key `{}`", shown(unknown));
    (ErrorKind::UnknownKey, render(path), message, Some(hint))
}

/// The value `unknown` where `allowed` are; a step kind is told apart.
fn unknown_variant(path: &[(Seg, bool)], unknown: &str, allowed: &[&str]) -> Classified {
    let step = is_step(path) && allowed.contains(&"expect_fault");
    let mut hint = suggestion(unknown, allowed);
    if step {
        hint.push_str(&format!("step kinds are: {}", STEP_KINDS.join(", ")));
        let message = format!("unknown step kind `{}`", shown(unknown));
        return (ErrorKind::UnknownStep, render(path), message, Some(hint));
    }
    hint.push_str(&format!("allowed values: {}", list(allowed)));
    let message = format!("unknown value `{}`", shown(unknown));
    (ErrorKind::WrongType, render(path), message, Some(hint))
}

/// The key path is that of the mapping missing `field`.
fn missing_field(mut path: Vec<(Seg, bool)>, field: &str) -> Classified {
    while path.last().is_some_and(|(_, is_map)| !is_map) {
        path.pop();
    }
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
    } else if message.contains("expected mapping start") {
        "expected a mapping `{ … }`".to_owned()
    } else if message.contains("expected string scalar") {
        "expected a single value, not a list or a mapping".to_owned()
    } else if message.starts_with("invalid length") {
        "expected `[lo, hi]`, a list of two numbers".to_owned()
    } else if message.contains("expected sequence start") {
        "expected a list `[ … ]`".to_owned()
    } else {
        message.to_owned()
    };
    (ErrorKind::WrongType, render(path), message, Some(hint))
}
