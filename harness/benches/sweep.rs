//! The sweep's speed and memory. Run: `cargo bench -p harness --bench sweep`.
//!
//! A sweep of `scenarios/full-cycle.yaml` with two drawn axes (a spring ±10 %, the tendon's
//! stiffness uniform on 80…120 N/mm) on all cores, 100 samples and then 1 000: samples per
//! second, seconds, the outputs' time (report, CSV, JSON, SVG), and the peak resident set
//! (`VmHWM`) after each, which stays flat when nothing per sample is kept but its outcome.

use std::path::{Path, PathBuf};
use std::time::Instant;

use harness::scenario;
use harness::suite::{self, Job};
use harness::sweep::run::{Sweep, write_outputs};
use harness::sweep::{SweepReport, Vary};

/// The budget for 1 000 samples of the full cycle on 2 cores, seconds.
const BUDGET_S: f64 = 10.0;

fn full_cycle() -> Job {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/full-cycle.yaml");
    Job {
        scenario: scenario::load(&path).expect("full-cycle.yaml loads"),
        path,
    }
}

/// The peak resident set so far, kB (`VmHWM` of /proc/self/status); 0 where there is none.
fn peak_rss_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        })
        .unwrap_or(0)
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_owned))
        .unwrap_or_else(|| "?".to_owned())
}

fn sweep_of(samples: u64, vary: &[Vary]) -> Sweep {
    Sweep::new(
        vec![full_cycle()],
        twin::Config::default(),
        vary.to_vec(),
        samples,
        1,
        None,
    )
    .expect("the sweep plans")
}

fn main() {
    let vary: Vec<Vary> = [
        "joints.spring2_n_mm_per_rad=pct(±10)",
        "tendon.stiffness_n_per_mm=uniform(80,120)",
    ]
    .iter()
    .map(|t| Vary::parse(t).expect("vary"))
    .collect();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep-bench");
    println!(
        "sweep of full-cycle.yaml, 2 drawn parameters; load average {} on {threads} cores",
        load_average()
    );
    let job = full_cycle();
    let mut plain_ms: Vec<f64> = (0..20)
        .map(|_| {
            let start = Instant::now();
            let r = suite::run_in_process(&job, 1, None, &twin::Config::default());
            assert!(r.is_ok_and(|r| r.outcome.ok()), "the full cycle passes");
            start.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    plain_ms.sort_by(f64::total_cmp);
    let start = Instant::now();
    sweep_of(20, &vary).run(1, |_| {});
    let one_ms = start.elapsed().as_secs_f64() / 20.0 * 1e3;
    println!(
        "  the full cycle alone (`harness run`'s path, 20 runs): fastest {:.1} ms, median {:.1} \
         ms; in the sweep on one worker: {one_ms:.1} ms a run (1 000 on {threads} cores: \
         {:.1} s at that rate)",
        plain_ms[0],
        plain_ms[10],
        one_ms * 1000.0 / threads as f64 / 1e3
    );
    let mut total_1000_s = 0.0;
    for samples in [100u64, 1000] {
        let sweep = sweep_of(samples, &vary);
        let start = Instant::now();
        let swept = sweep.run(threads, |_| {});
        let run_s = start.elapsed().as_secs_f64();
        let rss_run_kb = peak_rss_kb();
        let start = Instant::now();
        let results = &swept.results;
        let report =
            SweepReport::from_outcomes(&results.header, &results.outcomes).expect("report");
        write_outputs(&out, results, &report, &report.to_string()).expect("outputs");
        let outputs_s = start.elapsed().as_secs_f64();
        println!(
            "{samples:>5} samples on {threads} workers: {run_s:.2} s ({:.1} samples/s, \
             {:.1} ms per run per core), {}/{} passed; outputs {:.0} ms; peak RSS {rss_run_kb} \
             kB after the runs, {} kB after the outputs",
            samples as f64 / run_s,
            run_s * threads as f64 / samples as f64 * 1e3,
            report.passed,
            report.runs,
            outputs_s * 1e3,
            peak_rss_kb()
        );
        total_1000_s = run_s + outputs_s;
    }
    let verdict = if total_1000_s <= BUDGET_S {
        "within"
    } else {
        "over"
    };
    println!(
        "1 000 samples in {total_1000_s:.2} s: {verdict} the {BUDGET_S} s budget ({:+.2} s)",
        total_1000_s - BUDGET_S
    );
}
