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
        model: s.carcass.twin_config(),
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
