//! `harness sweep` through its command line: which samples fail and why, their replay
//! commands, the shards merged into exactly the unsharded numbers, the margins, and the
//! exit codes of bad input. Expected verdicts come from the physics, not from the code
//! (see each test's reasoning).

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A fresh output folder for one test.
fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli-sweep")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

struct Ran {
    code: Option<i32>,
    out: String,
    err: String,
}

fn harness(args: &[&str]) -> Ran {
    let o = Command::new(env!("CARGO_BIN_EXE_harness"))
        .current_dir(root())
        .args(args)
        .output()
        .expect("harness runs");
    Ran {
        code: o.status.code(),
        out: String::from_utf8_lossy(&o.stdout).into_owned(),
        err: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

fn sweep(out: &Path, args: &[&str]) -> Ran {
    let out = out.display().to_string();
    let mut all = vec!["sweep", "--out", out.as_str()];
    all.extend_from_slice(args);
    harness(&all)
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&read(path)).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The CSV's rows as (header → field) lookups.
fn rows(path: &Path) -> Vec<Vec<(String, String)>> {
    let text = read(path);
    let mut lines = text.lines();
    let head: Vec<String> = lines
        .next()
        .unwrap_or_default()
        .split(',')
        .map(str::to_owned)
        .collect();
    lines
        .map(|l| {
            head.iter()
                .cloned()
                .zip(l.split(',').map(str::to_owned))
                .collect()
        })
        .collect()
}

fn field<'a>(row: &'a [(String, String)], name: &str) -> &'a str {
    row.iter()
        .find(|(k, _)| k == name)
        .map_or_else(|| panic!("no column {name}: {row:?}"), |(_, v)| v.as_str())
}

/// Runs the sweep `args` as `n` shards into `NAME-shard-M`, merges their results into
/// `NAME-merged` (checking the merge's exit code is `code`) and returns the shards' results
/// files and the merged folder.
fn sharded_and_merged(
    name: &str,
    args: &[&str],
    n: u64,
    code: Option<i32>,
) -> (Vec<String>, PathBuf) {
    let mut files = Vec::new();
    for m in 1..=n {
        let dir = out_dir(&format!("{name}-shard-{m}"));
        let partition = format!("{m}/{n}");
        let mut all = args.to_vec();
        all.extend(["--partition", partition.as_str(), "--record-failures", "0"]);
        let s = sweep(&dir, &all);
        assert!(matches!(s.code, Some(0 | 1)), "{}{}", s.out, s.err);
        assert!(s.out.contains(&format!("shard {m}/{n}: ")), "{}", s.out);
        assert_eq!(json(&dir.join("results.json"))["shard"]["index"], m);
        files.push(dir.join("results.json").display().to_string());
    }
    let merged = out_dir(&format!("{name}-merged"));
    let merged_s = merged.display().to_string();
    let mut all = vec!["sweep", "--out", merged_s.as_str(), "--merge"];
    all.extend(files.iter().map(String::as_str));
    let m = harness(&all);
    assert_eq!(m.code, code, "{}{}", m.out, m.err);
    (files, merged)
}

/// The files of two sweeps' outputs that must be the same to the byte.
fn assert_same_outputs(a: &Path, b: &Path) {
    for file in ["report.json", "samples.csv", "results.json"] {
        assert_eq!(read(&a.join(file)), read(&b.join(file)), "{file} differs");
    }
}

#[test]
fn a_servo_too_weak_to_reel_fails_exactly_its_samples_and_each_replays() {
    // 10 N·mm on the 8 mm roller is 1.25 N for three tendons, against springs preloaded to
    // 21 N·mm per joint that a tendon moves through a lever arm of a few mm: the fingers
    // stay at rest and the first grasp (2.1 mm within 1 s) misses its deadline, a failed
    // step. 1500 N·mm is the twin's default, with which grasp.yaml passes. `list` is
    // enumerated, 2 samples each: samples 0 and 1 at 10, 2 and 3 at 1500.
    let out = out_dir("weak-servo");
    let args = [
        "scenarios/grasp.yaml",
        "--vary",
        "servo.max_torque_n_mm=list(10, 1500)",
        "--samples",
        "2",
    ];
    let r = sweep(&out, &args);
    assert_eq!(r.code, Some(1), "{}{}", r.out, r.err);
    assert!(r.out.contains("2/4 passed (50.0 %"), "{}", r.out);
    assert!(
        r.out.contains("failures per check:\n  step: 2\n"),
        "{}",
        r.out
    );
    let table = rows(&out.join("samples.csv"));
    assert_eq!(table.len(), 4);
    for (i, row) in table.iter().enumerate() {
        let weak = i < 2;
        assert_eq!(field(row, "index"), i.to_string());
        assert_eq!(field(row, "scenario"), "scenarios/grasp.yaml");
        let torque = field(row, "servo.max_torque_n_mm");
        assert_eq!(torque, if weak { "10" } else { "1500" });
        assert_eq!(field(row, "passed"), (!weak).to_string(), "{row:?}");
        assert_eq!(field(row, "failed_checks"), if weak { "step" } else { "" });
    }
    let failures = json(&out.join("failures.json"));
    let failures = failures.as_array().expect("a list");
    assert_eq!(failures.len(), 2);
    for f in failures {
        assert!(
            f["why"]
                .as_str()
                .is_some_and(|w| w.contains("deadline of 1.000 s missed")),
            "{f}"
        );
        assert_eq!(f["failed_again"], Value::Bool(true), "{f}");
        let replay = f["replay"].as_str().expect("recorded, so replayable");
        let dir = PathBuf::from(f["recording"].as_str().expect("its folder"));
        assert!(dir.join("grasp.mcap").is_file(), "{}", dir.display());
        // The file is the twin that ran: the default one with the weak servo.
        let cfg = twin::Config::from_file(&dir.join("twin.yaml")).expect("twin.yaml reads");
        let mut expected = twin::Config::default();
        expected.model.servo.max_torque_n_mm = 10.0;
        expected.model = harness::scenario::load(&root().join("scenarios/grasp.yaml"))
            .expect("grasp.yaml")
            .carcass
            .apply_to(&expected.model);
        assert_eq!(cfg, expected);
        assert!(r.out.contains(replay), "printed: {}", r.out);
        let args: Vec<&str> = replay.split(' ').skip(1).chain(["--no-record"]).collect();
        let again = harness(&args);
        assert_eq!(again.code, Some(1), "{replay}: {}{}", again.out, again.err);
        assert!(
            again.out.contains("deadline of 1.000 s missed"),
            "{}",
            again.out
        );
    }
    // The same sweep as two shards, merged: the same numbers, failures and drivers included.
    let (_, merged) = sharded_and_merged("weak-servo", &args, 2, Some(1));
    assert_same_outputs(&merged, &out);
    let report = json(&out.join("report.json"));
    assert_eq!(report["failures_by_check"]["step"], 2);
    // The weaker servo fails: the failure's rank correlation with the torque is −1.
    let drivers = report["failure_drivers"].as_array().expect("drivers");
    assert!(
        drivers
            .iter()
            .any(|d| d["target"] == "step" && d["rho"] == -1.0),
        "{drivers:?}"
    );
}

#[test]
fn three_shards_merged_give_exactly_the_unsharded_report_and_table() {
    let args = [
        "scenarios/grasp.yaml",
        "--vary",
        "joints.spring2_n_mm_per_rad=pct(±10)",
        "--vary",
        "tendon.stiffness_n_per_mm=uniform(80,120)",
        "--samples",
        "12",
        "--seed",
        "7",
    ];
    let whole = out_dir("whole");
    let r = sweep(&whole, &args);
    assert!(matches!(r.code, Some(0 | 1)), "{}{}", r.out, r.err);
    let (files, merged) = sharded_and_merged("twelve", &args, 3, r.code);
    assert_same_outputs(&merged, &whole);
    assert!(merged.join("sweep.svg").is_file());
    let report = json(&whole.join("report.json"));
    assert_eq!(report["runs"], 12);
    assert_eq!(report["method"], "Spearman rank correlation");
    // 12 samples round robin on 3 shards: 4 each, and a shard's report says it is partial.
    let shard = read(&Path::new(&files[1]).with_file_name("report.txt"));
    assert!(
        shard.contains("shard 2/3: 4 of them here — a partial report"),
        "{shard}"
    );
    assert!(shard.contains("— 4 of 12 planned samples"), "{shard}");
    // A shard missing is refused, naming it.
    let merged_s = merged.display().to_string();
    let two = harness(&["sweep", "--out", &merged_s, "--merge", &files[0], &files[1]]);
    assert_eq!(two.code, Some(2), "{}{}", two.out, two.err);
    assert!(two.err.contains("is shard 3/3 missing?"), "{}", two.err);
}

#[test]
fn margins_are_inside_the_limits_of_a_passing_grasp() {
    // grasp.yaml reels 7.5 mm and holds the stroke within [7.3, 7.7] mm; the stroke limit is
    // 9.5 mm, so its margin is 9.5 − 7.5 ≈ 2 mm (± the hold band). Its fastest reel is
    // 35 mm/s against the 40 mm/s limit: a rate margin near 5 mm/s. A passing run keeps
    // every margin ≥ 0 (each is the check's own comparison).
    let out = out_dir("margins");
    let r = sweep(
        &out,
        &[
            "scenarios/grasp.yaml",
            "--vary",
            "tendon.stiffness_n_per_mm=list(100)",
            "--samples",
            "1",
        ],
    );
    assert_eq!(r.code, Some(0), "{}{}", r.out, r.err);
    let results = json(&out.join("results.json"));
    let margins = &results["outcomes"][0]["margins"];
    let m = |name: &str| {
        margins[name]
            .as_f64()
            .unwrap_or_else(|| panic!("{name}: {margins}"))
    };
    assert!((1.75..=2.25).contains(&m("stroke.max_mm")), "{margins}");
    assert!((3.5..=6.5).contains(&m("stroke.rate_mm_s")), "{margins}");
    for (name, v) in margins.as_object().expect("margins") {
        assert!(v.as_f64().is_some_and(|v| v >= 0.0), "{name} = {v}");
    }
    assert!(read(&out.join("report.txt")).starts_with("sweep of scenarios/grasp.yaml: 1 samples"));
}

#[test]
fn a_value_the_config_refuses_fails_its_sample_as_config() {
    // A negative tendon stiffness is refused by the twin's validation: that sample fails
    // as the pseudo-check `config` with the reason, is not run (nothing to record), and
    // the other still runs and passes.
    let out = out_dir("config");
    let r = sweep(
        &out,
        &[
            "scenarios/grasp.yaml",
            "--vary",
            "tendon.stiffness_n_per_mm=list(-5, 100)",
            "--samples",
            "1",
        ],
    );
    assert_eq!(r.code, Some(1), "{}{}", r.out, r.err);
    assert!(r.out.contains("  config: 1\n"), "{}", r.out);
    assert!(
        r.out
            .contains("sample 0 (config): cannot set `tendon.stiffness_n_per_mm` to -5"),
        "{}",
        r.out
    );
    let failures = json(&out.join("failures.json"));
    assert_eq!(failures[0]["recording"], Value::Null);
    assert!(!out.join("failures").exists());
    let table = rows(&out.join("samples.csv"));
    assert_eq!(field(&table[1], "passed"), "true");
}

#[test]
fn several_scenarios_share_the_plan_and_the_table_names_each() {
    let out = out_dir("two-scenarios");
    let r = sweep(
        &out,
        &[
            "scenarios/grasp.yaml",
            "scenarios/rotation.yaml",
            "--vary",
            "servo.max_torque_n_mm=list(1400, 1500)",
            "--samples",
            "1",
        ],
    );
    assert_eq!(r.code, Some(0), "{}{}", r.out, r.err);
    let table = rows(&out.join("samples.csv"));
    let names: Vec<(&str, &str)> = table
        .iter()
        .map(|row| (field(row, "scenario"), field(row, "servo.max_torque_n_mm")))
        .collect();
    assert_eq!(
        names,
        [
            ("scenarios/grasp.yaml", "1400"),
            ("scenarios/grasp.yaml", "1500"),
            ("scenarios/rotation.yaml", "1400"),
            ("scenarios/rotation.yaml", "1500"),
        ]
    );
    assert!(
        r.out.contains("  scenarios/rotation.yaml: 2/2 passed"),
        "{}",
        r.out
    );
}

#[test]
fn bad_input_exits_2_before_anything_runs() {
    let out = out_dir("bad");
    let grasp = "scenarios/grasp.yaml";
    let cases: [(&[&str], &str); 7] = [
        (
            &["--vary", "joints.sprng2_n_mm_per_rad=pct(±10)"],
            "did you mean `spring2_n_mm_per_rad`?",
        ),
        (
            &["--vary", "joints.spring2_n_mm_per_rad=unifrom(1, 2)"],
            "did you mean `uniform`?",
        ),
        (&["--vary", "sim.contact=list(0, 1)"], "is a flag"),
        (
            &["--vary", "carcass.vent_width_mm=pct(±5)"],
            "each scenario's `carcass:` replaces",
        ),
        (
            &["--vary", "sim.max_substep_ns=uniform(100000, 200000)"],
            "takes whole numbers",
        ),
        (
            &[
                "--vary",
                "tendon.stiffness_n_per_mm=pct(±5)",
                "--partition",
                "4/3",
            ],
            "4/3",
        ),
        (
            &[
                "--vary",
                "tendon.stiffness_n_per_mm=pct(±5)",
                "--vary",
                "tendon.stiffness_n_per_mm=pct(±9)",
            ],
            "varied twice",
        ),
    ];
    for (args, why) in cases {
        let mut all = vec![grasp];
        all.extend_from_slice(args);
        all.extend(["--samples", "3"]);
        let r = sweep(&out, &all);
        assert_eq!(r.code, Some(2), "{args:?}: {}{}", r.out, r.err);
        assert!(r.err.contains(why), "{args:?}: {}", r.err);
        assert!(r.out.is_empty(), "nothing ran: {}", r.out);
    }
    assert!(!out.exists(), "nothing written");
    let missing = harness(&["sweep", "--merge", "no/such/results.json"]);
    assert_eq!(missing.code, Some(2), "{}", missing.err);
    assert!(
        missing.err.contains("no/such/results.json"),
        "{}",
        missing.err
    );
}

#[test]
fn an_output_folder_that_cannot_be_made_exits_4_before_running() {
    let file = out_dir("not-a-folder");
    std::fs::create_dir_all(file.parent().expect("parent")).expect("parent");
    std::fs::write(&file, "a file").expect("file");
    let r = sweep(
        &file.join("sub"),
        &["scenarios/grasp.yaml", "--samples", "1"],
    );
    assert_eq!(r.code, Some(4), "{}{}", r.out, r.err);
    assert!(r.out.is_empty(), "{}", r.out);
}
