//! The scenario language beyond single steps: `repeat` loops, step names, a partial
//! `release`, and an `expected_failure` that names a step and several checks. Each is
//! loaded from YAML and, where it does something, run against the in-process twin.

use harness::runner::{self, Outcome, ScenarioReport};
use harness::scenario::{self, CheckName, ErrorKind, StepKind};
use hil_time::DurationNs;
use transport::inprocess::InProcessBus;

const HEAD: &str =
    "name: lang\ndescription: the scenario language\ncarcass: cherry-valley-duck\nseed: 1\n";

fn load(body: &str) -> Result<scenario::Scenario, scenario::ScenarioError> {
    scenario::load_str("lang.yaml", &format!("{HEAD}{body}"))
}

fn run(s: &scenario::Scenario) -> ScenarioReport {
    let cfg = twin::Config {
        model: s
            .twin_model(&twin::model::TwinConfig::default())
            .expect("fits"),
        ..twin::Config::default()
    };
    let mut bus = InProcessBus::new(twin::Twin::new(cfg, 1), DurationNs::from_ms(1));
    runner::run_twin(s, 1, &mut bus, &mut runner::NullSink).expect("runs")
}

/// The side fingers turned parallel to the middle one first: at θ1 = 0 a bent hand's
/// fingers meet (the interference check).
const ROTATE: &str = "  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }\n";

/// One grasp-and-release cycle, as a step list at `indent` spaces.
fn cycle(indent: usize) -> String {
    let pad = " ".repeat(indent);
    format!(
        "{pad}- grasp: {{ name: squeeze, stroke_mm: 5, speed_mm_s: 20, within_s: 2 }}\n\
         {pad}- release: {{ speed_mm_s: 20, within_s: 2 }}\n"
    )
}

#[test]
fn a_repeat_unrolls_into_the_same_steps_as_pasting_them() {
    let looped = load(&format!(
        "steps:\n  - enable: {{}}\n{ROTATE}  - repeat:\n      times: 3\n      name: cycle\n      steps:\n{}",
        cycle(8)
    ))
    .expect("valid");
    let pasted = load(&format!(
        "steps:\n  - enable: {{}}\n{ROTATE}{}",
        cycle(2).repeat(3)
    ))
    .expect("valid");
    assert_eq!(looped.steps.len(), 2 + 3 * 2);
    assert_eq!(looped.steps.len(), pasted.steps.len());
    for (a, b) in looped.steps.iter().zip(&pasted.steps) {
        assert_eq!(a.kind, b.kind);
        assert_eq!(a.checks, b.checks);
        assert_eq!(a.name, b.name);
    }
    // Indices are the playing order; labels carry the iteration.
    let idx: Vec<usize> = looped.steps.iter().map(|s| s.index).collect();
    assert_eq!(idx, (0..8).collect::<Vec<_>>());
    assert_eq!(looped.steps[1].label, "");
    assert_eq!(looped.steps[2].label, "\"squeeze\", cycle 1/3");
    assert_eq!(looped.steps[3].label, "cycle 1/3");
    assert_eq!(looped.steps[7].label, "cycle 3/3");
    // Both play alike on the twin, to the nanosecond.
    let (a, b) = (run(&looped), run(&pasted));
    assert_eq!(a.outcome, Outcome::Passed, "{}", a.summary);
    assert_eq!(a.sim, b.sim);
    let ends = |r: &ScenarioReport| r.steps.iter().map(|s| s.end).collect::<Vec<_>>();
    assert_eq!(ends(&a), ends(&b));
    assert_eq!(a.steps[4].title(), "step 4 grasp [\"squeeze\", cycle 2/3]");
}

#[test]
fn nested_repeats_label_both_loops_and_merge_their_checks() {
    let s = load(
        "steps:\n  - enable: {}\n  - repeat:\n      times: 2\n      name: outer\n      \
         checks: { stroke: { max_mm: 8 } }\n      steps:\n        - repeat:\n            \
         times: 2\n            steps:\n              - wait: { for_s: 0.01 }\n",
    )
    .expect("valid");
    let labels: Vec<&str> = s.steps.iter().map(|s| s.label.as_str()).collect();
    assert_eq!(
        labels,
        [
            "",
            "outer 1/2, repeat 1/2",
            "outer 1/2, repeat 2/2",
            "outer 2/2, repeat 1/2",
            "outer 2/2, repeat 2/2"
        ]
    );
    assert_eq!(
        s.checks.stroke.range_mm.hi,
        scenario::Checks::default().stroke.range_mm.hi
    );
    assert!(
        s.steps[1..]
            .iter()
            .all(|st| st.checks.stroke.range_mm.hi == 8.0)
    );
}

#[test]
fn bad_repeats_are_errors_at_their_key_path() {
    let e = load("steps:\n  - repeat: { times: 0, steps: [ { wait: { for_s: 1 } } ] }\n")
        .expect_err("times 0");
    assert_eq!(e.key_path(), "steps[0].repeat.times", "{e}");
    let e = load("steps:\n  - repeat: { times: 2, steps: [] }\n").expect_err("empty");
    assert_eq!(e.kind(), ErrorKind::EmptySteps, "{e}");
    assert_eq!(e.key_path(), "steps[0].repeat.steps", "{e}");
    // 400 × 300 waits: past the expansion limit, refused before it is built.
    let e = load(
        "steps:\n  - repeat:\n      times: 400\n      steps:\n        - repeat:\n            \
         times: 300\n            steps: [ { wait: { for_s: 0.001 } } ]\n",
    )
    .expect_err("too many");
    assert_eq!(e.kind(), ErrorKind::TooLarge, "{e}");
    assert!(e.to_string().contains("100000 steps"), "{e}");
    let e = load("steps:\n  - wait: { for_s: 1, name: \"a \\\"quoted\\\" name\" }\n")
        .expect_err("quote");
    assert_eq!(e.kind(), ErrorKind::InvalidText, "{e}");
    assert_eq!(e.key_path(), "steps[0].wait.name", "{e}");
}

#[test]
fn a_partial_release_stops_at_its_stroke() {
    let s = load(
        "steps:\n  - enable: {}\n  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }\n  \
         - grasp: { stroke_mm: 7.5, speed_mm_s: 20, within_s: 2 }\n  \
         - release: { to_stroke_mm: 3, speed_mm_s: 20, within_s: 2 }\n  \
         - hold: { for_s: 0.3, signal: stroke_mm, between: [2.8, 3.2] }\n  \
         - release: { speed_mm_s: 20, within_s: 2 }\n  \
         - hold: { for_s: 0.3, signal: stroke_mm, between: [-0.3, 0.3] }\n",
    )
    .expect("valid");
    assert!(matches!(
        s.steps[3].kind,
        StepKind::Release { to_stroke_mm, .. } if to_stroke_mm == 3.0
    ));
    let r = run(&s);
    assert_eq!(r.outcome, Outcome::Passed, "{}", r.summary);
    // 7.5 → 3 mm at 20 mm/s takes at least 0.225 s.
    let release = &r.steps[3];
    assert!(release.end.since(release.start).as_secs_f64() >= 0.225);
    let e = load("steps:\n  - release: { to_stroke_mm: -1, within_s: 1 }\n").expect_err("negative");
    assert_eq!(e.key_path(), "steps[0].release.to_stroke_mm", "{e}");
}

/// The shipped crushing grasp, with its last step named and its expected failure replaced.
fn crushing(expected: &str) -> scenario::Scenario {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/negative/crushing-grasp.yaml"
    ))
    .expect("shipped");
    let body = text
        .replace(
            "  - wait: { for_s: 0.7, checks: *on-the-wall }",
            "  - wait: { name: squeeze, for_s: 0.7, checks: *on-the-wall }",
        )
        .replace(
            "  - rotate: { theta1_deg: 0, speed_deg_s: 90, within_s: 2, checks: *on-the-wall }",
            "  - rotate: { name: turn in, theta1_deg: 0, speed_deg_s: 90, within_s: 2, checks: *on-the-wall }",
        );
    let cut = body.find("expected_failure:").expect("has one");
    scenario::load_str("crushing.yaml", &format!("{}{expected}", &body[..cut])).expect("valid")
}

#[test]
fn an_expected_failure_can_name_its_step_and_several_checks() {
    let r = run(&crushing(
        "expected_failure: { check: grip, step: squeeze }\n",
    ));
    assert_eq!(r.outcome, Outcome::ExpectedFailure, "{}", r.summary);
    assert!(r.summary.contains("in step \"squeeze\""), "{}", r.summary);

    let r = run(&crushing(
        "expected_failure: { check: grip, step: turn in }\n",
    ));
    assert_eq!(r.outcome, Outcome::WrongFailure, "{}", r.summary);
    assert!(
        r.summary.contains("first failed outside that step"),
        "{}",
        r.summary
    );

    // Every named check must fail: the stroke check does not here.
    let r = run(&crushing("expected_failure: { checks: [grip, stroke] }\n"));
    assert_eq!(r.outcome, Outcome::WrongFailure, "{}", r.summary);
    assert!(r.summary.contains("`stroke` did not fail"), "{}", r.summary);

    let s = crushing("expected_failure: { checks: [grip] }\n");
    assert_eq!(
        s.expected_failure.as_ref().map(|e| e.checks.clone()),
        Some(vec![CheckName::Grip])
    );
}

#[test]
fn an_expected_failure_must_name_a_step_that_exists() {
    let body = "steps:\n  - wait: { name: settle, for_s: 1 }\nexpected_failure: { check: step, step: setle }\n";
    let e = load(body).expect_err("no such step");
    assert_eq!(e.kind(), ErrorKind::Contradiction, "{e}");
    assert_eq!(e.key_path(), "expected_failure.step", "{e}");
    assert!(e.help().is_some_and(|h| h.contains("`settle`")), "{e}");
    let e = load("steps:\n  - wait: { for_s: 1 }\nexpected_failure: { checks: [grip, grip] }\n")
        .expect_err("twice");
    assert!(e.to_string().contains("named twice"), "{e}");
    let e = load(
        "steps:\n  - wait: { for_s: 1 }\nexpected_failure: { checks: [grip, stroke], signal: stroke_mm }\n",
    )
    .expect_err("signal with two checks");
    assert_eq!(e.key_path(), "expected_failure.signal", "{e}");
}

/// A grasp at two speeds on two carcasses: four cases.
const PARAMETERISED: &str = concat!(
    "name: grasp-cases\ndescription: a grasp at two speeds\n",
    "parameters:\n  speed_mm_s: [15, 30]\n  bird: [cherry-valley-duck, broiler]\n",
    "carcass: $bird\nseed: 1\nsteps:\n  - enable: {}\n",
    "  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }\n",
    "  - grasp: { stroke_mm: 5, speed_mm_s: $speed_mm_s, within_s: 2 }\n",
    "  - release: { speed_mm_s: \"$speed_mm_s\", within_s: 2 }\n",
);

#[test]
fn parameters_make_one_case_per_combination_named_by_its_values() {
    let cases = scenario::load_cases_str("cases.yaml", PARAMETERISED).expect("valid");
    let names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "grasp-cases[speed_mm_s=15,bird=cherry-valley-duck]",
            "grasp-cases[speed_mm_s=15,bird=broiler]",
            "grasp-cases[speed_mm_s=30,bird=cherry-valley-duck]",
            "grasp-cases[speed_mm_s=30,bird=broiler]",
        ]
    );
    for (case, (speed, broiler)) in
        cases
            .iter()
            .zip([(15.0, false), (15.0, true), (30.0, false), (30.0, true)])
    {
        let StepKind::Grasp { speed_mm_s, .. } = case.steps[2].kind else {
            panic!("grasp")
        };
        assert_eq!(speed_mm_s, speed);
        // A quoted reference is replaced the same way: the number, not the text.
        let StepKind::Release { speed_mm_s, .. } = case.steps[3].kind else {
            panic!("release")
        };
        assert_eq!(speed_mm_s, speed);
        assert_eq!(
            case.carcass.preset == scenario::CarcassPreset::Broiler,
            broiler
        );
        // What ran is recorded: the case's own text.
        assert!(
            case.text.contains(&format!("speed_mm_s: {speed}")),
            "{}",
            case.text
        );
    }
    // Each case is the scenario as if typed in: the first plays like the literal file.
    let literal = load(
        "steps:\n  - enable: {}\n  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }\n  \
         - grasp: { stroke_mm: 5, speed_mm_s: 15, within_s: 2 }\n  \
         - release: { speed_mm_s: 15, within_s: 2 }\n",
    )
    .expect("valid");
    let (a, b) = (run(&cases[0]), run(&literal));
    assert_eq!(a.outcome, Outcome::Passed, "{}", a.summary);
    assert_eq!(a.sim, b.sim);
    // One scenario wanted, four cases given: a clear error.
    let e = scenario::load_str("cases.yaml", PARAMETERISED).expect_err("four cases");
    assert_eq!(e.kind(), ErrorKind::Parameter, "{e}");
    assert!(e.to_string().contains("4 cases"), "{e}");
}

#[test]
fn bad_parameters_are_errors_that_say_where() {
    let with = |params: &str, step: &str| {
        scenario::load_cases_str(
            "p.yaml",
            &format!("{HEAD}parameters:\n{params}steps:\n  - enable: {{}}\n  - {step}\n"),
        )
        .expect_err("invalid")
    };
    let e = with(
        "  speed: [15, 30]\n",
        "grasp: { stroke_mm: 5, speed_mm_s: $sped, within_s: 2 }",
    );
    assert_eq!(e.kind(), ErrorKind::Parameter, "{e}");
    assert_eq!(e.key_path(), "steps[1].grasp.speed_mm_s", "{e}");
    assert!(e.help().is_some_and(|h| h.contains("`$speed`")), "{e}");
    let e = with(
        "  speed: [15, 30]\n  unused: [1]\n",
        "grasp: { stroke_mm: 5, speed_mm_s: $speed, within_s: 2 }",
    );
    assert!(
        e.to_string()
            .contains("`unused` is declared but never used"),
        "{e}"
    );
    let e = with(
        "  speed: []\n",
        "grasp: { stroke_mm: 5, speed_mm_s: $speed, within_s: 2 }",
    );
    assert_eq!(e.key_path(), "parameters.speed", "{e}");
    let e = with(
        "  speed: [15, \"a b\"]\n",
        "grasp: { stroke_mm: 5, speed_mm_s: $speed, within_s: 2 }",
    );
    assert_eq!(e.key_path(), "parameters.speed[1]", "{e}");
    // A value out of bounds in one case: the validator's error, naming the case.
    let e = with(
        "  speed: [15, 5000]\n",
        "grasp: { stroke_mm: 5, speed_mm_s: $speed, within_s: 2 }",
    );
    assert_eq!(e.key_path(), "steps[1].grasp.speed_mm_s", "{e}");
    assert!(e.message().starts_with("in case [speed=5000]:"), "{e}");
    // 11 × 10 × 10 cases: past the limit.
    let list = |n: usize| {
        format!(
            "[{}]",
            (1..=n)
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let e = with(
        &format!("  a: {}\n  b: {}\n  c: {}\n", list(11), list(10), list(10)),
        "wait: { for_s: $a, checks: { stroke: { max_mm: $b, min_mm: $c } } }",
    );
    assert_eq!(e.kind(), ErrorKind::TooLarge, "{e}");
    // Without `parameters:`, a `$name` is an unknown parameter; other `$` text is text.
    let e = load("steps:\n  - wait: { for_s: $t }\n").expect_err("undeclared");
    assert_eq!(e.kind(), ErrorKind::Parameter, "{e}");
    assert!(scenario::load_str("d.yaml", "name: d\ndescription: costs $5 a bird\ncarcass: broiler\nsteps:\n  - wait: { for_s: 1 }\n").is_ok());
}

/// A scratch folder with a scenario and its sequences.
fn folder(name: &str, files: &[(&str, &str)]) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("use")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    for (file, text) in files {
        let path = dir.join(file);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
    dir
}

const SEQ: &str = concat!(
    "description: in\nparameters:\n  depth_mm: 180\nsteps:\n",
    "  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }\n",
    "  - grasp: { stroke_mm: 2.1, speed_mm_s: 35, within_s: 1 }\n",
    "  - insert: { depth_mm: $depth_mm, speed_mm_s: 120, within_s: 3 }\n",
);

#[test]
fn a_used_sequence_plays_its_steps_with_its_parameters_in_place() {
    let body = format!(
        "{HEAD}steps:\n  - enable: {{}}\n  - use: {{ file: seq/in.yaml, with: {{ depth_mm: 150 }} }}\n  \
         - use: seq/in.yaml\n"
    );
    let dir = folder("plays", &[("s.yaml", &body), ("seq/in.yaml", SEQ)]);
    let s = scenario::load(&dir.join("s.yaml")).expect("valid");
    assert_eq!(s.steps.len(), 7);
    let depths: Vec<f64> = s
        .steps
        .iter()
        .filter_map(|st| match st.kind {
            StepKind::Insert { depth_mm, .. } => Some(depth_mm),
            _ => None,
        })
        .collect();
    assert_eq!(depths, [150.0, 180.0]);
    // Lines are the sequence's own; the label says where the steps come from.
    assert_eq!(s.steps[2].line, 6);
    assert_eq!(s.steps[2].label, "from seq/in.yaml");
    let r = run(&s);
    assert_eq!(r.outcome, Outcome::Passed, "{}", r.summary);
    // The shipped sequence gives exactly the steps it replaced (grasp.yaml used to spell
    // them out).
    let grasp = scenario::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/grasp.yaml"
    )))
    .expect("shipped");
    let spelled = load(
        "steps:\n  - enable: {}\n  - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }\n  \
         - grasp: { stroke_mm: 2.1, speed_mm_s: 35, within_s: 1 }\n  \
         - expect: { signal: middle.theta2_deg, within_s: 0.5, below: 86.5 }\n  \
         - insert: { depth_mm: 180, speed_mm_s: 120, within_s: 3 }\n",
    )
    .expect("valid");
    for (a, b) in grasp.steps.iter().zip(&spelled.steps) {
        assert_eq!(a.kind, b.kind);
    }
}

#[test]
fn missing_sequences_cycles_and_errors_inside_say_both_places() {
    let use_it = |file: &str| format!("{HEAD}steps:\n  - enable: {{}}\n  - use: {file}\n");
    let dir = folder("missing", &[("s.yaml", &use_it("seq/nope.yaml"))]);
    let e = scenario::load(&dir.join("s.yaml")).expect_err("missing");
    assert_eq!(e.kind(), ErrorKind::Io, "{e}");
    assert_eq!((e.line(), e.key_path()), (7, "steps[1].use.file"), "{e}");
    assert!(e.to_string().contains("nope.yaml"), "{e}");

    let a = "steps:\n  - use: b.yaml\n";
    let b = "steps:\n  - wait: { for_s: 0.1 }\n  - use: a.yaml\n";
    let dir = folder(
        "cycle",
        &[
            ("s.yaml", &use_it("seq/a.yaml")),
            ("seq/a.yaml", a),
            ("seq/b.yaml", b),
        ],
    );
    let e = scenario::load(&dir.join("s.yaml")).expect_err("cycle");
    assert_eq!(e.kind(), ErrorKind::Contradiction, "{e}");
    assert!(e.file().ends_with("b.yaml"), "{e}");
    assert_eq!(e.line(), 3, "{e}");
    assert!(e.help().is_some_and(|h| h.contains("used from")), "{e}");

    let bad = "steps:\n  - insert: { depth_mm: 180, speed_mm_s: 12000, within_s: 3 }\n";
    let dir = folder(
        "inside",
        &[("s.yaml", &use_it("seq/bad.yaml")), ("seq/bad.yaml", bad)],
    );
    let e = scenario::load(&dir.join("s.yaml")).expect_err("bad step");
    assert!(e.file().ends_with("bad.yaml"), "{e}");
    assert_eq!(
        (e.line(), e.key_path()),
        (2, "steps[0].insert.speed_mm_s"),
        "{e}"
    );
    assert!(e.help().is_some_and(|h| h.contains("s.yaml:7")), "{e}");

    let body =
        format!("{HEAD}steps:\n  - use: {{ file: seq/in.yaml, with: {{ depht_mm: 150 }} }}\n");
    let dir = folder("with", &[("s.yaml", &body), ("seq/in.yaml", SEQ)]);
    let e = scenario::load(&dir.join("s.yaml")).expect_err("typo");
    assert_eq!(e.key_path(), "steps[0].use.with.depht_mm", "{e}");
    assert!(e.help().is_some_and(|h| h.contains("`depth_mm`")), "{e}");
}

#[test]
fn discover_passes_over_the_sequences_folder() {
    let dir = folder(
        "discover",
        &[
            (
                "s.yaml",
                &format!("{HEAD}steps:\n  - use: sequences/in.yaml\n"),
            ),
            ("sequences/in.yaml", SEQ),
        ],
    );
    let found = scenario::discover(std::slice::from_ref(&dir)).expect("found");
    assert_eq!(found, [dir.join("s.yaml")]);
}

/// `grasp.yaml`'s first steps with `twin:` values (and parameters) in front.
fn with_twin(head: &str) -> String {
    format!(
        "name: twin-values\ndescription: the twin's parameters in a scenario\n\
         carcass: cherry-valley-duck\nseed: 1\n{head}steps:\n  - enable: {{}}\n{ROTATE}  \
         - grasp: {{ stroke_mm: 2.1, speed_mm_s: 35, within_s: 1 }}\n"
    )
}

#[test]
fn twin_values_in_a_scenario_reach_the_twin_and_can_be_parameters() {
    // A 10 N·mm servo shared by three tendons cannot reel them (see cli_twin_config.rs):
    // the grasp misses its deadline. 1500 N·mm is the default.
    let text =
        with_twin("parameters:\n  torque: [10, 1500]\ntwin:\n  servo.max_torque_n_mm: $torque\n");
    let cases = scenario::load_cases_str("t.yaml", &text).expect("valid");
    assert_eq!(
        cases[0].twin,
        [(
            "servo.max_torque_n_mm".to_owned(),
            twin::model::ConfigValue::Number(10.0)
        )]
    );
    let weak = run(&cases[0]);
    assert_eq!(weak.outcome, Outcome::Failed, "{}", weak.summary);
    assert!(weak.summary.contains("deadline"), "{}", weak.summary);
    let strong = run(&cases[1]);
    assert_eq!(strong.outcome, Outcome::Passed, "{}", strong.summary);
    // The twin the suite builds carries the value.
    let model = cases[0]
        .twin_model(&twin::model::TwinConfig::default())
        .expect("fits");
    assert_eq!(model.servo.max_torque_n_mm, 10.0);
}

#[test]
fn bad_twin_values_are_errors_at_their_path() {
    let e = scenario::load_str("t.yaml", &with_twin("twin:\n  servo.max_torqe_n_mm: 10\n"))
        .expect_err("typo");
    assert_eq!(e.key_path(), "twin.servo.max_torqe_n_mm", "{e}");
    assert!(e.message().contains("max_torque_n_mm"), "{e}");
    let e = scenario::load_str("t.yaml", &with_twin("twin:\n  carcass.vent_width_mm: 40\n"))
        .expect_err("carcass");
    assert!(e.help().is_some_and(|h| h.contains("carcass:")), "{e}");
    let e =
        scenario::load_str("t.yaml", &with_twin("twin:\n  sim.contact: fast\n")).expect_err("name");
    assert_eq!(e.key_path(), "twin.sim.contact", "{e}");
    let e = scenario::load_str("t.yaml", &with_twin("twin:\n  sim.max_substep_ns: 1.5\n"))
        .expect_err("invalid");
    assert_eq!(e.key_path(), "twin.sim.max_substep_ns", "{e}");
}

#[test]
fn a_sweep_cannot_vary_what_the_scenario_sets_itself() {
    let s = scenario::load_str(
        "t.yaml",
        &with_twin("twin:\n  servo.max_torque_n_mm: 900\n"),
    )
    .expect("valid");
    let job = harness::suite::Job {
        path: "t.yaml".into(),
        scenario: s,
    };
    let vary = vec!["servo.max_torque_n_mm=pct(±10)".parse().expect("vary")];
    let Err(e) =
        harness::sweep::run::Sweep::new(vec![job], twin::Config::default(), vary, 4, 1, None)
    else {
        panic!("refused")
    };
    assert!(
        e.to_string()
            .contains("sets `servo.max_torque_n_mm` itself"),
        "{e}"
    );
}
