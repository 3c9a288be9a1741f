//! No false verdicts from damaged logs: a corpus of damaged recordings and logs, each
//! with its expected outcome (exit code and the key words of the message), run through
//! the `harness` command (`check`, `compare-log`, `decode-log`, `compare-traces`).
//!
//! Nothing here is committed as data: the MCAP damage is derived at test time from one
//! short recording (the `release` scenario, recorded in-process), and the candump cases
//! from its candump log, so every case is listed below with what it must give:
//! - MCAP: a flipped byte in each record kind (data section, chunks, summary, footer,
//!   magic), a bad chunk CRC, damage inside a chunk whose CRC was recomputed (unknown
//!   channel, a protobuf that does not decode, a frame of 12 bytes, a wrong DLC, time
//!   going back, an unknown opcode, an impossible length, a verdict that does not
//!   parse), summary statistics and the frame count that disagree with the data, a bad
//!   length at the top level, cuts at every kind of place (mid-magic, mid-header, before
//!   the first chunk, mid-chunk, between records, before data end, mid-summary, before
//!   the footer, mid-footer, mid-magic at the end), a missing end-of-run record, a wrong
//!   scenario name, bytes after the end, not an MCAP at all; a failed run cut short;
//! - candump: every grammar violation, error frames, remote, CAN FD and XL frames, LF,
//!   CRLF and CR line ends, µs and ns stamps, padded interface names, a huge line,
//!   binary garbage, time going back, repeated times, several runs (concatenated logs,
//!   a session log whose uptime restarts), an empty file, a cut last line, `DROPCOUNT`,
//!   two interfaces;
//! - the other readers of logs: `compare-log`, `decode-log`, `compare-traces`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use harness::scenario;
use harness::suite::{self, Job};

fn out_dir() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join("damaged-logs")
}

fn scenario_file(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(rel)
}

/// A stroke limit `release` breaks when it grasps: a failing run of the same steps.
fn strict_yaml() -> String {
    let text = std::fs::read_to_string(scenario_file("release.yaml")).unwrap();
    text.replace("name: release", "name: release-strict")
        .replace("steps:", "checks:\n  stroke: { max_mm: 6.0 }\nsteps:")
}

/// The recordings the cases are made from.
struct Base {
    dir: PathBuf,
    /// `release`: MCAP and candump log, a passing run.
    mcap: Vec<u8>,
    candump: String,
    /// `rotation`'s candump log: another run, for session logs.
    rotation: String,
    /// `release-strict`: a failing run's MCAP, and its scenario file.
    strict_mcap: Vec<u8>,
    strict_yaml: PathBuf,
    /// `release` finished without its end-of-run record (the run's end never came).
    unended_mcap: Vec<u8>,
}

fn job(path: PathBuf, text: Option<&str>) -> Job {
    let scenario = match text {
        Some(t) => scenario::load_str(&path.display().to_string(), t).unwrap(),
        None => scenario::load(&path).unwrap(),
    };
    Job { path, scenario }
}

/// `release` recorded with a recorder that is finished as after a run that never
/// reached its end.
fn unended(dir: &Path) -> Vec<u8> {
    let job = job(scenario_file("release.yaml"), None);
    let twin = twin::Twin::new(twin::Config::default(), 1);
    let mut bus = transport::inprocess::InProcessBus::new(twin, hil_time::DurationNs::from_ms(1));
    let mut rec =
        harness::record::Recorder::create(dir, &job, 1, "in-process twin", "twin0").unwrap();
    harness::runner::run_twin(&job.scenario, 1, &mut bus, &mut rec).unwrap();
    let files = rec.finish(None).unwrap();
    std::fs::read(files.mcap).unwrap()
}

fn base() -> &'static Base {
    static BASE: OnceLock<Base> = OnceLock::new();
    BASE.get_or_init(|| {
        let dir = out_dir();
        let _ = std::fs::remove_dir_all(&dir);
        let rec = dir.join("rec");
        for name in ["release.yaml", "rotation.yaml"] {
            suite::run_in_process(
                &job(scenario_file(name), None),
                1,
                Some(&rec),
                &twin::Config::default(),
            )
            .unwrap();
        }
        let strict_yaml_path = dir.join("release-strict.yaml");
        std::fs::write(&strict_yaml_path, strict_yaml()).unwrap();
        let strict = job(strict_yaml_path.clone(), Some(&strict_yaml()));
        let report =
            suite::run_in_process(&strict, 1, Some(&rec), &twin::Config::default()).unwrap();
        assert!(
            !report.outcome.ok(),
            "release-strict must fail: {}",
            report.summary
        );
        let read = |n: &str| std::fs::read(rec.join(n)).unwrap();
        let text = |n: &str| String::from_utf8(read(n)).unwrap();
        Base {
            unended_mcap: unended(&dir.join("unended")),
            mcap: read("release.mcap"),
            candump: text("release.candump.log"),
            rotation: text("rotation.candump.log"),
            strict_mcap: read("release-strict.mcap"),
            strict_yaml: strict_yaml_path,
            dir,
        }
    })
}

/// One damaged input and what `harness` must say about it.
struct Case {
    name: String,
    /// What kind of damage (for the corpus count).
    kind: &'static str,
    /// The file to write (`.mcap` or `.candump.log` by name).
    file: (String, Vec<u8>),
    /// The command, `{}` standing for the file.
    args: Vec<String>,
    exit: i32,
    /// Words the output (stdout and stderr) must hold.
    words: Vec<&'static str>,
}

fn case(
    kind: &'static str,
    name: &str,
    file: (&str, Vec<u8>),
    args: &[impl AsRef<str>],
    exit: i32,
    words: &[&'static str],
) -> Case {
    Case {
        name: name.to_owned(),
        kind,
        file: (file.0.to_owned(), file.1),
        args: args.iter().map(|a| a.as_ref().to_owned()).collect(),
        exit,
        words: words.to_vec(),
    }
}

fn release() -> String {
    scenario_file("release.yaml").display().to_string()
}

/// A command line: `parts`, then `extra`.
fn argv(parts: &[&str], extra: &[&str]) -> Vec<String> {
    parts.iter().chain(extra).map(|a| (*a).to_owned()).collect()
}

/// `harness check FILE --scenario release.yaml [extra]`.
fn check(extra: &[&str]) -> Vec<String> {
    argv(&["check", "{}", "--scenario", &release()], extra)
}

fn mcap_case(name: &str, bytes: Vec<u8>, exit: i32, words: &[&'static str]) -> Case {
    Case {
        name: name.to_owned(),
        kind: "mcap",
        file: (format!("{name}.mcap"), bytes),
        args: check(&[]),
        exit,
        words: words.to_vec(),
    }
}

/// A word list entry computed from the base recording (its frame count, line numbers).
fn w(text: String) -> &'static str {
    Box::leak(text.into_boxed_str())
}

/// Frames (= candump lines) of the base recording.
fn frames_n() -> usize {
    base().candump.lines().count()
}

fn candump_case(name: &str, text: impl Into<Vec<u8>>, exit: i32, words: &[&'static str]) -> Case {
    Case {
        name: name.to_owned(),
        kind: "candump",
        file: (format!("{name}.candump.log"), text.into()),
        args: check(&[]),
        exit,
        words: words.to_vec(),
    }
}

/// Runs a case: the mismatch, if any.
fn run(c: &Case) -> Option<String> {
    let dir = base().dir.join("cases");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(&c.file.0);
    std::fs::write(&path, &c.file.1).unwrap();
    let args: Vec<String> = c
        .args
        .iter()
        .map(|a| a.replace("{}", &path.display().to_string()))
        .collect();
    let out = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(&args)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let missing: Vec<&str> = c
        .words
        .iter()
        .copied()
        .filter(|w| !text.contains(w))
        .collect();
    let panicked = text.contains("panicked");
    (out.status.code() != Some(c.exit)
        || !missing.is_empty()
        || panicked
        || out.stderr.len() > 2000)
        .then(|| {
            format!(
                "{} [{}]: exit {:?} (want {}), missing {missing:?}, stderr {} bytes:\n{}",
                c.name,
                c.kind,
                out.status.code(),
                c.exit,
                out.stderr.len(),
                text.chars().take(1500).collect::<String>()
            )
        })
}

// ---- MCAP structure, as far as the cases need it ----

/// A record: its offset, opcode and body length.
#[derive(Debug, Clone, Copy)]
struct Rec {
    at: usize,
    op: u8,
    len: usize,
}

impl Rec {
    fn body(self) -> usize {
        self.at + 9
    }
    fn end(self) -> usize {
        self.body() + self.len
    }
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}

fn walk(b: &[u8], from: usize, to: usize) -> Vec<Rec> {
    let mut out = Vec::new();
    let mut at = from;
    while at + 9 <= to {
        let r = Rec {
            at,
            op: b[at],
            len: u64_at(b, at + 1) as usize,
        };
        out.push(r);
        if r.op == 0x02 {
            break;
        }
        at = r.end();
    }
    out
}

/// Top-level records (magic to footer).
fn top(b: &[u8]) -> Vec<Rec> {
    walk(b, 8, b.len())
}

fn nth(b: &[u8], op: u8, n: usize) -> Rec {
    top(b).into_iter().filter(|r| r.op == op).nth(n).unwrap()
}

/// The first record of kind `op` in the summary (after data end).
fn in_summary(b: &[u8], op: u8) -> Rec {
    top(b)
        .into_iter()
        .skip_while(|r| r.op != 0x0F)
        .find(|r| r.op == op)
        .unwrap()
}

/// The records inside a chunk (uncompressed: they follow a 40-byte header).
fn inner(b: &[u8], chunk: Rec) -> Vec<Rec> {
    let size = u64_at(b, chunk.body() + 16) as usize;
    walk(b, chunk.body() + 40, chunk.body() + 40 + size)
}

/// The channel ID of `topic` (its channel record at the top level).
fn channel(b: &[u8], topic: &str) -> u16 {
    top(b)
        .into_iter()
        .filter(|r| r.op == 0x04)
        .find_map(|r| {
            let body = &b[r.body()..r.end()];
            let n = u32::from_le_bytes(body[4..8].try_into().unwrap()) as usize;
            (&body[8..8 + n] == topic.as_bytes()).then(|| u16::from_le_bytes([body[0], body[1]]))
        })
        .unwrap()
}

/// Messages on `channel` in `chunk`.
fn messages(b: &[u8], chunk: Rec, channel: u16) -> Vec<Rec> {
    inner(b, chunk)
        .into_iter()
        .filter(|r| r.op == 0x05 && u16::from_le_bytes([b[r.body()], b[r.body() + 1]]) == channel)
        .collect()
}

/// Recomputes the CRCs a patch broke: the chunk's, the data section's, the summary's.
fn fix_crcs(mut b: Vec<u8>, chunk: Option<Rec>) -> Vec<u8> {
    if let Some(c) = chunk {
        let size = u64_at(&b, c.body() + 16) as usize;
        let crc = crc32fast::hash(&b[c.body() + 40..c.body() + 40 + size]);
        b[c.body() + 24..c.body() + 28].copy_from_slice(&crc.to_le_bytes());
    }
    let end = nth(&b, 0x0F, 0);
    let crc = crc32fast::hash(&b[..end.at]);
    b[end.body()..end.body() + 4].copy_from_slice(&crc.to_le_bytes());
    let footer = nth(&b, 0x02, 0);
    let start = u64_at(&b, footer.body()) as usize;
    let crc = crc32fast::hash(&b[start..footer.body() + 16]);
    b[footer.body() + 16..footer.body() + 20].copy_from_slice(&crc.to_le_bytes());
    b
}

fn flipped(b: &[u8], at: usize) -> Vec<u8> {
    let mut b = b.to_vec();
    b[at] ^= 0x20;
    b
}

/// A flipped byte in (the middle of) each kind of record.
#[rustfmt::skip]
fn mcap_flip_cases() -> Vec<Case> {
    let b = &base().mcap;
    let mid = |op: u8, n: usize| {
        let r = nth(b, op, n);
        flipped(b, r.body() + r.len / 2)
    };
    let data = &["corrupt MCAP", "Data section CRC failed"];
    let summary = &["corrupt MCAP", "Summary section CRC failed"];
    let chunk = nth(b, 0x06, 1);
    let footer = nth(b, 0x02, 0);
    vec![
        mcap_case("flip-header", mid(0x01, 0), 2, data),
        mcap_case("flip-attachment", mid(0x09, 0), 2, &["corrupt MCAP", "Attachment CRC failed"]),
        mcap_case("flip-metadata", mid(0x0C, 0), 2, data),
        mcap_case("flip-schema", mid(0x03, 0), 2, data),
        // `/can/raw` renamed: its frames vanish, which the recorder's frame count catches.
        mcap_case("flip-channel-name", flipped(b, nth(b, 0x04, 0).body() + 9), 2, &[w(format!("`effector-hil.end` counts {} frames, the file holds 0", frames_n()))]),
        mcap_case("flip-chunk-message", mid(0x06, 1), 2, &["corrupt MCAP", "chunk 2", "chunk CRC mismatch"]),
        mcap_case("flip-chunk-crc", flipped(b, chunk.body() + 25), 2, &["chunk 2", "chunk CRC mismatch"]),
        mcap_case("flip-chunk-size", flipped(b, chunk.body() + 16), 2, &["chunk 2", "corrupt MCAP"]),
        mcap_case("flip-message-index", mid(0x07, 0), 2, data),
        mcap_case("flip-data-end-crc", mid(0x0F, 0), 2, data),
        mcap_case("flip-summary-schema", flipped(b, in_summary(b, 0x03).body() + 3), 2, &["corrupt MCAP", "(schema", "does not parse"]),
        mcap_case("flip-summary-channel", flipped(b, in_summary(b, 0x04).body() + 9), 2, &["corrupt MCAP", "(channel", "multiple records that don't match"]),
        mcap_case("flip-statistics", mid(0x0B, 0), 2, summary),
        mcap_case("flip-chunk-index", mid(0x08, 0), 2, summary),
        mcap_case("flip-attachment-index", mid(0x0A, 0), 2, summary),
        mcap_case("flip-metadata-index", mid(0x0D, 0), 2, &["corrupt MCAP", "(metadata index", "does not parse"]),
        mcap_case("flip-summary-offset", mid(0x0E, 0), 2, summary),
        mcap_case("flip-footer-crc", flipped(b, footer.body() + 17), 2, summary),
        mcap_case("flip-start-magic", flipped(b, 1), 2, &["not an MCAP file", "byte 0"]),
        mcap_case("flip-end-magic", flipped(b, b.len() - 3), 2, &["corrupt MCAP", "magic"]),
    ]
}

/// Damage inside a chunk, with the CRCs recomputed (as a writer bug would leave it).
#[rustfmt::skip]
fn mcap_inner_cases() -> Vec<Case> {
    let b = &base().mcap;
    let chunk = nth(b, 0x06, 1);
    let raw = messages(b, chunk, channel(b, "/can/raw"));
    let patched = |f: &dyn Fn(&mut Vec<u8>)| {
        let mut v = b.clone();
        f(&mut v);
        fix_crcs(v, Some(chunk))
    };
    let m = raw[raw.len() / 2];
    // The message's protobuf: `... 0x32 0x08 <8 data bytes> 0x3A 0x02 "tx"|"rx" ...`.
    let data_at = (m.body() + 22..m.end() - 10)
        .find(|&i| b[i] == 0x32 && b[i + 1] == 0x08 && b[i + 10] == 0x3A)
        .unwrap();
    let dlc_at = (m.body() + 22..m.end() - 2)
        .find(|&i| b[i] == 0x28 && b[i + 1] == 0x08 && b[i + 2] == 0x32)
        .unwrap();
    let verdicts = top(b)
        .into_iter()
        .filter(|r| r.op == 0x06)
        .find_map(|c| Some((c, *messages(b, c, channel(b, "/verdicts")).first()?)))
        .unwrap();
    let (vchunk, v) = verdicts;
    let mut bad_verdict = b.clone();
    bad_verdict[v.body() + 22] = b'[';
    let bad_verdict = fix_crcs(bad_verdict, Some(vchunk));
    vec![
        mcap_case("unknown-channel", patched(&|v| v[m.body()..m.body() + 2].copy_from_slice(&0x777u16.to_le_bytes())), 2, &["chunk 2", "channel 1911"]),
        mcap_case("protobuf-garbage", patched(&|v| v[m.body() + 22..m.end()].fill(0xFF)), 2, &["chunk 2", "does not decode"]),
        mcap_case("frame-12-bytes", patched(&|v| v[data_at + 1] = 12), 2, &["chunk 2", "12 data bytes, more than 8"]),
        mcap_case("frame-dlc-9", patched(&|v| v[dlc_at + 1] = 9), 2, &["DLC 9 but 8 data bytes"]),
        mcap_case("time-goes-back", patched(&|v| v[m.body() + 6..m.body() + 14].fill(0)), 2, &["chunk 2", "time goes back"]),
        mcap_case("unknown-opcode-in-chunk", patched(&|v| v[m.at] = 0x42), 2, &["chunk 2", "unknown opcode 0x42"]),
        mcap_case("metadata-opcode-in-chunk", patched(&|v| v[m.at] = 0x0C), 2, &["chunk 2", "corrupt MCAP"]),
        mcap_case("impossible-length-in-chunk", patched(&|v| v[m.at + 6] = 0x40), 2, &["chunk 2", "impossible length"]),
        mcap_case("verdict-not-json", bad_verdict, 2, &["/verdicts message does not parse"]),
    ]
}

/// The summary or the recorder's records disagree with the data; framing damage.
#[rustfmt::skip]
fn mcap_semantic_cases() -> Vec<Case> {
    let b = &base().mcap;
    let stats = nth(b, 0x0B, 0);
    let mut miscount = b.clone();
    miscount[stats.body()] ^= 1;
    let result = top(b)
        .into_iter()
        .filter(|r| r.op == 0x0C)
        .find(|r| {
            b[r.body()..r.end()]
                .windows(19)
                .any(|w| w == b"effector-hil.result")
        })
        .unwrap();
    let frames_at = (result.body()..result.end())
        .find(|&i| b[i..].starts_with(b"frames"))
        .unwrap()
        + 6
        + 4;
    let mut frames = b.clone();
    frames[frames_at] = if frames[frames_at] == b'1' {
        b'2'
    } else {
        b'1'
    };
    let mut long = b.clone();
    long[nth(b, 0x09, 0).at + 6] = 0x01; // attachment length ≥ 2^40
    let mut header_moved = b.clone();
    header_moved[8] = 0x0C;
    let mut appended = b.clone();
    appended.extend_from_slice(b"trailing bytes");
    let mut chunk_len = b.clone();
    chunk_len[nth(b, 0x06, 1).at + 1] ^= 0x04;
    vec![
        mcap_case("statistics-miscount", fix_crcs(miscount, None), 2, &["the statistics count"]),
        mcap_case("result-frame-count", fix_crcs(frames, None), 2, &["`effector-hil.result` counts"]),
        mcap_case("impossible-top-level-length", long, 2, &["impossible length", "attachment"]),
        mcap_case("header-not-first", header_moved, 2, &["the header must be the first record"]),
        mcap_case("bytes-after-end", appended, 2, &["corrupt MCAP", "after end magic"]),
        mcap_case("chunk-length-off-by-4", chunk_len, 2, &["corrupt MCAP"]),
        mcap_case("not-mcap", b"(0000000000.000000) twin0 100#00\n".to_vec(), 2, &["not an MCAP file"]),
    ]
}

/// Cut at every kind of place: no frames yet (nothing to check), or incomplete.
#[rustfmt::skip]
fn mcap_cut_cases() -> Vec<Case> {
    let b = &base().mcap;
    let cut = |n: usize| b[..n].to_vec();
    let chunk = nth(b, 0x06, 2);
    let index = nth(b, 0x07, 2);
    let data_end = nth(b, 0x0F, 0);
    let stats = nth(b, 0x0B, 0);
    let footer = nth(b, 0x02, 0);
    let empty: &[&'static str] = &["no CAN frames"];
    let incomplete: &[&'static str] = &["is incomplete", "frames up to", "--allow-incomplete"];
    let mut out = vec![
        mcap_case("cut-empty", Vec::new(), 2, &["no CAN frames", "the file is empty"]),
        mcap_case("cut-mid-magic", cut(4), 2, &["no CAN frames", "4 B into its magic"]),
        mcap_case("cut-after-magic", cut(8), 2, empty),
        mcap_case("cut-mid-header", cut(20), 2, empty),
        mcap_case("cut-mid-attachment", cut(nth(b, 0x09, 0).at + 30), 2, empty),
        mcap_case("cut-before-first-chunk", cut(nth(b, 0x06, 0).at), 2, empty),
        mcap_case("cut-mid-chunk-header", cut(chunk.at + 20), 2, &["is incomplete", "into chunk 3"]),
        mcap_case("cut-mid-chunk", cut(chunk.at + chunk.len / 2), 2, &["is incomplete", "into chunk 3", "skipped"]),
        mcap_case("cut-between-records", cut(index.end()), 2, &["is incomplete", "after its last whole record", "no end-of-run record"]),
        mcap_case("cut-before-data-end", cut(data_end.at), 2, incomplete),
        mcap_case("cut-mid-data-end", cut(data_end.at + 5), 2, &["is incomplete", "data end"]),
        mcap_case("cut-mid-summary", cut(stats.at + 10), 2, &["is incomplete", "statistics"]),
        mcap_case("cut-before-footer", cut(footer.at), 2, incomplete),
        mcap_case("cut-mid-footer", cut(footer.at + 12), 2, &["is incomplete", "footer"]),
        mcap_case("cut-mid-end-magic", cut(b.len() - 3), 2, &["is incomplete", "5 B into its closing magic"]),
    ];
    let mut allowed = mcap_case(
        "cut-mid-chunk-allowed",
        cut(chunk.at + chunk.len / 2),
        0,
        &["PASS (INCOMPLETE: ", "into chunk 3"],
    );
    allowed.args = check(&["--allow-incomplete"]);
    out.push(allowed);
    out
}

/// The end of the run missing; another scenario; a failed run cut short.
#[rustfmt::skip]
fn mcap_run_cases() -> Vec<Case> {
    let base = base();
    let strict = base.strict_yaml.display().to_string();
    let strict_args = |extra: &[&str]| argv(&["check", "{}", "--scenario", &strict], extra);
    // Cut after the last chunk (and its message index) before the failure at 1.2 s: what
    // is there passes, and must not say a bare PASS.
    let b = &base.strict_mcap;
    let before = top(b)
        .into_iter()
        .rfind(|r| r.op == 0x06 && u64_at(b, r.body() + 8) < 1_100_000_000)
        .unwrap();
    let index_end = top(b)
        .into_iter()
        .skip_while(|r| r.at <= before.at)
        .take_while(|r| r.op == 0x07)
        .last()
        .map_or(before.end(), Rec::end);
    let early = b[..index_end].to_vec();
    let mut out = vec![
        mcap_case("no-end-of-run", base.unended_mcap.clone(), 2, &["is incomplete", "no end-of-run record"]),
        mcap_case("no-end-of-run-allowed", base.unended_mcap.clone(), 0, &["PASS (INCOMPLETE: ", "no end-of-run record"]),
        mcap_case("failed-run", b.clone(), 1, &["FAIL", "stroke"]),
        mcap_case("failed-run-cut", early.clone(), 2, &["is incomplete"]),
        mcap_case("failed-run-cut-allowed", early, 0, &["PASS (INCOMPLETE: ", "frames up to 1.0", "after its last whole record"]),
        mcap_case("wrong-scenario", b.clone(), 2, &["recording of scenario `release-strict`, not of `release`"]),
    ];
    out[1].args = check(&["--allow-incomplete"]);
    for c in &mut out[2..5] {
        c.args = strict_args(if c.name.ends_with("allowed") {
            &["--allow-incomplete"]
        } else {
            &[]
        });
    }
    out
}

// ---- candump ----

fn lines() -> Vec<String> {
    base().candump.lines().map(str::to_owned).collect()
}

fn joined(lines: &[String]) -> String {
    let mut s = lines.join("\n");
    s.push('\n');
    s
}

/// The release log with `new` inserted from line 101 on, stamped as line 100.
fn with_lines(new: &[&str]) -> String {
    let mut l = lines();
    let stamp = l[99][..19].to_owned();
    for (i, line) in new.iter().enumerate() {
        l.insert(100 + i, line.replace("STAMP", &stamp));
    }
    joined(&l)
}

fn with_line(line: &str) -> String {
    with_lines(&[line])
}

/// Each grammar violation, as line 101 of a valid log.
#[rustfmt::skip]
fn candump_grammar_cases() -> Vec<Case> {
    let bad: [(&str, &str, &'static str); 26] = [
        ("missing-frame", "STAMP twin0", "a field is missing"),
        ("trailing-field", "STAMP twin0 110#00 R", "trailing field `R`"),
        ("no-stamp", "twin0 110#00", "starts with `(`"),
        ("comment", "# a comment", "starts with `(`"),
        ("leading-space", " STAMP twin0 110#00", "starts with `(`"),
        ("one-digit-fraction", "(1.0) twin0 110#00", "1 fractional digits"),
        ("seven-digit-fraction", "(1.1234567) twin0 110#00", "7 fractional digits"),
        ("stamp-overflow", "(99999999999999999999.000000) twin0 110#00", "out of range"),
        ("no-hash", "STAMP twin0 11000", "no `#`"),
        ("id-4-digits", "STAMP twin0 1100#00", "4 digits"),
        ("id-plus-sign", "STAMP twin0 +10#00", "not hexadecimal"),
        ("std-id-over-7ff", "STAMP twin0 800#00", "exceeds 0x7FF"),
        ("ext-id-over-29-bits", "STAMP twin0 40000000#00", "exceeds 0x1FFFFFFF"),
        ("odd-hex", "STAMP twin0 110#000", "odd number of hex digits"),
        ("nine-bytes", "STAMP twin0 110#000000000000000000", "more than 8 data bytes"),
        ("not-hex", "STAMP twin0 110#ZZ", "not a hex digit"),
        ("double-dot", "STAMP twin0 110#11..22", "not a hex digit"),
        ("raw-dlc-short", "STAMP twin0 110#11_9", "raw DLC"),
        ("rtr-dlc-9", "STAMP twin0 110#R9", "unexpected `9`"),
        ("fd-no-flags", "STAMP twin0 110##", "flags"),
        ("fd-bad-length", "STAMP twin0 110##0112233445566778899", "not a CAN FD length"),
        ("error-frame-rtr", "STAMP twin0 20000004#R", "never a remote"),
        ("xl-bad-header", "STAMP twin0 45123#8100:12345678#11", "CAN XL"),
        ("iface-too-long", "STAMP averyveryverylongname 110#00", "interface name"),
        ("tab", "STAMP\ttwin0 110#00", "not printable ASCII"),
        ("dropcount-malformed", "DROPCOUNT: dropped many frames", "DROPCOUNT"),
    ];
    bad.into_iter()
        .map(|(name, line, why)| candump_case(name, with_line(line), 2, &["line 101", why]))
        .collect()
}

fn shifted(log: &str, by_s: u64) -> String {
    log.lines()
        .map(|l| {
            let (secs, rest) = l[1..].split_once('.').unwrap();
            let s: u64 = secs.parse().unwrap();
            format!("({:010}.{rest}\n", s + by_s)
        })
        .collect()
}

/// What a real bus adds, line ends and stamps, damage beyond a line.
#[rustfmt::skip]
fn candump_content_cases() -> Vec<Case> {
    let log = &base().candump;
    let l = lines();
    let mut garbage: Vec<u8> = (0..4096u32).map(|i| (i * 37 + 11) as u8).collect();
    garbage.push(b'\n');
    let mut back = l.clone();
    back[499].replace_range(..19, "(0000000000.000000)");
    // The first frame of the tick after line 100's stamped as line 100: one tick.
    let mut repeated = l.clone();
    let next_tick = (100..l.len()).find(|&j| l[j][..19] != l[99][..19]).unwrap();
    repeated[next_tick].replace_range(..19, &l[99][..19]);
    let mut two_buses = l.clone();
    two_buses[299] = two_buses[299].replace(" twin0 ", " can1 ");
    let mut huge = l[..100].join("\n").into_bytes();
    huge.extend_from_slice(b"\n(0000000000.000000) twin0 110#");
    huge.extend(std::iter::repeat_n(b'A', 10_000_000));
    let dropcount = with_line("DROPCOUNT: dropped 3 CAN frames on 'twin0' socket (total drops 3)");
    let cut = &log[..log.len() - 7];
    vec![
        candump_case("error-frame", with_line("STAMP twin0 20000004#0004000000000000"), 1, &["FAIL", "bus_health", "error frames", "1 error frame(s)"]),
        candump_case("remote-frame", with_line("STAMP twin0 210#R"), 1, &["FAIL", "bus_health"]),
        candump_case("fd-frame", with_line("STAMP twin0 123##1112233"), 1, &["FAIL", "bus_health", "1 CAN FD/XL frame(s)"]),
        candump_case("xl-frame", with_line("STAMP twin0 45123#81:00:12345678#11223344"), 1, &["FAIL", "bus_health"]),
        candump_case("crlf", log.replace('\n', "\r\n"), 0, &["PASS", w(format!("{} frames", frames_n()))]),
        candump_case("cr", log.replace('\n', "\r"), 0, &["PASS", w(format!("{} frames", frames_n()))]),
        candump_case("ns-stamps", log.replace(") twin0", "000) twin0"), 0, &["PASS", w(format!("{} frames", frames_n()))]),
        candump_case("padded-iface-lowercase", log.replace(") twin0 ", ")  twin0 ").to_lowercase(), 0, &["PASS"]),
        candump_case("unpadded-seconds", log.replace("(0000000000.", "(0."), 0, &["PASS"]),
        candump_case("repeated-time", joined(&repeated), 0, &["PASS"]),
        candump_case("huge-line", huge, 2, &["line 101", "longer than 8192"]),
        candump_case("binary-line", with_line("STAMP twin0 110#\u{1}\u{2}"), 2, &["line 101", "not printable ASCII"]),
        candump_case("binary-file", garbage, 2, &["line 1", "not printable ASCII"]),
        candump_case("time-back", joined(&back), 2, &["holds 2 runs", "line 500", "time goes back"]),
        candump_case("two-buses", joined(&two_buses), 2, &["two interfaces", "`can1` (line 300)"]),
        candump_case("empty", "", 2, &["no CAN frames"]),
        candump_case("blank-lines", "\n\n\r\n", 2, &["no CAN frames"]),
        candump_case("cut-mid-line", cut, 2, &["is incomplete", w(format!("middle of line {}", frames_n())), "--allow-incomplete"]),
        candump_case("dropcount", dropcount, 2, &["is incomplete", "lost 3 frame(s)", "line 101"]),
    ]
}

/// Several runs in one log; incomplete logs allowed.
#[rustfmt::skip]
fn candump_run_cases() -> Vec<Case> {
    let base = base();
    let twice = format!("{}{}", base.candump, base.candump);
    let session = format!("{}{}", base.candump, shifted(&base.rotation, 10));
    let rotation = scenario_file("rotation.yaml").display().to_string();
    let cut = base.candump[..base.candump.len() - 7].to_owned();
    let dropcount = with_line("DROPCOUNT: dropped 3 CAN frames on 'twin0' socket (total drops 3)");
    let mut out = vec![
        candump_case("concatenated", twice.clone(), 2, &["holds 2 runs", w(format!("run 2 from line {}", frames_n() + 1)), "--run N"]),
        candump_case("concatenated-run-2", twice.clone(), 0, &["PASS", w(format!("(run 2 of 2, from line {}", frames_n() + 1))]),
        candump_case("concatenated-run-3", twice, 2, &["there is no run 3"]),
        candump_case("session", session.clone(), 2, &["holds 2 runs", "MasterHeartbeat uptime restarts"]),
        candump_case("session-run-1", session.clone(), 0, &["PASS", "(run 1 of 2"]),
        candump_case("session-run-2", session, 0, &["PASS", "(run 2 of 2", "`rotation`"]),
        candump_case("cut-mid-line-allowed", cut, 0, &[w(format!("PASS (INCOMPLETE: {} frames", frames_n() - 1)), w(format!("middle of line {}", frames_n()))]),
        candump_case("dropcount-allowed", dropcount, 0, &["PASS (INCOMPLETE: ", "lost 3 frame(s)"]),
    ];
    out[1].args = check(&["--run", "2"]);
    out[2].args = check(&["--run", "3"]);
    out[4].args = check(&["--run", "1"]);
    out[5].args = argv(&["check", "{}", "--scenario", &rotation, "--run", "2"], &[]);
    out[6].args = check(&["--allow-incomplete"]);
    out[7].args = check(&["--allow-incomplete"]);
    out
}

/// `compare-log`, `decode-log` and `compare-traces` on damaged input.
#[rustfmt::skip]
fn tool_cases() -> Vec<Case> {
    let base = base();
    let rec = base.dir.join("rec");
    let harness_log = rec.join("release.candump.log").display().to_string();
    let cut = base.candump.as_bytes()[..base.candump.len() - 7].to_vec();
    // A frame the harness sent, gone from the middle of the bus log.
    let mut missing = lines();
    let sent = (1000..missing.len())
        .find(|&i| missing[i].contains(" twin0 1"))
        .unwrap();
    missing.remove(sent);
    let compare = |extra: &[&str]| argv(&["compare-log", "--bus-log", "{}", &harness_log], extra);
    let reference = rec.display().to_string();
    let traces = |extra: &[&str]| argv(&["compare-traces", "--reference", &reference, "{}"], extra);
    let m = &base.mcap;
    let mcap_cut = m[..nth(m, 0x06, 3).at + 100].to_vec();
    let decode = |f: (&str, Vec<u8>), exit, words: &[&'static str]| {
        case("tools", f.0, f, &["decode-log", "{}"], exit, words)
    };
    vec![
        case("tools", "compare-same", ("release.candump.log", base.candump.clone().into_bytes()), &compare(&[]), 0, &["ok", "1 of 1 harness log(s) match"]),
        case("tools", "compare-bus-cut", ("bus-cut.log", cut.clone()), &compare(&[]), 2, &["is incomplete", "--allow-incomplete"]),
        case("tools", "compare-bus-cut-allowed", ("bus-cut2.log", cut.clone()), &compare(&["--allow-incomplete"]), 1, &["INCOMPLETE", "MISMATCH"]),
        case("tools", "compare-bus-bad-line", ("bus-bad.log", with_line("STAMP twin0 110#0").into_bytes()), &compare(&[]), 2, &["line 101", "odd number"]),
        case("tools", "compare-bus-missing-frame", ("bus-missing.log", joined(&missing).into_bytes()), &compare(&[]), 1, &["MISMATCH", "sent frame", "differs"]),
        decode(("decode-bad.log", with_line("STAMP twin0 110#0").into_bytes()), 2, &["line 101", "odd number"]),
        decode(("decode-cut.log", cut), 0, &["INCOMPLETE", w(format!("middle of line {}", frames_n()))]),
        decode(("decode-fd.log", with_lines(&["STAMP twin0 123##1112233", "STAMP twin0 20000004#0004000000000000"]) .into_bytes()), 0, &["CAN FD frame, 3 bytes", "error frame, class 0x00000004"]),
        case("tools", "traces-cut", ("release.mcap", mcap_cut.clone()), &traces(&[]), 2, &["incomplete: ", "--allow-incomplete"]),
        case("tools", "traces-cut-allowed", ("release.mcap", mcap_cut), &traces(&["--allow-incomplete"]), 0, &["ok (INCOMPLETE: "]),
        case("tools", "traces-corrupt", ("release.mcap", flipped(m, nth(m, 0x06, 2).body() + 500)), &traces(&[]), 2, &["corrupt MCAP", "chunk 3"]),
    ]
}

#[test]
fn every_damaged_log_gets_its_expected_outcome() {
    let groups = [
        mcap_flip_cases(),
        mcap_inner_cases(),
        mcap_semantic_cases(),
        mcap_cut_cases(),
        mcap_run_cases(),
        candump_grammar_cases(),
        candump_content_cases(),
        candump_run_cases(),
        tool_cases(),
    ];
    let cases: Vec<&Case> = groups.iter().flatten().collect();
    let failures: Vec<String> = cases.iter().filter_map(|c| run(c)).collect();
    let count = |kind| cases.iter().filter(|c| c.kind == kind).count();
    println!(
        "{} cases: {} MCAP, {} candump, {} through the other tools",
        cases.len(),
        count("mcap"),
        count("candump"),
        count("tools")
    );
    assert!(cases.len() >= 50, "{}", cases.len());
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n\n")
    );
}
