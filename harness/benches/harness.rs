//! The harness's speed figures. Run: `cargo bench -p harness --bench harness`.
//!
//! Prints: the full-cycle scenario's real-time factor (recording off and on), the whole
//! shipped suite's wall time through the CLI, and frames decoded and checked per second.

use std::path::PathBuf;
use std::time::Instant;

use can_protocol::{CanFrame, decode};
use harness::checks::CheckOutcome;
use harness::frame_path::FramePath;
use harness::observe::Observed;
use harness::record::Recorder;
use harness::runner::{self, Judged, Sink, StepReport};
use harness::scenario;
use harness::suite::{self, Job};
use hil_time::{DurationNs, TimeNs};
use transport::inprocess::InProcessBus;
use transport::{Direction, TimedFrame};

fn scenarios_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios")
}

fn job(name: &str) -> Job {
    let path = scenarios_dir().join(name);
    Job {
        scenario: scenario::load(&path).expect("shipped scenario loads"),
        path,
    }
}

/// Runs `f` `n` times: (fastest, median) wall time in seconds, and the last result. The
/// fastest is what the code can do; the median shows what a busy machine makes of it.
fn timed<T>(n: usize, mut f: impl FnMut() -> T) -> (f64, f64, T) {
    let mut times = Vec::with_capacity(n);
    let mut last = None;
    for _ in 0..n {
        let t = Instant::now();
        let r = f();
        times.push(t.elapsed().as_secs_f64());
        last = Some(r);
    }
    times.sort_by(f64::total_cmp);
    (times[0], times[n / 2], last.expect("n > 0"))
}

fn best_of<T>(n: usize, f: impl FnMut() -> T) -> (f64, T) {
    let (best, _, r) = timed(n, f);
    (best, r)
}

/// What a run hands its recorder, kept to be replayed into one.
#[derive(Default)]
struct Tape {
    events: Vec<Event>,
}

enum Event {
    Frame(TimedFrame),
    Sample(TimeNs, Box<Observed>),
    Step(TimeNs, StepReport),
    Check(TimeNs, CheckOutcome),
}

impl Sink for Tape {
    fn frame(&mut self, f: &TimedFrame) {
        self.events.push(Event::Frame(*f));
    }
    fn sample(&mut self, t: TimeNs, m: &Observed) {
        self.events.push(Event::Sample(t, Box::new(m.clone())));
    }
    fn verdict(&mut self, t: TimeNs, judged: Judged<'_>) {
        self.events.push(match judged {
            Judged::Step(s) => Event::Step(t, s.clone()),
            Judged::Check(c) => Event::Check(t, c.clone()),
        });
    }
}

impl Tape {
    fn replay(&self, into: &mut impl Sink) {
        for e in &self.events {
            match e {
                Event::Frame(f) => into.frame(f),
                Event::Sample(t, m) => into.sample(*t, m),
                Event::Step(t, s) => into.verdict(*t, Judged::Step(s)),
                Event::Check(t, c) => into.verdict(*t, Judged::Check(c)),
            }
        }
    }
}

fn main() {
    let full = job("full-cycle.yaml");
    const RUNS: usize = 30;
    let (wall, median, report) = timed(RUNS, || {
        suite::run_in_process(&full, 1, None, &twin::Config::default()).expect("runs")
    });
    let sim = report.sim.as_secs_f64();
    println!(
        "full-cycle, in-process, recording off: {sim:.2} s simulated in {:.1} ms = {:.0}× real time (median of {RUNS}: {:.1} ms = {:.0}×)",
        wall * 1e3,
        sim / wall,
        median * 1e3,
        sim / median
    );

    let out = std::env::temp_dir().join(format!("effector-hil-bench-{}", std::process::id()));
    let (wall_rec, median_rec, _) = timed(RUNS, || {
        suite::run_in_process(&full, 1, Some(&out), &twin::Config::default()).expect("runs")
    });
    println!(
        "full-cycle, in-process, recording on:  {sim:.2} s simulated in {:.1} ms = {:.0}× real time (median of {RUNS}: {:.1} ms = {:.0}×)",
        wall_rec * 1e3,
        sim / wall_rec,
        median_rec * 1e3,
        sim / median_rec
    );

    // The recording's share: the same run's frames, poses and verdicts replayed into a
    // recorder with no run beside it (creating the files, the writer thread, finishing).
    let mut tape = Tape::default();
    let twin = twin::Twin::new(twin::Config::default(), 1);
    let mut bus = InProcessBus::new(twin, DurationNs::from_ms(1));
    runner::run_twin(&full.scenario, 1, &mut bus, &mut tape).expect("runs");
    let n_frames = tape
        .events
        .iter()
        .filter(|e| matches!(e, Event::Frame(_)))
        .count();
    let (wall_write, _) = best_of(5, || {
        let mut rec = Recorder::create(&out, &full, 1, "bench", "twin0").expect("creates");
        tape.replay(&mut rec);
        rec.finish(None).expect("finishes")
    });
    println!(
        "full-cycle, recording alone: {} events ({n_frames} frames) written in {:.1} ms = {:.0} ns/event",
        tape.events.len(),
        wall_write * 1e3,
        wall_write * 1e9 / tape.events.len() as f64
    );

    let frames: Vec<TimedFrame> =
        recorder::CandumpReader::open(&out.join("full-cycle.candump.log"))
            .expect("candump log written")
            .map(|line| line.expect("a valid line"))
            .filter_map(|line| match line.frame {
                recorder::LogFrame::Can(frame) => Some(TimedFrame {
                    at: TimeNs(line.t_ns),
                    dir: Direction::Rx,
                    frame,
                }),
                _ => None,
            })
            .collect();
    let _ = std::fs::remove_dir_all(&out);

    // Decode, update the measured state and run the frame checks: the runner's frame path.
    let reps = 200;
    let checks = &full.scenario.checks;
    let (wall_dec, n) = best_of(3, || {
        let mut path = FramePath::new(&full.scenario);
        let mut n = 0u64;
        for _ in 0..reps {
            for tf in &frames {
                path.on_frame(tf, checks);
                n += 1;
            }
        }
        std::hint::black_box(&path);
        n
    });
    println!(
        "frames decoded and checked: {n} in {:.1} ms = {:.1} M frames/s",
        wall_dec * 1e3,
        n as f64 / wall_dec / 1e6
    );
    let raw: Vec<CanFrame> = frames.iter().map(|t| t.frame).collect();
    let (wall_raw, k) = best_of(3, || {
        let mut k = 0u64;
        for _ in 0..reps {
            for f in &raw {
                k += u64::from(decode(f).is_ok());
            }
        }
        k
    });
    println!(
        "frames decoded only:        {k} in {:.1} ms = {:.1} M frames/s",
        wall_raw * 1e3,
        k as f64 / wall_raw / 1e6
    );

    let exe = env!("CARGO_BIN_EXE_harness");
    let (wall_cli, status) = best_of(3, || {
        std::process::Command::new(exe)
            .args(["run", "--out"])
            .arg(std::env::temp_dir().join("effector-hil-bench-cli"))
            .arg(scenarios_dir())
            .stdout(std::process::Stdio::null())
            .status()
            .expect("harness runs")
    });
    println!(
        "shipped suite through the CLI (recording on, all cores): {:.2} s, exit {}",
        wall_cli,
        status.code().unwrap_or(-1)
    );
}
