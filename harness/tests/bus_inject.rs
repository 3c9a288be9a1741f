//! Fault injection through the `Transport` trait, as on a bus: a target without a twin
//! fails the `inject` step with why; a twin behind a control channel (the JSON lines
//! `twin serve --control-stdin` reads, injections and clears) gives the in-process verdict.

use std::io::Write;
use std::path::PathBuf;
use std::sync::mpsc;
use std::sync::{Arc, Mutex};

use can_protocol::CanFrame;
use harness::runner::{self, NullSink, Outcome};
use harness::scenario;
use harness::suite::{self, Job};
use hil_time::{DurationNs, TimeNs};
use transport::control::ControlSink;
use transport::inprocess::InProcessBus;
use transport::{BusStats, TimedFrame, Transport, TransportError};

fn tendon_break() -> Job {
    shipped("tendon-break")
}

/// The shipped fault scenario `scenarios/negative/{name}.yaml`.
fn shipped(name: &str) -> Job {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/negative")
        .join(format!("{name}.yaml"));
    Job {
        scenario: scenario::load(&path).unwrap(),
        path,
    }
}

/// The in-process twin behind a bus transport: frames reach it, but injections only through
/// `control`, the way `SocketCanBus` sends them. The twin's end of the channel is read at the
/// start of every advance, as `twin serve` reads its channel at the start of every tick.
struct BehindControl {
    bus: InProcessBus,
    control: ControlSink,
    wire: Arc<Mutex<Vec<u8>>>,
    lines: usize,
}

#[derive(Clone)]
struct Wire(Arc<Mutex<Vec<u8>>>);

impl Write for Wire {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl BehindControl {
    fn new(control: bool) -> Self {
        let wire = Arc::new(Mutex::new(Vec::new()));
        Self {
            bus: InProcessBus::new(
                twin::Twin::new(twin::Config::default(), 1),
                DurationNs::from_ms(1),
            ),
            control: if control {
                ControlSink::new(Box::new(Wire(Arc::clone(&wire))))
            } else {
                ControlSink::default()
            },
            wire,
            lines: 0,
        }
    }
}

impl Transport for BehindControl {
    fn now(&self) -> TimeNs {
        self.bus.now()
    }
    fn send(&mut self, f: &CanFrame) -> Result<(), TransportError> {
        self.bus.send(f)
    }
    fn advance(&mut self, until: TimeNs, rx: &mut Vec<TimedFrame>) -> Result<(), TransportError> {
        let bytes = std::mem::take(&mut *self.wire.lock().unwrap());
        let (tx, injections) = mpsc::channel();
        let mut errors = Vec::new();
        self.lines += twin::injection::read_control(&bytes[..], &tx, &mut errors);
        assert!(errors.is_empty(), "{}", String::from_utf8_lossy(&errors));
        for i in injections.try_iter() {
            self.bus.inject(&i)?;
        }
        self.bus.advance(until, rx)
    }
    fn stats(&self) -> BusStats {
        self.bus.stats()
    }
    fn describe(&self) -> String {
        "can0".into()
    }
    fn inject(&mut self, change: &twin::injection::FaultChange) -> Result<(), TransportError> {
        self.control.inject(change, "can0")
    }
}

#[test]
fn without_a_twin_the_inject_step_fails_and_says_why() {
    let job = tendon_break();
    let mut bus = BehindControl::new(false);
    let report = runner::run(&job.scenario, 1, &mut bus, &mut NullSink).unwrap();
    assert_eq!(report.outcome, Outcome::Failed, "{}", report.summary);
    let step = report
        .steps
        .iter()
        .find(|s| s.failure.is_some())
        .expect("a failed step");
    assert_eq!(step.kind, "inject");
    let why = step.failure.as_deref().unwrap();
    assert!(
        why.contains("fault injection on can0 needs a twin")
            && why.contains("real boards cannot be told to fail")
            && why.contains("--spawn-twin"),
        "{why}"
    );
    assert_eq!(
        bus.bus.twin().plant().faults().tendon_broken,
        [false; 3],
        "nothing reached the twin"
    );
}

#[test]
fn through_a_control_channel_the_verdict_is_the_in_process_one() {
    let job = tendon_break();
    let seed = suite::seed_of(&job, 1);
    let reference = suite::run_in_process(&job, seed, None, &twin::Config::default()).unwrap();
    assert_eq!(reference.outcome, Outcome::Passed, "{}", reference.summary);
    let mut bus = BehindControl::new(true);
    let report = runner::run(&job.scenario, seed, &mut bus, &mut NullSink).unwrap();
    assert_eq!(bus.lines, 1, "one injection, one line");
    assert_eq!(bus.bus.twin().plant().faults().tendon_broken, [true; 3]);
    assert_eq!(report.outcome, reference.outcome, "{}", report.summary);
    assert_eq!(report.summary, reference.summary);
    let kinds = |r: &runner::ScenarioReport| r.steps.iter().map(|s| s.kind).collect::<Vec<_>>();
    assert_eq!(kinds(&report), kinds(&reference));
}

#[test]
fn a_clear_through_a_control_channel_gives_the_in_process_verdict() {
    let job = shipped("stall-cleared");
    let seed = suite::seed_of(&job, 1);
    let reference = suite::run_in_process(&job, seed, None, &twin::Config::default()).unwrap();
    assert_eq!(reference.outcome, Outcome::Passed, "{}", reference.summary);
    let mut bus = BehindControl::new(true);
    let report = runner::run(&job.scenario, seed, &mut bus, &mut NullSink).unwrap();
    assert_eq!(bus.lines, 2, "one injection and its clear, one line each");
    assert!(!bus.bus.twin().plant().faults().servo_stall, "cleared");
    assert_eq!(report.outcome, reference.outcome, "{}", report.summary);
    assert_eq!(report.summary, reference.summary);
}
