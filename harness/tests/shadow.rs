//! Shadow runs without CAN: the real-time run path (`bus::run_maybe_shadowed` on a
//! `Watched` transport, as `--bus` runs it) against the in-process bus as "the boards",
//! whose twin has secretly perturbed parameters; the shadow twin beside it has the defaults
//! (or the truth).

use std::path::PathBuf;
use std::time::Duration;

use harness::bus::{self, ShadowOptions, Watched};
use harness::runner::{Outcome, Sink};
use harness::scenario;
use harness::suite::Job;
use hil_time::DurationNs;
use transport::inprocess::InProcessBus;
use transport::{Direction, TimedFrame};
use twin::model::ConfigValue;

fn exercise() -> Job {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/conform/exercise.yaml");
    Job {
        scenario: scenario::load(&path).unwrap(),
        path,
    }
}

/// The joint-3 spring 35 % stiffer and the stage's loop 25 % slower than the defaults.
fn boards_config() -> twin::Config {
    let model = twin::model::TwinConfig::default()
        .with_path("joints.spring3_n_mm_per_rad", ConfigValue::Number(13.5))
        .and_then(|m| m.with_path("stage.position_gain_per_s", ConfigValue::Number(15.0)))
        .unwrap();
    twin::Config {
        model,
        ..twin::Config::default()
    }
}

#[derive(Default)]
struct Seen {
    estops: usize,
    predicted: usize,
    measured: usize,
}

impl Sink for Seen {
    fn frame(&mut self, f: &TimedFrame) {
        match f.dir {
            Direction::Tx if f.frame.raw_id() == 0x001 => self.estops += 1,
            Direction::Rx => self.measured += 1,
            Direction::Tx => {}
        }
    }
    fn predicted(&mut self, _f: &TimedFrame) {
        self.predicted += 1;
    }
}

fn run(shadow_base: twin::Config, abort: bool) -> (harness::runner::ScenarioReport, Seen) {
    let job = exercise();
    let cfg = harness::conform::twin_for(&job.scenario, &boards_config()).unwrap();
    let boards = InProcessBus::new(twin::Twin::new(cfg, 1), DurationNs::from_ms(1));
    let mut target = Watched::new(boards, Duration::from_millis(200));
    let opts = ShadowOptions {
        base: shadow_base,
        abort,
    };
    let mut seen = Seen::default();
    let report = bus::run_maybe_shadowed(&job, 1, &mut target, Some(&opts), &mut seen).unwrap();
    (report, seen)
}

#[test]
fn a_shadow_of_other_parameters_diverges_and_the_run_fails() {
    let (report, seen) = run(twin::Config::default(), false);
    let line = report.shadow.clone().unwrap();
    assert_eq!(report.outcome, Outcome::Failed, "{line}");
    assert!(line.contains("diverged"), "{line}");
    assert!(report.aborted.is_none(), "{:?}", report.aborted);
    // The twin's predictions were recorded beside the measurements: one frame for each of
    // the boards' (the same messages at the same periods) over the live part of the run,
    // which is all but the 50 ms wind-down (1.5 % of this 3.4 s run).
    let (p, m) = (seen.predicted as f64, seen.measured as f64);
    assert!(p > 0.97 * m && p <= m, "{p} predicted, {m} measured");
}

#[test]
fn a_shadow_of_the_boards_own_parameters_agrees() {
    let (report, _) = run(boards_config(), false);
    let line = report.shadow.clone().unwrap();
    assert_eq!(report.outcome, Outcome::Passed, "{line}");
    assert!(line.starts_with("shadow: PASS"), "{line}");
}

#[test]
fn shadow_abort_stops_with_the_emergency_stop_at_the_first_divergence() {
    let (full, _) = run(twin::Config::default(), false);
    let (report, seen) = run(twin::Config::default(), true);
    let why = report.aborted.clone().unwrap_or_default();
    assert!(why.starts_with("the shadow twin diverged: at "), "{why}");
    assert_eq!(report.outcome, Outcome::Failed);
    // The abort path: the E-stop at once and repeated through the wind-down.
    assert!(seen.estops >= 10, "{} E-stops", seen.estops);
    assert!(report.sim < full.sim, "{} vs {}", report.sim, full.sim);
}
