//! The adversarial scenario corpus in `tests/scenario_corpus/`: every file is refused with
//! the error kind, line, column, key path and message and hint words `manifest.json` states
//! for it (or loads, where the manifest says `Ok`), and renders without a panic. The files and
//! the manifest are written by `generate.py` beside them.

use std::path::{Path, PathBuf};

mod common;

use common::render;
use harness::scenario;
use serde_json::Value;

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenario_corpus")
}

fn manifest() -> Vec<Value> {
    let text = std::fs::read_to_string(dir().join("manifest.json")).expect("manifest.json");
    serde_json::from_str::<Value>(&text)
        .expect("manifest is JSON")
        .as_array()
        .cloned()
        .unwrap_or_default()
}

fn words(v: &Value) -> Vec<String> {
    v.as_array()
        .map(|a| {
            a.iter()
                .filter_map(|w| w.as_str().map(str::to_owned))
                .collect()
        })
        .unwrap_or_default()
}

/// What is wrong with the outcome of one case, if anything.
fn mismatch(case: &Value) -> Option<String> {
    let file = case["file"].as_str().unwrap_or_default();
    let path = dir().join("files").join(file);
    let want = case["kind"].as_str().unwrap_or_default();
    let e = match scenario::load(&path) {
        Ok(_) if want == "Ok" => return None,
        Ok(_) => return Some(format!("{file}: loaded, expected {want}")),
        Err(e) => e,
    };
    let _ = render(&e);
    let got = (
        format!("{:?}", e.kind()),
        e.line(),
        e.column(),
        e.key_path().to_owned(),
    );
    let expected = (
        want.to_owned(),
        case["line"].as_u64().unwrap_or(0),
        case["column"].as_u64().unwrap_or(0),
        case["key_path"].as_str().unwrap_or_default().to_owned(),
    );
    let help = e.help().unwrap_or_default().to_owned();
    let missing: Vec<String> = words(&case["message"])
        .into_iter()
        .filter(|w| !e.message().contains(w.as_str()))
        .chain(
            words(&case["hint"])
                .into_iter()
                .filter(|w| !help.contains(w.as_str())),
        )
        .collect();
    let line = e.to_string();
    let one_line = !line.contains('\n') && line.starts_with(&path.display().to_string());
    if got == expected && missing.is_empty() && one_line {
        return None;
    }
    Some(format!(
        "{file}: got {got:?}, expected {expected:?}; missing words {missing:?}\n    {line}\n    help: {help}"
    ))
}

#[test]
fn every_corpus_file_has_the_outcome_its_manifest_states() {
    let failures: Vec<String> = manifest().iter().filter_map(mismatch).collect();
    assert!(
        failures.is_empty(),
        "{} of {} cases differ:\n{}",
        failures.len(),
        manifest().len(),
        failures.join("\n")
    );
}

#[test]
fn the_manifest_lists_every_file_and_the_corpus_is_large() {
    let cases = manifest();
    let listed: Vec<&str> = cases.iter().filter_map(|c| c["file"].as_str()).collect();
    let files = std::fs::read_dir(dir().join("files")).expect("files/");
    let mut count = 0;
    for f in files {
        let name = f.expect("entry").file_name().to_string_lossy().into_owned();
        assert!(
            listed.contains(&name.as_str()),
            "{name} is not in the manifest"
        );
        count += 1;
    }
    assert_eq!(
        count,
        listed.len(),
        "the manifest lists files that are missing"
    );
    let old = std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_scenarios"))
        .expect("bad_scenarios/")
        .count();
    assert!(count + old >= 150, "the corpus has {} files", count + old);
}

#[test]
fn a_file_past_the_node_budget_is_too_large_with_the_count_and_the_limit() {
    // 66 667 `- estop: {}` items: three nodes each, plus the document's own.
    let head = "name: big\ndescription: too many nodes\ncarcass: cherry-valley-duck\nsteps:\n";
    let text = format!("{head}{}", "  - estop: {}\n".repeat(66_667));
    let e = harness::scenario::load_str("big.yaml", &text).expect_err("past the budget");
    assert_eq!(e.kind(), harness::scenario::ErrorKind::TooLarge);
    let limit = harness::scenario::MAX_NODES;
    assert!(
        e.message()
            .starts_with(&format!("too large: {} nodes, limit {limit}", limit + 1)),
        "{}",
        e.message()
    );
}
