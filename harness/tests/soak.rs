//! Soak: a thousand consecutive working cycles in one scenario, in virtual time, through the
//! real path (YAML, validation, runner, in-process twin with its ground truth). The verdict
//! stays the same, the rest posture does not drift, memory stays flat, and step
//! boundaries cost no time (a run of short waits lasts exactly their sum).
//!
//! In a test binary of its own, so that no other test's threads share its memory figures.

use harness::runner::{self, Judged, Outcome, Sink};
use harness::scenario;
use hil_time::{DurationNs, TimeNs};
use transport::inprocess::InProcessBus;

const CYCLES: usize = 1000;

/// One working cycle (PAPER.md §2.4, as `scenarios/full-cycle.yaml`, at faster speeds):
/// side fingers parallel, middle knuckles on their chamfers, in, grasp, out with the
/// viscera, release, fingers back. Ten steps; the tenth brings the hand to rest.
const CYCLE: &str = "  - rotate: { theta1_deg: 60, speed_deg_s: 180, within_s: 1 }
  - grasp: { stroke_mm: 2.1, speed_mm_s: 35, within_s: 1 }
  - expect: { signal: middle.theta2_deg, within_s: 0.5, below: 86.5 }
  - insert: { depth_mm: 180, speed_mm_s: 400, within_s: 1.5 }
  - grasp: { until: { signal: middle.theta3_deg, below: -35 }, speed_mm_s: 20, within_s: 2 }
  - hold: { for_s: 0.1, signal: middle.theta3_deg, between: [-37, -33] }
  - retract:
      depth_mm: 0
      speed_mm_s: 400
      within_s: 1.5
      checks:
        interference: { min_carcass_clearance_mm: -40 }
  - release: { speed_mm_s: 35, within_s: 2 }
  - expect: { signal: middle.theta2_deg, within_s: 1, value: 100, tolerance: 1 }
  - rotate: { theta1_deg: 0, speed_deg_s: 180, within_s: 1 }
";
const STEPS_PER_CYCLE: usize = 10;

fn scenario(name: &str, steps: &str, timeout_s: u32) -> scenario::Scenario {
    let text = format!(
        "name: {name}\ndescription: soak\ncarcass: cherry-valley-duck\nseed: 1\n\
         timeout_s: {timeout_s}\nsteps:\n  - enable: {{}}\n{steps}"
    );
    scenario::load_str(&format!("{name}.yaml"), &text).expect("valid scenario")
}

/// VmRSS of this process, kB.
fn rss_kb() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

/// What the soak keeps: the measured pose at the end of each cycle, when each cycle
/// ended, and the resident memory every hundred cycles.
#[derive(Default)]
struct Watch {
    theta_deg: [[f64; 3]; 3],
    rests: Vec<[[f64; 3]; 3]>,
    ends: Vec<TimeNs>,
    rss_kb: Vec<u64>,
}

impl Sink for Watch {
    fn sample(&mut self, _t: TimeNs, m: &harness::observe::Observed) {
        self.theta_deg = m.theta_deg;
    }

    fn verdict(&mut self, t: TimeNs, judged: Judged<'_>) {
        let Judged::Step(s) = judged else { return };
        assert!(
            s.failure.is_none(),
            "step {} failed: {:?}",
            s.index,
            s.failure
        );
        // Step 0 is `enable`; every tenth step after it ends a cycle.
        if s.index > 0 && s.index.is_multiple_of(STEPS_PER_CYCLE) {
            self.rests.push(self.theta_deg);
            self.ends.push(t);
            if self.rests.len().is_multiple_of(100) {
                self.rss_kb.push(rss_kb());
            }
        }
    }
}

#[test]
fn a_thousand_working_cycles_keep_their_verdict_posture_and_memory() {
    let s = scenario("soak", &CYCLE.repeat(CYCLES), 7200);
    let mut bus = InProcessBus::new(
        twin::Twin::new(twin::Config::default(), 1),
        DurationNs::from_ms(1),
    );
    let mut watch = Watch::default();
    let report = runner::run_twin(&s, 1, &mut bus, &mut watch).expect("runs");
    assert_eq!(report.outcome, Outcome::Passed, "{}", report.summary);
    assert_eq!(watch.rests.len(), CYCLES);

    // The rest posture: every cycle ends where the first did, to the sensor's resolution
    // (0.01°, the DBC's factor of the joint angles).
    let first = watch.rests[0];
    for (i, rest) in watch.rests.iter().enumerate() {
        for f in 0..3 {
            for j in 0..3 {
                let d = (rest[f][j] - first[f][j]).abs();
                assert!(
                    d <= 0.01 + 1e-9,
                    "cycle {i}: finger {f} joint {j} drifted {d}°"
                );
            }
        }
    }
    // The same cycle every time: each lasts as long as the second one, to the tick.
    let lengths: Vec<u64> = watch.ends.windows(2).map(|w| w[1].since(w[0]).0).collect();
    let (shortest, longest) = (lengths.iter().min().unwrap(), lengths.iter().max().unwrap());
    assert!(
        longest - shortest <= 1_000_000,
        "cycles last {shortest}..{longest} ns"
    );

    // Memory: what grows is the report (one entry per step, ~100 B), nothing per tick.
    // From cycle 100 to cycle 1000 (900 cycles, 3.3 million ticks) at most 4 MB more.
    let (at_100, at_1000) = (watch.rss_kb[0], *watch.rss_kb.last().unwrap());
    assert!(
        at_1000 <= at_100 + 4096,
        "resident memory grew from {at_100} kB to {at_1000} kB: {:?}",
        watch.rss_kb
    );
    println!(
        "soak: {CYCLES} cycles, {:.0} s simulated, cycle {:.3} s, RSS {:?} kB",
        report.sim.as_secs_f64(),
        *shortest as f64 * 1e-9,
        watch.rss_kb
    );
}

#[test]
fn step_boundaries_cost_no_time() {
    // A hundred 10 ms waits after the enable: exactly one second.
    let s = scenario("waits", &"  - wait: { for_s: 0.01 }\n".repeat(100), 10);
    let mut bus = InProcessBus::new(
        twin::Twin::new(twin::Config::default(), 1),
        DurationNs::from_ms(1),
    );
    let report = runner::run_twin(&s, 1, &mut bus, &mut runner::NullSink).expect("runs");
    assert_eq!(report.outcome, Outcome::Passed, "{}", report.summary);
    let waits = &report.steps[1..];
    assert_eq!(waits.len(), 100);
    let total = waits.last().unwrap().end.since(waits[0].start);
    assert_eq!(total, DurationNs::from_ms(1000));
    for w in waits.windows(2) {
        assert_eq!(
            w[1].start, w[0].end,
            "step {} starts where {} ended",
            w[1].index, w[0].index
        );
    }
}
