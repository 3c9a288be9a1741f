//! Scenario files: what the harness plays against a target.
//!
//! Three layers, as in probe-rs and nextest:
//! - [`raw`]: serde types that mirror the YAML exactly (unknown keys denied, steps externally
//!   tagged, locations kept); their JSON Schema is what editors use ([`schema_json`]).
//! - [`model`]: the validated [`Scenario`] the runner plays: durations in nanoseconds, signals
//!   parsed, check defaults filled in and merged per step, bounds checked against the machine.
//!   `model` only re-exports the modules that hold it, each named for its role:
//!   - `vocab`: fingers, joints, signals (with did-you-mean), ranges, conditions, the physical
//!     limits;
//!   - `params`: the check parameters and their defaults ([`Checks`]);
//!   - `steps`: the step model ([`StepKind`], [`Step`], [`Scenario`], [`STEP_KINDS`]);
//!   - `validate` (a folder) builds it from the raw types: numbers and durations, check
//!     overrides, conditions, one function per step kind, faults, the scenario as a whole;
//!     each mistake is an issue with a location and a key path.
//! - this module: [`load`] / [`load_str`] turn text into a [`Scenario`] or a [`ScenarioError`]
//!   that names the file, line, column and key path; [`discover`] finds scenario files.
//!
//! Beside them, [`error`] holds [`ScenarioError`], and `tree` turns the location of a serde
//! error into a key path and words its hint.
//!
//! A scenario in brief:
//!
//! ```yaml
//! name: grasp
//! description: Reel the tendon to 7.5 mm and hold it.
//! carcass: cherry-valley-duck
//! steps:
//!   - enable: {}
//!   - grasp: { stroke_mm: 7.5, speed_mm_s: 15, within_s: 2 }
//!   - hold: { for_s: 0.2, signal: stroke_mm, between: [7.0, 8.0] }
//! ```

pub mod bounds;
pub mod cases;
pub mod error;
pub mod model;
mod params;
pub mod raw;
mod schema;
mod steps;
pub mod text;
mod tree;
mod unique;
mod validate;
mod vocab;

use std::path::{Path, PathBuf};

use recorder::files::{self, SCENARIO_MAX_BYTES};

pub use error::{ErrorKind, ScenarioError};
pub use model::{
    BoardId, BusHealth, Carcass, CarcassPreset, CheckName, Checks, Condition, CycleTime,
    ExpectedFailure, Fault, FaultCode, FaultMatch, Faults, Finger, GraspTarget, Interference,
    Joint, JointLimits, Range, STEP_KINDS, Scenario, Signal, SignalCondition, Step, StepKind,
    StrokeCheck, UnknownSignal,
};
pub use schema::{schema_json, sequence_schema_json};
pub use unique::{check_unique, same_file};

/// The folder name [`discover`] passes over: it holds the step sequences scenarios `use`.
pub const SEQUENCES_DIR: &str = "sequences";

/// Scenario file extensions [`discover`] picks up in directories.
pub const EXTENSIONS: [&str; 2] = ["yaml", "yml"];

/// Most YAML nodes (mappings, sequences, scalars, aliases expanded) a scenario file may
/// hold: the shipped ones hold 60 to 200, a soak of a thousand ten-step working cycles
/// about 95 000 (`harness/tests/soak.rs`).
pub const MAX_NODES: usize = 200_000;
/// Deepest nesting of mappings and sequences: a scenario needs 8
/// (`steps[i].retract.checks.joint_limits.left.theta1_deg`), deeper is a mistake or an attack.
pub const MAX_DEPTH: usize = 16;
/// Most parser events (about two per node).
pub const MAX_EVENTS: usize = 4 * MAX_NODES;
/// Most aliases (`*name`) and anchors (`&name`).
pub const MAX_ALIASES: usize = 1_000;

/// Read and validate the scenario file at `path`, a regular file of at most
/// [`SCENARIO_MAX_BYTES`], which must hold one case (no `parameters:` with more than one
/// combination; [`load_cases`] reads those). Errors name the file as `path` is written.
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    let (name, text) = read(path)?;
    load_str(&name, &text)
}

/// Read and validate the scenario file at `path`: one scenario per case of its
/// `parameters:` (one when it has none), named `name[key=value,…]`.
pub fn load_cases(path: &Path) -> Result<Vec<Scenario>, ScenarioError> {
    let (name, text) = read(path)?;
    load_cases_str(&name, &text)
}

/// The file's name as errors show it, and its text.
fn read(path: &Path) -> Result<(String, String), ScenarioError> {
    let bytes = files::read_regular(path, SCENARIO_MAX_BYTES).map_err(ScenarioError::unread)?;
    let name = text::escaped(&path.display().to_string());
    let text = utf8(&name, bytes)?;
    Ok((name, text))
}

/// The text of `bytes`, or an error at the first byte that is not UTF-8.
pub(crate) fn utf8(name: &str, bytes: Vec<u8>) -> Result<String, ScenarioError> {
    String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let at = e.utf8_error().valid_up_to();
        let good = String::from_utf8_lossy(&bytes[..at]);
        let line = good.matches('\n').count() as u64 + 1;
        let column = good.rsplit('\n').next().map_or(0, |l| l.chars().count()) as u64 + 1;
        ScenarioError::new(
            ErrorKind::Encoding,
            name,
            &String::from_utf8_lossy(bytes),
            error::location(line, column),
            String::new(),
            if bytes.starts_with(&[0xff, 0xfe]) || bytes.starts_with(&[0xfe, 0xff]) {
                "the file is UTF-16, not UTF-8".to_owned()
            } else {
                format!("byte {at} (0x{:02x}) is not UTF-8", bytes[at])
            },
            Some("save the file as UTF-8 text".to_owned()),
        )
    })
}

/// Validate scenario `text` holding one case; `name` is the file name errors report.
pub fn load_str(name: &str, text: &str) -> Result<Scenario, ScenarioError> {
    let mut all = load_cases_str(name, text)?;
    match all.len() {
        1 => Ok(all.remove(0)),
        n => Err(ScenarioError::plain(
            ErrorKind::Parameter,
            name,
            format!("the file's parameters make {n} cases, and one scenario is wanted here"),
            "run it with `harness run`, which runs every case, or give the parameters one \
             alternative each"
                .to_owned(),
        )),
    }
}

/// Validate scenario `text`: every case of its `parameters:`, in order.
pub fn load_cases_str(name: &str, text: &str) -> Result<Vec<Scenario>, ScenarioError> {
    let tree = parse_tree(name, text)?;
    let Some(cases) = cases::cases(name, text, &tree)? else {
        return Ok(vec![load_one(name, text)?]);
    };
    cases
        .iter()
        .map(|c| {
            let mut s = load_one(name, &c.text).map_err(|e| e.in_case(&c.label))?;
            s.name = format!("{}[{}]", s.name, c.label);
            Ok(s)
        })
        .collect()
}

/// One case's text, validated.
fn load_one(name: &str, text: &str) -> Result<Scenario, ScenarioError> {
    let raw = parse_raw(name, text)?;
    let mut scenario = validate::validate(&raw, name).map_err(|i| match i.foreign {
        Some(e) => *e,
        None => ScenarioError::new(i.kind, name, text, i.loc, i.path, i.message, i.help),
    })?;
    scenario.text = text.to_owned();
    Ok(scenario)
}

/// The untyped tree of `text`, within the size limit and the parser's budget.
pub(crate) fn parse_tree(name: &str, text: &str) -> Result<raw::Sp<tree::Node>, ScenarioError> {
    if text.len() as u64 > SCENARIO_MAX_BYTES {
        return Err(ScenarioError::new(
            ErrorKind::TooLarge,
            name,
            "",
            serde_saphyr::Location::UNKNOWN,
            String::new(),
            format!(
                "too large: {} bytes, limit {SCENARIO_MAX_BYTES} bytes",
                text.len()
            ),
            Some("a scenario is a few kilobytes; split a longer one".to_owned()),
        ));
    }
    // The untyped parse comes first: if it fails, the YAML itself is broken (or past the
    // limits), and if it succeeds its node positions turn the typed parse's error location
    // into a key path.
    tree::parse(text).map_err(|e| {
        let (loc, message) = saphyr_message(&e);
        let (kind, key_path, message, help) = tree::classify_syntax(text, &e, &message);
        ScenarioError::new(kind, name, text, loc, key_path, message, help)
    })
}

/// Parse `text` into the raw types only (shape checked, values not validated).
pub fn parse_raw(name: &str, text: &str) -> Result<raw::RawScenario, ScenarioError> {
    parse_typed(name, text)
}

/// Parse `text` into `T` (a scenario, a sequence), errors with key paths.
pub(crate) fn parse_typed<T: serde::de::DeserializeOwned>(
    name: &str,
    text: &str,
) -> Result<T, ScenarioError> {
    let tree = parse_tree(name, text)?;
    serde_saphyr::from_str_with_options::<T>(text, options()).map_err(|e| {
        let (loc, message) = saphyr_message(&e);
        let (kind, key_path, message, help) = tree::classify(&tree, text, &e, loc, &message);
        ScenarioError::new(kind, name, text, loc, key_path, message, help)
    })
}

/// The parser's options: YAML 1.2 (booleans are `true` and `false`, numbers have no `_`, no
/// merge keys, no tags beyond the standard ones) within the budget above.
fn options() -> serde_saphyr::Options {
    use serde_saphyr::options::MergeKeyPolicy;
    let mut budget = serde_saphyr::Budget::default();
    budget.max_nodes = MAX_NODES;
    budget.max_depth = MAX_DEPTH;
    budget.flow_nesting_limit = MAX_DEPTH;
    budget.max_events = MAX_EVENTS;
    budget.max_aliases = MAX_ALIASES;
    budget.max_anchors = MAX_ALIASES;
    budget.max_documents = 1;
    budget.max_total_scalar_bytes = SCENARIO_MAX_BYTES as usize;
    budget.max_recorded_anchor_events = MAX_EVENTS;
    let mut options = serde_saphyr::Options::default();
    options.budget = Some(budget);
    options.alias_limits.max_total_replayed_events = MAX_EVENTS;
    options.alias_limits.max_replay_stack_depth = MAX_DEPTH;
    options.with_snippet = false;
    options.strict_booleans = true;
    options.allow_numeric_underscores = false;
    options.merge_keys = MergeKeyPolicy::Error;
    options.reject_unsupported_tags = true;
    options.no_schema = true;
    options
}

/// The error's location and its message without the location suffix.
fn saphyr_message(e: &serde_saphyr::Error) -> (serde_saphyr::Location, String) {
    let loc = e.location().unwrap_or(serde_saphyr::Location::UNKNOWN);
    let rendered = e.to_string();
    let suffix = format!(" at line {}, column {}", loc.line(), loc.column());
    let message = rendered
        .strip_suffix(&suffix)
        .unwrap_or(&rendered)
        .trim()
        .to_owned();
    (loc, message)
}

/// Scenario files under `paths`: files as given, directories searched recursively for
/// `*.yaml` / `*.yml`. Each directory's files are sorted by path; the result keeps the order of
/// `paths` and lists each file once.
pub fn discover(paths: &[PathBuf]) -> Result<Vec<PathBuf>, ScenarioError> {
    let mut out: Vec<PathBuf> = Vec::new();
    for p in paths {
        printable(p)?;
        let meta = std::fs::metadata(p).map_err(|e| {
            ScenarioError::io(p.clone(), "no such scenario file or directory", Some(e))
        })?;
        let mut found = Vec::new();
        if meta.is_dir() {
            walk(p, &mut found)?;
            found.sort();
        } else {
            found.push(p.clone());
        }
        for f in found {
            printable(&f)?;
            // The same file through another spelling or a link is listed once.
            if !out.iter().any(|o| same_file(o, &f)) {
                out.push(f);
            }
        }
    }
    Ok(out)
}

/// A path reports and recordings can repeat: without control characters.
fn printable(path: &Path) -> Result<(), ScenarioError> {
    let s = path.display().to_string();
    if !s.chars().any(text::forbidden) {
        return Ok(());
    }
    Err(ScenarioError::plain(
        ErrorKind::InvalidText,
        &text::escaped(&s),
        "the path contains control characters".to_owned(),
        "rename the file: reports and recordings repeat its path".to_owned(),
    ))
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), ScenarioError> {
    let read_err = |e| ScenarioError::io(dir.to_owned(), "failed to read directory", Some(e));
    for entry in std::fs::read_dir(dir).map_err(read_err)? {
        let entry = entry.map_err(read_err)?;
        let path = entry.path();
        // Symlinked directories are not followed, so a link cycle cannot loop.
        let ty = entry.file_type().map_err(read_err)?;
        if ty.is_dir() && path.file_name().is_some_and(|n| n == SEQUENCES_DIR) {
            // Step sequences are used by scenarios, not run on their own.
        } else if ty.is_dir() {
            walk(&path, out)?;
        } else if path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| EXTENSIONS.contains(&e))
            && path.is_file()
        {
            out.push(path);
        }
    }
    Ok(())
}
