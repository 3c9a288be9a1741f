//! The statistics of a sweep: a pass rate's Wilson interval, order statistics, histograms,
//! Spearman's rank correlation and the normal quantile.
//!
//! Every function here depends on its inputs' order only where it says so, and gives
//! `None` rather than NaN when a statistic does not exist (no data, zero variance).

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, Normal};

/// `Φ⁻¹(0.975)`: the two-sided 95 % point of the standard normal.
pub const Z_95: f64 = 1.959_963_984_540_054;

/// The name of the correlation the report gives, for its readers.
pub const CORRELATION_METHOD: &str = "Spearman rank correlation";

/// A closed interval of a proportion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

/// The standard normal's quantile `Φ⁻¹(p)` for `0 < p < 1` (statrs' inverse CDF, through
/// the inverse complementary error function); `None` outside that open interval.
pub fn normal_quantile(p: f64) -> Option<f64> {
    (p > 0.0 && p < 1.0).then(|| Normal::standard().inverse_cdf(p))
}

/// The Wilson score interval of `successes` in `trials` at normal point `z` (e.g. [`Z_95`]):
/// `(p̂ + z²/2n ± z·√(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n)`, clipped to [0, 1]. `None` for no
/// trials or more successes than trials.
pub fn wilson_interval(successes: u64, trials: u64, z: f64) -> Option<Interval> {
    if trials == 0 || successes > trials {
        return None;
    }
    let n = trials as f64;
    let p = successes as f64 / n;
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z / denom * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    Some(Interval {
        lo: (centre - half).clamp(0.0, 1.0),
        hi: (centre + half).clamp(0.0, 1.0),
    })
}

/// The `p`-quantile of ascending `sorted` values, interpolated linearly between order
/// statistics (Hyndman and Fan's type 7, R's and NumPy's default): at `h = (n−1)p`,
/// `x[⌊h⌋] + (h − ⌊h⌋)(x[⌊h⌋+1] − x[⌊h⌋])`. `None` for no values or `p` outside [0, 1].
pub fn quantile_sorted(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() || !(0.0..=1.0).contains(&p) {
        return None;
    }
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let x0 = *sorted.get(lo)?;
    match sorted.get(lo + 1) {
        Some(x1) => Some(x0 + (h - h.floor()) * (x1 - x0)),
        None => Some(x0),
    }
}

/// Order statistics and mean of a set of values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Finite values counted.
    pub count: u64,
    /// Smallest.
    pub min: f64,
    /// 5th percentile.
    pub p05: f64,
    /// 25th percentile.
    pub p25: f64,
    /// Median.
    pub median: f64,
    /// 75th percentile.
    pub p75: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest.
    pub max: f64,
    /// Mean (summed in ascending order, so the input's order never changes a bit of it).
    pub mean: f64,
}

/// The summary of the finite `values` (others are left out), whatever their order; `None`
/// if none is finite. Percentiles as [`quantile_sorted`].
pub fn summarize(values: &[f64]) -> Option<Summary> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let q = |p| quantile_sorted(&v, p);
    Some(Summary {
        count: v.len() as u64,
        min: *v.first()?,
        p05: q(0.05)?,
        p25: q(0.25)?,
        median: q(0.5)?,
        p75: q(0.75)?,
        p95: q(0.95)?,
        max: *v.last()?,
        mean: v.iter().sum::<f64>() / v.len() as f64,
    })
}

/// Counts in equal bins from the smallest to the largest value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// Left edge of the first bin: the smallest value.
    pub lo: f64,
    /// Right edge of the last bin: the largest value (which that bin includes).
    pub hi: f64,
    /// Values in each bin; a single bin when all values are equal.
    pub counts: Vec<u64>,
}

impl Histogram {
    /// The histogram of the finite `values` in `bins` equal bins (at least 1); `None` if
    /// none is finite. Bin `k` holds `lo + k·w ≤ x < lo + (k+1)·w`, the last also `x = hi`.
    pub fn new(values: &[f64], bins: usize) -> Option<Self> {
        let finite = || values.iter().copied().filter(|x| x.is_finite());
        let lo = finite().min_by(f64::total_cmp)?;
        let hi = finite().max_by(f64::total_cmp)?;
        let bins = if hi > lo { bins.max(1) } else { 1 };
        let mut counts = vec![0u64; bins];
        for x in finite() {
            let k = ((x - lo) / (hi - lo) * bins as f64).floor();
            let k = if k.is_finite() { k as usize } else { 0 };
            counts[k.min(bins - 1)] += 1;
        }
        Some(Self { lo, hi, counts })
    }

    /// The width of one bin.
    pub fn bin_width(&self) -> f64 {
        (self.hi - self.lo) / self.counts.len().max(1) as f64
    }
}

/// 1-based ranks of `values`, ties given the average of the ranks they span (so `[10, 20,
/// 20, 30]` ranks `[1, 2.5, 2.5, 4]`). Ordered by `f64::total_cmp`.
pub fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut out = vec![0.0; values.len()];
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && values[order[end]] == values[order[start]] {
            end += 1;
        }
        let rank = (start + 1 + end) as f64 / 2.0;
        for &i in &order[start..end] {
            out[i] = rank;
        }
        start = end;
    }
    out
}

/// Pearson's correlation of two equally long series, in [−1, 1]; `None` if shorter than 2,
/// of unequal length, or if either has no variance. Summed in the given order.
pub fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 2 {
        return None;
    }
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        let (dx, dy) = (a - mx, b - my);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    if sxx <= 0.0 || syy <= 0.0 {
        return None;
    }
    let r = sxy / (sxx * syy).sqrt();
    r.is_finite().then(|| r.clamp(-1.0, 1.0))
}

/// Spearman's rank correlation: Pearson's correlation of the average ranks
/// ([`ranks`]) of the pairs where both values are finite. With `y` a 0/1 indicator this is
/// the point-biserial correlation of `x`'s ranks. `None` as for [`pearson`].
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() {
        return None;
    }
    let (fx, fy): (Vec<f64>, Vec<f64>) = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .unzip();
    pearson(&ranks(&fx), &ranks(&fy))
}
