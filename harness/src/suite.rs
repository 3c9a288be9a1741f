//! Runs many scenarios: in parallel on all cores, deterministically sharded.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use hil_time::DurationNs;
use transport::Transport;
use transport::inprocess::InProcessBus;
use twin::Twin;

use crate::runner::{self, NullSink, RunError, ScenarioReport};
use crate::scenario::Scenario;

/// Which part of a suite this machine runs: `M/N`, 1-based.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Partition {
    /// This shard, 1..=`of`.
    pub index: usize,
    /// Number of shards.
    pub of: usize,
}

impl std::str::FromStr for Partition {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (m, n) = s.split_once('/').ok_or("expected M/N, e.g. 1/3")?;
        let (index, of): (usize, usize) = (
            m.trim().parse().map_err(|_| "M is not a number")?,
            n.trim().parse().map_err(|_| "N is not a number")?,
        );
        if of == 0 || index == 0 || index > of {
            return Err(format!("{index}/{of}: need 1 ≤ M ≤ N"));
        }
        Ok(Self { index, of })
    }
}

impl Partition {
    /// Whether the `i`-th scenario (in sorted discovery order) belongs to this shard.
    /// Round-robin on the sorted list: stable, and every shard gets a similar count.
    pub fn contains(self, i: usize) -> bool {
        i % self.of == self.index - 1
    }
}

/// One scenario to run, loaded and validated.
#[derive(Debug, Clone)]
pub struct Job {
    /// Its file.
    pub path: PathBuf,
    /// The scenario.
    pub scenario: Scenario,
}

/// `jobs` with each file once (a file given twice, through another spelling or a link, runs
/// once, at its first place), or an error naming both files when two scenarios share a name
/// and so would write the same recording ([`crate::scenario::check_unique`]). The command line
/// calls it on what it loaded, before running or validating.
pub fn unique(jobs: Vec<Job>) -> Result<Vec<Job>, crate::scenario::ScenarioError> {
    let keep = crate::scenario::check_unique(jobs.iter().map(|j| (j.path.as_path(), &j.scenario)))?;
    Ok(jobs
        .into_iter()
        .enumerate()
        .filter(|(i, _)| keep.contains(i))
        .map(|(_, j)| j)
        .collect())
}

/// The seed a scenario runs with: its own, else the suite's.
pub fn seed_of(job: &Job, suite_seed: u64) -> u64 {
    job.scenario.seed.unwrap_or(suite_seed)
}

/// Runs one scenario against a fresh in-process twin made from `base` (`--twin-config`, or
/// `twin::Config::default()`) with the scenario's carcass in place of the base's.
pub fn run_in_process(
    job: &Job,
    seed: u64,
    out_dir: Option<&Path>,
    base: &twin::Config,
) -> Result<ScenarioReport, RunError> {
    let cfg = twin::Config {
        model: job
            .scenario
            .twin_model(&base.model)
            .map_err(|e| RunError::TwinConfig(e.to_string()))?,
        ..base.clone()
    };
    let twin = Twin::new(cfg, seed);
    let mut bus = InProcessBus::new(twin, DurationNs::from_ms(1));
    match out_dir {
        Some(dir) => {
            let mut rec =
                crate::record::Recorder::create(dir, job, seed, &bus.describe(), "twin0")?;
            let report = runner::run_twin(&job.scenario, seed, &mut bus, &mut rec);
            // Finish the recording whatever the run did: it is most needed after a failure.
            let files = rec.finish(report.as_ref().ok());
            let mut report = report?;
            match files {
                Ok(f) => report.recording = Some(f.mcap.display().to_string()),
                Err(e) => return Err(e.into()),
            }
            Ok(report)
        }
        None => runner::run_twin(&job.scenario, seed, &mut bus, &mut NullSink),
    }
}

/// Runs `jobs` on `threads` worker threads; `done` is called as each finishes (in
/// completion order); the result is in input order.
pub fn run_all(
    jobs: &[Job],
    threads: usize,
    run_one: impl Fn(&Job) -> Result<ScenarioReport, RunError> + Sync,
    done: impl Fn(&Job, &Result<ScenarioReport, RunError>) + Sync,
) -> Vec<Result<ScenarioReport, RunError>> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<ScenarioReport, RunError>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..threads.max(1).min(jobs.len().max(1)) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    let r = run_one(job);
                    done(job, &r);
                    if let Ok(mut all) = results.lock() {
                        all[i] = Some(r);
                    }
                }
            });
        }
    });
    results
        .into_inner()
        .unwrap_or_default()
        .into_iter()
        .flatten()
        .collect()
}
