//! Conformance and calibration without hardware (scratch).

use std::path::{Path, PathBuf};

use harness::conform::{self, fit, synth};
use harness::offline::CheckOptions;
use harness::scenario;
use twin::model::ConfigValue;

fn exercise() -> scenario::Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/conform/exercise.yaml");
    scenario::load(&path).unwrap()
}

fn perturbed(base: &twin::Config, set: &[(&str, f64)]) -> twin::Config {
    let mut model = base.model.clone();
    for (p, v) in set {
        model = model.with_path(p, ConfigValue::Number(*v)).unwrap();
    }
    twin::Config {
        model,
        ..base.clone()
    }
}

#[test]
fn scratch() {
    let sc = exercise();
    let base = conform::twin_for(&sc, &twin::Config::default()).unwrap();
    let truth = perturbed(
        &base,
        &[
            ("servo.position_gain_per_s", 28.0),
            ("gear.position_gain_per_s", 42.0),
            ("stage.position_gain_per_s", 14.0),
            ("stage.force_per_amp_n", 150.0),
            ("servo.friction_n_mm_s_per_rad", 3.0),
            ("joints.spring2_n_mm_per_rad", 14.0),
        ],
    );
    let dir = std::env::temp_dir().join("conform-scratch");
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("bench.log");
    let noise = synth::BenchNoise {
        lsb_std: 2.0,
        latency_ns: 2_000_000,
        jitter_ns: 500_000,
        seed: 7,
    };
    let t = std::time::Instant::now();
    synth::bench_log(&sc, &truth, &noise, &log).unwrap();
    eprintln!("log in {:?}", t.elapsed());
    let t = std::time::Instant::now();
    let (rep, _) =
        conform::conform_log(&log, &sc, &base, &CheckOptions::default(), &sc.conformance).unwrap();
    eprintln!(
        "conform default in {:?}: {} {}",
        t.elapsed(),
        rep.label(),
        rep.summary()
    );
    for s in &rep.signals {
        eprintln!("  {} {}", s.signal.name(), conform::output::line(s));
    }
    let (rep, _) =
        conform::conform_log(&log, &sc, &truth, &CheckOptions::default(), &sc.conformance).unwrap();
    eprintln!("conform truth: {} {}", rep.label(), rep.summary());
    for s in &rep.signals {
        eprintln!("  {} {}", s.signal.name(), conform::output::line(s));
    }
    let run = harness::offline::read_run(&log, &sc, &CheckOptions::default()).unwrap();
    let runs = vec![fit::FitRun::new(run)];
    let paths: Vec<String> = [
        "servo.position_gain_per_s",
        "gear.position_gain_per_s",
        "stage.position_gain_per_s",
        "stage.force_per_amp_n",
        "servo.friction_n_mm_s_per_rad",
        "joints.spring2_n_mm_per_rad",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let t = std::time::Instant::now();
    let r = fit::fit(&runs, &base, &paths, &sc.conformance, 1).unwrap();
    eprintln!(
        "fit in {:?}: {} replays, rms {} -> {}, {}",
        t.elapsed(),
        r.replays,
        r.rms_before,
        r.rms_after,
        r.termination
    );
    for e in &r.estimates {
        eprintln!("  {e:?}");
    }
    let _ = Path::new("");
}

#[test]
fn scratch_one_at_a_time() {
    let sc = exercise();
    let base = conform::twin_for(&sc, &twin::Config::default()).unwrap();
    let dir = std::env::temp_dir().join("conform-scratch");
    std::fs::create_dir_all(&dir).unwrap();
    let noise = synth::BenchNoise {
        lsb_std: 2.0,
        latency_ns: 2_000_000,
        jitter_ns: 500_000,
        seed: 7,
    };
    for p in [
        "servo.position_gain_per_s",
        "gear.position_gain_per_s",
        "stage.position_gain_per_s",
        "joints.spring2_n_mm_per_rad",
        "joints.spring3_n_mm_per_rad",
        "joints.damping2_n_mm_s_per_rad",
        "servo.friction_n_mm_s_per_rad",
        "tendon.stiffness_n_per_mm",
        "gear.motor_torque_per_amp_n_mm",
        "servo.torque_per_amp_n_mm",
        "stage.mass_kg",
        "servo.speed_gain_n_mm_s_per_rad",
    ] {
        let v0 = match base.model.get_path(p).unwrap() {
            ConfigValue::Number(v) => v,
            _ => panic!(),
        };
        let truth = perturbed(&base, &[(p, v0 * 1.4)]);
        let log = dir.join(format!("{p}.log"));
        synth::bench_log(&sc, &truth, &noise, &log).unwrap();
        let run = harness::offline::read_run(&log, &sc, &CheckOptions::default()).unwrap();
        let runs = vec![fit::FitRun::new(run)];
        let r = fit::fit(&runs, &base, &[p.to_string()], &sc.conformance, 1).unwrap();
        let e = &r.estimates[0];
        eprintln!(
            "{p}: truth {:.3} got {:.3} [{:.3}, {:.3}] rms {:.3}->{:.3} {} replays {}",
            v0 * 1.4,
            e.value,
            e.ci95.0,
            e.ci95.1,
            r.rms_before,
            r.rms_after,
            r.termination,
            r.replays
        );
    }
}
