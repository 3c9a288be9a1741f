//! Measured against predicted: per signal the residual's RMS, 95th percentile and
//! maximum on a common 1 ms grid, the time lag by cross-correlation; the events matched
//! one to one.

use hil_time::{DurationNs, TimeNs};

use super::replay::{Event, Traces};
use crate::scenario::model::{Band, ConformSignal, Conformance};

/// The grid both traces are read on (linear between samples).
pub const GRID: DurationNs = DurationNs::from_ms(1);
/// Lags searched, either way.
pub const LAG_SEARCH: DurationNs = DurationNs::from_ms(200);
/// A lag is judged only for a signal whose spread is this many band RMS or more.
pub const LAG_MIN_STD_BANDS: f64 = 2.0;
/// The coarse step of the lag search (refined to [`GRID`] around the best).
const LAG_COARSE_STEPS: i64 = 5;

/// How one signal compares.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalResult {
    /// The signal.
    pub signal: ConformSignal,
    /// The band in force.
    pub band: Band,
    /// Grid points compared (0: not evaluated).
    pub points: usize,
    /// Residual (measured − predicted) RMS.
    pub rms: f64,
    /// 95th percentile of |residual|.
    pub p95: f64,
    /// Largest |residual|.
    pub max: f64,
    /// Time lag of the measured signal behind the twin's, ms (negative: ahead); `None`
    /// when the signal does not move beyond its band (nothing to correlate).
    pub lag_ms: Option<f64>,
    /// Why it fails, if it does; why it could not be judged, if it could not.
    pub verdict: Verdict,
}

/// A signal's or the events' verdict.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Verdict {
    /// Within every threshold.
    Pass,
    /// Outside one: which, by how much.
    Fail(String),
    /// Not judged, and why (a signal the log does not carry): never a pass.
    NotEvaluated(String),
}

impl Verdict {
    /// Whether this is a failure.
    pub fn failed(&self) -> bool {
        matches!(self, Self::Fail(_))
    }
}

/// A measured event and the twin's that matches it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Matched {
    /// The boards'.
    pub measured: Event,
    /// The twin's.
    pub predicted: Event,
}

impl Matched {
    /// The twin's time minus the boards', ns.
    pub fn offset_ns(&self) -> i64 {
        self.predicted.at.0 as i64 - self.measured.at.0 as i64
    }
}

/// How the events compare.
#[derive(Debug, Clone, PartialEq)]
pub struct EventResult {
    /// Each measured event with the twin's.
    pub matched: Vec<Matched>,
    /// Measured events the twin did not show.
    pub missing: Vec<Event>,
    /// The twin's events the boards did not show.
    pub extra: Vec<Event>,
    /// The verdict.
    pub verdict: Verdict,
}

/// `trace` at `t`, linear between its samples; `None` outside them. `cursor` remembers
/// where the last read was (reads go forward in time).
pub fn value_at(trace: &[(TimeNs, f64)], t: TimeNs, cursor: &mut usize) -> Option<f64> {
    while *cursor + 1 < trace.len() && trace[*cursor + 1].0 <= t {
        *cursor += 1;
    }
    let (t0, v0) = *trace.get(*cursor)?;
    if t < t0 {
        return None;
    }
    match trace.get(*cursor + 1) {
        Some(&(t1, v1)) if t1 > t0 => {
            let f = (t.0 - t0.0) as f64 / (t1.0 - t0.0) as f64;
            Some(v0 + f * (v1 - v0))
        }
        Some(_) => Some(v0),
        None => (t == t0).then_some(v0),
    }
}

/// Both traces on the grid where both have samples: (measured, predicted) per point.
pub fn on_grid(measured: &[(TimeNs, f64)], predicted: &[(TimeNs, f64)]) -> Vec<(f64, f64)> {
    let (Some(m0), Some(p0), Some(m1), Some(p1)) = (
        measured.first(),
        predicted.first(),
        measured.last(),
        predicted.last(),
    ) else {
        return Vec::new();
    };
    let start = m0.0.max(p0.0).0.div_ceil(GRID.0) * GRID.0;
    let end = m1.0.min(p1.0).0;
    let (mut cm, mut cp) = (0, 0);
    (start..=end)
        .step_by(GRID.0 as usize)
        .filter_map(|t| {
            let t = TimeNs(t);
            Some((
                value_at(measured, t, &mut cm)?,
                value_at(predicted, t, &mut cp)?,
            ))
        })
        .collect()
}

/// The 95th percentile of |r| (nearest rank).
fn p95(abs: &mut [f64]) -> f64 {
    abs.sort_unstable_by(f64::total_cmp);
    let rank = ((abs.len() as f64) * 0.95).ceil() as usize;
    abs[rank.clamp(1, abs.len()) - 1]
}

/// Pearson's correlation of `m(k)` with `p(k − lag)` over the points both have.
fn pearson(pairs: &[(f64, f64)], lag: i64) -> f64 {
    let n = pairs.len() as i64;
    let (lo, hi) = (lag.max(0), n + lag.min(0));
    let k = (hi - lo).max(1) as f64;
    let (mut sm, mut sp, mut smm, mut spp, mut smp) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in lo..hi {
        let (m, p) = (pairs[i as usize].0, pairs[(i - lag) as usize].1);
        sm += m;
        sp += p;
        smm += m * m;
        spp += p * p;
        smp += m * p;
    }
    let cov = smp - sm * sp / k;
    let var = (smm - sm * sm / k) * (spp - sp * sp / k);
    if var > 0.0 {
        cov / var.sqrt()
    } else {
        f64::NEG_INFINITY
    }
}

/// The lag (grid steps, within ±`max_steps`) that best aligns `m` with `p`: the maximum of
/// Pearson's correlation of m(k) with p(k − L) over their overlap, searched every
/// [`LAG_COARSE_STEPS`] and refined around the best; `None` when either is flat.
pub fn lag_steps(pairs: &[(f64, f64)], max_steps: i64) -> Option<i64> {
    let n = pairs.len() as i64;
    let spread = |f: fn(&(f64, f64)) -> f64| {
        let (lo, hi) = pairs
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        hi - lo
    };
    if n < 4 || spread(|x| x.0) < 1e-9 || spread(|x| x.1) < 1e-9 {
        return None;
    }
    let max_steps = max_steps.min(n / 2);
    let best = |lags: &mut dyn Iterator<Item = i64>| {
        lags.map(|l| (pearson(pairs, l), l))
            .max_by(|a, b| a.0.total_cmp(&b.0).then(b.1.abs().cmp(&a.1.abs())))
            .map(|(_, l)| l)
    };
    let coarse = best(&mut (-max_steps..=max_steps).step_by(LAG_COARSE_STEPS as usize))?;
    let lo = (coarse - LAG_COARSE_STEPS + 1).max(-max_steps);
    let hi = (coarse + LAG_COARSE_STEPS - 1).min(max_steps);
    best(&mut (lo..=hi))
}

/// Whether the measured signal moves enough for a lag to mean something: its standard
/// deviation is at least [`LAG_MIN_STD_BANDS`] times its band's RMS. A signal that stays
/// within its residual band (a current that hardly leaves 0 A, in steps of 0.02 A) has
/// nothing to align: its correlation peak is noise.
fn moves(pairs: &[(f64, f64)], band: &Band) -> bool {
    let n = pairs.len() as f64;
    let mean = pairs.iter().map(|p| p.0).sum::<f64>() / n;
    let var = pairs.iter().map(|p| (p.0 - mean).powi(2)).sum::<f64>() / n;
    var.sqrt() >= LAG_MIN_STD_BANDS * band.rms
}

/// One signal, measured against predicted, judged with `c`.
pub fn signal(
    s: ConformSignal,
    measured: &[(TimeNs, f64)],
    predicted: &[(TimeNs, f64)],
    c: &Conformance,
) -> SignalResult {
    let band = c.band(&s);
    let pairs = on_grid(measured, predicted);
    let mut result = SignalResult {
        signal: s,
        band,
        points: pairs.len(),
        rms: f64::NAN,
        p95: f64::NAN,
        max: f64::NAN,
        lag_ms: None,
        verdict: Verdict::Pass,
    };
    if pairs.is_empty() {
        result.verdict = match (measured.is_empty(), predicted.is_empty()) {
            (true, _) => Verdict::NotEvaluated("the log holds no sample of it".into()),
            (false, true) => Verdict::Fail("the boards sent it, the twin never did".into()),
            _ => Verdict::NotEvaluated("the log's and the twin's samples do not overlap".into()),
        };
        return result;
    }
    let mut abs: Vec<f64> = pairs.iter().map(|(m, p)| (m - p).abs()).collect();
    result.rms = (abs.iter().map(|r| r * r).sum::<f64>() / abs.len() as f64).sqrt();
    result.max = abs.iter().copied().fold(0.0, f64::max);
    result.p95 = p95(&mut abs);
    let max_steps = (LAG_SEARCH.0 / GRID.0) as i64;
    result.lag_ms = moves(&pairs, &band)
        .then(|| lag_steps(&pairs, max_steps))
        .flatten()
        .map(|l| l as f64 * GRID.as_secs_f64() * 1e3);
    result.verdict = judge(&result, c);
    result
}

fn judge(r: &SignalResult, c: &Conformance) -> Verdict {
    let b = &r.band;
    let mut over = Vec::new();
    for (what, value, limit) in [
        ("RMS", r.rms, b.rms),
        ("p95", r.p95, b.p95),
        ("max", r.max, b.max),
    ] {
        // NaN (nothing compared) is no pass.
        if value.is_nan() || value > limit {
            over.push(format!("{what} {value:.4} > {limit}"));
        }
    }
    let max_lag_ms = c.max_lag.as_secs_f64() * 1e3;
    if let Some(lag) = r.lag_ms.filter(|l| l.abs() > max_lag_ms) {
        over.push(format!("lag {lag:+.0} ms beyond ±{max_lag_ms:.0} ms"));
    }
    if over.is_empty() {
        Verdict::Pass
    } else {
        Verdict::Fail(over.join(", "))
    }
}

/// Every compared signal of `measured` against `predicted`.
pub fn signals(measured: &Traces, predicted: &Traces, c: &Conformance) -> Vec<SignalResult> {
    ConformSignal::all()
        .into_iter()
        .enumerate()
        .map(|(i, s)| signal(s, &measured.signals[i], &predicted.signals[i], c))
        .collect()
}

/// The events matched one to one in order, per kind: each measured event with the twin's
/// next unmatched one of the same kind.
pub fn events(measured: &[Event], predicted: &[Event], c: &Conformance) -> EventResult {
    let mut used = vec![false; predicted.len()];
    let mut matched = Vec::new();
    let mut missing = Vec::new();
    for m in measured {
        let found = (0..predicted.len()).find(|&j| !used[j] && predicted[j].kind == m.kind);
        match found {
            Some(j) => {
                used[j] = true;
                matched.push(Matched {
                    measured: *m,
                    predicted: predicted[j],
                });
            }
            None => missing.push(*m),
        }
    }
    let extra: Vec<Event> = (0..predicted.len())
        .filter(|&j| !used[j])
        .map(|j| predicted[j])
        .collect();
    let limit_ns = c.max_event_offset.0 as i64;
    let late = matched.iter().find(|m| m.offset_ns().abs() > limit_ns);
    let verdict = if let Some(e) = missing.first() {
        Verdict::Fail(format!(
            "{} at {:.3} s: the twin did not show it",
            e.kind,
            e.at.as_secs_f64()
        ))
    } else if let Some(e) = extra.first() {
        Verdict::Fail(format!(
            "the twin showed {} at {:.3} s: the boards did not",
            e.kind,
            e.at.as_secs_f64()
        ))
    } else if let Some(m) = late {
        Verdict::Fail(format!(
            "{} at {:.3} s: the twin's {:+.1} ms off (limit ±{:.0} ms)",
            m.measured.kind,
            m.measured.at.as_secs_f64(),
            m.offset_ns() as f64 * 1e-6,
            c.max_event_offset.as_secs_f64() * 1e3
        ))
    } else {
        Verdict::Pass
    };
    EventResult {
        matched,
        missing,
        extra,
        verdict,
    }
}
