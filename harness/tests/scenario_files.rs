//! What a run is handed: only regular files are read as scenarios, with a size cap (a FIFO,
//! `/dev/zero`, a directory or a socket is an error at once, never a hang); a file named twice
//! runs once; two scenarios with one name (and so one recording) are an error naming both.

use std::os::unix::net::UnixListener;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use harness::scenario::{self, ErrorKind};
use harness::suite::{self, Job};
use recorder::files::SCENARIO_MAX_BYTES;

const GOOD: &str = include_str!("../../scenarios/grasp.yaml");
const POSTURE: &str = include_str!("../../scenarios/sequences/insertion-posture.yaml");

fn temp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("scenario-files")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    // `GOOD` (the shipped grasp) uses the shipped insertion posture, relative to itself.
    std::fs::create_dir_all(dir.join("sequences")).expect("temp dir");
    std::fs::write(dir.join("sequences/insertion-posture.yaml"), POSTURE).expect("write");
    dir
}

/// The stderr of a run as one line: miette wraps long messages (long paths) at its width,
/// with `│` at the start of each continued line.
fn flat(stderr: &[u8]) -> String {
    String::from_utf8_lossy(stderr)
        .replace('│', " ")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

fn harness(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(args)
        .output()
        .expect("harness runs")
}

#[test]
fn only_regular_files_are_read_and_never_block() {
    let dir = temp("kinds");
    let fifo = dir.join("fifo.yaml");
    nix::unistd::mkfifo(&fifo, nix::sys::stat::Mode::S_IRWXU).expect("mkfifo");
    let socket = dir.join("socket.yaml");
    let _listener = UnixListener::bind(&socket).expect("socket");
    let cases = [
        (fifo.clone(), ErrorKind::NotAFile, "named pipe"),
        (socket, ErrorKind::NotAFile, "socket"),
        (
            PathBuf::from("/dev/zero"),
            ErrorKind::NotAFile,
            "character device",
        ),
        (dir.clone(), ErrorKind::NotAFile, "directory"),
        (dir.join("missing.yaml"), ErrorKind::Io, "cannot be read"),
    ];
    for (path, kind, words) in cases {
        let e = scenario::load(&path).expect_err("not a scenario file");
        assert_eq!(e.kind(), kind, "{e}");
        assert!(e.to_string().contains(words), "{e}");
        assert!(
            e.to_string().starts_with(&path.display().to_string()),
            "{e}"
        );
        assert!(e.help().is_some(), "{e}");
    }
    // The CLI: a FIFO given by name is an invalid file (exit 2), at once.
    let out = harness(&["validate".as_ref(), fifo.as_os_str()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(flat(&out.stderr).contains("named pipe"));
}

#[test]
fn files_past_the_byte_cap_are_refused_before_parsing() {
    let dir = temp("cap");
    let big = dir.join("big.yaml");
    let mut text = GOOD.to_owned();
    text.push_str(&format!("# {}\n", "x".repeat(SCENARIO_MAX_BYTES as usize)));
    std::fs::write(&big, &text).expect("write");
    let e = scenario::load(&big).expect_err("too large");
    assert_eq!(e.kind(), ErrorKind::TooLarge);
    assert!(
        e.to_string().contains(&format!(
            "is too large: {} bytes, limit {SCENARIO_MAX_BYTES} bytes",
            text.len()
        )),
        "{e}"
    );
    let e = scenario::load_str("big.yaml", &text).expect_err("too large");
    assert_eq!(e.kind(), ErrorKind::TooLarge);
    assert!(e.to_string().contains("limit 1048576 bytes"), "{e}");
}

#[test]
fn a_file_named_twice_runs_once() {
    let dir = temp("twice");
    let file = dir.join("grasp.yaml");
    std::fs::write(&file, GOOD).expect("write");
    let link = dir.join("link.yaml");
    std::os::unix::fs::symlink(&file, &link).expect("symlink");
    let dotted = dir.join(".").join("grasp.yaml");
    let found = scenario::discover(&[file.clone(), dotted.clone(), link.clone(), dir.clone()])
        .expect("discover");
    assert_eq!(found, vec![file.clone()]);
    // Given as jobs (not through `discover`), the same file is still kept once.
    let job = |path: &Path| Job {
        path: path.to_owned(),
        scenario: scenario::load(path).expect("valid"),
    };
    let jobs = suite::unique(vec![job(&file), job(&link), job(&dotted)]).expect("one file");
    assert_eq!(jobs.len(), 1);
    assert!(scenario::same_file(&file, &link));
}

#[test]
fn two_scenarios_with_one_name_are_an_error_naming_both_files() {
    let dir = temp("names");
    let a = dir.join("a.yaml");
    let b = dir.join("b.yaml");
    std::fs::write(&a, GOOD).expect("write");
    std::fs::write(&b, GOOD.replace("reels 7.5 mm", "reels 7.5 mm again")).expect("write");
    let jobs = [&a, &b].map(|p| Job {
        path: p.clone(),
        scenario: scenario::load(p).expect("valid"),
    });
    let e = suite::unique(jobs.to_vec()).expect_err("same name");
    assert_eq!(e.kind(), ErrorKind::DuplicateName);
    let line = e.to_string();
    assert!(line.starts_with(&b.display().to_string()), "{line}");
    assert!(line.contains(&a.display().to_string()), "{line}");
    assert!(line.contains("`grasp.mcap`"), "{line}");
    for cmd in ["validate", "run"] {
        let out = harness(
            &[
                cmd.as_ref(),
                "--no-record".as_ref(),
                a.as_os_str(),
                b.as_os_str(),
            ]
            .into_iter()
            .filter(|arg| cmd == "run" || *arg != std::ffi::OsStr::new("--no-record"))
            .collect::<Vec<_>>(),
        );
        assert_eq!(out.status.code(), Some(2), "{cmd}");
        let err = flat(&out.stderr);
        assert!(err.contains("is also the name of"), "{cmd}: {err}");
    }
}

#[test]
fn paths_with_control_characters_are_refused() {
    let dir = temp("control");
    let file = dir.join("a\nPASS.yaml");
    std::fs::write(&file, GOOD).expect("write");
    let e = scenario::discover(std::slice::from_ref(&dir)).expect_err("control character");
    assert_eq!(e.kind(), ErrorKind::InvalidText);
    assert!(!e.to_string().contains('\n'), "{e}");
    assert!(e.to_string().contains("a\\nPASS.yaml"), "{e}");
}
