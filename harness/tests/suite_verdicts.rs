//! The shipped suite, run in-process: every scenario gets the verdict it was written for,
//! for the stated reason, and a run is reproducible bit for bit from its seed.

use std::path::PathBuf;

use harness::runner::Outcome;
use harness::scenario;
use harness::scenario::model::CheckName;
use harness::suite::{self, Job};

fn jobs() -> Vec<Job> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    scenario::discover(&[root])
        .unwrap()
        .into_iter()
        .map(|path| Job {
            scenario: scenario::load(&path).unwrap(),
            path,
        })
        .collect()
}

/// The shipped scenario called `name`.
fn job(name: &str) -> Job {
    jobs()
        .into_iter()
        .find(|j| j.scenario.name == name)
        .unwrap()
}

/// The shipped scenario `name` with `from` replaced by `to` in its text, as `file`.
/// A scenario written here, as the file `file`.
fn inline(file: &str, text: &str) -> Job {
    Job {
        scenario: scenario::load_str(file, text).unwrap(),
        path: PathBuf::from(file),
    }
}

fn edited(name: &str, from: &str, to: &str, file: &str) -> Job {
    let mut job = job(name);
    let text = job.scenario.text.replace(from, to);
    assert_ne!(text, job.scenario.text, "{from:?} is in {name}");
    job.scenario = scenario::load_str(file, &text).unwrap();
    job
}

#[test]
fn every_shipped_scenario_gets_its_intended_verdict() {
    for job in jobs() {
        let report = suite::run_in_process(
            &job,
            suite::seed_of(&job, 1),
            None,
            &twin::Config::default(),
        )
        .unwrap();
        let name = &job.scenario.name;
        match &job.scenario.expected_failure {
            None => assert_eq!(
                report.outcome,
                Outcome::Passed,
                "{name}: {}",
                report.summary
            ),
            Some(ex) => {
                assert_eq!(
                    report.outcome,
                    Outcome::ExpectedFailure,
                    "{name}: {}",
                    report.summary
                );
                for &check in &ex.checks {
                    if check == CheckName::Step {
                        assert!(report.failed_step().is_some(), "{name}: a step failed");
                        continue;
                    }
                    let failed = report
                        .checks
                        .iter()
                        .find(|c| c.failed() && c.check == check)
                        .expect("the expected check failed");
                    if let Some(sig) = ex.signal {
                        assert_eq!(
                            failed.first.as_ref().unwrap().signal,
                            harness::checks::Quantity::Signal(sig),
                            "{name}"
                        );
                    }
                    // Safety checks abort the run with an E-stop; the grip check and a
                    // failed step do not need to.
                    if matches!(
                        check,
                        CheckName::JointLimits | CheckName::Stroke | CheckName::Interference
                    ) {
                        assert!(
                            report.aborted.is_some(),
                            "{name}: a safety violation aborts the run with an E-stop"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn negative_scenarios_that_do_not_fail_as_stated_are_failures() {
    let cases = [
        // over-rotation with a target inside its own envelope must not pass as "expected".
        (
            edited(
                "over-rotation",
                "theta1_deg: 80",
                "theta1_deg: 50",
                "tame.yaml",
            ),
            Outcome::UnexpectedPass,
        ),
        // over-stroke expects the stroke check; tighter joint limits make it fail there first.
        (
            edited(
                "over-stroke",
                "  stroke: { max_mm: 8.0 }",
                "  stroke: { max_mm: 8.0 }\n  joint_limits:\n    middle: { theta3_deg: [-10, 0] }",
                "wrong.yaml",
            ),
            Outcome::WrongFailure,
        ),
    ];
    for (job, outcome) in cases {
        let report = suite::run_in_process(&job, 1, None, &twin::Config::default()).unwrap();
        assert_eq!(report.outcome, outcome, "{}", report.summary);
    }
}

#[test]
fn the_same_seed_gives_byte_identical_recordings() {
    let job = job("full-cycle");
    let dir = |n: &str| {
        std::env::temp_dir().join(format!(
            "effector-hil-determinism-{}-{n}",
            std::process::id()
        ))
    };
    for n in ["a", "b"] {
        let _ = std::fs::remove_dir_all(dir(n));
        suite::run_in_process(&job, 5, Some(&dir(n)), &twin::Config::default()).unwrap();
    }
    for ext in ["candump.log", "mcap"] {
        let a = std::fs::read(dir("a").join(format!("full-cycle.{ext}"))).unwrap();
        let b = std::fs::read(dir("b").join(format!("full-cycle.{ext}"))).unwrap();
        assert!(!a.is_empty());
        assert!(a == b, "{ext} differs between two runs with seed 5");
    }
    for n in ["a", "b"] {
        let _ = std::fs::remove_dir_all(dir(n));
    }
}

#[test]
fn offline_checks_of_a_recording_agree_with_the_live_run() {
    let dir = std::env::temp_dir().join(format!("effector-hil-offline-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for job in jobs() {
        let name = job.scenario.name.clone();
        let live = suite::run_in_process(&job, 1, Some(&dir), &twin::Config::default()).unwrap();
        // An MCAP has the step timeline; a candump log only suits scenarios without
        // step-level check overrides.
        let overrides = job
            .scenario
            .steps
            .iter()
            .any(|s| s.checks != job.scenario.checks);
        let logs: &[&str] = if overrides {
            &["mcap"]
        } else {
            &["mcap", "candump.log"]
        };
        for ext in logs {
            let log = dir.join(format!("{name}.{ext}"));
            let offline =
                harness::offline::check_log(&log, &job.scenario, &Default::default()).unwrap();
            assert!(offline.shortfalls.is_empty(), "{name}.{ext}");
            assert!(
                offline.overrides_skipped.is_empty() || !overrides,
                "{name}.{ext}"
            );
            for c in live.checks.iter().filter(|c| c.enabled && !c.truth) {
                let o = offline
                    .checks
                    .iter()
                    .find(|o| o.check == c.check && !o.truth)
                    .unwrap();
                assert_eq!(
                    o.failed(),
                    c.failed(),
                    "{name}.{ext} {}: live {:?} offline {:?}",
                    c.check.name(),
                    c.first,
                    o.first
                );
                if let (Some(a), Some(b)) = (&c.first, &o.first) {
                    assert_eq!(a.signal, b.signal, "{name}.{ext}");
                }
            }
            // The scenario's outcome on the log is the run's on its bus checks (the
            // ground truth is not in a log).
            let bus: Vec<_> = live.checks.iter().filter(|c| !c.truth).cloned().collect();
            assert_eq!(
                offline.outcome(&job.scenario).0,
                harness::runner::checks_outcome(&job.scenario, &bus).0,
                "{name}.{ext}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The in-process twin seen as a bench: same frames, but real boards could be listening,
/// as on a SocketCAN interface that is not vcan.
struct AsBench(transport::inprocess::InProcessBus);

impl transport::Transport for AsBench {
    fn now(&self) -> hil_time::TimeNs {
        self.0.now()
    }
    fn send(&mut self, f: &can_protocol::CanFrame) -> Result<(), transport::TransportError> {
        self.0.send(f)
    }
    fn advance(
        &mut self,
        until: hil_time::TimeNs,
        rx: &mut Vec<transport::TimedFrame>,
    ) -> Result<(), transport::TransportError> {
        self.0.advance(until, rx)
    }
    fn is_bench(&self) -> bool {
        true
    }
    fn stats(&self) -> transport::BusStats {
        self.0.stats()
    }
    fn describe(&self) -> String {
        "bench".into()
    }
    fn inject(
        &mut self,
        change: &twin::injection::FaultChange,
    ) -> Result<(), transport::TransportError> {
        self.0.inject(change)
    }
}

#[derive(Default)]
struct SentGearTargets(Vec<f64>);

impl harness::runner::Sink for SentGearTargets {
    fn frame(&mut self, f: &transport::TimedFrame) {
        if f.dir == transport::Direction::Tx
            && let Ok(d) = can_protocol::decode(&f.frame)
            && let Some(v) = d.message.signal("TargetAngle_deg")
        {
            self.0.push(v);
        }
    }
}

#[test]
fn on_a_real_bus_a_target_outside_the_envelope_is_refused_before_it_is_sent() {
    let job = job("over-rotation");
    let twin = twin::Twin::new(twin::Config::default(), 1);
    let mut bus = AsBench(transport::inprocess::InProcessBus::new(
        twin,
        hil_time::DurationNs::from_ms(1),
    ));
    let mut sent = SentGearTargets::default();
    let report = harness::runner::run(&job.scenario, 1, &mut bus, &mut sent).unwrap();
    let step = report.steps.iter().find(|s| s.kind == "rotate").unwrap();
    let why = step.failure.as_deref().unwrap_or_default();
    assert!(why.starts_with("refused before sending"), "{why}");
    assert!(
        !sent.0.is_empty(),
        "gear commands were sent (holding position)"
    );
    assert!(
        sent.0.iter().all(|v| v.abs() < 1.0),
        "no command towards 80° went out: {:?}",
        sent.0.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    );
    assert!(report.aborted.is_some());
}

/// A recorder that fails (panics) half a second into the run.
struct PanicsLater(u32);

impl harness::runner::Sink for PanicsLater {
    fn frame(&mut self, _: &transport::TimedFrame) {
        self.0 += 1;
        assert!(self.0 < 600, "recorder bug (on purpose)");
    }
}

#[test]
fn a_panic_during_a_run_still_sends_the_emergency_stop() {
    let job = job("full-cycle");
    let twin = twin::Twin::new(twin::Config::default(), 1);
    let mut bus = transport::inprocess::InProcessBus::new(twin, hil_time::DurationNs::from_ms(1));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        harness::runner::run(&job.scenario, 1, &mut bus, &mut PanicsLater(0))
    }));
    assert!(result.is_err(), "the panic propagates");
    let twin = bus.twin();
    for b in [
        twin::boards::BoardId::Servo,
        twin::boards::BoardId::Gear,
        twin::boards::BoardId::Stage,
    ] {
        assert_eq!(
            twin.drive_state(b),
            Some(can_protocol::vocab::BoardState::EStop),
            "{b:?}"
        );
    }
}

#[test]
fn trace_comparison_accepts_a_rerun_and_rejects_another_scenario() {
    let dir = |n: &str| {
        std::env::temp_dir().join(format!("effector-hil-traces-{}-{n}", std::process::id()))
    };
    let all = jobs();
    let pick = |name: &str| all.iter().find(|j| j.scenario.name == name).unwrap();
    for (n, name) in [("a", "full-cycle"), ("b", "full-cycle"), ("b", "grasp")] {
        suite::run_in_process(pick(name), 1, Some(&dir(n)), &twin::Config::default()).unwrap();
    }
    let tol = harness::traces::TraceTolerance {
        angle_deg: 2.0,
        stroke_mm: 0.25,
        time_ms: 40.0,
    };
    let compare = |a: &str, b: &str| {
        harness::traces::compare_recordings(&dir("a").join(a), &dir("b").join(b), tol, false)
    };
    let same = compare("full-cycle.mcap", "full-cycle.mcap");
    assert!(
        same.as_ref()
            .is_ok_and(|a| a.samples > 1000 && a.incomplete.is_empty()),
        "{same:?}"
    );
    let other = compare("full-cycle.mcap", "grasp.mcap");
    assert!(
        other.as_ref().is_err_and(|e| {
            let e = e.to_string();
            e.contains("`full-cycle`") && e.contains("`grasp`")
        }),
        "a different scenario's traces must not agree: {other:?}"
    );
    for n in ["a", "b"] {
        let _ = std::fs::remove_dir_all(dir(n));
    }
}

/// Every servo command the harness sent: (target stroke, speed limit).
#[derive(Default)]
struct SentServo(Vec<(f64, f64)>);

impl harness::runner::Sink for SentServo {
    fn frame(&mut self, f: &transport::TimedFrame) {
        if f.dir == transport::Direction::Tx
            && let Ok(d) = can_protocol::decode(&f.frame)
            && let (Some(t), Some(v)) = (
                d.message.signal("TargetStroke_mm"),
                d.message.signal("SpeedLimit_mm_s"),
            )
        {
            self.0.push((t, v));
        }
    }
}

#[test]
fn the_targets_on_the_bus_are_the_scenarios_not_truncated_or_clamped() {
    // grasp.yaml reels to 2.1 mm at 35 mm/s, then to 7.5 mm at 15 mm/s: those numbers go
    // out as written (the DBC's step is 0.001 mm and 0.01 mm/s; a truncating encoder would
    // send 7.499).
    let job = job("grasp");
    let twin = twin::Twin::new(twin::Config::default(), 1);
    let mut bus = transport::inprocess::InProcessBus::new(twin, hil_time::DurationNs::from_ms(1));
    let mut sent = SentServo::default();
    harness::runner::run_twin(&job.scenario, 1, &mut bus, &mut sent).unwrap();
    for (stroke, speed) in [(2.1, 35.0), (7.5, 15.0)] {
        assert!(
            sent.0.iter().any(|&(t, v)| t == stroke && v == speed),
            "no ServoCommand for {stroke} mm at {speed} mm/s; the first: {:?}",
            &sent.0[..sent.0.len().min(20)]
        );
    }
}

/// The grasp negatives fail on the grip check for their stated reasons, and the shipped full
/// cycle takes the viscera out (the grip check's defaults are 1 N, 15 N, 10 mm).
#[test]
fn grasp_scenarios_fail_for_their_stated_reasons() {
    let run =
        |name: &str| suite::run_in_process(&job(name), 1, None, &twin::Config::default()).unwrap();
    // The grip check on the bus's knuckle force sensors, and on the twin's truth.
    let grip = |r: &harness::runner::ScenarioReport, truth: bool| {
        r.checks
            .iter()
            .find(|c| c.check == CheckName::Grip && c.truth == truth)
            .cloned()
            .unwrap()
    };
    for truth in [false, true] {
        let v = grip(&run("crushing-grasp"), truth).first.unwrap();
        assert!(v.value > 15.0, "crushed above the 15 N default: {v}");
        let slack = job("slack-drops-viscera");
        let min_hold = slack.scenario.checks.grip.min_hold_n;
        let v = grip(
            &suite::run_in_process(&slack, 1, None, &twin::Config::default()).unwrap(),
            truth,
        )
        .first
        .unwrap();
        assert!(v.value < min_hold, "dropped below its {min_hold} N: {v}");
        let weak = run("weak-grip-slips");
        assert!(
            grip(&weak, truth).failed(),
            "a 4 N grip does not take the viscera out at 120 mm/s"
        );
        // It slips on the way out: the first violation is inside the retraction.
        let retract = weak
            .steps
            .iter()
            .find(|s| s.kind == "retract")
            .expect("a retract step");
        let at = grip(&weak, truth).first.unwrap().t_ns;
        assert!(
            retract.start.0 <= at && at <= retract.end.0,
            "{at} outside the retraction {:?}..{:?}",
            retract.start,
            retract.end
        );
    }
    let empty = run("empty-cavity");
    assert_eq!(empty.outcome, Outcome::ExpectedFailure, "{}", empty.summary);
    assert_eq!(empty.failed_step().unwrap().kind, "grasp");
    let full = run("full-cycle");
    assert_eq!(full.outcome, Outcome::Passed, "{}", full.summary);
    for truth in [false, true] {
        let g = grip(&full, truth);
        assert!(
            g.enabled && g.not_evaluated.is_none() && !g.failed(),
            "{g:?}"
        );
    }
}

/// Without the twin's ground truth the grip check cannot see the grasp: it is reported as
/// not evaluated, never as passed.
#[test]
fn the_grip_check_without_ground_truth_is_not_evaluated() {
    use harness::checks::Monitor;
    use harness::observe::Observed;
    use hil_time::{DurationNs, TimeNs};
    let checks = job("full-cycle").scenario.checks;
    let mut m = Monitor::new(DurationNs::from_ms(200));
    m.on_sample(TimeNs(1_000_000), &Observed::default(), None, &checks);
    let (out, _) = m.finish(TimeNs(2_000_000), &checks, 0);
    let g = out.iter().find(|c| c.check == CheckName::Grip).unwrap();
    assert!(!g.enabled && !g.failed());
    assert!(g.not_evaluated.is_some());
}

/// The shipped cycle extracts the viscera: held from the grasp through the retraction, the
/// pack's top out past the vent plane before the hand lets go, and the connective tissue torn
/// (the twin's ground truth, which the steps cannot use: they run on benches too).
#[test]
fn the_full_cycle_pulls_the_viscera_out_through_the_vent() {
    use harness::observe::Observed;
    use harness::runner::{self, Judged, Sink};
    use hil_time::{DurationNs, TimeNs};
    use transport::inprocess::InProcessBus;

    #[derive(Default)]
    struct Grasp {
        /// (time, viscera depth, held) per sample.
        samples: Vec<(TimeNs, f64, bool)>,
        /// When the release step started.
        release: Option<TimeNs>,
    }
    impl Sink for Grasp {
        fn sample(&mut self, t: TimeNs, m: &Observed) {
            self.samples
                .push((t, m.grasp.viscera_depth_mm, m.grasp.held));
        }
        fn verdict(&mut self, _t: TimeNs, judged: Judged<'_>) {
            if let Judged::Step(s) = judged
                && s.kind == "release"
                && self.release.is_none_or(|r| s.start > r)
            {
                self.release = Some(s.start);
            }
        }
    }
    let full = job("full-cycle");
    let twin = twin::Twin::new(
        twin::Config {
            model: full.scenario.carcass.twin_config(),
            ..twin::Config::default()
        },
        1,
    );
    let mut bus = InProcessBus::new(twin, DurationNs::from_ms(1));
    let mut seen = Grasp::default();
    let report = runner::run_twin(&full.scenario, 1, &mut bus, &mut seen).unwrap();
    assert_eq!(report.outcome, Outcome::Passed, "{}", report.summary);
    let top0 = twin::model::TwinConfig::default()
        .carcass
        .vent_to_viscera_top_mm;
    // The last release is the one outside; the grasp's hold began before the retraction.
    let release = seen.release.expect("a release step");
    let first_held = seen
        .samples
        .iter()
        .find(|s| s.2)
        .map(|s| s.0)
        .expect("held at some point");
    let before: Vec<_> = seen
        .samples
        .iter()
        .filter(|s| s.0 >= first_held && s.0 < release)
        .collect();
    let held = before.iter().filter(|s| s.2).count();
    assert!(
        held as f64 >= 0.99 * before.len() as f64,
        "held in {held} of {} samples between the grasp and the release",
        before.len()
    );
    let out_at_release = seen
        .samples
        .iter()
        .rfind(|s| s.0 <= release)
        .map(|s| s.1)
        .unwrap();
    assert!(
        out_at_release < 0.0 && out_at_release < top0 - 150.0,
        "the pack's top at {out_at_release} mm when the hand let go (rest {top0} mm)"
    );
    assert!(
        !bus.twin().plant().state().grasp.attached,
        "tissue not torn"
    );
}

/// `job` run in-process with seed 1.
fn run(job: &Job) -> harness::runner::ScenarioReport {
    suite::run_in_process(job, 1, None, &twin::Config::default()).unwrap()
}

#[test]
fn a_cleared_stall_needs_both_the_clear_and_the_boards_reset() {
    let report = run(&job("stall-cleared"));
    assert_eq!(report.outcome, Outcome::Passed, "{}", report.summary);
    let kinds: Vec<&str> = report.steps.iter().map(|s| s.kind).collect();
    let clear = kinds.iter().position(|k| *k == "clear_fault").unwrap();
    assert_eq!(kinds[clear - 3..clear], ["inject", "expect_fault", "hold"]);
    // Without the clear the roller stays jammed, and holds the fingers closed.
    let jammed = edited(
        "stall-cleared",
        "  - clear_fault: { fault: servo_stall }\n",
        "  - wait: { for_s: 0.1 }\n",
        "jammed.yaml",
    );
    // Without the reset the board keeps the Stall it latched: the servo stays off.
    let latched = edited(
        "stall-cleared",
        "  - enable: { name: reset }\n",
        "",
        "latched.yaml",
    );
    for (job, why) in [(jammed, "middle.theta2_deg"), (latched, "stroke at")] {
        let report = run(&job);
        assert_eq!(report.outcome, Outcome::Failed, "{}", report.summary);
        let step = report.failed_step().expect("a step failed");
        let failure = step.failure.as_deref().unwrap_or_default();
        assert!(failure.contains(why), "{}: {failure}", job.path.display());
    }
}

/// A board that went silent after reporting Enabled does not pass an `enable` on its last
/// (stale) status: the step waits for a status reported after it began, and fails naming
/// the board that sent none.
#[test]
fn an_enable_is_not_passed_by_a_silent_boards_last_status() {
    let text = "name: gear-gone\n\
        description: The gear board falls silent while enabled; a second enable cannot be passed by its last status.\n\
        carcass: cherry-valley-duck\n\
        timeout_s: 5\n\
        steps:\n  - enable: {}\n  - inject: { fault: board_silent, board: gear }\n\
        \x20 - enable: { within_s: 0.3 }\n";
    let job = inline("gear-gone.yaml", text);
    let report = run(&job);
    assert_eq!(report.outcome, Outcome::Failed, "{}", report.summary);
    let step = report.failed_step().expect("a step failed");
    assert_eq!((step.kind, step.index), ("enable", 2), "{step:?}");
    let failure = step.failure.as_deref().unwrap_or_default();
    assert!(
        failure.contains("no status from gear since the step began")
            && failure.contains("gear=enabled"),
        "{failure}"
    );
}

/// Nor is a motion: a rotation to where a silent gear board last said it was does not
/// arrive on that (stale) status.
#[test]
fn a_motion_does_not_arrive_on_a_silent_boards_last_status() {
    let text = "name: gear-gone-rotate\n\
        description: The gear board falls silent at rest; a rotation to where it last reported cannot pass on that report.\n\
        carcass: cherry-valley-duck\n\
        timeout_s: 5\n\
        steps:\n  - enable: {}\n  - inject: { fault: board_silent, board: gear }\n\
        \x20 - rotate: { theta1_deg: 0, speed_deg_s: 90, within_s: 0.3 }\n";
    let job = inline("gear-gone-rotate.yaml", text);
    let report = run(&job);
    assert_eq!(report.outcome, Outcome::Failed, "{}", report.summary);
    let step = report.failed_step().expect("a step failed");
    assert_eq!((step.kind, step.index), ("rotate", 2), "{step:?}");
    let failure = step.failure.as_deref().unwrap_or_default();
    assert!(
        failure.contains("no status from the drive since the step began"),
        "{failure}"
    );
    // With the board speaking, the same rotation (already there) passes.
    let alive = text.replace("  - inject: { fault: board_silent, board: gear }\n", "");
    let job = inline("gear-rotate.yaml", &alive);
    let report = run(&job);
    assert_eq!(report.outcome, Outcome::Passed, "{}", report.summary);
}

#[test]
fn a_cleared_heartbeat_stop_resumes_the_heartbeat_and_enable_recovers() {
    let text = "name: heartbeat-back\n\
        description: The heartbeat stops, every drive trips its watchdog, the heartbeat resumes and an enable recovers them.\n\
        carcass: cherry-valley-duck\n\
        timeout_s: 10\n\
        steps:\n  - enable: {}\n  - inject: { fault: heartbeat_stop }\n\
        \x20 - expect_fault: { board: servo, code: Watchdog, within_s: 0.5 }\n\
        \x20 - expect_fault: { board: gear, code: Watchdog, within_s: 0.5 }\n\
        \x20 - expect_fault: { board: stage, code: Watchdog, within_s: 0.5 }\n\
        \x20 - clear_fault: { fault: heartbeat_stop }\n\
        \x20 - wait: { for_s: 0.05 }\n\
        \x20 - enable: {}\n\
        \x20 - rotate: { theta1_deg: 30, speed_deg_s: 90, within_s: 2 }\n";
    let job = |text: &str| inline("heartbeat-back.yaml", text);
    let report = run(&job(text));
    assert_eq!(report.outcome, Outcome::Passed, "{}", report.summary);
    // Without the `wait`, the enable begins in the tick the fault events arrive, when each
    // board's last status still says Enabled: it must wait for a status reported after it
    // began (which says Fault), reset, and enable — not take the stale one and leave the
    // drives faulted for the rotation.
    let report = run(&job(&text.replace("  - wait: { for_s: 0.05 }\n", "")));
    assert_eq!(report.outcome, Outcome::Passed, "{}", report.summary);
    // Without the clear, no board enables without its master.
    let report = run(&job(
        &text.replace("  - clear_fault: { fault: heartbeat_stop }\n", "")
    ));
    assert_eq!(report.outcome, Outcome::Failed, "{}", report.summary);
    assert_eq!(report.failed_step().map(|s| s.kind), Some("enable"));
}
