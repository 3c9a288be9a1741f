//! The condition of an `expect` or `hold` step, or of a grasp's `until`: exactly one of
//! `value` (with `tolerance`), `below`, `above` and `between`, each within what the signal can
//! read ([`bounds::signal_range`]), and able to fail: a condition that every reading meets
//! would pass a step without looking.

use serde_saphyr::Location;

use super::values::{range, within};
use super::{ErrorKind, Issue, V, invalid, issue, join};
use crate::scenario::bounds::{self, Bound};
use crate::scenario::raw::{ConditionKeys, Sp};
use crate::scenario::vocab::{Condition, Range, Signal};

const HELP: &str =
    "give exactly one of `value` (with `tolerance`), `below`, `above` or `between: [lo, hi]`";

/// The condition the `keys` of the mapping at `loc` (key path `path`) give on `sig`.
pub(super) fn condition(
    keys: ConditionKeys<'_>,
    loc: Location,
    path: &str,
    sig: Signal,
) -> V<Condition> {
    exactly_one(&keys, loc, path)?;
    let span = bounds::signal_range(sig);
    let (condition, at, key) = if let Some(v) = keys.value {
        let value = within(v, &join(path, "value"), &span)?;
        (near(value, v, keys.tolerance, path, sig)?, v.loc, "value")
    } else if let Some(t) = keys.tolerance {
        return Err(invalid(
            t.loc,
            &join(path, "tolerance"),
            "`tolerance` only goes with `value`".to_owned(),
            HELP,
        ));
    } else if let Some(v) = keys.below {
        let x = within(v, &join(path, "below"), &span)?;
        (Condition::Below(x), v.loc, "below")
    } else if let Some(v) = keys.above {
        let x = within(v, &join(path, "above"), &span)?;
        (Condition::Above(x), v.loc, "above")
    } else if let Some(r) = keys.between {
        let r2 = range(r, &join(path, "between"), &span)?;
        (Condition::Between(r2), r.loc, "between")
    } else {
        return Err(no_condition(loc, path));
    };
    can_fail(condition, &span, sig, at, &join(path, key))?;
    Ok(condition)
}

/// Exactly one of `value`, `below`, `above` and `between` is given.
fn exactly_one(keys: &ConditionKeys<'_>, loc: Location, path: &str) -> V<()> {
    let given = [
        keys.value.is_some(),
        keys.below.is_some(),
        keys.above.is_some(),
        keys.between.is_some(),
    ]
    .into_iter()
    .filter(|g| *g)
    .count();
    match given {
        1 => Ok(()),
        0 => Err(no_condition(loc, path)),
        _ => Err(issue(
            ErrorKind::Contradiction,
            loc,
            path,
            "more than one condition given".to_owned(),
            Some(HELP.to_owned()),
        )),
    }
}

fn no_condition(loc: Location, path: &str) -> Issue {
    invalid(loc, path, "no condition given".to_owned(), HELP)
}

/// `value` (already checked, at `v`) ± a tolerance, which must be given, > 0 and at most
/// the signal's span.
fn near(
    value: f64,
    v: &Sp<f64>,
    tolerance: Option<&Sp<f64>>,
    path: &str,
    sig: Signal,
) -> V<Condition> {
    let Some(t) = tolerance else {
        return Err(invalid(
            v.loc,
            &join(path, "value"),
            "`value` needs a `tolerance`".to_owned(),
            "e.g. `value: 60, tolerance: 1` for 60 ± 1",
        ));
    };
    let tolerance = within(t, &join(path, "tolerance"), &bounds::tolerance(sig))?;
    Ok(Condition::Near { value, tolerance })
}

/// A condition that every reading of the signal meets cannot fail: the step would pass
/// without looking.
fn can_fail(c: Condition, span: &Bound, sig: Signal, loc: Location, path: &str) -> V<()> {
    let whole = Range {
        lo: span.lo,
        hi: span.hi,
    };
    let always = match c {
        Condition::Near { value, tolerance } => {
            value - tolerance <= whole.lo && value + tolerance >= whole.hi
        }
        Condition::Below(x) => x >= whole.hi,
        Condition::Above(x) => x <= whole.lo,
        Condition::Between(r) => r.lo <= whole.lo && r.hi >= whole.hi,
    };
    if !always {
        return Ok(());
    }
    Err(issue(
        ErrorKind::Contradiction,
        loc,
        path,
        format!(
            "`{c}` holds for every reading of {} ({}): the condition cannot fail",
            sig.name(),
            span.interval()
        ),
        Some(format!(
            "narrow the condition inside {}; {}",
            span.interval(),
            span.reason
        )),
    ))
}
