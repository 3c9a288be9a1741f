//! The report of a sweep: pass rate with its Wilson interval, failures per check, each
//! margin's distribution, and which parameters drive each margin and each failure.
//!
//! Everything is computed from the outcomes sorted by index, so the same outcomes in any
//! order, whole or merged from shards, give the same report to the bit.

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};

use super::result::{SampleOutcome, SweepHeader, by_index, margin_names};
use super::stats::{
    CORRELATION_METHOD, Histogram, Interval, Summary, Z_95, spearman, summarize, wilson_interval,
};

/// Bins of each margin's histogram.
pub const HISTOGRAM_BINS: usize = 20;

/// The target name of the correlation with "some check failed".
pub const ANY_FAILURE: &str = "(any check)";

/// Drivers shown per failing check in the text summary.
const TOP_DRIVERS: usize = 3;

/// Why a report was not computed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReportError {
    /// Two outcomes with one index.
    #[error("report the sweep: sample {index} appears twice; expected each index once")]
    DuplicateIndex {
        /// The index.
        index: u64,
    },
    /// An outcome whose values are not aligned with the `--vary` list.
    #[error("report the sweep: sample {index} has {got} parameter values, expected {expected}")]
    ValuesLength {
        /// The sample.
        index: u64,
        /// Values it has.
        got: usize,
        /// Parameters varied.
        expected: usize,
    },
}

/// One margin's distribution over the samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MarginStats {
    /// Order statistics of its finite values.
    pub summary: Summary,
    /// Samples without a finite value of it.
    pub missing: u64,
    /// Its histogram ([`HISTOGRAM_BINS`] bins from min to max).
    pub histogram: Histogram,
}

/// The rank correlation of one parameter with one target (a margin, or a check's failure).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Correlation {
    /// The parameter's path.
    pub parameter: String,
    /// The margin, the check, or [`ANY_FAILURE`].
    pub target: String,
    /// Spearman's rho; `None` when it does not exist (fewer than 2 pairs, or either side
    /// constant).
    pub rho: Option<f64>,
    /// Pairs it was computed from.
    pub n: u64,
}

/// The report of a sweep (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepReport {
    /// The sweep.
    pub header: SweepHeader,
    /// Samples in the report (the plan's [`SweepHeader::total`] once all shards are in).
    pub runs: u64,
    /// Samples that passed.
    pub passed: u64,
    /// `passed / runs`; `None` with no runs.
    pub pass_rate: Option<f64>,
    /// The pass rate's 95 % Wilson score interval.
    pub pass_ci95: Option<Interval>,
    /// Samples each check failed in (checks that never failed are absent).
    pub failures_by_check: BTreeMap<String, u64>,
    /// Each margin's distribution.
    pub margins: BTreeMap<String, MarginStats>,
    /// Every parameter × margin correlation, parameters in `--vary` order, margins sorted.
    pub margin_drivers: Vec<Correlation>,
    /// Every parameter × failing check correlation with the check's 0/1 failure
    /// indicator (point-biserial on ranks), [`ANY_FAILURE`] first, then checks sorted.
    pub failure_drivers: Vec<Correlation>,
    /// How the correlations were computed: [`CORRELATION_METHOD`].
    pub method: String,
}

impl SweepReport {
    /// The report of `outcomes` (in any order) of the sweep `header`.
    pub fn from_outcomes(
        header: &SweepHeader,
        outcomes: &[SampleOutcome],
    ) -> Result<Self, ReportError> {
        let sorted = by_index(outcomes);
        let params = header.parameters();
        for (i, o) in sorted.iter().enumerate() {
            if i > 0 && sorted[i - 1].index == o.index {
                return Err(ReportError::DuplicateIndex { index: o.index });
            }
            if o.values.len() != params.len() {
                return Err(ReportError::ValuesLength {
                    index: o.index,
                    got: o.values.len(),
                    expected: params.len(),
                });
            }
        }
        let runs = sorted.len() as u64;
        let passed = sorted.iter().filter(|o| o.passed).count() as u64;
        let mut failures_by_check = BTreeMap::new();
        for o in &sorted {
            for c in &o.failed_checks {
                *failures_by_check.entry(c.clone()).or_insert(0) += 1;
            }
        }
        let margins = margin_stats(&sorted);
        let (margin_drivers, failure_drivers) = drivers(&params, &sorted, &failures_by_check);
        Ok(Self {
            header: header.clone(),
            runs,
            passed,
            pass_rate: (runs > 0).then(|| passed as f64 / runs as f64),
            pass_ci95: wilson_interval(passed, runs, Z_95),
            failures_by_check,
            margins,
            margin_drivers,
            failure_drivers,
            method: CORRELATION_METHOD.to_owned(),
        })
    }
}

/// A margin's value in each sample (NaN where it has none).
fn margin_column(sorted: &[&SampleOutcome], name: &str) -> Vec<f64> {
    sorted
        .iter()
        .map(|o| o.margins.get(name).copied().unwrap_or(f64::NAN))
        .collect()
}

fn margin_stats(sorted: &[&SampleOutcome]) -> BTreeMap<String, MarginStats> {
    let names = margin_names(sorted.iter().copied());
    names
        .into_iter()
        .filter_map(|name| {
            let col = margin_column(sorted, &name);
            let summary = summarize(&col)?;
            let histogram = Histogram::new(&col, HISTOGRAM_BINS)?;
            let missing = col.len() as u64 - summary.count;
            Some((
                name,
                MarginStats {
                    summary,
                    missing,
                    histogram,
                },
            ))
        })
        .collect()
}

/// The parameter × margin and parameter × failure correlations.
fn drivers(
    params: &[String],
    sorted: &[&SampleOutcome],
    failures: &BTreeMap<String, u64>,
) -> (Vec<Correlation>, Vec<Correlation>) {
    let margin_cols: Vec<(String, Vec<f64>)> = margin_names(sorted.iter().copied())
        .into_iter()
        .map(|m| {
            let col = margin_column(sorted, &m);
            (m, col)
        })
        .collect();
    let indicator = |failed: &dyn Fn(&SampleOutcome) -> bool| -> Vec<f64> {
        sorted
            .iter()
            .map(|o| if failed(o) { 1.0 } else { 0.0 })
            .collect()
    };
    let mut fail_cols = Vec::new();
    if !failures.is_empty() {
        fail_cols.push((ANY_FAILURE.to_owned(), indicator(&|o| !o.passed)));
    }
    for check in failures.keys() {
        fail_cols.push((
            check.clone(),
            indicator(&|o| o.failed_checks.iter().any(|c| c == check)),
        ));
    }
    let correlate = |cols: &[(String, Vec<f64>)]| -> Vec<Correlation> {
        let mut out = Vec::new();
        for (p, param) in params.iter().enumerate() {
            let x: Vec<f64> = sorted.iter().map(|o| o.values[p]).collect();
            for (target, y) in cols {
                let n = x
                    .iter()
                    .zip(y)
                    .filter(|(a, b)| a.is_finite() && b.is_finite())
                    .count() as u64;
                out.push(Correlation {
                    parameter: param.clone(),
                    target: target.clone(),
                    rho: spearman(&x, y),
                    n,
                });
            }
        }
        out
    };
    (correlate(&margin_cols), correlate(&fail_cols))
}

/// A number in about four significant digits, in plain or scientific notation.
fn num(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{x:.3e}")
    } else {
        let digits = if a >= 100.0 {
            1
        } else if a >= 1.0 {
            3
        } else {
            4
        };
        format!("{x:.digits$}")
    }
}

/// The correlations of `list` with `target` that exist, by |rho| descending (then in
/// their order in `list`: parameters in `--vary` order), at most `k`.
pub fn top_drivers<'a>(list: &'a [Correlation], target: &str, k: usize) -> Vec<&'a Correlation> {
    let mut v: Vec<&Correlation> = list
        .iter()
        .filter(|c| c.target == target && c.rho.is_some())
        .collect();
    v.sort_by(|a, b| {
        let (ra, rb) = (a.rho.unwrap_or(0.0).abs(), b.rho.unwrap_or(0.0).abs());
        rb.total_cmp(&ra)
    });
    v.truncate(k);
    v
}

impl SweepReport {
    /// The strongest drivers of the failure of `check` (or [`ANY_FAILURE`]): see
    /// [`top_drivers`].
    pub fn top_failure_drivers(&self, check: &str, k: usize) -> Vec<&Correlation> {
        top_drivers(&self.failure_drivers, check, k)
    }

    /// The strongest drivers of the margin `margin`: see [`top_drivers`].
    pub fn top_margin_drivers(&self, margin: &str, k: usize) -> Vec<&Correlation> {
        top_drivers(&self.margin_drivers, margin, k)
    }

    fn fmt_pass_line(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (Some(rate), Some(ci)) = (self.pass_rate, self.pass_ci95) else {
            return writeln!(f, "no samples ran (of {} planned)", self.header.total);
        };
        write!(
            f,
            "{}/{} passed ({:.1} %, 95 % CI {:.1}–{:.1} %)",
            self.passed,
            self.runs,
            rate * 100.0,
            ci.lo * 100.0,
            ci.hi * 100.0
        )?;
        if self.runs != self.header.total {
            write!(
                f,
                " — {} of {} planned samples",
                self.runs, self.header.total
            )?;
        }
        writeln!(f)
    }
}

impl fmt::Display for SweepReport {
    /// The terminal summary: the pass line, failures per check, each margin's
    /// min / median / max, and the top drivers of each failing check.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.fmt_pass_line(f)?;
        if !self.failures_by_check.is_empty() {
            writeln!(f, "failures per check:")?;
            for (check, n) in &self.failures_by_check {
                writeln!(f, "  {check}: {n}")?;
            }
        }
        if !self.margins.is_empty() {
            writeln!(f, "margins (min / median / max):")?;
            for (name, m) in &self.margins {
                let s = &m.summary;
                write!(
                    f,
                    "  {name}: {} / {} / {}",
                    num(s.min),
                    num(s.median),
                    num(s.max)
                )?;
                if m.missing > 0 {
                    write!(f, " ({} samples without it)", m.missing)?;
                }
                writeln!(f)?;
            }
        }
        if self.failures_by_check.is_empty() {
            return Ok(());
        }
        writeln!(
            f,
            "drivers of each failure ({} with the 0/1 failure, point-biserial on ranks; \
             ρ > 0: larger values fail more):",
            self.method
        )?;
        let targets =
            std::iter::once(ANY_FAILURE).chain(self.failures_by_check.keys().map(String::as_str));
        for target in targets {
            let top = self.top_failure_drivers(target, TOP_DRIVERS);
            let list: Vec<String> = top
                .iter()
                .map(|c| format!("{} ρ = {:+.2}", c.parameter, c.rho.unwrap_or(0.0)))
                .collect();
            let list = if list.is_empty() {
                "none (no parameter varies with it)".to_owned()
            } else {
                list.join(", ")
            };
            writeln!(f, "  {target}: {list}")?;
        }
        Ok(())
    }
}
