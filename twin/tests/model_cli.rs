//! `twin model …` in-process and as a binary.

use clap::Parser;
use std::io::{Cursor, Write};
use std::process::{Command, Stdio};
use twin::cli::{Cli, CliError, run};

fn call(args: &[&str], stdin: &str) -> Result<Vec<serde_json::Value>, CliError> {
    let cli = Cli::try_parse_from(std::iter::once("twin").chain(args.iter().copied()))
        .expect("valid args");
    let mut out = Vec::new();
    run(cli, &mut Cursor::new(stdin.as_bytes().to_vec()), &mut out)?;
    Ok(String::from_utf8(out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect())
}

#[test]
fn fk_from_flags_and_from_csv() {
    let v = call(
        &[
            "model",
            "fk",
            "--theta1-deg",
            "0",
            "--theta2-deg",
            "90",
            "--theta3-deg",
            "-90",
        ],
        "",
    )
    .unwrap();
    assert_eq!(v.len(), 1);
    let p: Vec<f64> = serde_json::from_value(v[0]["p_mm"].clone()).unwrap();
    assert!((p[0] - 41.0).abs() < 1e-9 && p[1].abs() < 1e-9 && (p[2] - 170.0).abs() < 1e-9);
    assert_eq!(v[0]["r"].as_array().unwrap().len(), 3);
    let v = call(
        &["model", "fk"],
        "theta1_deg,theta2_deg,theta3_deg\n0,90,0\n\n# comment\n10, 95, -5\n",
    )
    .unwrap();
    assert_eq!(v.len(), 2);
    assert!((v[0]["p_mm"][2].as_f64().unwrap() - 211.0).abs() < 1e-9);
}

#[test]
fn bad_rows_name_the_line() {
    match call(
        &["model", "fk"],
        "theta1_deg,theta2_deg,theta3_deg\n0,90,0\n1,abc,3\n",
    ) {
        Err(e @ CliError::Input { line: 3, .. }) => {
            assert_eq!(e.exit_code(), 2);
            assert!(e.to_string().contains("theta2_deg"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        call(&["model", "ik"], "1,2\n"),
        Err(CliError::Input { line: 1, .. })
    ));
    assert!(matches!(
        call(&["model", "fk", "--theta1-deg", "3"], ""),
        Err(CliError::Usage(_))
    ));
}

#[test]
fn ik_lists_all_solutions() {
    // The tip of (θ1, θ2, θ3) = (0, 88, −20) by hand: ρ = 85·cos 88° + 41·cos 68°.
    let (a, b) = (88f64.to_radians(), 68f64.to_radians());
    let (x, z) = (
        85.0 * a.cos() + 41.0 * b.cos(),
        85.0 + 85.0 * a.sin() + 41.0 * b.sin(),
    );
    let (xs, zs) = (x.to_string(), z.to_string());
    let v = call(
        &["model", "ik", "--x-mm", &xs, "--y-mm", "0", "--z-mm", &zs],
        "",
    )
    .unwrap();
    let sols = v[0]["solutions"].as_array().unwrap();
    assert_eq!(sols.len(), 4);
    let inside: Vec<_> = sols.iter().filter(|s| s["in_range"] == true).collect();
    assert_eq!(inside.len(), 1);
    let t: Vec<f64> = serde_json::from_value(inside[0]["theta_deg"].clone()).unwrap();
    assert!(t[0].abs() < 1e-9 && (t[1] - 88.0).abs() < 1e-9 && (t[2] + 20.0).abs() < 1e-9);
}

#[test]
fn stroke_of_the_rest_tilt() {
    let v = call(&["model", "stroke", "--beta-deg", "10"], "").unwrap();
    let s_beta = 116.0 * (10f64.to_radians().cos() - 1.0) + 1.5 * 10f64.to_radians();
    assert!((v[0]["s_beta_mm"].as_f64().unwrap() - s_beta).abs() < 1e-12);
    assert_eq!(v[0]["stroke_mm"].as_f64().unwrap(), 0.0);
    let v = call(
        &["model", "stroke"],
        "beta_deg,theta2_deg,theta3_deg\n0,4,37\n",
    )
    .unwrap();
    assert!((v[0]["stroke_mm"].as_f64().unwrap() - 9.348).abs() < 1e-3);
}

#[test]
fn envelope_and_chamfers_emit_one_line_each() {
    assert_eq!(call(&["model", "envelope"], "").unwrap().len(), 3);
    let v = call(&["model", "chamfers"], "").unwrap();
    assert_eq!(v.len(), 14);
    assert_eq!(v[9]["group"], 10);
    // 3 radii × 2 spacings; at 33.75 mm and ±120° the paper's group 10 is the best.
    let svg = std::env::temp_dir().join(format!("twin-mountings-{}.svg", std::process::id()));
    let v = call(
        &[
            "model",
            "mountings",
            "--radius-from-mm",
            "33.25",
            "--radius-to-mm",
            "34.25",
            "--radius-step-mm",
            "0.5",
            "--spacing-deg",
            "120",
            "--spacing-deg",
            "130",
            "--svg",
            svg.to_str().unwrap(),
        ],
        "",
    )
    .unwrap();
    assert_eq!(v.len(), 6);
    assert_eq!(
        (v[1]["radius_mm"].as_f64(), v[1]["best_group"].as_u64()),
        (Some(33.75), Some(10))
    );
    let drawn = std::fs::read_to_string(&svg).unwrap();
    assert_eq!(
        drawn
            .matches("Table 2 groups against the mounting radius")
            .count(),
        2
    );
    std::fs::remove_file(&svg).unwrap();
    let e = call(&["model", "mountings", "--radius-step-mm", "0.001"], "").unwrap_err();
    assert!(e.to_string().contains("below 0.01"), "{e}");
}

#[test]
fn config_files_yaml_and_errors() {
    let dir = std::env::temp_dir().join(format!("twin-model-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("good.yaml");
    std::fs::write(&good, "finger:\n  l3_mm: 50\n").unwrap();
    let v = call(
        &[
            "model",
            "fk",
            "--config",
            good.to_str().unwrap(),
            "--theta1-deg",
            "0",
            "--theta2-deg",
            "90",
            "--theta3-deg",
            "0",
        ],
        "",
    )
    .unwrap();
    assert!((v[0]["p_mm"][2].as_f64().unwrap() - 220.0).abs() < 1e-9);
    let bad = dir.join("bad.yaml");
    std::fs::write(&bad, "finger:\n  l3_mm: 50\n  stiffnes: 3\n").unwrap();
    let e = call(&["model", "fk", "--config", bad.to_str().unwrap()], "").unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("bad.yaml") && msg.contains("stiffnes") && msg.contains('3'),
        "{msg}"
    );
    assert_eq!(e.exit_code(), 2);
    let json = dir.join("bad.json");
    std::fs::write(&json, "{\"mount\": {\"radius_mm\": -1}}").unwrap();
    let e = call(
        &["model", "chamfers", "--config", json.to_str().unwrap()],
        "",
    )
    .unwrap_err();
    assert!(e.to_string().contains("mount.radius_mm"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The `twin` binary with `args`, all three standard streams piped.
fn spawn(args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_twin"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn the_binary_exits_2_on_a_bad_row() {
    let mut child = spawn(&["model", "stroke"]);
    child
        .stdin
        .take()
        .unwrap()
        .write_all(b"0,2,3\n4,5\n")
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("line 2"));
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 1);
}

#[test]
fn nan_infinite_and_absurd_values_are_refused_in_flags_and_rows() {
    for bad in ["nan", "inf", "-inf", "1e300", "361"] {
        let cli = Cli::try_parse_from([
            "twin",
            "model",
            "fk",
            "--theta1-deg",
            bad,
            "--theta2-deg",
            "90",
            "--theta3-deg",
            "0",
        ]);
        assert!(cli.is_err(), "--theta1-deg {bad} was accepted");
        let rows = call(&["model", "fk"], &format!("0,90,{bad}\n"));
        match rows {
            Err(CliError::Input { line: 1, message }) => {
                assert!(message.contains("theta3_deg"), "{message}")
            }
            other => panic!("row with {bad}: {other:?}"),
        }
    }
    let far = call(&["model", "ik"], "0,0,5000\n");
    assert!(
        matches!(far, Err(CliError::Input { line: 1, .. })),
        "{far:?}"
    );
    for bad in ["nan", "0", "-1", "inf"] {
        let serve = Cli::try_parse_from(["twin", "serve", "--bus", "vcan0", "--for-s", bad]);
        assert!(serve.is_err(), "--for-s {bad} was accepted");
    }
}

#[test]
fn a_closed_stdout_ends_quietly() {
    // The reader is gone before the first line is written (as after `| head -1`).
    let mut child = spawn(&["model", "fk"]);
    drop(child.stdout.take());
    if let Some(mut stdin) = child.stdin.take() {
        // The twin may already have stopped reading: a failed write is expected then.
        let _ = stdin.write_all("0,90,0\n".repeat(1000).as_bytes());
    }
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.code(), Some(0), "{stderr}");
}
