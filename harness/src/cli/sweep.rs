//! `harness sweep`: a parameter sweep against the in-process twin (the driver is
//! [`crate::sweep::run`]), or `--merge` of its shards' results; the summary, the outputs
//! and the exit code.

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};

use super::{CliError, load_all};
use crate::exit;
use crate::sweep::run::{Failure, OutputError, Sweep, Swept, write_json};
use crate::sweep::{SampleOutcome, Shard, ShardResults, SweepReport, Vary, merge_files};

/// Failing samples listed on the terminal and in `report.txt` (all are in `failures.json`).
const LISTED_FAILURES: usize = 20;

#[derive(Debug, clap::Args)]
#[command(after_help = "\
Distributions (DIST):
  uniform(a, b)      drawn uniformly on [a, b]
  normal(mu, sigma)  drawn from a normal distribution
  pct(±p)            drawn uniformly within ±p % of the path's value in the base config
  list(v1, v2, …)    each value in turn (enumerated)
  grid(a, b, n)      n evenly spaced values from a to b (enumerated)
Drawn values come from a Latin hypercube; the enumerated ones multiply: each list/grid
combination runs --samples samples.

Outputs in --out: results.json, samples.csv, report.json, report.txt, sweep.svg,
failures.json, and failures/<scenario>-<index>/ (recording and twin.yaml of a failing sample).

Exit codes: 0 every sample passed, 1 some failed, 2 bad input (nothing ran),
4 an output could not be written, 130 interrupted.")]
pub(super) struct SweepArgs {
    /// Scenario files or folders (searched recursively for *.yaml); each runs every sample
    /// of the plan.
    #[arg(required_unless_present_any = ["merge", "paths"])]
    scenarios: Vec<PathBuf>,
    /// A twin-config parameter and its distribution, e.g.
    /// `--vary joints.spring2_n_mm_per_rad=pct(±10)`; repeat for more parameters.
    #[arg(long, value_name = "PATH=DIST")]
    vary: Vec<Vary>,
    /// Samples per list/grid combination (drawn by Latin hypercube when a DIST is drawn).
    #[arg(long, value_name = "N", required_unless_present_any = ["merge", "paths"])]
    samples: Option<u64>,
    /// The sweep's seed: the samples' values and run seeds follow from it (a scenario that
    /// fixes `seed:` runs with its own).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Run only shard M of N (1-based; sample i is in shard i mod N + 1); merge the shards'
    /// results.json with `--merge`.
    #[arg(long, value_name = "M/N")]
    partition: Option<Shard>,
    /// Worker threads, 1 to 256 (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=256))]
    jobs: Option<u16>,
    /// The base twin configuration (YAML or JSON, as `harness run --twin-config`); each
    /// scenario's `carcass:` replaces its `model.carcass` section.
    #[arg(long, value_name = "FILE")]
    twin_config: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/sweep")]
    out: PathBuf,
    /// Failing samples re-run with recording (the first N by index), each with its
    /// twin.yaml and replay command.
    #[arg(long, value_name = "N", default_value_t = 20)]
    record_failures: usize,
    /// Merge shards' results.json files into the whole sweep's outputs (the same numbers
    /// as one unsharded run) instead of running.
    #[arg(long, value_name = "RESULTS", num_args = 1..,
          conflicts_with_all = ["scenarios", "vary", "samples", "partition", "jobs",
                                "twin_config", "record_failures", "seed"])]
    merge: Vec<PathBuf>,
    /// Print every twin-config PATH with its value in the base configuration (the
    /// defaults, or --twin-config's), and exit.
    #[arg(long, conflicts_with_all = ["merge", "scenarios"])]
    paths: bool,
}

/// Runs `harness sweep`.
pub(super) fn sweep(args: SweepArgs) -> Result<u8, CliError> {
    if !args.merge.is_empty() {
        return merge(&args);
    }
    let base = twin_config(args.twin_config.as_deref())?;
    if args.paths {
        print_paths(&base.model);
        return Ok(exit::OK);
    }
    let jobs = load_all(&args.scenarios)?;
    let samples = args.samples.unwrap_or(1);
    let sweep = Sweep::new(
        jobs,
        base,
        args.vary.clone(),
        samples,
        args.seed,
        args.partition,
    )?;
    // Before the first sample: a folder that cannot be written stops the sweep now, not
    // after it ran.
    std::fs::create_dir_all(&args.out).map_err(|source| OutputError::Dir {
        path: args.out.clone(),
        source,
    })?;
    if let Err(e) = ctrlc::set_handler(|| {
        crate::runner::INTERRUPTED.store(true, Ordering::Relaxed);
    }) {
        crate::warn!("warning: no Ctrl-C handler ({e}): an interrupt will end the sweep at once");
    }
    let threads = args.jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        usize::from,
    );
    let start = Instant::now();
    let mut swept = run_with_progress(&sweep, threads);
    let (recorded, mut errors) = sweep.record(
        &mut swept.failures,
        &args.out,
        args.record_failures,
        threads,
    );
    let report = SweepReport::from_outcomes(&swept.results.header, &swept.results.outcomes)
        .map_err(crate::sweep::run::SweepError::from)?;
    let text = summary(&sweep, &swept, &report, recorded, args.record_failures);
    crate::say!("{}", text.trim_end());
    let written = crate::sweep::run::write_outputs(&args.out, &swept.results, &report, &text)
        .and_then(|()| write_json(&args.out.join("failures.json"), &swept.failures));
    errors.extend(written.err());
    let wall_s = start.elapsed().as_secs_f64();
    let ran = swept.results.outcomes.len();
    crate::say!(
        "{ran} samples in {wall_s:.1} s ({:.1} samples/s on {threads} workers); outputs in {}",
        ran as f64 / wall_s.max(1e-9),
        args.out.display()
    );
    Ok(exit_code(&errors, swept.interrupted, &swept.results))
}

/// `--merge`: the shards' results into the whole sweep's outputs.
fn merge(args: &SweepArgs) -> Result<u8, CliError> {
    let results = merge_files(&args.merge)?;
    let report = SweepReport::from_outcomes(&results.header, &results.outcomes)
        .map_err(crate::sweep::run::SweepError::from)?;
    let mut text = format!(
        "sweep of {} merged from {} results files\n",
        results.header.scenarios.join(", "),
        args.merge.len()
    );
    text.push_str(&report.to_string());
    per_scenario(&results, &mut text);
    let failing = results.outcomes.iter().filter(|o| !o.passed).count();
    if failing > 0 {
        let _ = writeln!(
            text,
            "{failing} failing sample(s): their recordings and replay commands are in each \
             shard's failures.json and failures/"
        );
    }
    crate::say!("{}", text.trim_end());
    let written = crate::sweep::run::write_outputs(&args.out, &results, &report, &text);
    crate::say!("outputs in {}", args.out.display());
    let errors: Vec<OutputError> = written.err().into_iter().collect();
    Ok(exit_code(&errors, false, &results))
}

/// The exit code: interrupted, then outputs missing, then failing samples.
fn exit_code(errors: &[OutputError], interrupted: bool, results: &ShardResults) -> u8 {
    for e in errors {
        crate::warn!("error: {e}");
    }
    if interrupted {
        exit::INTERRUPTED
    } else if !errors.is_empty() {
        exit::OUTPUT_FAILED
    } else if results.outcomes.iter().any(|o| !o.passed) {
        exit::CHECK_FAILED
    } else {
        exit::OK
    }
}

/// The base twin configuration: the file's, else the defaults.
fn twin_config(path: Option<&Path>) -> Result<twin::Config, CliError> {
    let Some(path) = path else {
        return Ok(twin::Config::default());
    };
    twin::Config::from_file(path).map_err(|source| CliError::TwinConfig {
        path: path.to_owned(),
        source,
    })
}

/// Every path of `model` with its value, one a line (`joints.spring2_n_mm_per_rad = 10`).
fn print_paths(model: &twin::model::TwinConfig) {
    for path in twin::model::TwinConfig::paths() {
        if crate::out::stdout_closed() {
            return;
        }
        match model.get_path(&path) {
            Ok(value) if path.starts_with("carcass.") => {
                crate::say!("{path} = {value}  (each scenario's `carcass:` sets it: not varied)");
            }
            Ok(value) => crate::say!("{path} = {value}"),
            Err(e) => crate::say!("{path}: {e}"),
        }
    }
}

/// Runs the sweep with a progress bar and time-left estimate on a terminal (stderr, where
/// the bar is drawn, as `harness run` draws its own), nothing elsewhere.
fn run_with_progress(sweep: &Sweep, threads: usize) -> Swept {
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::new(sweep.here())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template(
        "{bar:30} {pos}/{len} samples  {per_sec}  {elapsed} elapsed, ~{eta} left  {msg}",
    ) {
        bar.set_style(style);
    }
    let failed = AtomicU64::new(0);
    let swept = sweep.run(threads, |o: &SampleOutcome| {
        if !o.passed {
            let n = failed.fetch_add(1, Ordering::Relaxed) + 1;
            bar.set_message(format!("{n} failed"));
        }
        bar.inc(1);
    });
    bar.finish_and_clear();
    swept
}

/// The summary printed and written to `report.txt`: what ran, the report, the samples per
/// scenario, and the failing samples with their replay commands.
fn summary(
    sweep: &Sweep,
    swept: &Swept,
    report: &SweepReport,
    recorded: usize,
    cap: usize,
) -> String {
    let h = sweep.header();
    let mut text = format!(
        "sweep of {}: {} samples ({} per list/grid combination, {} parameter(s), seed {})",
        h.scenarios.join(", "),
        h.total,
        h.samples,
        h.vary.len(),
        h.seed
    );
    if let Some(s) = sweep.shard() {
        let _ = write!(
            text,
            "; shard {s}: {} of them here — a partial report: `harness sweep --merge` the \
             shards' results.json for the whole sweep",
            sweep.here()
        );
    }
    text.push('\n');
    if swept.interrupted {
        text.push_str("interrupted (Ctrl-C): the samples not run are missing\n");
    }
    text.push_str(&report.to_string());
    per_scenario(&swept.results, &mut text);
    failures(&swept.failures, recorded, cap, &mut text);
    text
}

/// Passed samples per scenario, when there are several.
fn per_scenario(results: &ShardResults, text: &mut String) {
    if results.header.scenarios.len() < 2 {
        return;
    }
    text.push_str("per scenario:\n");
    for s in &results.header.scenarios {
        let (mut ran, mut passed) = (0, 0);
        for o in results.outcomes.iter().filter(|o| &o.scenario == s) {
            ran += 1;
            passed += u64::from(o.passed);
        }
        let _ = writeln!(text, "  {s}: {passed}/{ran} passed");
    }
}

/// The failing samples: how many were recorded, then the first few with their replay
/// command (or why they could not run).
fn failures(list: &[Failure], recorded: usize, cap: usize, text: &mut String) {
    if list.is_empty() {
        return;
    }
    let _ = writeln!(
        text,
        "{} failing sample(s); {recorded} recorded (--record-failures {cap}), all in \
         failures.json:",
        list.len()
    );
    for f in list.iter().take(LISTED_FAILURES) {
        let checks = f.failed_checks.join(", ");
        let _ = match &f.replay {
            Some(replay) => writeln!(text, "  sample {} ({checks}): {replay}", f.index),
            None => writeln!(text, "  sample {} ({checks}): {}", f.index, f.why),
        };
        if f.failed_again == Some(false) {
            let _ = writeln!(
                text,
                "    warning: it passed when re-run with recording: the run is not \
                 deterministic (a bug)"
            );
        }
    }
    if list.len() > LISTED_FAILURES {
        let _ = writeln!(text, "  … and {} more", list.len() - LISTED_FAILURES);
    }
}
