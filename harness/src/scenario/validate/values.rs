//! Single values: finite numbers within their [`Bound`], durations in nanoseconds, `[lo, hi]`
//! ranges, speeds with their defaults, counts and signal names.

use super::{ErrorKind, Issue, V, invalid, issue};
use crate::scenario::bounds::{self, Bound};
use crate::scenario::raw::{self, Sp};
use crate::scenario::text::shown;
use crate::scenario::vocab::{Range, Signal};
use hil_time::DurationNs;
use serde_saphyr::Location;

/// The issue of a number that is NaN or infinite.
fn not_finite(x: f64, loc: Location, path: &str, bound: &Bound) -> Issue {
    issue(
        ErrorKind::InvalidNumber,
        loc,
        path,
        format!("{x} is not a finite number"),
        Some(format!(
            "write a finite number (`.nan` and `.inf` are not); {}",
            bound.hint()
        )),
    )
}

/// A finite value inside `bound`.
pub(super) fn within(v: &Sp<f64>, path: &str, bound: &Bound) -> V<f64> {
    let x = v.value;
    if !x.is_finite() {
        return Err(not_finite(x, v.loc, path, bound));
    }
    if bound.contains(x) {
        return Ok(x);
    }
    Err(invalid(
        v.loc,
        path,
        format!("{x} is outside {}", bound.interval()),
        &bound.hint(),
    ))
}

/// A count inside `bound`.
pub(super) fn count(v: &Sp<u32>, path: &str, bound: &Bound) -> V<u32> {
    if bound.contains(f64::from(v.value)) {
        return Ok(v.value);
    }
    Err(invalid(
        v.loc,
        path,
        format!("{} is outside {}", v.value, bound.interval()),
        &bound.hint(),
    ))
}

/// A duration in seconds within [`bounds::duration`], as nanoseconds.
pub(super) fn duration(v: &Sp<f64>, path: &str) -> V<DurationNs> {
    let s = within(v, path, &bounds::duration())?;
    Ok(DurationNs::from_secs_f64(s))
}

/// The whole-run timeout, within [`bounds::timeout`].
pub(super) fn timeout(v: &Sp<f64>, path: &str) -> V<DurationNs> {
    let s = within(v, path, &bounds::timeout())?;
    Ok(DurationNs::from_secs_f64(s))
}

/// A range `[lo, hi]` with `lo < hi`, both ends inside `bound`.
pub(super) fn range(v: &Sp<[f64; 2]>, path: &str, bound: &Bound) -> V<Range> {
    let [lo, hi] = v.value;
    for x in [lo, hi] {
        if !x.is_finite() {
            return Err(not_finite(x, v.loc, path, bound));
        }
    }
    if lo >= hi {
        return Err(issue(
            ErrorKind::Contradiction,
            v.loc,
            path,
            format!("[{lo}, {hi}] is empty: the lower bound must be less than the upper"),
            Some("write ranges as `[lo, hi]` with lo < hi".to_owned()),
        ));
    }
    if !bound.contains(lo) || !bound.contains(hi) {
        return Err(invalid(
            v.loc,
            path,
            format!("[{lo}, {hi}] reaches outside {}", bound.interval()),
            &bound.hint(),
        ));
    }
    Ok(Range { lo, hi })
}

/// A signal name, parsed.
pub(super) fn signal(v: &Sp<raw::SignalName>, path: &str) -> V<Signal> {
    v.value.0.parse::<Signal>().map_err(|e| {
        issue(
            ErrorKind::UnknownSignal,
            v.loc,
            path,
            format!("unknown signal `{}`", shown(&v.value.0)),
            Some(e.to_string()),
        )
    })
}

/// A speed inside `bound`, `default` when not given.
pub(super) fn speed(v: &Option<Sp<f64>>, path: &str, default: f64, bound: &Bound) -> V<f64> {
    match v {
        None => Ok(default),
        Some(v) => within(v, path, bound),
    }
}
