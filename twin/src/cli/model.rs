//! `twin model …`: the pure model from the command line, one JSON object per line.
//!
//! With all value flags given, one case is evaluated; with none, cases are read as CSV
//! rows from stdin (a header row is allowed; blank lines and `#` comments are skipped).

use super::CliError;
use crate::model::analysis;
use crate::model::tendon::{self, Inclination, TendonModel};
use crate::model::{FingerKinematics, TwinConfig};
use clap::{Args, Subcommand};
use nalgebra::Vector3;
use serde::Serialize;
use std::io::{BufRead, Write};
use std::path::PathBuf;

/// Arguments of `twin model`.
#[derive(Debug, Args)]
pub struct ModelArgs {
    /// TwinConfig file (YAML, or JSON by `.json` extension); defaults otherwise.
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// The evaluation.
    #[command(subcommand)]
    pub command: ModelCommand,
}

/// `twin model` subcommands.
#[derive(Debug, Subcommand)]
pub enum ModelCommand {
    /// Forward kinematics of one finger (frame 0): tip position and orientation.
    /// Stdin CSV columns: theta1_deg,theta2_deg,theta3_deg.
    Fk {
        /// θ1, deg (D-H).
        #[arg(long, allow_negative_numbers = true, value_parser = degrees)]
        theta1_deg: Option<f64>,
        /// θ2, deg (D-H).
        #[arg(long, allow_negative_numbers = true, value_parser = degrees)]
        theta2_deg: Option<f64>,
        /// θ3, deg (D-H).
        #[arg(long, allow_negative_numbers = true, value_parser = degrees)]
        theta3_deg: Option<f64>,
    },
    /// Inverse kinematics of the tip (finger frame 0): every solution.
    /// Stdin CSV columns: x_mm,y_mm,z_mm.
    Ik {
        /// Tip x, mm.
        #[arg(long, allow_negative_numbers = true, value_parser = millimetres)]
        x_mm: Option<f64>,
        /// Tip y, mm.
        #[arg(long, allow_negative_numbers = true, value_parser = millimetres)]
        y_mm: Option<f64>,
        /// Tip z, mm.
        #[arg(long, allow_negative_numbers = true, value_parser = millimetres)]
        z_mm: Option<f64>,
    },
    /// Eq. 3 for inclination angles (β outward; θ2, θ3 inward; missing = 0), plus the
    /// twin's stroke of the matching D-H pose. Stdin CSV columns: beta_deg,theta2_deg,theta3_deg.
    Stroke {
        /// Outward rest tilt β, deg.
        #[arg(long, allow_negative_numbers = true, value_parser = degrees)]
        beta_deg: Option<f64>,
        /// Inward tilt θ2 of the middle knuckle, deg.
        #[arg(long, allow_negative_numbers = true, value_parser = degrees)]
        theta2_deg: Option<f64>,
        /// Inward tilt θ3 of the distal knuckle, deg.
        #[arg(long, allow_negative_numbers = true, value_parser = degrees)]
        theta3_deg: Option<f64>,
    },
    /// Grasp envelope V1 against the viscera volume V0 at the characteristic poses.
    Envelope,
    /// The Table 2 chamfer study, one line per group.
    Chamfers,
    /// The Table 2 study over the fingers' mounting: for each radius and spacing, which
    /// groups do not interfere and which of them closes the hand the tightest. One line
    /// per mounting.
    Mountings {
        /// Smallest mounting radius, mm.
        #[arg(long, default_value_t = 5.0, value_parser = millimetres)]
        radius_from_mm: f64,
        /// Largest mounting radius, mm.
        #[arg(long, default_value_t = 50.0, value_parser = millimetres)]
        radius_to_mm: f64,
        /// Radius step, mm (at least 0.01; at most 10 000 radii).
        #[arg(long, default_value_t = 0.5, value_parser = millimetres)]
        radius_step_mm: f64,
        /// Side-finger spacings to try, deg (repeat the flag; default 120).
        #[arg(long, value_parser = degrees)]
        spacing_deg: Vec<f64>,
        /// Also draw the map (group against radius, one panel per spacing) to this SVG.
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
    },
}

/// Largest angle and length a case may name: a turn either way, and a metre (the finger
/// is 150 mm long); anything beyond is a typo, not a pose.
const MAX_DEG: f64 = 360.0;
const MAX_MM: f64 = 1000.0;

/// `from`, `from + step`, … up to `to` (within a thousandth of a step), or why not.
fn radius_grid(from: f64, to: f64, step: f64) -> Result<Vec<f64>, CliError> {
    let bad = |why: String| CliError::Usage(why);
    if from <= 0.0 || to < from {
        return Err(bad(format!(
            "need 0 < --radius-from-mm ≤ --radius-to-mm, got {from} and {to}"
        )));
    }
    if step < 0.01 {
        return Err(bad(format!("--radius-step-mm {step} is below 0.01 mm")));
    }
    let n = ((to - from) / step + 1e-3).floor() as usize + 1;
    if n > 10_000 {
        return Err(bad(format!(
            "{n} radii; at most 10 000: raise --radius-step-mm"
        )));
    }
    Ok((0..n).map(|i| from + step * i as f64).collect())
}

fn degrees(s: &str) -> Result<f64, String> {
    plausible(s, MAX_DEG, "deg")
}

fn millimetres(s: &str) -> Result<f64, String> {
    plausible(s, MAX_MM, "mm")
}

/// A finite number within ±`max`; NaN, infinities and absurd values are refused.
fn plausible(s: &str, max: f64, unit: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v.abs() <= max => Ok(v),
        Ok(v) if v.is_finite() => Err(format!("{v:.3e} {unit} is outside ±{max} {unit}")),
        _ => Err(format!("`{s}` is not a finite number")),
    }
}

/// The bound of a CSV column by its unit suffix.
fn column_bound(name: &str) -> (f64, &'static str) {
    if name.ends_with("_mm") {
        (MAX_MM, "mm")
    } else {
        (MAX_DEG, "deg")
    }
}

fn load_config(path: &Option<PathBuf>) -> Result<TwinConfig, CliError> {
    match path {
        Some(p) => Ok(TwinConfig::from_file(p)?),
        None => Ok(TwinConfig::default()),
    }
}

/// Either one case from flags, or every CSV row of `input`.
fn cases<const N: usize>(
    flags: [Option<f64>; N],
    names: [&str; N],
    all_required: bool,
    input: &mut dyn BufRead,
    mut each: impl FnMut([f64; N]) -> Result<(), CliError>,
) -> Result<(), CliError> {
    if flags.iter().any(Option::is_some) {
        if all_required && flags.iter().any(Option::is_none) {
            let missing: Vec<String> = names
                .iter()
                .zip(flags)
                .filter(|(_, f)| f.is_none())
                .map(|(n, _)| format!("--{}", n.replace('_', "-")))
                .collect();
            return Err(CliError::Usage(format!(
                "missing {} (give all value flags, or none to read CSV rows from stdin)",
                missing.join(", ")
            )));
        }
        return each(flags.map(|f| f.unwrap_or(0.0)));
    }
    let mut first = true;
    for (i, line) in input.lines().enumerate() {
        let line = line?;
        let lineno = i + 1;
        let text = line.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = text.split(',').map(str::trim).collect();
        let header = first
            && fields.iter().any(|f| f.parse::<f64>().is_err())
            && fields
                .iter()
                .all(|f| f.chars().next().is_some_and(|c| c.is_ascii_alphabetic()));
        first = false;
        if header {
            continue;
        }
        if fields.len() != N {
            return Err(CliError::Input {
                line: lineno,
                message: format!(
                    "expected {N} fields ({}), got {}",
                    names.join(","),
                    fields.len()
                ),
            });
        }
        let mut row = [0.0; N];
        for (k, f) in fields.iter().enumerate() {
            let (max, unit) = column_bound(names[k]);
            row[k] = plausible(f, max, unit).map_err(|why| CliError::Input {
                line: lineno,
                message: format!("field {} ({}): {why}", k + 1, names[k]),
            })?;
        }
        each(row)?;
    }
    Ok(())
}

/// One `fk` line, fields in the documented order.
#[derive(Serialize)]
struct FkLine {
    theta_deg: [f64; 3],
    p_mm: [f64; 3],
    r: [[f64; 3]; 3],
}

/// One IK solution.
#[derive(Serialize)]
struct IkSolutionLine {
    theta_deg: [f64; 3],
    in_range: bool,
}

/// One `ik` line.
#[derive(Serialize)]
struct IkLine {
    p_mm: [f64; 3],
    solutions: Vec<IkSolutionLine>,
    theta1_free: bool,
}

/// One `stroke` line.
#[derive(Serialize)]
struct StrokeLine {
    beta_deg: f64,
    theta2_deg: f64,
    theta3_deg: f64,
    s_beta_mm: f64,
    s_theta_mm: f64,
    theta23_dh_deg: [f64; 2],
    stroke_mm: f64,
}

fn emit_line<T: Serialize>(out: &mut dyn Write, v: &T) -> Result<(), CliError> {
    serde_json::to_writer(&mut *out, v).map_err(std::io::Error::from)?;
    out.write_all(b"\n")?;
    Ok(())
}

fn mat_rows(r: &nalgebra::Matrix3<f64>) -> [[f64; 3]; 3] {
    core::array::from_fn(|i| core::array::from_fn(|j| r[(i, j)]))
}

/// Runs `twin model …`.
pub fn run(args: ModelArgs, input: &mut dyn BufRead, out: &mut dyn Write) -> Result<(), CliError> {
    let cfg = load_config(&args.config)?;
    match args.command {
        ModelCommand::Fk {
            theta1_deg,
            theta2_deg,
            theta3_deg,
        } => {
            let k = FingerKinematics::new(&cfg.finger);
            cases(
                [theta1_deg, theta2_deg, theta3_deg],
                ["theta1_deg", "theta2_deg", "theta3_deg"],
                true,
                input,
                |t| {
                    let f = k.fk(t);
                    let line = FkLine {
                        theta_deg: t,
                        p_mm: f.p_mm.into(),
                        r: mat_rows(&f.r),
                    };
                    emit_line(out, &line)
                },
            )
        }
        ModelCommand::Ik { x_mm, y_mm, z_mm } => {
            let k = FingerKinematics::new(&cfg.finger);
            cases(
                [x_mm, y_mm, z_mm],
                ["x_mm", "y_mm", "z_mm"],
                true,
                input,
                |p| {
                    let s = k.ik(Vector3::from(p));
                    let solutions = s
                        .solutions
                        .iter()
                        .map(|s| IkSolutionLine {
                            theta_deg: s.theta_deg,
                            in_range: s.in_range,
                        })
                        .collect();
                    emit_line(
                        out,
                        &IkLine {
                            p_mm: p,
                            solutions,
                            theta1_free: s.theta1_free,
                        },
                    )
                },
            )
        }
        ModelCommand::Stroke {
            beta_deg,
            theta2_deg,
            theta3_deg,
        } => {
            let m = TendonModel::new(&cfg);
            let t = &cfg.tendon;
            cases(
                [beta_deg, theta2_deg, theta3_deg],
                ["beta_deg", "theta2_deg", "theta3_deg"],
                false,
                input,
                |[b, t2, t3]| {
                    if b > 0.0 && t2 > 0.0 {
                        return Err(CliError::Usage(format!(
                            "beta_deg = {b} and theta2_deg = {t2}: the middle knuckle tilts either outward or inward"
                        )));
                    }
                    let dh = tendon::inclination_to_dh(Inclination {
                        beta_deg: b,
                        theta2_deg: t2,
                        theta3_deg: t3,
                    });
                    let line = StrokeLine {
                        beta_deg: b,
                        theta2_deg: t2,
                        theta3_deg: t3,
                        s_beta_mm: tendon::s_beta_mm(t.a1_mm, t.a2_mm, t.pin_radius_mm, b),
                        s_theta_mm: tendon::s_theta_mm(t.a1_mm, t.a2_mm, t.pin_radius_mm, t2, t3),
                        theta23_dh_deg: dh,
                        stroke_mm: m.stroke_mm(dh[0], dh[1]),
                    };
                    emit_line(out, &line)
                },
            )
        }
        ModelCommand::Envelope => {
            for r in analysis::envelope_reports(&cfg) {
                emit_line(out, &r)?;
            }
            Ok(())
        }
        ModelCommand::Chamfers => {
            for r in analysis::chamfer_study(&cfg) {
                emit_line(out, &r)?;
            }
            Ok(())
        }
        ModelCommand::Mountings {
            radius_from_mm,
            radius_to_mm,
            radius_step_mm,
            spacing_deg,
            svg,
        } => {
            let radii = radius_grid(radius_from_mm, radius_to_mm, radius_step_mm)?;
            let spacings = if spacing_deg.is_empty() {
                vec![cfg.mount.side_spacing_deg]
            } else {
                spacing_deg.clone()
            };
            let results = analysis::mounting_study(&cfg, &radii, &spacings);
            if let Some(path) = svg {
                super::mounting_map::draw(&path, &results, &spacings)
                    .map_err(|e| CliError::Usage(format!("cannot draw {}: {e}", path.display())))?;
            }
            for r in &results {
                emit_line(out, r)?;
            }
            Ok(())
        }
    }
}
