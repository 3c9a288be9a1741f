//! Shadow runs (`harness run --bus IFACE --shadow`): a twin in lockstep with the real
//! boards, fed every command the harness puts on the bus, its predictions recorded beside
//! the measurements. Each measured sample is compared as it arrives with the twin's value
//! at that instant: one beyond its band's `max` is a divergence, which with
//! `--shadow-abort` stops the scenario with the emergency stop like a failed safety check
//! (the runner's one abort path). At the end the whole run is judged as `harness conform`
//! judges a log ([`super::compare`]).

use hil_time::{DurationNs, TimeNs};
use transport::{Direction, TimedFrame};
use twin::{FIRMWARE_TICK, Twin};

use super::ConformReport;
use super::compare::{self, EventResult};
use super::replay::Tracer;
use crate::scenario::model::{ConformSignal, Conformance};

/// The first sample beyond its band.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// When (since the run's start).
    pub at: TimeNs,
    /// The signal, `Message.Signal`.
    pub signal: String,
    /// What the boards said.
    pub measured: f64,
    /// What the twin predicted then.
    pub predicted: f64,
    /// The band's `max`.
    pub limit: f64,
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "at {:.3} s {} = {:.4}, the twin {:.4} (|residual| > {})",
            self.at.as_secs_f64(),
            self.signal,
            self.measured,
            self.predicted,
            self.limit
        )
    }
}

/// A twin beside a live run.
#[derive(Debug)]
pub struct Shadow {
    twin: Twin,
    signals: Vec<ConformSignal>,
    thresholds: Conformance,
    /// The run's start on the target's clock (the first frame's time).
    t0: Option<TimeNs>,
    commands: Vec<TimedFrame>,
    measured: Tracer,
    predicted: Tracer,
    /// Per signal, the measured samples already compared, and where in the prediction the
    /// last one was read.
    checked: Vec<usize>,
    cursors: Vec<usize>,
    /// The twin's frames of the last tick (for the recording).
    tick_frames: Vec<TimedFrame>,
    first: Option<Divergence>,
    divergences: u64,
    /// Whether the first divergence aborts the run.
    pub abort: bool,
}

impl Shadow {
    /// A shadow twin made from `cfg` (the scenario's twin), judged with `thresholds`.
    pub fn new(cfg: twin::Config, seed: u64, thresholds: Conformance, abort: bool) -> Self {
        let signals = ConformSignal::all();
        Self {
            twin: Twin::new(cfg, seed),
            checked: vec![0; signals.len()],
            cursors: vec![0; signals.len()],
            measured: Tracer::new(&signals),
            predicted: Tracer::new(&signals),
            signals,
            thresholds,
            t0: None,
            commands: Vec::new(),
            tick_frames: Vec::new(),
            first: None,
            divergences: 0,
            abort,
        }
    }

    /// The run starts at `t0` on the target's clock: the twin's time 0.
    pub fn start(&mut self, t0: TimeNs) {
        self.t0 = Some(t0);
    }

    fn since_start(&mut self, at: TimeNs) -> TimeNs {
        let t0 = *self.t0.get_or_insert(at);
        TimeNs(at.0.saturating_sub(t0.0))
    }

    /// A frame of the run, either way: a command for the twin, or a measurement.
    pub fn frame(&mut self, tf: &TimedFrame) {
        let at = self.since_start(tf.at);
        let local = TimedFrame { at, ..*tf };
        match tf.dir {
            Direction::Tx => self.commands.push(local),
            Direction::Rx => self.measured.frame(&local),
        }
    }

    /// The end of the run's tick at `now` (target clock): the twin is fed the tick's
    /// commands and stepped to `now`; the samples measured meanwhile are compared. The
    /// first divergence, if this tick brought it.
    pub fn end_tick(&mut self, now: TimeNs) -> Option<Divergence> {
        let now = self.since_start(now);
        self.tick_frames.clear();
        for f in self.commands.drain(..) {
            self.twin.handle(&f.frame);
        }
        while self.twin.now() < now {
            let dt = DurationNs(FIRMWARE_TICK.0.min(now.0 - self.twin.now().0));
            let at = self.twin.now() + dt;
            for &frame in self.twin.step(dt) {
                let tf = TimedFrame {
                    at,
                    dir: Direction::Rx,
                    frame,
                };
                self.predicted.frame(&tf);
                self.tick_frames.push(tf);
            }
        }
        let was = self.first.is_some();
        self.compare_new_samples();
        (!was).then(|| self.first.clone()).flatten()
    }

    fn compare_new_samples(&mut self) {
        for (i, s) in self.signals.iter().enumerate() {
            let measured = &self.measured.traces.signals[i];
            let predicted = &self.predicted.traces.signals[i];
            let limit = self.thresholds.band(s).max;
            let cursor = &mut self.cursors[i];
            for &(t, m) in &measured[self.checked[i]..] {
                let p = compare::value_at(predicted, t, cursor)
                    .or_else(|| predicted.last().map(|p| p.1));
                if let Some(p) = p.filter(|p| (m - p).abs() > limit) {
                    self.divergences += 1;
                    self.first.get_or_insert(Divergence {
                        at: t,
                        signal: s.name(),
                        measured: m,
                        predicted: p,
                        limit,
                    });
                }
            }
            self.checked[i] = measured.len();
        }
    }

    /// The twin's frames of the last tick, on the target's clock (to record them).
    pub fn predictions(&self) -> impl Iterator<Item = TimedFrame> + '_ {
        let t0 = self.t0.unwrap_or_default();
        self.tick_frames.iter().map(move |f| TimedFrame {
            at: t0 + DurationNs(f.at.0),
            ..*f
        })
    }

    /// The whole run judged as `harness conform` judges a log.
    pub fn finish(&self, span: DurationNs) -> ShadowReport {
        let (m, p) = (&self.measured.traces, &self.predicted.traces);
        let events: EventResult = compare::events(&m.events, &p.events, &self.thresholds);
        ShadowReport {
            conform: ConformReport {
                signals: compare::signals(m, p, &self.thresholds),
                events,
                frames: m.signals.iter().map(Vec::len).sum(),
                span,
                incomplete: None,
            },
            first: self.first.clone(),
            divergences: self.divergences,
        }
    }
}

/// How a shadow run went.
#[derive(Debug, Clone)]
pub struct ShadowReport {
    /// The run judged as a log is.
    pub conform: ConformReport,
    /// The first sample beyond its band.
    pub first: Option<Divergence>,
    /// How many samples were.
    pub divergences: u64,
}

impl ShadowReport {
    /// Whether the boards and the twin agreed: no divergence, and the run conforms.
    pub fn passed(&self) -> bool {
        self.first.is_none() && self.conform.passed()
    }

    /// One line for the report.
    pub fn summary(&self) -> String {
        match &self.first {
            Some(d) => format!("shadow: {} sample(s) diverged, first {d}", self.divergences),
            None => format!(
                "shadow: {} {}",
                self.conform.label(),
                self.conform.summary()
            ),
        }
    }
}

/// A shadow run's verdict folded into the run's: recorded in its report, and a divergence
/// or a run that does not conform fails a scenario that had passed, like a failed check.
pub fn fold_into(report: &mut crate::runner::ScenarioReport, shadow: &ShadowReport) {
    let line = shadow.summary();
    if !shadow.passed() && report.outcome.ok() {
        report.outcome = crate::runner::Outcome::Failed;
        report.summary = line.clone();
    }
    report.shadow = Some(line);
}
