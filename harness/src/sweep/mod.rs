//! Parameter sweeps: one scenario run many times against the in-process twin, each sample
//! with twin-config parameters drawn from distributions, and what the samples add up to.
//!
//! The modules below are the pure core of `harness sweep`; [`run`] is its driver (the
//! samples on all cores, the failures recorded, the outputs written) and [`margins`] what it
//! measures in each run.
//!
//! # Layout
//! - [`dist`]: `uniform(a,b)`, `normal(mu,sigma)`, `pct(±p)`, `list(…)`, `grid(a,b,n)`
//!   and the `PATH=DIST` of one `--vary`, read from text.
//! - [`plan`]: the samples' values (list/grid enumerated, the rest by Latin hypercube), their
//!   run seeds, and shards.
//! - [`stats`]: Wilson interval, quantiles, histograms, Spearman's rank correlation.
//! - [`result`]: each sample's [`SampleOutcome`], a shard's results file (JSON), the CSV.
//! - [`merge`](mod@merge): shards' results into the whole sweep's, checked.
//! - [`report`]: the [`SweepReport`] and its terminal summary; [`svg`]: its plot.
//! - [`margins`]: each check's margin in one run, from the measured state (a runner `Sink`).
//! - [`run`]: the driver: [`run::Sweep`] runs the samples and records the failing ones.

pub mod dist;
pub mod margins;
pub mod merge;
pub mod plan;
pub mod report;
pub mod result;
pub mod run;
pub mod stats;
pub mod svg;

pub use dist::{Dist, DistError, Vary};
pub use merge::{MergeError, merge, merge_files, merge_labelled};
pub use plan::{Plan, PlanError, SamplePoint, Shard, in_shard, run_seed};
pub use report::{ReportError, SweepReport};
pub use result::{ResultError, SampleOutcome, ShardResults, SweepHeader, write_csv};
pub use svg::{SvgError, write_svg};
