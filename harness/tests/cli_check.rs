//! `harness check` on recorded logs: a negative scenario's log passes when it shows the
//! expected failure (XFAIL, exit 0), and a log without it is XPASS (exit 1), as in a run.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scenario(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(rel)
}

fn harness(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_negative_scenario_checked_offline_passes_only_with_its_failure() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-check");
    let _ = std::fs::remove_dir_all(&out);
    let over_stroke = scenario("negative/over-stroke.yaml");
    let grasp = scenario("grasp.yaml");
    let rotation = scenario("rotation.yaml");
    for s in [&over_stroke, &grasp, &rotation] {
        let run = harness(&[
            "run".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
            s.as_os_str(),
        ]);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stdout)
        );
    }
    let check = |log: &str, scenario: &Path| {
        let o = harness(&[
            "check".as_ref(),
            out.join(log).as_os_str(),
            "--scenario".as_ref(),
            scenario.as_os_str(),
        ]);
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
        )
    };
    // Its own log shows the over-stroke: the scenario passes, from the MCAP and from the
    // candump log alike.
    for log in ["over-stroke.mcap", "over-stroke.candump.log"] {
        let (code, text) = check(log, &over_stroke);
        assert_eq!(code, Some(0), "{text}");
        assert!(
            text.starts_with("XFAIL") && text.contains("failed as expected"),
            "{text}"
        );
        assert!(text.contains("✗ stroke"), "{text}");
    }
    // An MCAP says which scenario it recorded: checked against another, it is refused.
    let (code, text) = check("rotation.mcap", &over_stroke);
    assert_eq!(code, Some(2), "{text}");
    // A rotation's log (no grasp) passes every check: the negative scenario is not met.
    let (code, text) = check("rotation.candump.log", &over_stroke);
    assert_eq!(code, Some(1), "{text}");
    assert!(
        text.starts_with("XPASS") && text.contains("expected `stroke` to fail"),
        "{text}"
    );
    // A grasp's log, inserted into the carcass, fails for another reason (over-stroke has
    // no step that allows the grasp's carcass contact).
    let (code, text) = check("grasp.candump.log", &over_stroke);
    assert_eq!(code, Some(1), "{text}");
    assert!(
        text.starts_with("FAIL") && text.contains("but `stroke` did not fail: interference"),
        "{text}"
    );
    // And the grasp's log against its own scenario passes plainly.
    let (code, text) = check("grasp.mcap", &grasp);
    assert_eq!(code, Some(0), "{text}");
    assert!(
        text.starts_with("PASS") && text.contains("all checks passed"),
        "{text}"
    );
}
