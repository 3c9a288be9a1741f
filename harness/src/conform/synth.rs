//! Synthetic bench logs, for the tests and benches of conformance and calibration (and
//! for trying the workflow without boards): a scenario run on an in-process twin whose
//! parameters the caller perturbed, with what a bench adds to the received frames —
//! sensor noise on every physical signal, a latency and a jitter on every timestamp —
//! written as a `candump -L` log.

use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use transport::inprocess::InProcessBus;
use transport::{Direction, TimedFrame};

use crate::runner::{self, Sink};
use crate::scenario::model::Scenario;

/// What the bench adds to the boards' frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchNoise {
    /// Standard deviation of the noise on each physical signal, per unit of its DBC
    /// factor (1.0: one least significant bit).
    pub lsb_std: f64,
    /// Fixed delay of every received frame's timestamp, ns.
    pub latency_ns: u64,
    /// Uniform jitter of every received frame's timestamp, ± this, ns.
    pub jitter_ns: u64,
    /// Seed of the noise.
    pub seed: u64,
    /// How long the boards had been powered when the run (and the log) began, ns: 0 for
    /// boards started with the run, as a spawned twin is.
    pub powered_before_ns: u64,
}

#[derive(Default)]
struct Frames(Vec<TimedFrame>);

impl Sink for Frames {
    fn frame(&mut self, frame: &TimedFrame) {
        self.0.push(*frame);
    }
}

/// A standard normal draw (Box–Muller).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// `frame` with noise on each physical signal (the counter kept, the CRC made anew).
fn noisy(
    frame: &can_protocol::CanFrame,
    rng: &mut ChaCha8Rng,
    lsb_std: f64,
) -> can_protocol::CanFrame {
    let Ok(d) = can_protocol::decode(frame) else {
        return *frame;
    };
    let spec = d.message.spec();
    let values: Vec<(&str, f64)> = d.message.signals().map(|(s, v)| (s.name, v)).collect();
    let built = can_protocol::codec::build(spec, |s| {
        let v = values.iter().find(|(n, _)| *n == s.name)?.1;
        let noise = if s.unit.is_empty() {
            0.0
        } else {
            normal(rng) * lsb_std * s.factor
        };
        Some(s.saturate(v + noise))
    });
    built
        .ok()
        .and_then(|m| can_protocol::encode(&m, d.counter).ok())
        .unwrap_or(*frame)
}

/// Runs `scenario` on a twin made from `cfg` and writes what a bench logger would have
/// seen to `path` as a candump log: the harness's frames as sent, the boards' with
/// `noise`, in time order.
///
/// # Errors
/// The run failed to run, or the log could not be written.
pub fn bench_log(
    scenario: &Scenario,
    cfg: &twin::Config,
    noise: &BenchNoise,
    path: &Path,
) -> Result<(), String> {
    let twin = twin::Twin::new(cfg.clone(), scenario.seed.unwrap_or(1));
    let mut bus = InProcessBus::new(twin, hil_time::DurationNs::from_ms(1));
    let mut before = Vec::new();
    transport::Transport::advance(
        &mut bus,
        hil_time::TimeNs(noise.powered_before_ns),
        &mut before,
    )
    .map_err(|e| e.to_string())?;
    let t0 = noise.powered_before_ns;
    let mut frames = Frames::default();
    runner::run_twin(scenario, 1, &mut bus, &mut frames).map_err(|e| e.to_string())?;
    let mut rng = ChaCha8Rng::seed_from_u64(noise.seed);
    let mut lines: Vec<(u64, can_protocol::CanFrame)> = frames
        .0
        .iter()
        .map(|f| match f.dir {
            Direction::Tx => (f.at.0 - t0, f.frame),
            Direction::Rx => {
                let jitter = rng.random_range(0..=2 * noise.jitter_ns);
                let t = (f.at.0 - t0 + noise.latency_ns + jitter).saturating_sub(noise.jitter_ns);
                (t, noisy(&f.frame, &mut rng, noise.lsb_std))
            }
        })
        .collect();
    lines.sort_by_key(|(t, _)| *t);
    let mut text = String::new();
    for (t, frame) in &lines {
        recorder::candump::format_line(
            &mut text,
            t + recorder::CANDUMP_EPOCH_S * 1_000_000_000,
            "can0",
            frame,
        );
    }
    std::fs::write(path, text).map_err(|e| format!("write {}: {e}", path.display()))
}
