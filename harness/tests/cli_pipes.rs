//! The CLI on a pipe that closes early (`harness decode-log LOG | head`): it stops quietly.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

#[test]
fn decode_log_into_a_closed_pipe_exits_cleanly() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-pipes");
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("long.candump.log");
    // 20 000 lines: far more than a pipe buffers, so the writer meets the closed pipe.
    let text: String = (0..20_000u64)
        .map(|i| {
            format!(
                "({:010}.{:06}) vcan0 7AB#0102030405060708\n",
                i / 1000,
                (i % 1000) * 1000
            )
        })
        .collect();
    std::fs::write(&log, text).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_harness"))
        .arg("decode-log")
        .arg(&log)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.contains("7AB"), "{first}");
    // The reader is gone: the pipe is closed.
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
}

/// Runs the harness with stdout and stderr closed before it writes a byte (the reader gone,
/// as after `| head -1`): it must not panic, and its exit code must still be the command's.
fn with_closed_pipes(args: &[&str]) -> std::process::ExitStatus {
    let mut child = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    drop(child.stderr.take());
    child.wait().unwrap()
}

#[test]
fn closed_stdout_and_stderr_end_quietly_with_the_commands_exit_code() {
    // A panic exits 101; each of these must give its own code.
    assert_eq!(
        with_closed_pipes(&["validate", "scenarios"]).code(),
        Some(0)
    );
    assert_eq!(with_closed_pipes(&["schema"]).code(), Some(0));
    let bad = "harness/tests/bad_scenarios/unknown-signal.yaml";
    assert_eq!(with_closed_pipes(&["validate", bad]).code(), Some(2));
    assert_eq!(
        with_closed_pipes(&["run", "scenarios/grasp.yaml", "--no-record"]).code(),
        Some(0)
    );
}
