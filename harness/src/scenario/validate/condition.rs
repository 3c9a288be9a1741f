//! The condition of an `expect` or `hold` step, or of a grasp's `until`: exactly one of
//! `value` (with `tolerance`), `below`, `above` and `between`, each within what the signal can
//! physically read.

use serde_saphyr::Location;

use super::values::{bounded, positive, range};
use super::{Issue, V, invalid, join};
use crate::scenario::raw::{ConditionKeys, Sp};
use crate::scenario::vocab::{Condition, Signal};

const HELP: &str =
    "give exactly one of `value` (with `tolerance`), `below`, `above` or `between: [lo, hi]`";

/// The condition the `keys` of the mapping at `loc` (key path `path`) give on `sig`.
pub(super) fn condition(
    keys: ConditionKeys<'_>,
    loc: Location,
    path: &str,
    sig: Signal,
) -> V<Condition> {
    let plausible = sig.plausible();
    exactly_one(&keys, loc, path)?;
    let hint = format!(
        "{} ranges over [{}, {}]",
        sig.name(),
        plausible.lo,
        plausible.hi
    );
    let plausible_value =
        |v: &Sp<f64>, key: &str| bounded(v, &join(path, key), plausible.lo, plausible.hi, &hint);
    if let Some(v) = keys.value {
        let value = plausible_value(v, "value")?;
        return near(value, v, keys.tolerance, path);
    }
    if let Some(t) = keys.tolerance {
        return Err(invalid(
            t.loc,
            &join(path, "tolerance"),
            "`tolerance` only goes with `value`".to_owned(),
            HELP,
        ));
    }
    if let Some(v) = keys.below {
        return Ok(Condition::Below(plausible_value(v, "below")?));
    }
    if let Some(v) = keys.above {
        return Ok(Condition::Above(plausible_value(v, "above")?));
    }
    match keys.between {
        Some(r) => Ok(Condition::Between(range(
            r,
            &join(path, "between"),
            plausible.lo,
            plausible.hi,
            &hint,
        )?)),
        None => Err(no_condition(loc, path)),
    }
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
        _ => Err(invalid(
            loc,
            path,
            "more than one condition given".to_owned(),
            HELP,
        )),
    }
}

fn no_condition(loc: Location, path: &str) -> Issue {
    invalid(loc, path, "no condition given".to_owned(), HELP)
}

/// `value` (already checked, at `v`) ± a tolerance, which must be given and > 0.
fn near(value: f64, v: &Sp<f64>, tolerance: Option<&Sp<f64>>, path: &str) -> V<Condition> {
    let Some(t) = tolerance else {
        return Err(invalid(
            v.loc,
            &join(path, "value"),
            "`value` needs a `tolerance`".to_owned(),
            "e.g. `value: 60, tolerance: 1` for 60 ± 1",
        ));
    };
    let tolerance = positive(
        t,
        &join(path, "tolerance"),
        f64::MAX,
        "a tolerance must be greater than 0",
    )?;
    Ok(Condition::Near { value, tolerance })
}
