//! Calibration (`harness fit`): the twin parameters that make the replayed runs match their
//! logs best, by nonlinear least squares (`levenberg-marquardt`, MINPACK's exact LM).
//!
//! The residuals are every measured sample of every compared signal of every log, minus
//! the twin's prediction at that instant, divided by the signal's conformance band RMS
//! (so that degrees, millimetres and amperes weigh by how closely each must agree). The
//! parameters are fitted as `ln(value / start)`: they stay positive (as every fitted
//! TwinConfig value must) and a step is relative. The Jacobian is by forward differences
//! of [`FD_STEP`], each column a replay of every log, on all cores.
//!
//! At the optimum the covariance is s²(JᵀJ)⁻¹ with s² = ‖r‖²/(m − n); a parameter whose
//! Jacobian column is near zero, or whose interval is wider than its value, is one the
//! logs do not excite.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra_lm::{DMatrix, DVector, Dyn, Owned};

use hil_time::TimeNs;
use twin::model::ConfigValue;

use super::replay::{self, Traces};
use crate::offline::LoggedRun;
use crate::scenario::model::{ConformSignal, Conformance};

/// The relative step of the Jacobian's differences (in `ln(value)`): large enough that
/// the DBC's rounding of each value (a few parts per thousand of a move) does not swamp
/// the difference.
pub const FD_STEP: f64 = 0.02;
/// z of a two-sided 95 % interval.
const Z95: f64 = 1.959_964;
/// A parameter whose interval's half-width exceeds this fraction of its value is reported
/// as not excited.
const UNEXCITED_REL: f64 = 0.5;
/// Estimates correlated beyond this (|ρ| of the covariance at the optimum) are reported.
pub const CORRELATED: f64 = 0.9;
/// A Jacobian column below this fraction of the largest one's norm is not excited.
const MIN_EXCITATION: f64 = 1e-3;

/// Why a fit cannot run.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// A `--param` path the twin does not have, or not a positive number.
    #[error("--param {path}: {why}")]
    Param {
        /// The path.
        path: String,
        /// Why.
        why: String,
    },
    /// The logs hold no sample to fit.
    #[error("the logs hold no sample of a compared signal: nothing to fit")]
    NoResiduals,
}

/// One log, ready to be replayed again and again.
#[derive(Debug, Clone)]
pub struct FitRun {
    /// The log's run.
    pub run: LoggedRun,
    frames: Vec<transport::TimedFrame>,
    measured: Traces,
}

impl FitRun {
    /// `run`, with its measured traces.
    pub fn new(run: LoggedRun) -> Self {
        let frames: Vec<_> = run.frames().collect();
        let measured = replay::traces(&frames);
        Self {
            run,
            frames,
            measured,
        }
    }

    fn predicted(&self, cfg: &twin::Config, seed: u64) -> Traces {
        let end = TimeNs(self.run.span().0);
        replay::traces(&replay::replay(&self.frames, end, cfg, seed))
    }
}

/// One fitted parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Its dotted path.
    pub path: String,
    /// Where the fit started.
    pub start: f64,
    /// The estimate.
    pub value: f64,
    /// The 95 % interval (from the covariance at the optimum).
    pub ci95: (f64, f64),
    /// The Jacobian column's norm against the largest one's.
    pub excitation: f64,
    /// The logs do not excite it: its column is near zero or its interval wider than half
    /// its value.
    pub unexcited: bool,
}

/// How one signal's residual went.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalFit {
    /// `Message.Signal`.
    pub name: String,
    /// Its unit.
    pub unit: &'static str,
    /// Residual RMS at the start, in the unit.
    pub before: f64,
    /// The same at the estimate.
    pub after: f64,
}

/// A fit's result.
#[derive(Debug, Clone)]
pub struct FitReport {
    /// Each parameter, in `--param` order.
    pub estimates: Vec<Estimate>,
    /// RMS of the weighted residuals (residual / band RMS) at the start.
    pub rms_before: f64,
    /// The same at the estimate.
    pub rms_after: f64,
    /// Residuals (samples) fitted.
    pub residuals: usize,
    /// Replays run.
    pub replays: usize,
    /// The optimiser's reason to stop.
    pub termination: String,
    /// Per compared signal the logs carry, its residual RMS at the start and at the
    /// estimate.
    pub signals: Vec<SignalFit>,
    /// Pairs of parameters (indices) whose estimates are correlated beyond
    /// [`CORRELATED`]: the logs tell them apart poorly, and their errors trade off.
    pub correlated: Vec<(usize, usize, f64)>,
}

/// The least-squares problem: parameters `x` (ln of value over start) to residuals.
struct Problem<'a> {
    runs: &'a [FitRun],
    base: &'a twin::Config,
    paths: &'a [String],
    start: Vec<f64>,
    weights: Vec<f64>,
    seed: u64,
    x: DVector<f64>,
    /// The residuals at `x`, once computed (LM asks for them, then for the Jacobian).
    cached: std::sync::Mutex<Option<DVector<f64>>>,
    replays: std::sync::atomic::AtomicUsize,
}

impl Problem<'_> {
    fn config(&self, x: &DVector<f64>) -> Option<twin::Config> {
        let mut model = self.base.model.clone();
        for (i, path) in self.paths.iter().enumerate() {
            let v = self.start[i] * x[i].exp();
            model = model.with_path(path, ConfigValue::Number(v)).ok()?;
        }
        Some(twin::Config {
            model,
            ..self.base.clone()
        })
    }

    /// The residuals at each of `xs`, the replays spread over the cores.
    fn evaluate(&self, xs: &[DVector<f64>]) -> Vec<Option<DVector<f64>>> {
        let cfgs: Vec<Option<twin::Config>> = xs.iter().map(|x| self.config(x)).collect();
        let jobs: Vec<(usize, usize)> = (0..xs.len())
            .flat_map(|c| (0..self.runs.len()).map(move |r| (c, r)))
            .filter(|(c, _)| cfgs[*c].is_some())
            .collect();
        let traces = parallel(&jobs, |&(c, r)| {
            let cfg = cfgs[c].as_ref().expect("filtered above");
            self.runs[r].predicted(cfg, self.seed)
        });
        self.replays
            .fetch_add(jobs.len(), std::sync::atomic::Ordering::Relaxed);
        let mut per_config: Vec<Vec<Option<Traces>>> = vec![vec![None; self.runs.len()]; xs.len()];
        for ((c, r), t) in jobs.into_iter().zip(traces) {
            per_config[c][r] = Some(t);
        }
        per_config
            .into_iter()
            .map(|ts| {
                let ts: Option<Vec<Traces>> = ts.into_iter().collect();
                ts.map(|ts| residuals(self.runs, &ts, &self.weights))
            })
            .collect()
    }
}

/// `f` over `items` on all cores, results in order.
fn parallel<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = items.len().div_ceil(threads.max(1)).max(1);
    std::thread::scope(|s| {
        let handles: Vec<_> = items
            .chunks(chunk)
            .map(|part| s.spawn(|| part.iter().map(&f).collect::<Vec<R>>()))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    })
}

/// Every measured sample minus the prediction there, weighted; a sample outside the
/// prediction's span (or of a signal the twin never sent) counts 0, so the vector's length
/// never depends on the parameters.
fn residuals(runs: &[FitRun], predicted: &[Traces], weights: &[f64]) -> DVector<f64> {
    let mut out = Vec::new();
    for (run, pred) in runs.iter().zip(predicted) {
        for (i, measured) in run.measured.signals.iter().enumerate() {
            let p = &pred.signals[i];
            let mut cursor = 0;
            for &(t, m) in measured {
                let r = super::compare::value_at(p, t, &mut cursor).map_or(0.0, |v| m - v);
                out.push(r / weights[i]);
            }
        }
    }
    DVector::from_vec(out)
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.x.copy_from(x);
        *self
            .cached
            .get_mut()
            .unwrap_or_else(std::sync::PoisonError::into_inner) = None;
    }

    fn params(&self) -> DVector<f64> {
        self.x.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let mut cached = self
            .cached
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if cached.is_none() {
            *cached = self.evaluate(std::slice::from_ref(&self.x)).pop().flatten();
        }
        cached.clone()
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let n = self.x.len();
        let r0 = self.residuals()?;
        let xs: Vec<DVector<f64>> = (0..n)
            .map(|i| {
                let mut x = self.x.clone();
                x[i] += FD_STEP;
                x
            })
            .collect();
        let rs: Option<Vec<DVector<f64>>> = self.evaluate(&xs).into_iter().collect();
        let rs = rs?;
        let mut j = DMatrix::zeros(r0.len(), n);
        for (i, r) in rs.iter().enumerate() {
            j.set_column(i, &((r - &r0) / FD_STEP));
        }
        Some(j)
    }
}

/// Per signal (of those the logs carry) the RMS, in its unit, of `before` and `after`:
/// residual vectors laid out as [`residuals`] lays them out.
fn signal_rms(
    runs: &[FitRun],
    weights: &[f64],
    before: &DVector<f64>,
    after: &DVector<f64>,
) -> Vec<SignalFit> {
    let signals = ConformSignal::all();
    let mut sums = vec![(0.0, 0.0, 0usize); signals.len()];
    let mut k = 0;
    for run in runs {
        for (i, measured) in run.measured.signals.iter().enumerate() {
            for _ in measured {
                let w = weights[i];
                sums[i].0 += (before[k] * w).powi(2);
                sums[i].1 += (after[k] * w).powi(2);
                sums[i].2 += 1;
                k += 1;
            }
        }
    }
    signals
        .iter()
        .zip(sums)
        .filter(|(_, (_, _, n))| *n > 0)
        .map(|(s, (b, a, n))| SignalFit {
            name: s.name(),
            unit: s.signal.unit,
            before: (b / n as f64).sqrt(),
            after: (a / n as f64).sqrt(),
        })
        .collect()
}

/// The start values of `paths` on `base`: each a positive number.
fn start_values(base: &twin::Config, paths: &[String]) -> Result<Vec<f64>, FitError> {
    paths
        .iter()
        .map(|p| match base.model.get_path(p) {
            Ok(ConfigValue::Number(v)) if v.is_finite() && v > 0.0 => Ok(v),
            Ok(v) => Err(FitError::Param {
                path: p.clone(),
                why: format!(
                    "is {v:?}: only a positive number can be fitted (its ln is what the fit moves)"
                ),
            }),
            Err(e) => Err(FitError::Param {
                path: p.clone(),
                why: e.to_string(),
            }),
        })
        .collect()
}

/// Fits `paths` of `base` (the scenario's twin) to `runs`. `conformance` weighs each
/// signal by its band's RMS.
///
/// # Errors
/// [`FitError`]: a path that cannot be fitted, or logs with nothing to fit.
pub fn fit(
    runs: &[FitRun],
    base: &twin::Config,
    paths: &[String],
    conformance: &Conformance,
    seed: u64,
) -> Result<FitReport, FitError> {
    let start = start_values(base, paths)?;
    let weights: Vec<f64> = ConformSignal::all()
        .iter()
        .map(|s| conformance.band(s).rms)
        .collect();
    let problem = Problem {
        runs,
        base,
        paths,
        start: start.clone(),
        weights,
        seed,
        x: DVector::zeros(paths.len()),
        cached: std::sync::Mutex::new(None),
        replays: Default::default(),
    };
    let r0 = problem.residuals().ok_or(FitError::NoResiduals)?;
    if r0.is_empty() {
        return Err(FitError::NoResiduals);
    }
    let (problem, report) = LevenbergMarquardt::new()
        .with_ftol(1e-6)
        .with_xtol(1e-4)
        .with_patience(20)
        .minimize(problem);
    let r = problem.residuals().unwrap_or_else(|| r0.clone());
    let j = problem.jacobian();
    let rms = |r: &DVector<f64>| (r.norm_squared() / r.len() as f64).sqrt();
    let signals = signal_rms(runs, &problem.weights, &r0, &r);
    let (estimates, correlated) = estimates(paths, &start, &problem.x, &r, j.as_ref());
    Ok(FitReport {
        rms_before: rms(&r0),
        rms_after: rms(&r),
        residuals: r.len(),
        replays: problem.replays.load(std::sync::atomic::Ordering::Relaxed),
        termination: format!("{:?}", report.termination),
        estimates,
        correlated,
        signals,
    })
}

/// Each estimate with its interval from s²(JᵀJ)⁻¹ (in ln(value), mapped back), and its
/// excitation, and the pairs correlated beyond [`CORRELATED`]. A column near zero is left
/// out of the inverse (its parameter is not excited: its interval is unbounded), so the
/// others still get theirs.
fn estimates(
    paths: &[String],
    start: &[f64],
    x: &DVector<f64>,
    r: &DVector<f64>,
    j: Option<&DMatrix<f64>>,
) -> (Vec<Estimate>, Vec<(usize, usize, f64)>) {
    let n = paths.len();
    let norms: Vec<f64> = (0..n)
        .map(|i| j.map_or(0.0, |j| j.column(i).norm()))
        .collect();
    let largest = norms.iter().copied().fold(0.0, f64::max);
    let excitation: Vec<f64> = norms
        .iter()
        .map(|v| if largest > 0.0 { v / largest } else { 0.0 })
        .collect();
    let kept: Vec<usize> = (0..n)
        .filter(|&i| excitation[i] >= MIN_EXCITATION)
        .collect();
    let s2 = r.norm_squared() / (r.len().saturating_sub(kept.len())).max(1) as f64;
    let cov = j
        .map(|j| j.select_columns(&kept))
        .and_then(|j| (j.transpose() * j).try_inverse())
        .map(|inv| inv * s2);
    let correlated = cov
        .as_ref()
        .map_or_else(Vec::new, |c| correlations(c, &kept));
    let estimates = (0..n)
        .map(|i| {
            let value = start[i] * x[i].exp();
            let sigma = kept
                .iter()
                .position(|&k| k == i)
                .and_then(|k| cov.as_ref().map(|c| c[(k, k)].max(0.0).sqrt()))
                .unwrap_or(f64::INFINITY);
            let ci95 = (value * (-Z95 * sigma).exp(), value * (Z95 * sigma).exp());
            let half_rel = (ci95.1 - ci95.0) / (2.0 * value);
            Estimate {
                path: paths[i].clone(),
                start: start[i],
                value,
                ci95,
                excitation: excitation[i],
                unexcited: excitation[i] < MIN_EXCITATION
                    || half_rel.is_nan()
                    || half_rel > UNEXCITED_REL,
            }
        })
        .collect();
    (estimates, correlated)
}

/// (i, j, ρ) for the parameters `kept[a]`, `kept[b]` whose correlation in `cov` exceeds
/// [`CORRELATED`].
fn correlations(cov: &DMatrix<f64>, kept: &[usize]) -> Vec<(usize, usize, f64)> {
    let mut out = Vec::new();
    for a in 0..kept.len() {
        for b in a + 1..kept.len() {
            let rho = cov[(a, b)] / (cov[(a, a)] * cov[(b, b)]).sqrt();
            if rho.abs() > CORRELATED {
                out.push((kept[a], kept[b], rho));
            }
        }
    }
    out
}

/// `base` with each estimate set (the configuration file a fit writes: the scenario's
/// carcass and `twin:` values stay the scenario's).
///
/// # Errors
/// An estimate the configuration refuses.
pub fn apply(
    base: &twin::Config,
    estimates: &[Estimate],
) -> Result<twin::Config, twin::model::PathError> {
    let model = estimates.iter().try_fold(base.model.clone(), |m, e| {
        m.with_path(&e.path, ConfigValue::Number(e.value))
    })?;
    Ok(twin::Config {
        model,
        ..base.clone()
    })
}
