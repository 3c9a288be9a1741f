//! `harness compare-traces`: do the joint angles and the stroke of a run on a real bus
//! follow those of the in-process run of the same scenario?
//!
//! Real time and virtual time drift apart step by step (each step ends when a measured
//! condition holds), so the traces are aligned at every step start, taken from the step
//! verdicts both MCAP recordings carry. Within a step, each reference sample must be
//! matched by the other run within ±[`TraceTolerance::time_ms`] of the same time into the
//! step and within the value tolerance — the other run taken as the line through its
//! samples, so that a joint snapping several degrees between two 10 ms sensor frames is
//! matched wherever it passed the reference value, not only where a frame happened to
//! be — up to the first emergency stop, after which the springs move the fingers from
//! wherever the stop caught them.

use std::path::{Path, PathBuf};

use can_protocol::decode;

use crate::exit;

/// Arguments of `harness compare-traces`.
#[derive(Debug, clap::Args)]
pub struct TraceArgs {
    /// Folder with the reference recordings (`<scenario>.mcap`, e.g. an in-process run).
    #[arg(long, value_name = "DIR")]
    pub reference: PathBuf,
    /// The recordings to compare (`<scenario>.mcap`, e.g. a run with `--bus`).
    #[arg(required = true)]
    pub recordings: Vec<PathBuf>,
    /// Allowed joint-angle difference (defaults: what a real-time run in a software-emulated
    /// VM, with ticks up to ~30 ms late, holds against virtual time, with margin).
    /// Degrees, more than 0 and at most 30.
    #[arg(long, default_value_t = 3.0, value_parser = tolerance(30.0))]
    pub angle_deg: f64,
    /// Allowed stroke difference, mm, more than 0 and at most 5.
    #[arg(long, default_value_t = 0.3, value_parser = tolerance(5.0))]
    pub stroke_mm: f64,
    /// Allowed time offset within a step, ms, more than 0 and at most 1000.
    #[arg(long, default_value_t = 60.0, value_parser = tolerance(1000.0))]
    pub time_ms: f64,
    /// Compare recordings that end early (cut, or without their end-of-run record) as far
    /// as they go; the result says `INCOMPLETE`.
    #[arg(long)]
    pub allow_incomplete: bool,
}

/// A tolerance in (0, `max`]: a tolerance of 0 fails every sample, an unbounded one passes
/// every run (NaN and infinities are refused).
fn tolerance(max: f64) -> impl Fn(&str) -> Result<f64, String> + Clone {
    move |s| match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= max => Ok(v),
        Ok(v) if v.is_finite() => Err(format!("{v} is outside (0, {max}]")),
        _ => Err(format!("`{s}` is not a finite number")),
    }
}

/// The tolerances of a trace comparison.
#[derive(Debug, Clone, Copy)]
pub struct TraceTolerance {
    /// Joint angles, degrees.
    pub angle_deg: f64,
    /// Stroke, mm.
    pub stroke_mm: f64,
    /// Time offset within a step, ms.
    pub time_ms: f64,
}

/// The traced signals: `(message, signal)`.
const TRACED: [(&str, &str); 9] = [
    ("JointAnglesMiddle", "Theta2_deg"),
    ("JointAnglesMiddle", "Theta3_deg"),
    ("JointAnglesLeft", "Theta1_deg"),
    ("JointAnglesLeft", "Theta2_deg"),
    ("JointAnglesLeft", "Theta3_deg"),
    ("JointAnglesRight", "Theta1_deg"),
    ("JointAnglesRight", "Theta2_deg"),
    ("JointAnglesRight", "Theta3_deg"),
    ("ServoStatus", "Stroke_mm"),
];

/// One recording's traces: per traced signal, `(t_ns, value)`; the step start times;
/// when the harness first sent an emergency stop; the scenario it names; and what the
/// recording lacks (it ends early).
struct Traces {
    signals: Vec<Vec<(u64, f64)>>,
    step_starts: Vec<u64>,
    estop_at: Option<u64>,
    scenario: Option<String>,
    incomplete: Option<String>,
}

fn read(path: &Path) -> Result<Traces, String> {
    let recording = recorder::read_mcap(path).map_err(|e| e.to_string())?;
    let mut signals = vec![Vec::new(); TRACED.len()];
    let mut estop_at = None;
    for f in &recording.frames {
        let Ok(d) = decode(&f.frame) else { continue };
        if f.tx {
            if d.message.name() == "EStop" && d.message.signal("Active") == Some(1.0) {
                estop_at.get_or_insert(f.t_ns);
            }
            continue;
        }
        for (i, (msg, sig)) in TRACED.iter().enumerate() {
            if d.message.name() == *msg
                && let Some(v) = d.message.signal(sig)
            {
                signals[i].push((f.t_ns, v));
            }
        }
    }
    let verdicts = &recording.verdicts;
    let frames = &recording.frames;
    // Step i starts when step i-1 ended; step 0 at the first frame.
    let mut ends: Vec<(u64, usize)> = verdicts
        .iter()
        .filter_map(|v| Some((v.t_ns, v.subject.step_index()?)))
        .collect();
    ends.sort_unstable_by_key(|e| e.1);
    let first = frames.first().map_or(0, |f| f.t_ns);
    let step_starts = std::iter::once(first)
        .chain(ends.iter().map(|e| e.0))
        .collect();
    let incomplete = (!recording.shortfalls.is_empty()).then(|| {
        let last = recording
            .frame_span_ns
            .map_or(0, |(a, b)| b.saturating_sub(a));
        recorder::incomplete_summary(recording.frame_count, last, &recording.shortfalls)
    });
    Ok(Traces {
        signals,
        step_starts,
        estop_at,
        scenario: recording.scenario_name().map(str::to_owned),
        incomplete,
    })
}

/// The values the line through the samples `c` (sorted by time) takes on `[lo, hi]`: the
/// samples inside and the interpolated values at both ends, `None` if it has no sample
/// there and none on both sides.
fn range_within(c: &[(u64, f64)], lo: u64, hi: u64) -> Option<(f64, f64)> {
    let a = c.partition_point(|(t, _)| *t < lo);
    let b = c.partition_point(|(t, _)| *t <= hi);
    let mut range: Option<(f64, f64)> = None;
    let mut add = |v: f64| {
        range = Some(range.map_or((v, v), |(min, max)| (min.min(v), max.max(v))));
    };
    for &(_, v) in &c[a..b] {
        add(v);
    }
    // Between c[i - 1] and c[i] (c[i - 1].t < t ≤ c[i].t or c[i - 1].t ≤ t < c[i].t).
    let at = |t: u64, i: usize| {
        let ((t0, v0), (t1, v1)) = (c[i - 1], c[i]);
        v0 + (v1 - v0) * (t.saturating_sub(t0)) as f64 / (t1 - t0).max(1) as f64
    };
    if a > 0 && a < c.len() {
        add(at(lo, a));
    }
    if b > 0 && b < c.len() {
        add(at(hi, b));
    }
    range
}

/// The first disagreement of `other` with `reference`, if any, as a message.
fn compare(reference: &Traces, other: &Traces, tol: TraceTolerance) -> Result<usize, String> {
    let steps = reference.step_starts.len().min(other.step_starts.len());
    let window = (tol.time_ms * 1e6) as u64;
    let mut checked = 0;
    for (i, (name_msg, name_sig)) in TRACED.iter().enumerate() {
        let value_tol = if name_sig.ends_with("_mm") {
            tol.stroke_mm
        } else {
            tol.angle_deg
        };
        let cand = &other.signals[i];
        // After an emergency stop the springs move the fingers on their own, from wherever
        // the stop caught them: that part depends on timing, not on the boards.
        let until = reference.estop_at.unwrap_or(u64::MAX);
        for &(t, v) in reference.signals[i].iter().filter(|(t, _)| *t < until) {
            // Which step the reference sample falls in, and where that step began in each run.
            let Some(step) = (0..steps).rev().find(|&s| reference.step_starts[s] <= t) else {
                continue;
            };
            if step + 1 >= steps {
                // After the last step both runs wind down on their own clocks.
                continue;
            }
            let into = t - reference.step_starts[step];
            let target = other.step_starts[step] + into;
            let lo = target.saturating_sub(window);
            let hi = target + window;
            let best = range_within(cand, lo, hi)
                .map_or(f64::INFINITY, |(min, max)| (min - v).max(v - max).max(0.0));
            if best > value_tol {
                return Err(format!(
                    "{name_msg}.{name_sig}: {:.3} s into step {step} the reference reads {v:.3}, the run is off by {best:.3} (tolerance {value_tol} within ±{} ms)",
                    into as f64 * 1e-9,
                    tol.time_ms
                ));
            }
            checked += 1;
        }
    }
    Ok(checked)
}

/// What a trace comparison found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Agreement {
    /// Reference samples checked.
    pub samples: usize,
    /// For recordings that end early (compared with `allow_incomplete`): how much was
    /// there and what is missing, per recording.
    pub incomplete: Vec<String>,
}

/// Why two recordings' traces do not agree, or cannot be compared.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TraceError {
    /// A recording is unreadable, damaged, incomplete (without `allow_incomplete`), or
    /// of another scenario than its reference: nothing was compared (exit code 2).
    #[error("{0}")]
    Unusable(String),
    /// The traces disagree (exit code 1): the first disagreement.
    #[error("{0}")]
    Disagree(String),
}

impl TraceError {
    /// The exit code this error calls for.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Unusable(_) => exit::INVALID,
            Self::Disagree(_) => exit::CHECK_FAILED,
        }
    }
}

/// Compares the recording at `path` with the reference recording at `reference`: the
/// number of reference samples checked, or the first disagreement. Both must be of the
/// same scenario, and whole unless `allow_incomplete`.
///
/// # Errors
/// [`TraceError::Disagree`] with the first disagreement; [`TraceError::Unusable`] when the
/// recordings cannot be compared (unreadable, damaged, of different scenarios, incomplete).
pub fn compare_recordings(
    reference: &Path,
    path: &Path,
    tol: TraceTolerance,
    allow_incomplete: bool,
) -> Result<Agreement, TraceError> {
    let unusable = |p: &Path, e: String| TraceError::Unusable(format!("{}: {e}", p.display()));
    let r = read(reference).map_err(|e| unusable(reference, e))?;
    let o = read(path).map_err(|e| unusable(path, e))?;
    if r.scenario != o.scenario {
        let name = |s: &Option<String>| s.clone().unwrap_or_else(|| "(none)".into());
        return Err(TraceError::Unusable(format!(
            "the reference records scenario `{}`, the run `{}`",
            name(&r.scenario),
            name(&o.scenario)
        )));
    }
    let mut incomplete = Vec::new();
    for (p, t) in [(reference, &r), (path, &o)] {
        if let Some(what) = &t.incomplete {
            if !allow_incomplete {
                let why =
                    format!("incomplete: {what}; `--allow-incomplete` compares what is there");
                return Err(unusable(p, why));
            }
            incomplete.push(format!("{}: {what}", p.display()));
        }
    }
    let samples = compare(&r, &o, tol).map_err(TraceError::Disagree)?;
    Ok(Agreement {
        samples,
        incomplete,
    })
}

/// Runs `harness compare-traces`.
pub fn main(args: &TraceArgs) -> u8 {
    let tol = TraceTolerance {
        angle_deg: args.angle_deg,
        stroke_mm: args.stroke_mm,
        time_ms: args.time_ms,
    };
    let mut code = exit::OK;
    for path in &args.recordings {
        let Some(name) = path.file_name() else {
            continue;
        };
        let ref_path = args.reference.join(name);
        let result = compare_recordings(&ref_path, path, tol, args.allow_incomplete);
        match result {
            Ok(a) => crate::say!(
                "ok{}   {}: {} samples agree with {} (±{}°, ±{} mm, ±{} ms into each step)",
                if a.incomplete.is_empty() {
                    String::new()
                } else {
                    format!(" (INCOMPLETE: {})", a.incomplete.join("; "))
                },
                path.display(),
                a.samples,
                ref_path.display(),
                tol.angle_deg,
                tol.stroke_mm,
                tol.time_ms
            ),
            Err(e) => {
                // Nothing compared outranks a disagreement.
                code = code.max(e.exit_code());
                match e {
                    TraceError::Disagree(why) => crate::say!("FAIL {}: {why}", path.display()),
                    TraceError::Unusable(why) => crate::say!("ERROR {why}"),
                }
            }
        }
    }
    code
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A joint that holds, snaps 35° in 50 ms (7° per 10 ms frame) and holds, sampled
    /// every 10 ms from `phase_ms`, plus `offset_deg`.
    fn snap(phase_ms: u64, offset_deg: f64) -> Traces {
        let theta = |t_ms: f64| 100.0 - 35.0 * ((t_ms - 200.0) / 50.0).clamp(0.0, 1.0);
        let samples: Vec<(u64, f64)> = (0..50)
            .map(|k| {
                let t_ms = phase_ms + 10 * k;
                (t_ms * 1_000_000, theta(t_ms as f64) + offset_deg)
            })
            .collect();
        Traces {
            signals: vec![samples; TRACED.len()],
            step_starts: vec![0, 600_000_000],
            estop_at: None,
            scenario: Some("snap".into()),
            incomplete: None,
        }
    }

    const TOL: TraceTolerance = TraceTolerance {
        angle_deg: 3.0,
        stroke_mm: 3.0,
        time_ms: 20.0,
    };

    #[test]
    fn a_snap_between_frames_matches_wherever_it_passed() {
        // Sampled 5 ms later: no frame of the other run is within 3° of the reference
        // frames in mid-snap (they are 3.5° apart), but the line through them passes.
        let reference = snap(0, 0.0);
        assert_eq!(
            compare(&reference, &snap(5, 0.0), TOL),
            Ok(50 * TRACED.len())
        );
        assert_eq!(
            compare(&reference, &snap(0, 2.9), TOL),
            Ok(50 * TRACED.len())
        );
    }

    #[test]
    fn a_run_off_in_value_or_time_fails() {
        let reference = snap(0, 0.0);
        let err = compare(&reference, &snap(0, 3.5), TOL).unwrap_err();
        assert!(err.contains("off by 3.500"), "{err}");
        // 60 ms late: the snap is outside the ±20 ms window.
        let late = compare(&reference, &snap(60, 0.0), TOL).unwrap_err();
        assert!(late.contains("into step 0"), "{late}");
    }

    #[test]
    fn the_range_includes_the_interpolated_ends() {
        let c = [(0, 0.0), (10, 10.0), (20, 0.0)];
        assert_eq!(range_within(&c, 5, 5), Some((5.0, 5.0)));
        assert_eq!(range_within(&c, 5, 15), Some((5.0, 10.0)));
        assert_eq!(range_within(&c, 30, 40), None);
        assert_eq!(range_within(&[], 0, 10), None);
    }
}
