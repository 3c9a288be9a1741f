//! The speed of conformance and calibration. Run: `cargo bench -p harness --bench conform`.
//!
//! Bench logs of `tests/conform/exercise-6s.yaml` (6.7 s) from a twin with six parameters
//! perturbed, with 2 LSB of noise, 2 ms latency and ±0.5 ms jitter (three noise seeds:
//! three logs); then conforming one log (budget 0.1 s) and a fit of the six parameters
//! over the three logs (budget 30 s on 2 cores), with the estimates against the truth.

use std::path::PathBuf;
use std::time::Instant;

use harness::conform::{self, fit, synth};
use harness::offline::CheckOptions;
use harness::scenario;
use twin::model::ConfigValue;

const CONFORM_BUDGET_S: f64 = 0.1;
const FIT_BUDGET_S: f64 = 30.0;

/// Six parameters the paper does not give, 20–40 % off their defaults.
const TRUTH: [(&str, f64); 6] = [
    ("servo.position_gain_per_s", 28.0),
    ("gear.position_gain_per_s", 42.0),
    ("stage.position_gain_per_s", 15.0),
    ("joints.spring3_n_mm_per_rad", 13.5),
    ("tendon.stiffness_n_per_mm", 80.0),
    ("servo.torque_per_amp_n_mm", 780.0),
];

fn main() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/conform/exercise-6s.yaml");
    let sc = scenario::load(&path).expect("the bench scenario loads");
    let base = conform::twin_for(&sc, &twin::Config::default()).expect("its twin");
    let model = TRUTH.iter().fold(base.model.clone(), |m, (p, v)| {
        m.with_path(p, ConfigValue::Number(*v))
            .expect("a valid value")
    });
    let truth = twin::Config {
        model,
        ..base.clone()
    };
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("conform-bench");
    std::fs::create_dir_all(&dir).expect("a folder");
    let logs: Vec<PathBuf> = (1..=3)
        .map(|seed| {
            let log = dir.join(format!("bench-{seed}.candump.log"));
            let noise = synth::BenchNoise {
                lsb_std: 2.0,
                latency_ns: 2_000_000,
                jitter_ns: 500_000,
                seed,
                powered_before_ns: 0,
            };
            synth::bench_log(&sc, &truth, &noise, &log).expect("a bench log");
            log
        })
        .collect();
    let options = CheckOptions::default();

    let start = Instant::now();
    let (report, _) = conform::conform_log(&logs[0], &sc, &base, &options, &sc.conformance)
        .expect("the log conforms or not");
    let conform_s = start.elapsed().as_secs_f64();
    println!(
        "conform of a {:.1} s log ({} frames) against the default twin: {:.3} s (budget {CONFORM_BUDGET_S} s): {} {}",
        report.span.as_secs_f64(),
        report.frames,
        conform_s,
        report.label(),
        report.summary()
    );

    let start = Instant::now();
    let runs: Vec<fit::FitRun> = logs
        .iter()
        .map(|l| fit::FitRun::new(harness::offline::read_run(l, &sc, &options).expect("a run")))
        .collect();
    let paths: Vec<String> = TRUTH.iter().map(|(p, _)| (*p).to_owned()).collect();
    let r = fit::fit(&runs, &base, &paths, &sc.conformance, 1).expect("a fit");
    let fit_s = start.elapsed().as_secs_f64();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "fit of {} parameters over {} logs: {fit_s:.1} s on {cores} cores (budget {FIT_BUDGET_S} s), {} replays, weighted RMS {:.3} → {:.3}, {}",
        paths.len(),
        runs.len(),
        r.replays,
        r.rms_before,
        r.rms_after,
        r.termination
    );
    for (e, (_, t)) in r.estimates.iter().zip(TRUTH) {
        println!(
            "  {:<32} {:>9.3} (truth {t:>7.2}, {:+5.1} %), 95 % CI [{:.3}, {:.3}]{}",
            e.path,
            e.value,
            (e.value - t) / t * 100.0,
            e.ci95.0,
            e.ci95.1,
            if e.unexcited { "  NOT EXCITED" } else { "" }
        );
    }
    for &(i, j, rho) in &r.correlated {
        println!(
            "  correlated: {} and {} (ρ = {rho:+.2})",
            paths[i], paths[j]
        );
    }
    let fitted = fit::apply(&twin::Config::default(), &r.estimates).expect("fitted config");
    let fitted = conform::twin_for(&sc, &fitted).expect("its twin");
    let (after, _) =
        conform::conform_log(&logs[0], &sc, &fitted, &options, &sc.conformance).expect("conform");
    println!(
        "conform against the fitted twin: {} {}",
        after.label(),
        after.summary()
    );
}
