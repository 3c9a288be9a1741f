//! Single values: finite numbers within bounds, durations in nanoseconds, `[lo, hi]` ranges,
//! speeds with their defaults, and signal names.

use super::{ErrorKind, V, invalid, issue};
use crate::scenario::raw::{self, Sp};
use crate::scenario::vocab::{Range, Signal};
use hil_time::DurationNs;

/// Longest duration any timing field may have, seconds: a cell cycle is a few seconds, an hour
/// is certainly a typo.
const MAX_DURATION_S: f64 = 3600.0;
/// Longest whole-run timeout, seconds: a soak of a thousand cycles runs an hour or more, a
/// day is the most a bench leaves a scenario to run.
const MAX_TIMEOUT_S: f64 = 86_400.0;

/// A finite number.
fn finite(v: &Sp<f64>, path: &str) -> V<f64> {
    if v.value.is_finite() {
        Ok(v.value)
    } else {
        Err(issue(
            ErrorKind::InvalidValue,
            v.loc,
            path,
            format!("{} is not a finite number", v.value),
            None,
        ))
    }
}

/// A value in `[lo, hi]`; `hint` explains the bound.
pub(super) fn bounded(v: &Sp<f64>, path: &str, lo: f64, hi: f64, hint: &str) -> V<f64> {
    let x = finite(v, path)?;
    if lo <= x && x <= hi {
        Ok(x)
    } else {
        Err(invalid(
            v.loc,
            path,
            format!("{x} is outside the possible range [{lo}, {hi}]"),
            hint,
        ))
    }
}

/// A value in `(0, max]`; `hint` explains the bound.
pub(super) fn positive(v: &Sp<f64>, path: &str, max: f64, hint: &str) -> V<f64> {
    let x = finite(v, path)?;
    if x > 0.0 && x <= max {
        Ok(x)
    } else if x <= 0.0 {
        Err(invalid(
            v.loc,
            path,
            format!("{x} must be greater than 0"),
            hint,
        ))
    } else {
        Err(invalid(
            v.loc,
            path,
            format!("{x} is larger than the possible {max}"),
            hint,
        ))
    }
}

/// A value `>= 0`; `hint` explains the bound.
pub(super) fn non_negative(v: &Sp<f64>, path: &str, hint: &str) -> V<f64> {
    let x = finite(v, path)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(invalid(
            v.loc,
            path,
            format!("{x} must not be negative"),
            hint,
        ))
    }
}

/// A duration in seconds, in `(0, 3600]`, as nanoseconds.
pub(super) fn duration(v: &Sp<f64>, path: &str) -> V<DurationNs> {
    let s = positive(
        v,
        path,
        MAX_DURATION_S,
        "durations are seconds, greater than 0 and at most 3600 (e.g. `within_s: 1.5`)",
    )?;
    Ok(DurationNs::from_secs_f64(s))
}

/// The whole-run timeout: seconds in (0, 86 400].
pub(super) fn timeout(v: &Sp<f64>, path: &str) -> V<DurationNs> {
    let s = positive(
        v,
        path,
        MAX_TIMEOUT_S,
        "the whole-run timeout is seconds, greater than 0 and at most 86400 (a day)",
    )?;
    Ok(DurationNs::from_secs_f64(s))
}

/// A range `[lo, hi]` with `lo < hi` inside `[lo_max, hi_max]`; `hint` explains the bounds.
pub(super) fn range(
    v: &Sp<[f64; 2]>,
    path: &str,
    lo_max: f64,
    hi_max: f64,
    hint: &str,
) -> V<Range> {
    let [lo, hi] = v.value;
    if !lo.is_finite() || !hi.is_finite() {
        return Err(issue(
            ErrorKind::InvalidValue,
            v.loc,
            path,
            format!("[{lo}, {hi}] has a bound that is not a finite number"),
            None,
        ));
    }
    if lo >= hi {
        return Err(invalid(
            v.loc,
            path,
            format!("[{lo}, {hi}] is empty: the lower bound must be less than the upper"),
            "write ranges as `[lo, hi]` with lo < hi",
        ));
    }
    if lo < lo_max || hi > hi_max {
        return Err(invalid(
            v.loc,
            path,
            format!("[{lo}, {hi}] reaches outside the possible range [{lo_max}, {hi_max}]"),
            hint,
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
            format!("unknown signal `{}`", v.value.0),
            Some(e.to_string()),
        )
    })
}

/// A speed in `(0, max]` in `unit`, `default` when not given.
pub(super) fn speed(v: &Option<Sp<f64>>, path: &str, default: f64, max: f64, unit: &str) -> V<f64> {
    match v {
        None => Ok(default),
        Some(v) => positive(
            v,
            path,
            max,
            &format!("a speed in {unit}, greater than 0 and at most {max}"),
        ),
    }
}
