//! `use`: the steps of a sequence file, validated where they are used, with the checks
//! and loops around the `use` step. A sequence's path is relative to the file that uses
//! it; its parameters are bound from the step's `with` (else their defaults) before its
//! steps are parsed, exactly as a scenario's cases are. An error inside a sequence names
//! the sequence file, its line and the place it was used from; a missing file or a cycle
//! is an error at the `use` step, naming the file it could not take.

use std::path::{Path, PathBuf};

use recorder::files::{self, SCENARIO_MAX_BYTES};
use serde_saphyr::Location;

use super::steps::{Around, expand, step_name};
use super::{ErrorKind, Issue, V, issue, join};
use crate::scenario::cases::{self, BindError};
use crate::scenario::raw::{RawSequence, RawUse, Sp};
use crate::scenario::steps::Step;
use crate::scenario::{ScenarioError, text};

/// Most sequence files one chain of `use` may go through.
pub const MAX_USE_DEPTH: usize = 8;

/// The file steps are read from, and the sequence files that led to it.
#[derive(Debug, Clone)]
pub(crate) struct Files {
    /// Its name as errors show it.
    name: String,
    /// The folder its `use` paths are relative to.
    dir: PathBuf,
    /// The files of the chain, outermost first, as found on disk (to find cycles).
    chain: Vec<PathBuf>,
}

impl Files {
    /// The scenario file `source` (as `load` names it) at the top of the chain.
    pub fn new(source: &str) -> Self {
        let path = Path::new(source);
        Self {
            name: source.to_owned(),
            dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
            chain: std::fs::canonicalize(path).into_iter().collect(),
        }
    }
}

/// A sequence file found from a `use` step: its path as errors show it, and on disk.
struct Found {
    shown: String,
    full: PathBuf,
    canon: PathBuf,
}

/// The steps of the sequence `u` (the `use` step at key path `path`), into `out`.
pub(super) fn use_steps(
    u: &RawUse,
    step_loc: Location,
    path: &str,
    around: Around<'_>,
    out: &mut Vec<Step>,
) -> V<()> {
    let (file, with, name) = u.parts();
    // `use` takes a path or a mapping: its parts keep no position of their own (serde
    // reads either shape from a buffer), so errors point at the step.
    let file = &Sp {
        value: file.value.clone(),
        loc: step_loc,
    };
    let name = name
        .map(|n| step_name(n, &join(path, "name")))
        .transpose()?;
    let found = locate(file, path, around.files)?;
    let site = format!("{}:{}", around.files.name, file.loc.line());
    let foreign = |e: ScenarioError| Issue {
        foreign: Some(Box::new(e.used_from(&site))),
        ..issue(
            ErrorKind::Io,
            file.loc,
            &join(path, "file"),
            String::new(),
            None,
        )
    };
    let values = with_values(with, path, file.loc)?;
    let bound = read_bound(&found, &values, file.loc, path, &foreign)?;
    let seq: RawSequence = crate::scenario::parse_typed(&found.shown, &bound).map_err(foreign)?;
    let mut chain = around.files.chain.clone();
    chain.push(found.canon.clone());
    let inner_files = Files {
        name: found.shown.clone(),
        dir: found
            .canon
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default(),
        chain,
    };
    let here = name.unwrap_or_else(|| format!("from {}", file.value));
    let loops = if around.loops.is_empty() {
        here
    } else {
        format!("{}, {here}", around.loops)
    };
    let inner = Around {
        checks: around.checks,
        loops: &loops,
        files: &inner_files,
    };
    expand(&seq.steps, "steps", inner, out).map_err(|i| match i.foreign {
        Some(_) => i,
        None => foreign(ScenarioError::new(
            i.kind,
            &found.shown,
            &bound,
            i.loc,
            i.path,
            i.message,
            i.help,
        )),
    })
}

/// The sequence `file` names, relative to the file in `files`: it exists, is not already
/// in the chain of `use`, and the chain is not too deep.
fn locate(file: &Sp<String>, path: &str, files: &Files) -> V<Found> {
    let full = files.dir.join(&file.value);
    let shown = text::escaped(&full.display().to_string());
    let at = join(path, "file");
    let io = |message: String, help: &str| {
        issue(ErrorKind::Io, file.loc, &at, message, Some(help.to_owned()))
    };
    let canon = std::fs::canonicalize(&full).map_err(|e| {
        io(
            format!("cannot read sequence file `{shown}`: {e}"),
            "the path is relative to the file that uses it",
        )
    })?;
    if files.chain.contains(&canon) {
        let chain: Vec<String> = files
            .chain
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        return Err(issue(
            ErrorKind::Contradiction,
            file.loc,
            &at,
            format!(
                "`{shown}` is already being used: {} → {shown}",
                chain.join(" → ")
            ),
            Some("a sequence cannot use itself, directly or through others".to_owned()),
        ));
    }
    if files.chain.len() >= MAX_USE_DEPTH {
        return Err(io(
            format!("sequences nest deeper than {MAX_USE_DEPTH} files"),
            "flatten the chain of `use`",
        ));
    }
    Ok(Found { shown, full, canon })
}

/// The sequence's text with its parameters bound from `values` (else their defaults).
fn read_bound(
    found: &Found,
    values: &[(String, String)],
    loc: Location,
    path: &str,
    foreign: &dyn Fn(ScenarioError) -> Issue,
) -> V<String> {
    let bytes = files::read_regular(&found.full, SCENARIO_MAX_BYTES).map_err(|e| {
        issue(
            ErrorKind::Io,
            loc,
            &join(path, "file"),
            format!("cannot read sequence file: {e}"),
            Some("give a regular file".to_owned()),
        )
    })?;
    let shown = &found.shown;
    let text = crate::scenario::utf8(shown, bytes).map_err(foreign)?;
    let tree = crate::scenario::parse_tree(shown, &text).map_err(foreign)?;
    match cases::bind(shown, &text, &tree, values) {
        Ok(t) => Ok(t),
        Err(BindError::InFile(e)) => Err(foreign(e)),
        Err(BindError::UnknownWith { key, declared }) => {
            let names = declared.iter().map(String::as_str);
            let help = match crate::scenario::model::did_you_mean(&key, names) {
                Some(m) => format!("did you mean `{m}`?"),
                None if declared.is_empty() => "the sequence declares no parameters".to_owned(),
                None => format!("its parameters are {}", declared.join(", ")),
            };
            Err(issue(
                ErrorKind::Parameter,
                loc,
                &format!("{path}.with.{key}"),
                format!("sequence `{shown}` has no parameter `{key}`"),
                Some(help),
            ))
        }
    }
}

/// The `with` values as text, each a plain number, flag or name.
fn with_values(
    with: Option<&crate::scenario::raw::RawWith>,
    path: &str,
    loc: Location,
) -> V<Vec<(String, String)>> {
    let Some(with) = with else {
        return Ok(Vec::new());
    };
    with.value
        .iter()
        .map(|(k, v)| {
            let value = v.value.to_string();
            if cases::plain_value(&value) {
                Ok((k.clone(), value))
            } else {
                Err(issue(
                    ErrorKind::Parameter,
                    loc,
                    &format!("{path}.with.{k}"),
                    format!(
                        "`{}` is not a plain number, flag or name",
                        text::shown(&value)
                    ),
                    Some("give a number, `true`/`false` or a name such as `broiler`".to_owned()),
                ))
            }
        })
        .collect()
}
