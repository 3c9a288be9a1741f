//! A parameterised file through the command line: every case runs and reports under its
//! name, and a failed case's replay line runs that case alone, failing again the same way.

use std::path::Path;
use std::process::Command;

fn harness(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr),
    )
}

#[test]
fn each_case_runs_and_a_failed_case_replays_alone() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-cases");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("speeds.yaml");
    // 5 mm at 15 mm/s takes a third of a second, at 30 mm/s a sixth: a 0.3 s deadline
    // fails the slow case only.
    std::fs::write(
        &file,
        "name: speeds\ndescription: a grasp at two speeds\nparameters:\n  speed_mm_s: [15, 30]\n\
         carcass: cherry-valley-duck\nsteps:\n  - enable: {}\n  \
         - rotate: { theta1_deg: 60, speed_deg_s: 90, within_s: 2 }\n  \
         - grasp: { stroke_mm: 5, speed_mm_s: $speed_mm_s, within_s: 0.3 }\n",
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let (code, out) = harness(&["run", "--no-record", f]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("FAIL  speeds[speed_mm_s=15]"), "{out}");
    assert!(out.contains("PASS  speeds[speed_mm_s=30]"), "{out}");
    let replay = out
        .lines()
        .find_map(|l| l.trim().strip_prefix("replay: harness "))
        .expect("a replay line");
    assert!(
        replay.contains("--only 'speeds[speed_mm_s=15]'"),
        "{replay}"
    );
    // The replay line, as a shell would split it (the case's name is quoted).
    let mut args: Vec<String> = Vec::new();
    for (i, part) in replay.split('\'').enumerate() {
        if i % 2 == 1 {
            args.push(part.to_owned());
        } else {
            args.extend(part.split_whitespace().map(str::to_owned));
        }
    }
    args.insert(1, "--no-record".to_owned());
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, again) = harness(&args);
    assert_eq!(code, Some(1), "{again}");
    assert!(
        again.contains("FAIL  speeds[speed_mm_s=15]") && !again.contains("speed_mm_s=30"),
        "{again}"
    );
    let (code, out) = harness(&["run", "--no-record", f, "--only", "speeds[speed_mm_s=45]"]);
    assert_eq!(code, Some(2), "{out}");
    assert!(
        out.contains("the names are: speeds[speed_mm_s=15], speeds[speed_mm_s=30]"),
        "{out}"
    );
}
