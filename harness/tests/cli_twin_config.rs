//! `harness run --twin-config FILE` against the in-process twin: the file is the twin's
//! configuration (as `twin serve --config` reads it), the scenario's carcass replaces its
//! `model.carcass`, and a bad file stops the run with exit 2 before any scenario.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use harness::scenario::model::Carcass;
use twin::model::{CarcassPreset, TwinConfig};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A twin configuration file with `text`, in this test's own folder.
fn config_file(name: &str, text: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-twin-config");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn run_grasp(twin_config: Option<&Path>, more: &[&str]) -> (Option<i32>, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_harness"));
    cmd.current_dir(root())
        .args(["run", "scenarios/grasp.yaml", "--no-record"])
        .args(more);
    if let Some(path) = twin_config {
        cmd.arg("--twin-config").arg(path);
    }
    let Output {
        status,
        stdout,
        stderr,
    } = cmd.output().unwrap();
    (
        status.code(),
        String::from_utf8_lossy(&stdout).into_owned(),
        String::from_utf8_lossy(&stderr).into_owned(),
    )
}

#[test]
fn a_weak_servo_in_the_twin_config_fails_the_grasp() {
    let (code, out, err) = run_grasp(None, &[]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(out.starts_with("PASS  grasp"), "{out}");
    // 10 N·mm on the 8 mm roller is 1.25 N for three tendons, against springs preloaded to
    // 21 N·mm per joint that a tendon moves through a lever arm of a few mm (several N of
    // tension): the fingers stay at rest and the reel turns only by stretching the tendons,
    // 0.4 N / (100 N/mm) = 0.004 mm. The first grasp (2.1 mm within 1 s) misses its deadline.
    let weak = config_file(
        "weak-servo.yaml",
        "model:\n  servo:\n    max_torque_n_mm: 10\n",
    );
    let (code, out, err) = run_grasp(Some(&weak), &[]);
    assert_eq!(code, Some(1), "{out}{err}");
    assert!(out.starts_with("FAIL  grasp"), "{out}");
    assert!(
        out.contains(
            "grasp [from sequences/insertion-posture.yaml] (line 13): deadline of 1.000 s missed: \
             stroke at 0.004 mm"
        ),
        "{out}"
    );
    // The replay command carries the configuration, so replaying it fails again.
    assert!(
        out.contains(&format!("--seed 1 --twin-config {}", weak.display())),
        "{out}"
    );
}

#[test]
fn a_boards_only_file_serves_both_targets() {
    // The vcan tier's file (`boards:` only) is what `--spawn-twin` passes to `twin serve`;
    // in-process it widens the same watchdogs, and the grasp still passes.
    let tcg = root().join("scripts/vcan-tier-tcg.yaml");
    let cfg = twin::Config::from_file(&tcg).unwrap();
    assert_eq!(cfg.boards.command_timeout_ms, 150);
    assert_eq!(cfg.model, TwinConfig::default());
    let (code, out, err) = run_grasp(Some(&tcg), &[]);
    assert_eq!(code, Some(0), "{out}{err}");
}

#[test]
fn the_scenarios_carcass_replaces_the_files() {
    let mut base = TwinConfig {
        carcass: CarcassPreset::Broiler.carcass(0.5),
        ..TwinConfig::default()
    };
    base.carcass.viscera_present = false;
    base.servo.max_torque_n_mm = 10.0;
    let duck = Carcass::preset(CarcassPreset::CherryValleyDuck);
    let cfg = duck.apply_to(&base);
    assert_eq!(cfg.carcass, duck.twin_config().carcass);
    assert_eq!(cfg.servo, base.servo);
    assert_eq!(
        TwinConfig {
            carcass: base.carcass.clone(),
            ..cfg
        },
        base,
        "only the carcass changed"
    );
}

#[test]
fn a_bad_twin_config_exits_2_naming_the_file() {
    let unknown = config_file("unknown-key.yaml", "model:\n  servo:\n    max_torque: 10\n");
    let invalid = config_file(
        "invalid-value.yaml",
        "model:\n  joints:\n    stop_restitution: 2\n",
    );
    let missing = Path::new(env!("CARGO_TARGET_TMPDIR")).join("no-such-twin-config.yaml");
    for (file, why) in [
        (&unknown, "unknown field `max_torque`"),
        (
            &invalid,
            "`joints.stop_restitution`: must be within 0…1, got 2",
        ),
        (&missing, "failed to read config file"),
    ] {
        let (code, out, err) = run_grasp(Some(file), &[]);
        assert_eq!(code, Some(2), "{}: {out}{err}", file.display());
        assert!(out.is_empty(), "nothing ran: {out}");
        let shown = file.display().to_string();
        assert!(err.starts_with("error: --twin-config"), "{err}");
        assert!(err.contains(&shown) && err.contains(why), "{err}");
        assert_eq!(err.matches(&shown).count(), 1, "named once: {err}");
    }
    // Real boards take no twin configuration; nothing is opened.
    let weak = config_file(
        "weak-servo-bus.yaml",
        "model:\n  servo:\n    max_torque_n_mm: 10\n",
    );
    let (code, out, err) = run_grasp(Some(&weak), &["--bus", "vcan0"]);
    assert_eq!(code, Some(2), "{out}{err}");
    assert!(err.contains("with --bus it needs --spawn-twin"), "{err}");
}
