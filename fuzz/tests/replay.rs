//! Every file of `corpus/<target>/` through its target: the seeds, and every input AFL++
//! found that once crashed or hung something (kept as regressions). Runs in CI with the
//! workspace's tests; fuzzing itself runs outside CI (`fuzz/README.md`).

use std::path::PathBuf;

fn corpus(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("corpus")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("entry").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{} is empty", dir.display());
    files
        .into_iter()
        .map(|p| {
            let bytes = std::fs::read(&p).expect("readable");
            (p, bytes)
        })
        .collect()
}

fn replay(target: &str, run: Target) {
    for (path, bytes) in corpus(target) {
        let outcome = std::panic::catch_unwind(|| run(&bytes));
        assert!(outcome.is_ok(), "{} panicked", path.display());
    }
}

/// A fuzz target.
type Target = fn(&[u8]);

#[test]
fn every_corpus_replays() {
    let targets: [(&str, Target); 6] = [
        ("scenario", effector_fuzz::scenario),
        ("codec", effector_fuzz::codec),
        ("candump", effector_fuzz::candump),
        ("mcap", effector_fuzz::mcap),
        ("socketcand", effector_fuzz::socketcand),
        ("cannelloni", effector_fuzz::cannelloni),
    ];
    for (target, run) in targets {
        replay(target, run);
    }
}
