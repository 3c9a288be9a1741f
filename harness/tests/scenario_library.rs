//! The shipped scenario library in `scenarios/` loads, validates and says what it proves.

use std::path::{Path, PathBuf};

use harness::scenario::{self, CheckName, FaultCode, Scenario, Signal, StepKind};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios")
}

fn library() -> Vec<(PathBuf, Scenario)> {
    let files = scenario::discover(&[root()]).expect("scenarios/ exists");
    files
        .into_iter()
        .map(|f| match scenario::load(&f) {
            Ok(s) => (f, s),
            Err(e) => panic!("{:?}", miette::Report::new(e)),
        })
        .collect()
}

fn get<'a>(lib: &'a [(PathBuf, Scenario)], name: &str) -> &'a Scenario {
    &lib.iter()
        .find(|(_, s)| s.name == name)
        .unwrap_or_else(|| panic!("no scenario named {name}"))
        .1
}

#[test]
fn every_shipped_scenario_loads_and_is_named_after_its_file() {
    let lib = library();
    let names: Vec<&str> = lib.iter().map(|(_, s)| s.name.as_str()).collect();
    for want in [
        "insertion",
        "rotation",
        "grasp",
        "release",
        "full-cycle",
        "chamfer-pose",
        "over-rotation",
        "over-stroke",
        "spread-in-vent",
        "heartbeat-loss",
        "tendon-break",
        "estop-mid-grasp",
        "stall-cleared",
    ] {
        assert!(
            names.contains(&want),
            "missing scenario {want}; have {names:?}"
        );
    }
    for (f, s) in &lib {
        let stem = f.file_stem().unwrap_or_default().to_string_lossy();
        assert_eq!(s.name, stem, "{}", f.display());
        assert!(
            s.description.len() > 40,
            "{}: describe what it proves",
            f.display()
        );
    }
}

#[test]
fn every_shipped_scenario_points_its_editor_at_the_schema() {
    for (f, _) in library() {
        let text = std::fs::read_to_string(&f).expect("readable");
        let first = text.lines().next().unwrap_or_default();
        let rel = first
            .strip_prefix("# yaml-language-server: $schema=")
            .unwrap_or_else(|| panic!("{}: first line must be the schema modeline", f.display()));
        let schema = f.parent().expect("in a directory").join(rel);
        let same =
            schema.canonicalize().ok() == root().join("scenario.schema.json").canonicalize().ok();
        assert!(
            same,
            "{}: {rel} does not resolve to scenarios/scenario.schema.json",
            f.display()
        );
    }
}

#[test]
fn negative_scenarios_expect_the_failure_they_are_named_for() {
    let lib = library();
    let expect = |name: &str, check: CheckName, signal: Option<&str>| {
        let f = get(&lib, name)
            .expected_failure
            .as_ref()
            .unwrap_or_else(|| panic!("{name}"));
        assert_eq!(f.checks, [check], "{name}");
        assert_eq!(f.signal.map(Signal::name), signal, "{name}");
    };
    expect(
        "over-rotation",
        CheckName::JointLimits,
        Some("left.theta1_deg"),
    );
    expect("over-stroke", CheckName::Stroke, Some("stroke_mm"));
    // Vent rim or a neighbouring finger, whichever the spreading hand touches first.
    expect("spread-in-vent", CheckName::Interference, None);
    for name in [
        "heartbeat-loss",
        "tendon-break",
        "estop-mid-grasp",
        "stall-cleared",
    ] {
        assert!(
            get(&lib, name).expected_failure.is_none(),
            "{name} passes via expect_fault"
        );
    }
    for (f, s) in &lib {
        let negative = f.parent().is_some_and(|p| p.ends_with("negative"));
        let faulting = s
            .steps
            .iter()
            .any(|st| matches!(st.kind, StepKind::ExpectFault { .. }));
        assert!(
            !negative || s.expected_failure.is_some() || faulting,
            "{}",
            f.display()
        );
        assert!(negative || s.expected_failure.is_none(), "{}", f.display());
    }
}

#[test]
fn fault_scenarios_expect_the_right_codes() {
    let lib = library();
    let codes = |name: &str| -> Vec<FaultCode> {
        get(&lib, name)
            .steps
            .iter()
            .filter_map(|s| match s.kind {
                StepKind::ExpectFault { code, .. } => Some(code),
                _ => None,
            })
            .collect()
    };
    assert!(
        codes("heartbeat-loss")
            .iter()
            .all(|c| *c == FaultCode::Watchdog)
    );
    assert_eq!(
        codes("tendon-break"),
        vec![FaultCode::TendonSlack, FaultCode::TendonBreak]
    );
    assert!(
        codes("estop-mid-grasp")
            .iter()
            .all(|c| *c == FaultCode::EStop)
    );
    assert_eq!(codes("stall-cleared"), vec![FaultCode::Stall]);
    assert!(get(&lib, "tendon-break").needs_twin());
    assert!(get(&lib, "stall-cleared").needs_twin());
    assert!(!get(&lib, "full-cycle").needs_twin());
}

#[test]
fn the_full_cycle_takes_a_few_seconds_and_overrides_insertion_checks() {
    let lib = library();
    let s = get(&lib, "full-cycle");
    assert_eq!(s.seed, Some(1));
    let text = std::fs::read_to_string(root().join("full-cycle.yaml")).expect("readable");
    let enable_line = text
        .lines()
        .position(|l| l.contains("- enable:"))
        .expect("an enable step");
    assert_eq!(s.steps[0].line, enable_line as u64 + 1);
    assert!(matches!(
        s.steps[0].kind,
        StepKind::Enable {
            servo: true,
            gear: true,
            stage: true,
            ..
        }
    ));
    assert_eq!(s.timeout, hil_time::DurationNs::from_ms(30_000));
    let retract = s
        .steps
        .iter()
        .find(|st| matches!(st.kind, StepKind::Retract { .. }))
        .expect("a retract step");
    // The vent stretches around the grasped viscera on the way out (full-cycle.yaml).
    assert_eq!(retract.checks.interference.min_carcass_clearance_mm, -40.0);
    // ... and squeezes the closed fingers onto the pack: the grip may peak over the default.
    assert_eq!(retract.checks.grip.max_squeeze_n, 20.0);
    assert_eq!(s.checks.grip.max_squeeze_n, 15.0);
    assert_eq!(s.checks.interference.min_carcass_clearance_mm, 0.0);
    let deadlines: hil_time::DurationNs = s.steps.iter().filter_map(|st| st.kind.duration()).sum();
    assert!(
        deadlines < s.timeout,
        "deadlines {deadlines} ns exceed the timeout"
    );
}

#[test]
fn discover_is_sorted_recursive_and_deduplicated() {
    let files = scenario::discover(&[root(), root().join("grasp.yaml")]).expect("discover");
    let negative: Vec<_> = files
        .iter()
        .filter(|f| f.parent().is_some_and(|p| p.ends_with("negative")))
        .collect();
    assert_eq!(negative.len(), 11);
    let mut sorted = files.clone();
    sorted.sort();
    assert_eq!(files, sorted);
    assert_eq!(
        files.iter().filter(|f| f.ends_with("grasp.yaml")).count(),
        1
    );
    assert!(
        files
            .iter()
            .all(|f| f.extension().is_some_and(|e| e == "yaml" || e == "yml"))
    );
}
