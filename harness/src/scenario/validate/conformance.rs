//! The `conformance:` section: thresholds of `harness conform` and of shadow runs.

use super::values::within;
use super::{ErrorKind, V, issue, join};
use crate::scenario::bounds;
use crate::scenario::model::{Band, ConformSignal, Conformance};
use crate::scenario::raw::{self, Sp};
use crate::scenario::text::shown;
use hil_time::DurationNs;

/// The thresholds: the defaults, with what the file sets.
pub(super) fn conformance(raw: Option<&Sp<raw::RawConformance>>) -> V<Conformance> {
    let mut c = Conformance::default();
    let Some(raw) = raw else {
        return Ok(c);
    };
    let p = "conformance";
    if let Some(v) = &raw.value.max_lag_ms {
        c.max_lag = milliseconds(v, &join(p, "max_lag_ms"))?;
    }
    if let Some(v) = &raw.value.max_event_offset_ms {
        c.max_event_offset = milliseconds(v, &join(p, "max_event_offset_ms"))?;
    }
    if let Some(signals) = &raw.value.signals {
        for (name, band) in &signals.value {
            let at = join(&join(p, "signals"), name);
            let Some(signal) = ConformSignal::by_name(name) else {
                return Err(unknown_signal(name, signals.loc, &at));
            };
            let b = band_of(&band.value, Band::default_for(signal.signal.unit), &at)?;
            c.bands.push((name.clone(), b));
        }
    }
    Ok(c)
}

fn milliseconds(v: &Sp<f64>, path: &str) -> V<DurationNs> {
    let ms = within(v, path, &bounds::conform_time())?;
    Ok(DurationNs::from_secs_f64(ms * 1e-3))
}

fn band_of(raw: &raw::RawBand, default: Band, path: &str) -> V<Band> {
    let get = |v: &Option<Sp<f64>>, key: &str, d: f64| match v {
        Some(v) => within(v, &join(path, key), &bounds::conform_band()),
        None => Ok(d),
    };
    Ok(Band {
        rms: get(&raw.rms, "rms", default.rms)?,
        p95: get(&raw.p95, "p95", default.p95)?,
        max: get(&raw.max, "max", default.max)?,
    })
}

fn unknown_signal(name: &str, loc: serde_saphyr::Location, path: &str) -> super::Issue {
    let names: Vec<String> = ConformSignal::all()
        .iter()
        .map(ConformSignal::name)
        .collect();
    let nearest = names
        .iter()
        .map(|n| (strsim::jaro_winkler(n, name), n))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .filter(|(score, _)| *score > 0.8)
        .map(|(_, n)| format!("did you mean `{n}`? "));
    issue(
        ErrorKind::UnknownSignal,
        loc,
        path,
        format!("`{}` is not a compared signal", shown(name)),
        Some(format!(
            "{}the compared signals are {}",
            nearest.unwrap_or_default(),
            names.join(", ")
        )),
    )
}
