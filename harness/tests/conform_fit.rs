//! Conformance and calibration without hardware: "bench logs" from a twin whose parameters
//! were secretly perturbed, with sensor noise, latency and jitter on what the boards sent
//! (`harness::conform::synth`); `harness fit` must recover the parameters and `harness
//! conform` must fail the default twin against those logs and pass the fitted one.
//!
//! The exercise (`tests/conform/exercise.yaml`, 3.3 s) moves each drive on its own into
//! its target, where the position loops show, and bends the fingers with the tendon.

use std::path::{Path, PathBuf};
use std::process::Command;

use harness::conform::{self, fit, synth};
use harness::offline::{CheckOptions, OfflineError};
use harness::scenario;
use twin::model::ConfigValue;

fn exercise_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/conform/exercise.yaml")
}

fn exercise() -> scenario::Scenario {
    scenario::load(&exercise_path()).unwrap()
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("conform-fit")
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The scenario's twin (carcass, `twin:`) on the defaults.
fn default_twin(sc: &scenario::Scenario) -> twin::Config {
    conform::twin_for(sc, &twin::Config::default()).unwrap()
}

fn with(base: &twin::Config, set: &[(&str, f64)]) -> twin::Config {
    let model = set.iter().fold(base.model.clone(), |m, (p, v)| {
        m.with_path(p, ConfigValue::Number(*v)).unwrap()
    });
    twin::Config {
        model,
        ..base.clone()
    }
}

/// The secret perturbation: parameters the paper does not give, 20–40 % off their
/// defaults (in brackets): the three position-loop gains (servo 40, gear 30, stage 20 /s),
/// the joint-3 torsion spring (10 N·mm/rad) and the tendon's stiffness (100 N/mm).
const TRUTH: [(&str, f64); 5] = [
    ("servo.position_gain_per_s", 28.0),
    ("gear.position_gain_per_s", 42.0),
    ("stage.position_gain_per_s", 15.0),
    ("joints.spring3_n_mm_per_rad", 13.5),
    ("tendon.stiffness_n_per_mm", 80.0),
];

/// What the bench adds: 2 LSB of noise on every physical signal (0.02° on a joint angle,
/// 0.002 mm on the stroke, 0.04 A on a current), 2 ms of latency and ±0.5 ms of jitter
/// on every frame the boards sent — none of which the twin models.
const NOISE: synth::BenchNoise = synth::BenchNoise {
    lsb_std: 2.0,
    latency_ns: 2_000_000,
    jitter_ns: 500_000,
    seed: 7,
    powered_before_ns: 0,
};

fn bench_log(sc: &scenario::Scenario, truth: &twin::Config, name: &str) -> PathBuf {
    let log = dir("logs").join(name);
    synth::bench_log(sc, truth, &NOISE, &log).unwrap();
    log
}

fn conform(log: &Path, sc: &scenario::Scenario, cfg: &twin::Config) -> conform::ConformReport {
    conform::conform_log(log, sc, cfg, &CheckOptions::default(), &sc.conformance)
        .unwrap()
        .0
}

/// A log of the default twin without noise, latency or jitter (its boards powered
/// `powered_before_ns` before the run), conformed against that twin: it must replay to the
/// bit — every residual exactly zero, every event on the same instant.
fn assert_replays_to_the_bit(name: &str, powered_before_ns: u64) {
    let sc = exercise();
    let quiet = synth::BenchNoise {
        lsb_std: 0.0,
        latency_ns: 0,
        jitter_ns: 0,
        seed: 1,
        powered_before_ns,
    };
    let log = dir(name).join(format!("{name}.candump.log"));
    synth::bench_log(&sc, &default_twin(&sc), &quiet, &log).unwrap();
    let r = conform(&log, &sc, &default_twin(&sc));
    assert!(r.passed(), "{}", r.summary());
    for s in &r.signals {
        assert!(s.points > 3000, "{}: {} points", s.signal.name(), s.points);
        assert_eq!((s.rms, s.max), (0.0, 0.0), "{}", s.signal.name());
    }
    assert!(r.events.matched.len() >= 6, "{:?}", r.events);
    assert!(r.events.matched.iter().all(|m| m.offset_ns() == 0));
}

#[test]
fn a_run_of_the_twin_replays_to_the_bit() {
    // The log is the run itself: replaying its commands into a fresh twin of the same
    // configuration gives every frame again.
    assert_replays_to_the_bit("exact", 0);
}

#[test]
fn fit_recovers_the_perturbation_and_conform_tells_the_twins_apart() {
    let sc = exercise();
    let base = default_twin(&sc);
    let truth = with(&base, &TRUTH);
    let log = bench_log(&sc, &truth, "perturbed.candump.log");

    // The default twin is not this bench: the joint-3 spring moves the distal joints by
    // degrees, the gains the approach of every drive to its target.
    let before = conform(&log, &sc, &base);
    assert!(!before.passed(), "{}", before.summary());
    let failed: Vec<String> = before
        .signals
        .iter()
        .filter(|s| s.verdict.failed())
        .map(|s| s.signal.name())
        .collect();
    for name in ["JointAnglesMiddle.Theta3_deg", "StageStatus.Depth_mm"] {
        assert!(
            failed.iter().any(|f| f == name),
            "{name} should fail: {failed:?}"
        );
    }

    let run = harness::offline::read_run(&log, &sc, &CheckOptions::default()).unwrap();
    let paths: Vec<String> = TRUTH.iter().map(|(p, _)| (*p).to_owned()).collect();
    let report = fit::fit(&[fit::FitRun::new(run)], &base, &paths, &sc.conformance, 1).unwrap();
    // Down to the noise: 2 LSB over the bands' RMS is about 0.25 for most signals.
    assert!(
        report.rms_after < 0.6 * report.rms_before && report.rms_after < 0.3,
        "{} → {}",
        report.rms_before,
        report.rms_after
    );
    for (e, (path, truth)) in report.estimates.iter().zip(TRUTH) {
        eprintln!("{path}: {} (truth {truth}), 95 % CI {:?}", e.value, e.ci95);
        // 10 %: the perturbations are 20–40 %, and what the twin does not model (the
        // 2 ms latency above all) biases the estimates by up to ~7 % (one-at-a-time fits
        // of each parameter +40 % off: 1–7 %); the 95 % intervals (a few %) understate
        // that, as the residuals are correlated in time.
        let err = (e.value - truth).abs() / truth;
        assert!(
            err < 0.10,
            "{path}: {} for {truth} ({:.1} %)",
            e.value,
            err * 100.0
        );
        assert!(!e.unexcited, "{path}: {e:?}");
        assert!(e.ci95.0 < e.value && e.value < e.ci95.1, "{e:?}");
    }

    let fitted = fit::apply(&twin::Config::default(), &report.estimates).unwrap();
    let after = conform(&log, &sc, &default_twin_of(&sc, &fitted));
    assert!(after.passed(), "{}", after.summary());
}

/// The scenario's twin on `base`.
fn default_twin_of(sc: &scenario::Scenario, base: &twin::Config) -> twin::Config {
    conform::twin_for(sc, base).unwrap()
}

#[test]
fn a_parameter_the_logs_do_not_excite_is_named() {
    // The stage's force constant only scales its current (which the 0.02 A step of
    // `StageStatus.Current_A` rounds away for a 2 kg carriage at these accelerations):
    // its Jacobian column is zero, and the fit says so instead of inventing a value.
    let sc = exercise();
    let base = default_twin(&sc);
    let log = bench_log(&sc, &with(&base, &TRUTH[2..3]), "stage-gain.candump.log");
    let run = harness::offline::read_run(&log, &sc, &CheckOptions::default()).unwrap();
    let paths = [
        "stage.position_gain_per_s".to_owned(),
        "stage.force_per_amp_n".to_owned(),
    ];
    let r = fit::fit(&[fit::FitRun::new(run)], &base, &paths, &sc.conformance, 1).unwrap();
    assert!(!r.estimates[0].unexcited, "{:?}", r.estimates[0]);
    assert!(
        (r.estimates[0].value - 15.0).abs() < 1.5,
        "{:?}",
        r.estimates[0]
    );
    let force = &r.estimates[1];
    assert!(force.unexcited, "{force:?}");
    assert!(
        force.ci95.1.is_infinite() || force.ci95.1 > 2.0 * force.value,
        "{force:?}"
    );
}

#[test]
fn damaged_or_cut_logs_never_pass() {
    let sc = exercise();
    let base = default_twin(&sc);
    let log = bench_log(&sc, &base, "whole.candump.log");
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = text.lines().collect();

    // A line that is not candump's grammar: an error that names it, no verdict.
    let mut damaged = lines.clone();
    damaged[100] = "(1767225600.1) can0 not-a-frame";
    let path = dir("damaged").join("damaged.candump.log");
    std::fs::write(&path, damaged.join("\n") + "\n").unwrap();
    let err = conform::conform_log(&path, &sc, &base, &CheckOptions::default(), &sc.conformance)
        .unwrap_err();
    assert!(matches!(err, OfflineError::Read(_)), "{err}");
    assert!(err.to_string().contains("line 101"), "{err}");

    // Cut mid-line: refused, and with --allow-incomplete the verdict says INCOMPLETE.
    let cut = &text[..text.len() / 2];
    let path = dir("cut").join("cut.candump.log");
    std::fs::write(&path, &cut[..cut.rfind('#').unwrap() + 3]).unwrap();
    let err = conform::conform_log(&path, &sc, &base, &CheckOptions::default(), &sc.conformance)
        .unwrap_err();
    assert!(matches!(err, OfflineError::Incomplete { .. }), "{err}");
    let allow = CheckOptions {
        allow_incomplete: true,
        run: None,
    };
    let (r, _) = conform::conform_log(&path, &sc, &base, &allow, &sc.conformance).unwrap();
    assert!(r.label().contains("INCOMPLETE"), "{}", r.label());
}

fn harness_cmd(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(args)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.code(), text)
}

#[test]
fn the_commands_fail_then_fit_then_pass_and_the_fitted_file_loads_where_configs_load() {
    let sc = exercise();
    let truth = with(&default_twin(&sc), &TRUTH[..3]);
    let log = bench_log(&sc, &truth, "gains.candump.log");
    let (log_s, scenario_s) = (log.to_str().unwrap(), exercise_path());
    let scenario_s = scenario_s.to_str().unwrap();
    let out = dir("cli");
    let junit = out.join("conform.xml");
    // Two logs: the twin's own (conforms) and the perturbed bench's (does not).
    let own = bench_log(&sc, &default_twin(&sc), "own.candump.log");
    let (code, text) = harness_cmd(&[
        "conform",
        own.to_str().unwrap(),
        log_s,
        "--scenario",
        scenario_s,
        "--out",
        out.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(1), "{text}");
    assert!(text.starts_with("PASS "), "{text}");
    assert!(text.contains("\nFAIL "), "{text}");
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert_eq!(xml.matches("<testcase ").count(), 2, "{xml}");
    assert_eq!(xml.matches("<failure").count(), 1, "{xml}");
    let mcap = out.join("gains").join("conform-exercise.mcap");
    // The strict reader takes it whole; its channels hold both sides.
    let recording = recorder::read_mcap(&mcap).unwrap();
    assert!(
        recording.shortfalls.is_empty(),
        "{:?}",
        recording.shortfalls
    );
    let (code, text) = harness_cmd(&["check", mcap.to_str().unwrap(), "--scenario", scenario_s]);
    assert_eq!(code, Some(0), "harness check reads it: {text}");
    let bytes = std::fs::read(&mcap).unwrap();
    for topic in [
        "/can/ServoStatus",
        "/twin/ServoStatus",
        "/twin/JointAnglesMiddle",
    ] {
        assert!(
            bytes.windows(topic.len()).any(|w| w == topic.as_bytes()),
            "{topic}"
        );
    }
    let svg = std::fs::read_to_string(out.join("gains").join("StageStatus.Depth_mm.svg")).unwrap();
    roxmltree::Document::parse(&svg).unwrap();

    let fitted = out.join("fitted.yaml");
    let (code, text) = harness_cmd(&[
        "fit",
        log_s,
        "--scenario",
        scenario_s,
        "--param",
        "servo.position_gain_per_s",
        "--param",
        "gear.position_gain_per_s",
        "--param",
        "stage.position_gain_per_s",
        "--out",
        fitted.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("95 % CI"), "{text}");
    // `twin fit` is the same fit (it runs this binary): the same file, to the byte.
    let twin_bin = Path::new(env!("CARGO_BIN_EXE_harness")).with_file_name("twin");
    assert!(
        twin_bin.is_file(),
        "no {} (cargo test --workspace builds it)",
        twin_bin.display()
    );
    let by_twin = out.join("fitted-by-twin.yaml");
    let status = Command::new(&twin_bin)
        .args(["fit", log_s, "--scenario", scenario_s])
        .args([
            "--param",
            "servo.position_gain_per_s",
            "--param",
            "gear.position_gain_per_s",
        ])
        .args([
            "--param",
            "stage.position_gain_per_s",
            "--out",
            by_twin.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(status.status.code(), Some(0), "{status:?}");
    assert_eq!(
        std::fs::read(&by_twin).unwrap(),
        std::fs::read(&fitted).unwrap()
    );
    let bad = Command::new(&twin_bin)
        .args(["fit", "--param", "no.such"])
        .output()
        .unwrap();
    assert_eq!(
        bad.status.code(),
        Some(2),
        "harness fit's usage error comes through"
    );
    // What `harness run --twin-config` reads, and what `twin serve --config` reads.
    let run_cfg = twin::Config::from_file(&fitted).unwrap();
    let serve_cfg: twin::Config = twin::model::config::parse_config_file(&fitted).unwrap();
    assert_eq!(run_cfg, serve_cfg);
    let gain = run_cfg.model.get_path("stage.position_gain_per_s").unwrap();
    assert!(
        matches!(gain, ConfigValue::Number(v) if (v - 15.0).abs() < 1.5),
        "{gain:?}"
    );

    let (code, text) = harness_cmd(&[
        "conform",
        log_s,
        "--scenario",
        scenario_s,
        "--no-record",
        "--twin-config",
        fitted.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{text}");
    let (code, text) = harness_cmd(&[
        "run",
        scenario_s,
        "--no-record",
        "--twin-config",
        fitted.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{text}");
}

#[test]
fn thresholds_come_from_the_scenario_and_the_flags() {
    let sc = scenario::load_str(
        "t.yaml",
        "name: t\ndescription: d\ncarcass: cherry-valley-duck\nsteps:\n  - wait: { for_s: 0.1 }\n\
         conformance:\n  max_lag_ms: 5\n  signals:\n    ServoStatus.Stroke_mm: { rms: 0.05 }\n",
    )
    .unwrap();
    let stroke = harness::scenario::model::ConformSignal::by_name("ServoStatus.Stroke_mm").unwrap();
    let band = sc.conformance.band(&stroke);
    assert_eq!((band.rms, band.p95, band.max), (0.05, 0.5, 1.5));
    assert_eq!(sc.conformance.max_lag, hil_time::DurationNs::from_ms(5));
    let bad = scenario::load_str(
        "t.yaml",
        "name: t\ndescription: d\ncarcass: cherry-valley-duck\nsteps:\n  - wait: { for_s: 0.1 }\n\
         conformance:\n  signals:\n    ServoStatus.Stroke: { rms: 0.05 }\n",
    )
    .unwrap_err();
    let text = format!("{:?}", miette::Report::new(bad));
    assert!(
        text.contains("did you mean `ServoStatus.Stroke_mm`"),
        "{text}"
    );
}

#[test]
fn boards_powered_before_the_log_are_matched_by_a_booted_twin() {
    // A bench's boards are up before the harness starts: the log shows no `Boot`, and the
    // harness's first enable acts at once. The replay boots its twin before the log's
    // first instant (a whole number of 100 ms, the heartbeats' period), so a log of the
    // twin itself powered 1 s before the run, the frames in the same phase, still replays
    // to the bit; a bench's boards have a phase of their own, which costs up to a status
    // period of lag (within the bands).
    assert_replays_to_the_bit("powered", 1_000_000_000);
}

#[test]
fn boards_still_booting_when_the_log_starts_leave_boot_when_the_logs_did() {
    // A `twin serve` started with the run (the vcan tier): the boards were powered 20 ms
    // before the harness's first frame, so they leave `Boot` 20 ms sooner into the log than
    // a twin powered at its start, and the harness's first enables, sent during a fresh
    // twin's boot, reach boards that take them. The replay powers its twin that much
    // before the log's first instant: the log replays to the bit.
    assert_replays_to_the_bit("booting", 20_000_000);
}

#[test]
fn an_mcap_recording_of_a_run_replays_to_the_bit_too() {
    // The harness's own MCAP of an in-process run: the same reader `harness check` uses,
    // the same replay, zero residuals.
    let sc = exercise();
    let job = harness::suite::Job {
        path: exercise_path(),
        scenario: sc.clone(),
    };
    let out = dir("mcap");
    harness::suite::run_in_process(&job, 1, Some(&out), &twin::Config::default()).unwrap();
    let r = conform(&out.join("conform-exercise.mcap"), &sc, &default_twin(&sc));
    assert!(r.passed(), "{}", r.summary());
    assert!(r.signals.iter().all(|s| s.points > 3000 && s.max == 0.0));
    assert!(r.events.matched.iter().all(|m| m.offset_ns() == 0));
}
