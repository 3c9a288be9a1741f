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

pub mod error;
pub mod model;
mod params;
pub mod raw;
mod steps;
mod tree;
mod validate;
mod vocab;

use std::path::{Path, PathBuf};

pub use error::{ErrorKind, ScenarioError};
pub use model::{
    BoardId, BusHealth, CarcassPreset, CheckName, Checks, Condition, CycleTime, ExpectedFailure,
    Fault, FaultCode, FaultMatch, Faults, Finger, GraspTarget, Interference, Joint, JointLimits,
    Range, STEP_KINDS, Scenario, Signal, SignalCondition, Step, StepKind, StrokeCheck,
    UnknownSignal,
};

/// Scenario file extensions [`discover`] picks up in directories.
pub const EXTENSIONS: [&str; 2] = ["yaml", "yml"];

/// Read and validate the scenario file at `path`. Errors name the file as `path` is written.
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| ScenarioError::io(path.to_owned(), "failed to read scenario", Some(e)))?;
    load_str(&path.display().to_string(), &text)
}

/// Validate scenario `text`; `name` is the file name errors report.
pub fn load_str(name: &str, text: &str) -> Result<Scenario, ScenarioError> {
    let raw = parse_raw(name, text)?;
    let mut scenario = validate::validate(&raw, name)
        .map_err(|i| ScenarioError::new(i.kind, name, text, i.loc, i.path, i.message, i.help))?;
    scenario.text = text.to_owned();
    Ok(scenario)
}

/// Parse `text` into the raw types only (shape checked, values not validated).
pub fn parse_raw(name: &str, text: &str) -> Result<raw::RawScenario, ScenarioError> {
    // The untyped parse comes first: if it fails, the YAML itself is broken, and if it
    // succeeds its node positions turn the typed parse's error location into a key path.
    let tree = tree::parse(text).map_err(|e| {
        let (loc, message) = saphyr_message(&e);
        let help = syntax_hint(&message).to_owned();
        ScenarioError::new(
            ErrorKind::Syntax,
            name,
            text,
            loc,
            String::new(),
            message,
            Some(help),
        )
    })?;
    serde_saphyr::from_str_with_options::<raw::RawScenario>(text, options()).map_err(|e| {
        let (loc, message) = saphyr_message(&e);
        let (kind, key_path, message, help) = tree::classify(&tree, loc, &message);
        ScenarioError::new(kind, name, text, loc, key_path, message, help)
    })
}

fn syntax_hint(message: &str) -> &'static str {
    if message.contains("flow mapping") || message.contains("flow sequence") {
        "a `{ … }` or `[ … ]` opened at or before this point is not closed"
    } else if message.contains("tabs") || message.contains(" tab ") {
        "YAML indents with spaces, not tabs"
    } else {
        "the file is not valid YAML; check indentation, colons and brackets"
    }
}

fn options() -> serde_saphyr::Options {
    let mut options = serde_saphyr::Options::default();
    options.with_snippet = false;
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
            if !out.contains(&f) {
                out.push(f);
            }
        }
    }
    Ok(out)
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), ScenarioError> {
    let read_err = |e| ScenarioError::io(dir.to_owned(), "failed to read directory", Some(e));
    for entry in std::fs::read_dir(dir).map_err(read_err)? {
        let entry = entry.map_err(read_err)?;
        let path = entry.path();
        // Symlinked directories are not followed, so a link cycle cannot loop.
        let ty = entry.file_type().map_err(read_err)?;
        if ty.is_dir() {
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

/// The JSON Schema (draft-07) of scenario files, pretty-printed with a trailing newline.
/// The committed copy is `scenarios/scenario.schema.json`.
pub fn schema_json() -> String {
    let schema = schemars::generate::SchemaSettings::draft07()
        .into_generator()
        .into_root_schema_for::<raw::RawScenario>();
    let mut s = serde_json::to_string_pretty(&schema).unwrap_or_default();
    s.push('\n');
    s
}
