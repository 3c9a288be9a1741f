//! Parameterised scenarios: a file's `parameters:` — named lists of alternatives — and
//! its cases, one per combination.
//!
//! ```yaml
//! parameters:
//!   speed_mm_s: [15, 25]
//!   carcass: [cherry-valley-duck, broiler]
//! carcass: $carcass
//! steps:
//!   - grasp: { stroke_mm: 5, speed_mm_s: $speed_mm_s, within_s: 2 }
//! ```
//!
//! A value that is exactly `$name` (a whole scalar, quoted or not) refers to a parameter.
//! Each case is the file's text with every reference replaced by one alternative, as
//! written, so it is parsed, validated and reported exactly as if it had been typed in:
//! errors keep their lines, and the JSON Schema (which accepts a `$name` wherever a number,
//! a flag or a named value goes) checks the file before expansion and each case after.
//! Cases combine in declaration order, the last parameter changing fastest, and are named
//! `name[key=value,…]`.

use std::collections::BTreeSet;

use serde_saphyr::Location;

use super::error::{ErrorKind, ScenarioError};
use super::raw::Sp;
use super::tree::Node;

/// Most cases a file may expand to.
pub const MAX_CASES: usize = 1000;
/// Most alternatives one parameter may list.
pub const MAX_VALUES: usize = 100;
/// The pattern of parameter names (what follows `$`).
pub const PARAM_NAME_PATTERN: &str = "^[a-z][a-z0-9_]{0,31}$";
/// The pattern of a parameter's alternatives: a number, a flag or a name, written plainly
/// (case names and recording files repeat them).
pub const PARAM_VALUE_PATTERN: &str = "^(?:[A-Za-z0-9]|-[0-9])[A-Za-z0-9._+-]{0,30}$";

/// One case: its label (`speed_mm_s=15,carcass=broiler`) and its text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Case {
    /// `key=value` for each parameter, comma-separated, in declaration order.
    pub label: String,
    /// The file's text with this case's values in place of the references.
    pub text: String,
}

/// A parameter and its alternatives (their text).
struct Param {
    name: String,
    values: Vec<String>,
    used: bool,
}

/// A `$name` reference: where its scalar's bytes are, and which parameter it names.
struct Ref {
    start: usize,
    len: usize,
    param: usize,
}

/// The cases of `text` (file `file`, untyped tree `tree`): `None` when it declares no
/// parameters and refers to none.
pub(crate) fn cases(
    file: &str,
    text: &str,
    tree: &Sp<Node>,
) -> Result<Option<Vec<Case>>, ScenarioError> {
    let err = error_in(file, text);
    let Node::Map(entries) = &tree.value else {
        return Ok(None);
    };
    let declared = entries
        .iter()
        .find(|(k, _)| matches!(&k.value, Node::Scalar(s) if s == "parameters"));
    let mut params = match declared {
        Some((_, v)) => declarations(v, &err)?,
        None => Vec::new(),
    };
    let mut refs = Vec::new();
    for (k, v) in entries {
        if !matches!(&k.value, Node::Scalar(s) if s == "parameters") {
            let key = match &k.value {
                Node::Scalar(s) => s.as_str(),
                _ => "",
            };
            references(v, key, &mut params, &mut refs, text, &err)?;
        }
    }
    if declared.is_none() {
        return Ok(None);
    }
    if let Some(p) = params.iter().find(|p| !p.used) {
        let loc = declared.map_or(Location::UNKNOWN, |(k, _)| k.loc);
        return Err(err(
            loc,
            &format!("parameters.{}", p.name),
            format!("parameter `{}` is declared but never used", p.name),
            "refer to it as `$name` where a value goes, or drop it",
        ));
    }
    let total = params
        .iter()
        .try_fold(1usize, |n, p| n.checked_mul(p.values.len()))
        .filter(|n| *n <= MAX_CASES);
    let Some(total) = total else {
        let loc = declared.map_or(Location::UNKNOWN, |(k, _)| k.loc);
        return Err(ScenarioError::new(
            ErrorKind::TooLarge,
            file,
            text,
            loc,
            "parameters".to_owned(),
            format!("the parameters combine into more than {MAX_CASES} cases"),
            Some(
                "list fewer alternatives, or sweep the twin's parameters with `harness sweep`"
                    .to_owned(),
            ),
        ));
    };
    refs.sort_by_key(|r| std::cmp::Reverse(r.start));
    Ok(Some(
        (0..total).map(|i| case(text, &params, &refs, i)).collect(),
    ))
}

/// Case `i`: the odometer reading `i` over the parameters' alternatives, last fastest.
fn case(text: &str, params: &[Param], refs: &[Ref], i: usize) -> Case {
    let mut pick = vec![0; params.len()];
    let mut rest = i;
    for (k, p) in params.iter().enumerate().rev() {
        pick[k] = rest % p.values.len();
        rest /= p.values.len();
    }
    let mut out = text.to_owned();
    for r in refs {
        out.replace_range(
            r.start..r.start + r.len,
            &params[r.param].values[pick[r.param]],
        );
    }
    let label: Vec<String> = params
        .iter()
        .zip(&pick)
        .map(|(p, &k)| format!("{}={}", p.name, p.values[k]))
        .collect();
    Case {
        label: label.join(","),
        text: out,
    }
}

type Err<'a> = &'a dyn Fn(Location, &str, String, &str) -> ScenarioError;

/// A [`ErrorKind::Parameter`] error in `text` (file `file`), at a location and key path.
fn error_in<'a>(
    file: &'a str,
    text: &'a str,
) -> impl Fn(Location, &str, String, &str) -> ScenarioError + 'a {
    move |loc, path, message, help| {
        ScenarioError::new(
            ErrorKind::Parameter,
            file,
            text,
            loc,
            path.to_owned(),
            message,
            Some(help.to_owned()),
        )
    }
}

/// Why a sequence's parameters could not be bound.
#[derive(Debug)]
pub(crate) enum BindError {
    /// Something wrong in the sequence file itself.
    InFile(ScenarioError),
    /// A `with` key the sequence does not declare.
    UnknownWith {
        /// The key.
        key: String,
        /// The parameters it declares.
        declared: Vec<String>,
    },
}

/// A sequence file's text (file `file`, untyped tree `tree`) with its parameters bound:
/// each `$name` replaced by `with`'s value for it, else by the default the file declares
/// (`parameters: { depth_mm: 180 }`).
pub(crate) fn bind(
    file: &str,
    text: &str,
    tree: &Sp<Node>,
    with: &[(String, String)],
) -> Result<String, BindError> {
    let err = error_in(file, text);
    let Node::Map(entries) = &tree.value else {
        return Ok(text.to_owned());
    };
    let is_params = |k: &Sp<Node>| matches!(&k.value, Node::Scalar(s) if s == "parameters");
    let mut params = match entries.iter().find(|(k, _)| is_params(k)) {
        Some((_, v)) => defaults(v, &err).map_err(BindError::InFile)?,
        None => Vec::new(),
    };
    for (key, value) in with {
        match params.iter_mut().find(|p| &p.name == key) {
            Some(p) => p.values = vec![value.clone()],
            None => {
                return Err(BindError::UnknownWith {
                    key: key.clone(),
                    declared: params.iter().map(|p| p.name.clone()).collect(),
                });
            }
        }
    }
    let mut refs = Vec::new();
    for (k, v) in entries.iter().filter(|(k, _)| !is_params(k)) {
        let key = match &k.value {
            Node::Scalar(s) => s.as_str(),
            _ => "",
        };
        references(v, key, &mut params, &mut refs, text, &err).map_err(BindError::InFile)?;
    }
    refs.sort_by_key(|r| std::cmp::Reverse(r.start));
    Ok(case(text, &params, &refs, 0).text)
}

/// A sequence's `parameters:`: each name with its one default value.
fn defaults(v: &Sp<Node>, err: Err<'_>) -> Result<Vec<Param>, ScenarioError> {
    let hint = "write `parameters: { depth_mm: 180 }`: each name with its default, a plain \
                number, flag or name";
    let Node::Map(entries) = &v.value else {
        return Err(err(
            v.loc,
            "parameters",
            "`parameters` is not a mapping".to_owned(),
            hint,
        ));
    };
    let mut params: Vec<Param> = Vec::new();
    for (k, d) in entries {
        let (Node::Scalar(name), Node::Scalar(value)) = (&k.value, &d.value) else {
            return Err(err(
                k.loc,
                "parameters",
                "a parameter is `name: default`".to_owned(),
                hint,
            ));
        };
        let path = format!("parameters.{name}");
        if !name_ok(name) || params.iter().any(|p| &p.name == name) {
            return Err(err(
                k.loc,
                &path,
                format!("`{}` is not a new parameter name", super::text::shown(name)),
                hint,
            ));
        }
        if !value_ok(value) {
            return Err(err(
                d.loc,
                &path,
                format!(
                    "`{}` is not a plain number, flag or name",
                    super::text::shown(value)
                ),
                hint,
            ));
        }
        params.push(Param {
            name: name.clone(),
            values: vec![value.clone()],
            used: true,
        });
    }
    Ok(params)
}

/// Whether `value` may stand in for a parameter (a `with` value, an alternative).
pub(crate) fn plain_value(value: &str) -> bool {
    value_ok(value)
}

/// The `parameters:` mapping: each name with its non-empty list of plain values.
fn declarations(v: &Sp<Node>, err: Err<'_>) -> Result<Vec<Param>, ScenarioError> {
    let Node::Map(entries) = &v.value else {
        return Err(err(
            v.loc,
            "parameters",
            "`parameters` is not a mapping".to_owned(),
            "write `parameters: { speed_mm_s: [15, 25] }`: each name with its alternatives",
        ));
    };
    let mut params: Vec<Param> = Vec::new();
    let mut names = BTreeSet::new();
    for (k, vals) in entries {
        let name = match &k.value {
            Node::Scalar(s) if name_ok(s) => s.clone(),
            Node::Scalar(s) => {
                return Err(err(
                    k.loc,
                    "parameters",
                    format!("`{}` is not a parameter name", super::text::shown(s)),
                    "a parameter name is 1 to 32 lowercase letters, digits or `_`, starting \
                     with a letter, e.g. `speed_mm_s`",
                ));
            }
            _ => {
                return Err(err(
                    k.loc,
                    "parameters",
                    "a parameter name must be text".to_owned(),
                    "e.g. `speed_mm_s`",
                ));
            }
        };
        let path = format!("parameters.{name}");
        if !names.insert(name.clone()) {
            return Err(err(
                k.loc,
                &path,
                format!("parameter `{name}` is declared twice"),
                "declare each parameter once",
            ));
        }
        params.push(Param {
            values: alternatives(vals, &path, err)?,
            name,
            used: false,
        });
    }
    Ok(params)
}

/// A parameter's alternatives: a sequence of 1 to [`MAX_VALUES`] plain scalars, each once.
fn alternatives(v: &Sp<Node>, path: &str, err: Err<'_>) -> Result<Vec<String>, ScenarioError> {
    let hint = "list the alternatives as plain numbers, flags or names, e.g. `[15, 25]` or \
                `[cherry-valley-duck, broiler]`";
    let Node::Seq(items) = &v.value else {
        return Err(err(
            v.loc,
            path,
            "a parameter takes a list of alternatives".to_owned(),
            hint,
        ));
    };
    if items.is_empty() || items.len() > MAX_VALUES {
        return Err(err(
            v.loc,
            path,
            format!(
                "a parameter lists 1 to {MAX_VALUES} alternatives, not {}",
                items.len()
            ),
            hint,
        ));
    }
    let mut values: Vec<String> = Vec::new();
    for (i, item) in items.iter().enumerate() {
        let at = format!("{path}[{i}]");
        match &item.value {
            Node::Scalar(s) if value_ok(s) && !values.contains(s) => values.push(s.clone()),
            Node::Scalar(s) if value_ok(s) => {
                return Err(err(
                    item.loc,
                    &at,
                    format!("`{s}` is listed twice"),
                    "list each alternative once",
                ));
            }
            Node::Scalar(s) => {
                return Err(err(
                    item.loc,
                    &at,
                    format!(
                        "`{}` is not a plain number, flag or name",
                        super::text::shown(s)
                    ),
                    hint,
                ));
            }
            _ => {
                return Err(err(
                    item.loc,
                    &at,
                    "an alternative is one value, not a list or mapping".to_owned(),
                    hint,
                ));
            }
        }
    }
    Ok(values)
}

/// Every `$name` scalar under `v` (at key path `path`), checked against the parameters.
fn references(
    v: &Sp<Node>,
    path: &str,
    params: &mut [Param],
    out: &mut Vec<Ref>,
    text: &str,
    err: Err<'_>,
) -> Result<(), ScenarioError> {
    match &v.value {
        Node::Map(entries) => {
            for (k, val) in entries {
                let key = match &k.value {
                    Node::Scalar(s) => s.as_str(),
                    _ => "",
                };
                references(val, &join(path, key), params, out, text, err)?;
            }
        }
        Node::Seq(items) => {
            for (i, item) in items.iter().enumerate() {
                references(item, &format!("{path}[{i}]"), params, out, text, err)?;
            }
        }
        Node::Scalar(s) => {
            // Only `$name` is a reference: other text that starts with `$` is text.
            if let Some(name) = s.strip_prefix('$').filter(|n| name_ok(n)) {
                let r = reference(v, s, name, path, params, text, err)?;
                params[r.param].used = true;
                out.push(r);
            }
        }
    }
    Ok(())
}

/// The reference `$name` (the scalar `v`, text `s`, at key path `path`): the parameter it
/// names and where its bytes are.
fn reference(
    v: &Sp<Node>,
    s: &str,
    name: &str,
    path: &str,
    params: &[Param],
    text: &str,
    err: Err<'_>,
) -> Result<Ref, ScenarioError> {
    let Some(param) = params.iter().position(|p| p.name == name) else {
        let declared: Vec<String> = params.iter().map(|p| format!("`${}`", p.name)).collect();
        let names = params.iter().map(|p| p.name.as_str());
        let help = match super::model::did_you_mean(name, names) {
            Some(m) => format!("did you mean `${m}`?"),
            None if declared.is_empty() => format!("declare it: `parameters: {{ {name}: [ … ] }}`"),
            None => format!("the parameters are {}", declared.join(", ")),
        };
        let message = format!("unknown parameter `{}`", super::text::shown(s));
        return Err(err(v.loc, path, message, &help));
    };
    let span = v.loc.span();
    let (Some(start), Some(len)) = (span.byte_offset(), span.byte_len()) else {
        let message = "a parameter reference without a position".to_owned();
        return Err(err(v.loc, path, message, "report this as a bug"));
    };
    let (start, len) = (start as usize, len as usize);
    if text.get(start..start + len).is_none_or(|t| !t.contains(s)) {
        return Err(err(
            v.loc,
            path,
            format!(
                "`{}` must be a whole value on its own",
                super::text::shown(s)
            ),
            "write the reference as a plain value, e.g. `speed_mm_s: $speed_mm_s`",
        ));
    }
    Ok(Ref { start, len, param })
}

fn name_ok(s: &str) -> bool {
    let mut chars = s.chars();
    chars.next().is_some_and(|c| c.is_ascii_lowercase())
        && s.len() <= 32
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

fn value_ok(s: &str) -> bool {
    let b = s.as_bytes();
    let first = match b {
        [b'-', d, ..] => d.is_ascii_digit(),
        [c, ..] => c.is_ascii_alphanumeric(),
        [] => false,
    };
    first
        && s.len() <= 32
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '+' | '-'))
}

/// The key path `path.key` (just `key` at the root).
fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    }
}
