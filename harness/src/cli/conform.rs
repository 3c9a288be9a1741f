//! `harness conform` (is the twin this bench?) and `harness fit` (the twin parameters that
//! make it so): bench logs replayed into the twin ([`crate::conform`]).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::CliError;
use crate::conform::{self, ConformReport, fit, output};
use crate::exit;
use crate::offline::CheckOptions;
use crate::scenario::model::{Band, ConformSignal, Conformance, Scenario};
use crate::scenario::{self, bounds};
use crate::suite::Job;

/// What both commands read.
#[derive(Debug, clap::Args)]
pub(super) struct LogArgs {
    /// Bench logs: `*.mcap` (this harness's recordings) or candump logs (`candump -L`).
    #[arg(required = true)]
    logs: Vec<PathBuf>,
    /// The scenario the logs ran: its carcass and `twin:` values build the twin, its
    /// `conformance:` section sets the thresholds.
    #[arg(long)]
    scenario: PathBuf,
    /// The twin's configuration (as `harness run --twin-config` reads it); default: the
    /// twin's defaults.
    #[arg(long, value_name = "FILE")]
    twin_config: Option<PathBuf>,
    /// Read logs that end early as far as they go; the verdict says `INCOMPLETE`.
    #[arg(long)]
    allow_incomplete: bool,
    /// In a log holding several runs, use run N.
    #[arg(long, value_name = "N")]
    run: Option<usize>,
}

#[derive(Debug, clap::Args)]
#[command(after_help = "\
Exit codes: 0 every log conforms, 1 one does not, 2 bad input (a damaged log, one that
ends early without --allow-incomplete, an invalid scenario or twin config), 4 an output
could not be written.")]
pub(super) struct ConformArgs {
    #[command(flatten)]
    input: LogArgs,
    /// Folder for the outputs: per log `<out>/<log>/` with `<scenario>.mcap` (measured on
    /// `/can/<Message>`, the twin on `/twin/<Message>`) and an SVG per signal.
    #[arg(long, default_value = "out/conform")]
    out: PathBuf,
    /// Write no MCAP and no SVG.
    #[arg(long)]
    no_record: bool,
    /// Write a JUnit XML report here (one test case per log).
    #[arg(long)]
    junit: Option<PathBuf>,
    /// Largest lag of a signal, ms, over the scenario's `conformance.max_lag_ms`.
    #[arg(long, value_name = "MS")]
    max_lag_ms: Option<f64>,
    /// Largest event offset, ms, over the scenario's `conformance.max_event_offset_ms`.
    #[arg(long, value_name = "MS")]
    max_event_offset_ms: Option<f64>,
    /// A band over the scenario's: `Message.Signal.rms|p95|max=VALUE`, e.g.
    /// `--band ServoStatus.Stroke_mm.rms=0.3`; repeat for more.
    #[arg(long, value_name = "SIGNAL.METRIC=VALUE")]
    band: Vec<String>,
}

#[derive(Debug, clap::Args)]
pub(super) struct FitArgs {
    #[command(flatten)]
    input: LogArgs,
    /// A twin-config parameter to estimate, by dotted path (`servo.position_gain_per_s`);
    /// repeat for more. `harness sweep --paths` lists them.
    #[arg(long = "param", value_name = "PATH", required = true)]
    params: Vec<String>,
    /// Where to write the fitted configuration (the `--twin-config` file, or the
    /// defaults, with the estimates set): what `harness run --twin-config` and
    /// `twin serve --config` read.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

/// The scenario, the base configuration and the scenario's twin.
fn inputs(a: &LogArgs) -> Result<(Job, twin::Config, twin::Config), CliError> {
    let scenario = scenario::load(&a.scenario)?;
    let base = match &a.twin_config {
        Some(path) => twin::Config::from_file(path).map_err(|source| CliError::TwinConfig {
            path: path.clone(),
            source,
        })?,
        None => twin::Config::default(),
    };
    let cfg = conform::twin_for(&scenario, &base).map_err(CliError::Usage)?;
    let job = Job {
        path: a.scenario.clone(),
        scenario,
    };
    Ok((job, base, cfg))
}

fn options(a: &LogArgs) -> CheckOptions {
    CheckOptions {
        allow_incomplete: a.allow_incomplete,
        run: a.run,
    }
}

/// The scenario's thresholds with the flags' over them.
fn thresholds(args: &ConformArgs, scenario: &Scenario) -> Result<Conformance, CliError> {
    let mut c = scenario.conformance.clone();
    let time = |flag: &str, ms: f64| {
        let b = bounds::conform_time();
        if b.contains(ms) {
            Ok(hil_time::DurationNs::from_secs_f64(ms * 1e-3))
        } else {
            Err(CliError::Usage(format!("{flag} {ms}: {}", b.hint())))
        }
    };
    if let Some(ms) = args.max_lag_ms {
        c.max_lag = time("--max-lag-ms", ms)?;
    }
    if let Some(ms) = args.max_event_offset_ms {
        c.max_event_offset = time("--max-event-offset-ms", ms)?;
    }
    for spec in &args.band {
        let (signal, band) = parse_band(spec, &c)?;
        c.bands.push((signal, band));
    }
    Ok(c)
}

/// `Message.Signal.metric=value` on the band in force.
fn parse_band(spec: &str, c: &Conformance) -> Result<(String, Band), CliError> {
    let usage = |why: String| CliError::Usage(format!("--band {spec}: {why}"));
    let (key, value) = spec.split_once('=').ok_or_else(|| {
        usage("write SIGNAL.METRIC=VALUE, e.g. ServoStatus.Stroke_mm.rms=0.3".into())
    })?;
    let (name, metric) = key
        .rsplit_once('.')
        .ok_or_else(|| usage("the metric is rms, p95 or max".into()))?;
    let signal = ConformSignal::by_name(name).ok_or_else(|| {
        let names: Vec<String> = ConformSignal::all()
            .iter()
            .map(ConformSignal::name)
            .collect();
        usage(format!(
            "`{name}` is not a compared signal; they are {}",
            names.join(", ")
        ))
    })?;
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| usage(format!("`{value}` is not a number")))?;
    let bound = bounds::conform_band();
    if !bound.contains(v) {
        return Err(usage(bound.hint()));
    }
    let mut band = c.band(&signal);
    match metric {
        "rms" => band.rms = v,
        "p95" => band.p95 = v,
        "max" => band.max = v,
        other => return Err(usage(format!("`{other}` is not a metric: rms, p95 or max"))),
    }
    Ok((name.to_owned(), band))
}

/// The report of one log, as printed.
fn report_text(log: &Path, scenario: &Scenario, r: &ConformReport) -> String {
    let mut out = format!(
        "{} {}: {} frames over {:.3} s against the twin of scenario `{}`: {}\n",
        r.label(),
        log.display(),
        r.frames,
        r.span.as_secs_f64(),
        scenario.name,
        r.summary()
    );
    for s in &r.signals {
        let mark = match s.verdict {
            conform::compare::Verdict::Pass => "✓",
            conform::compare::Verdict::Fail(_) => "✗",
            conform::compare::Verdict::NotEvaluated(_) => "–",
        };
        let _ = writeln!(
            out,
            "      {mark} {:<28} {}",
            s.signal.name(),
            output::line(s)
        );
    }
    let e = &r.events;
    let worst = e
        .matched
        .iter()
        .map(|m| m.offset_ns().abs())
        .max()
        .unwrap_or(0);
    let mark = if e.verdict.failed() { "✗" } else { "✓" };
    let _ = writeln!(
        out,
        "      {mark} events: {} matched (largest offset {:.1} ms), {} missing in the twin, {} extra",
        e.matched.len(),
        worst as f64 * 1e-6,
        e.missing.len(),
        e.extra.len()
    );
    out
}

pub(super) fn conform(args: &ConformArgs) -> Result<u8, CliError> {
    let (job, _, cfg) = inputs(&args.input)?;
    let c = thresholds(args, &job.scenario)?;
    let mut tests = Vec::new();
    let (mut failed, mut output_failed) = (false, false);
    for log in &args.input.logs {
        let (report, replayed) =
            conform::conform_log(log, &job.scenario, &cfg, &options(&args.input), &c)?;
        let text = report_text(log, &job.scenario, &report);
        crate::say!("{}", text.trim_end());
        failed |= !report.passed();
        if !args.no_record {
            let dir = output::dir_for(&args.out, log);
            match output::write(
                &dir,
                &job,
                conform::seed_of(&job.scenario),
                &replayed,
                &report,
            ) {
                Ok(mcap) => crate::say!("      outputs: {} and an SVG per signal", mcap.display()),
                Err(e) => {
                    crate::warn!("error: {e}");
                    output_failed = true;
                }
            }
        }
        let name = format!("{} {}", job.scenario.name, log.display());
        let passed = report.passed();
        tests.push(crate::report::junit_case(
            &name,
            "conform",
            passed,
            &report.summary(),
            &text,
        ));
    }
    if let Some(path) = &args.junit
        && let Err(e) = crate::report::write_suite(path, "conform", tests)
    {
        crate::warn!(
            "error: failed to write JUnit report {}: {e}",
            path.display()
        );
        output_failed = true;
    }
    Ok(if output_failed {
        exit::OUTPUT_FAILED
    } else if failed {
        exit::CHECK_FAILED
    } else {
        exit::OK
    })
}

/// A `--param` the scenario sets itself cannot be fitted into the config file: the
/// scenario's value would replace it in every run.
fn check_params(params: &[String], scenario: &Scenario) -> Result<(), CliError> {
    match params
        .iter()
        .find(|p| scenario.twin.iter().any(|(s, _)| s == *p))
    {
        Some(p) => Err(CliError::Usage(format!(
            "--param {p}: the scenario sets it (`twin:`), so a fitted value in the config file \
             would never be used; fit it with a scenario that leaves it to the config"
        ))),
        None => Ok(()),
    }
}

pub(super) fn fit(args: &FitArgs) -> Result<u8, CliError> {
    let (job, base, cfg) = inputs(&args.input)?;
    check_params(&args.params, &job.scenario)?;
    let runs = args
        .input
        .logs
        .iter()
        .map(|log| crate::offline::read_run(log, &job.scenario, &options(&args.input)))
        .collect::<Result<Vec<_>, _>>()?;
    let runs: Vec<fit::FitRun> = runs.into_iter().map(fit::FitRun::new).collect();
    let start = std::time::Instant::now();
    let report = fit::fit(
        &runs,
        &cfg,
        &args.params,
        &job.scenario.conformance,
        conform::seed_of(&job.scenario),
    )?;
    crate::say!(
        "{}",
        fit_text(&report, runs.len(), start.elapsed().as_secs_f64()).trim_end()
    );
    let fitted =
        fit::apply(&base, &report.estimates).map_err(|e| CliError::Usage(e.to_string()))?;
    crate::sweep::run::write_twin_yaml(&fitted, &args.out)?;
    crate::say!(
        "wrote {}: load it with `harness run --twin-config {0}` or `twin serve --config {0}`",
        args.out.display()
    );
    Ok(exit::OK)
}

fn fit_text(r: &fit::FitReport, logs: usize, wall_s: f64) -> String {
    let mut out = format!(
        "fit of {} parameter(s) over {logs} log(s), {} residuals: weighted residual RMS {:.3} → {:.3} ({} replays in {wall_s:.1} s; {})\n",
        r.estimates.len(),
        r.residuals,
        r.rms_before,
        r.rms_after,
        r.replays,
        r.termination
    );
    for e in &r.estimates {
        let _ = writeln!(
            out,
            "  {:<36} {:>12.6}  95 % CI [{:.6}, {:.6}]  (start {}, excitation {:.3})",
            e.path, e.value, e.ci95.0, e.ci95.1, e.start, e.excitation
        );
    }
    let _ = writeln!(out, "  residual RMS per signal, start → estimate:");
    for s in &r.signals {
        let _ = writeln!(
            out,
            "    {:<30} {:>9.4} → {:>9.4} {}",
            s.name, s.before, s.after, s.unit
        );
    }
    for &(i, j, rho) in &r.correlated {
        let _ = writeln!(
            out,
            "warning: {} and {} are correlated (ρ = {rho:+.2}): these logs tell them apart poorly, their errors trade off beyond their intervals; record a run that moves them apart, or fit one of them",
            r.estimates[i].path, r.estimates[j].path
        );
    }
    for e in r.estimates.iter().filter(|e| e.unexcited) {
        let _ = writeln!(
            out,
            "warning: {} is not excited by these logs (its Jacobian column is {:.1e} of the largest, its interval [{:.4}, {:.4}]): the estimate means little; record a run that moves what it acts on",
            e.path, e.excitation, e.ci95.0, e.ci95.1
        );
    }
    out
}
