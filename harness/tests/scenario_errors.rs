//! The bad-file corpus in `tests/bad_scenarios/`: one mistake per file, each error must name the
//! file, line, column and key path, carry the right kind and a useful hint, and render well.

use std::path::{Path, PathBuf};

mod common;

use common::render;
use harness::scenario::{self, ErrorKind};

fn bad(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/bad_scenarios")
        .join(name)
}

struct Case {
    file: &'static str,
    kind: ErrorKind,
    line: u64,
    column: u64,
    key_path: &'static str,
    message: &'static str,
    hint: &'static str,
}

const CASES: &[Case] = &[
    Case {
        file: "syntax-error.yaml",
        kind: ErrorKind::Syntax,
        line: 7,
        column: 9,
        key_path: "",
        message: "did not find expected ',' or '}'",
        hint: "is not closed",
    },
    Case {
        file: "unknown-top-level-key.yaml",
        kind: ErrorKind::UnknownKey,
        line: 4,
        column: 1,
        key_path: "repeat",
        message: "unknown key `repeat`",
        hint: "allowed keys here: `name`, `parameters`, `description`, `carcass`, `twin`, `seed`, `timeout_s`, `checks`, `steps`, `expected_failure`, `conformance`",
    },
    Case {
        file: "misspelt-step-key.yaml",
        kind: ErrorKind::UnknownKey,
        line: 6,
        column: 14,
        key_path: "steps[1].grasp.strok_mm",
        message: "unknown key `strok_mm`",
        hint: "did you mean `stroke_mm`?",
    },
    Case {
        file: "unknown-step-kind.yaml",
        kind: ErrorKind::UnknownStep,
        line: 6,
        column: 5,
        key_path: "steps[1].squeeze",
        message: "unknown step kind `squeeze`",
        hint: "step kinds are: enable, insert, rotate, grasp, release, retract, expect, hold, wait, estop, inject, expect_fault",
    },
    Case {
        file: "wrong-type.yaml",
        kind: ErrorKind::WrongType,
        line: 6,
        column: 27,
        key_path: "steps[1].rotate.theta1_deg",
        message: "expected a number",
        hint: "write a number",
    },
    Case {
        file: "lo-not-below-hi.yaml",
        kind: ErrorKind::Contradiction,
        line: 6,
        column: 25,
        key_path: "checks.joint_limits.left.theta1_deg",
        message: "[90, -90] is empty",
        hint: "lo < hi",
    },
    Case {
        file: "impossible-stroke.yaml",
        kind: ErrorKind::InvalidValue,
        line: 7,
        column: 25,
        key_path: "steps[2].grasp.stroke_mm",
        message: "500 is outside [0, 15] mm",
        hint: "the DBC's command range is [0, 20] mm and the machine reaches 15 mm",
    },
    Case {
        file: "unknown-signal.yaml",
        kind: ErrorKind::UnknownSignal,
        line: 6,
        column: 23,
        key_path: "steps[1].expect.signal",
        message: "unknown signal `left.theta_1_deg`",
        hint: "did you mean `left.theta1_deg`?",
    },
    Case {
        file: "middle-theta1.yaml",
        kind: ErrorKind::UnknownSignal,
        line: 6,
        column: 23,
        key_path: "steps[1].expect.signal",
        message: "unknown signal `middle.theta1_deg`",
        hint: "the middle finger is fixed and has no theta1",
    },
    Case {
        file: "empty-steps.yaml",
        kind: ErrorKind::EmptySteps,
        line: 4,
        column: 8,
        key_path: "steps",
        message: "at least one step",
        hint: "step kinds are:",
    },
    Case {
        file: "negative-duration.yaml",
        kind: ErrorKind::InvalidValue,
        line: 6,
        column: 20,
        key_path: "steps[1].wait.for_s",
        message: "-0.5 is outside [0.001, 3600] s",
        hint: "1 ms ticks",
    },
    Case {
        file: "missing-deadline.yaml",
        kind: ErrorKind::MissingKey,
        line: 6,
        column: 5,
        key_path: "steps[1].insert",
        message: "missing key `within_s`",
        hint: "`no_wait: true`",
    },
    Case {
        file: "unknown-fault-code.yaml",
        kind: ErrorKind::WrongType,
        line: 6,
        column: 41,
        key_path: "steps[1].expect_fault.code",
        message: "unknown value `TendonSnap`",
        hint: "did you mean `TendonSlack`?",
    },
    Case {
        file: "value-without-tolerance.yaml",
        kind: ErrorKind::InvalidValue,
        line: 6,
        column: 51,
        key_path: "steps[1].hold.value",
        message: "`value` needs a `tolerance`",
        hint: "tolerance: 1",
    },
    Case {
        file: "inject-missing-parameter.yaml",
        kind: ErrorKind::InvalidValue,
        line: 6,
        column: 22,
        key_path: "steps[1].inject.fault",
        message: "fault `tendon_slack` needs `extra_mm`",
        hint: "`tendon_slack` takes `extra_mm`",
    },
    Case {
        file: "step-check-override.yaml",
        kind: ErrorKind::InvalidValue,
        line: 10,
        column: 50,
        key_path: "steps[1].insert.checks.interference.min_finger_clearance_mm",
        message: "-1 is outside [0, 100] mm",
        hint: "knuckles of different fingers could overlap unseen",
    },
    Case {
        file: "duplicate-key.yaml",
        kind: ErrorKind::Syntax,
        line: 6,
        column: 25,
        key_path: "steps[1].wait.for_s",
        message: "duplicate key `for_s`",
        hint: "only once",
    },
    Case {
        file: "carcass-viscera-scale.yaml",
        kind: ErrorKind::InvalidValue,
        line: 3,
        column: 55,
        key_path: "carcass.viscera_scale",
        message: "2 is outside [0.5, 1]",
        hint: "already fill its cavity's width",
    },
    Case {
        file: "carcass-unknown-key.yaml",
        kind: ErrorKind::UnknownKey,
        line: 3,
        column: 29,
        key_path: "carcass.viscera",
        message: "unknown key `viscera`",
        hint: "did you mean `viscera_scale`?",
    },
    Case {
        file: "grip-squeeze-zero.yaml",
        kind: ErrorKind::InvalidValue,
        line: 5,
        column: 26,
        key_path: "checks.grip.max_squeeze_n",
        message: "0 is outside (0, 200] N",
        hint: "a squeeze limit is > 0 N",
    },
    Case {
        file: "grip-hold-over-squeeze.yaml",
        kind: ErrorKind::Contradiction,
        line: 5,
        column: 42,
        key_path: "checks.grip.max_squeeze_n",
        message: "min_hold_n 20 is not below max_squeeze_n 15",
        hint: "min_hold_n must be less than max_squeeze_n",
    },
];

#[test]
fn every_bad_file_is_rejected_with_file_line_column_key_path_and_hint() {
    for case in CASES {
        let path = bad(case.file);
        let e = scenario::load(&path).expect_err(case.file);
        let file = path.display().to_string();
        let want_head = if case.key_path.is_empty() {
            format!("{file}:{}:{}: ", case.line, case.column)
        } else {
            format!("{file}:{}:{}: {}: ", case.line, case.column, case.key_path)
        };
        let line = e.to_string();
        assert!(
            line.starts_with(&want_head),
            "{}: `{line}` should start with `{want_head}`",
            case.file
        );
        assert!(
            line.contains(case.message),
            "{}: `{line}` should contain `{}`",
            case.file,
            case.message
        );
        assert_eq!(e.kind(), case.kind, "{}", case.file);
        assert_eq!(
            (e.line(), e.column()),
            (case.line, case.column),
            "{}",
            case.file
        );
        assert_eq!(e.key_path(), case.key_path, "{}", case.file);
        let help = e.help().unwrap_or_default();
        assert!(
            help.contains(case.hint),
            "{}: hint `{}` missing in `{help}`",
            case.file,
            case.hint
        );
        let rendered = render(&e);
        assert!(
            rendered.contains("help: "),
            "{}: no help in\n{rendered}",
            case.file
        );
        assert!(
            rendered.contains(&format!("[{file}:{}:{}]", case.line, case.column)),
            "{}: snippet header missing in\n{rendered}",
            case.file
        );
        if !case.key_path.is_empty() {
            assert!(
                rendered.contains(&format!("╰── {}", case.key_path)),
                "{}: label missing in\n{rendered}",
                case.file
            );
        }
    }
}

#[test]
fn the_corpus_has_a_case_for_every_file() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_scenarios");
    let files = scenario::discover(&[dir]).expect("corpus directory");
    let names: Vec<String> = files
        .iter()
        .map(|f| {
            f.file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    for n in &names {
        assert!(
            CASES.iter().any(|c| c.file == n),
            "no test case for bad_scenarios/{n}"
        );
    }
    assert_eq!(names.len(), CASES.len());
}

#[test]
fn print_rendered_errors() {
    // Run with `--nocapture` to read them.
    for case in CASES.iter().take(4) {
        let e = scenario::load(&bad(case.file)).expect_err(case.file);
        println!("{}", render(&e));
    }
}

#[test]
fn a_missing_file_is_an_io_error_naming_the_path() {
    let e = scenario::load(Path::new("no/such/scenario.yaml")).expect_err("missing file");
    assert_eq!(e.kind(), ErrorKind::Io);
    assert!(
        e.to_string()
            .starts_with("no/such/scenario.yaml: cannot be read"),
        "{e}"
    );
    let e = scenario::discover(&[PathBuf::from("no/such/dir")]).expect_err("missing dir");
    assert_eq!(e.kind(), ErrorKind::Io);
    assert!(e.to_string().contains("no/such/dir"), "{e}");
}

#[test]
fn an_empty_or_non_mapping_file_is_rejected() {
    for text in ["", "# only a comment\n", "42\n", "- enable: {}\n"] {
        let e = scenario::load_str("x.yaml", text).expect_err(text);
        assert!(e.to_string().starts_with("x.yaml"), "{e}");
        assert!(e.help().is_some(), "{e}");
    }
}
