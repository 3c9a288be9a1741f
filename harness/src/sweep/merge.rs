//! Merging the results of a sweep's shards into the whole sweep's.

use std::collections::BTreeMap;
use std::path::PathBuf;

use super::plan::Shard;
use super::result::{ResultError, SampleOutcome, ShardResults, SweepHeader};

/// Missing indices an error lists before it says "…".
const LIST_MISSING: usize = 10;

/// Why shards were not merged. `file` is a file's path, or `input N` (1-based) for
/// results not read from a file.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// Nothing to merge.
    #[error("merge sweep results: no shard results given")]
    NoShards,
    /// A results file that could not be read.
    #[error(transparent)]
    Read(#[from] ResultError),
    /// A header that differs from the first one's.
    #[error(
        "merge sweep results: {file} is of another sweep than {first}: its `{field}` is \
             {got}, expected {expected}"
    )]
    HeaderDiffers {
        /// The first input.
        first: String,
        /// The input that differs.
        file: String,
        /// The header field that differs.
        field: &'static str,
        /// The first input's value.
        expected: String,
        /// This input's value.
        got: String,
    },
    /// Shards of different partitions (`2/3` beside `1/4`).
    #[error("merge sweep results: {file} is shard {got} but {first} is of {expected} shards")]
    ShardCount {
        /// The first input with a shard.
        first: String,
        /// The input that differs.
        file: String,
        /// Its shard.
        got: Shard,
        /// The first shard's count.
        expected: u64,
    },
    /// One index twice.
    #[error(
        "merge sweep results: sample {index} is in {first} and again in {file}; expected \
             each sample once (is one shard given twice?)"
    )]
    DuplicateIndex {
        /// The index.
        index: u64,
        /// Where it was first.
        first: String,
        /// Where it was again.
        file: String,
    },
    /// An index past the plan's end.
    #[error("merge sweep results: {file} has sample {index}, but the sweep has {total} \
             (indices 0 to {})", total.saturating_sub(1))]
    OutOfRange {
        /// The index.
        index: u64,
        /// The plan's size.
        total: u64,
        /// Where.
        file: String,
    },
    /// An index that its file's shard does not hold.
    #[error(
        "merge sweep results: {file} says it is shard {shard} but has sample {index}, \
             which is not in it"
    )]
    NotInShard {
        /// The index.
        index: u64,
        /// The shard the file says.
        shard: Shard,
        /// Where.
        file: String,
    },
    /// Indices of the plan that no input has.
    #[error("merge sweep results: {count} of {total} samples missing: {}{}", list(missing, *count),
            hint(shards))]
    Missing {
        /// The first missing indices (at most ten).
        missing: Vec<u64>,
        /// How many are missing.
        count: u64,
        /// The plan's size.
        total: u64,
        /// The shards the missing samples belong to, when the inputs say their shards.
        shards: Vec<Shard>,
    },
}

fn list(missing: &[u64], count: u64) -> String {
    let shown: Vec<String> = missing.iter().map(u64::to_string).collect();
    let more = if count > missing.len() as u64 {
        ", …"
    } else {
        ""
    };
    format!("{}{more}", shown.join(", "))
}

fn hint(shards: &[Shard]) -> String {
    if shards.is_empty() {
        return String::new();
    }
    let names: Vec<String> = shards.iter().map(|s| format!("shard {s}")).collect();
    format!(" (is {} missing?)", names.join(" or "))
}

/// Merges shards' results (named `input 1`, `input 2`, … in errors): see [`merge_labelled`].
pub fn merge(shards: Vec<ShardResults>) -> Result<ShardResults, MergeError> {
    merge_labelled(
        shards
            .into_iter()
            .enumerate()
            .map(|(i, s)| (format!("input {}", i + 1), s))
            .collect(),
    )
}

/// Reads the results files `paths` and merges them: see [`merge_labelled`].
pub fn merge_files(paths: &[PathBuf]) -> Result<ShardResults, MergeError> {
    let shards = paths
        .iter()
        .map(|p| Ok((p.display().to_string(), ShardResults::read_json(p)?)))
        .collect::<Result<Vec<_>, MergeError>>()?;
    merge_labelled(shards)
}

/// Merges `(label, results)` pairs into the whole sweep's results (no shard, outcomes in
/// index order). Every header must equal the first; every shard must be of the same count
/// and hold only its own samples; no index may come twice; and together they must hold
/// every index of the plan, `0..total`.
pub fn merge_labelled(shards: Vec<(String, ShardResults)>) -> Result<ShardResults, MergeError> {
    let Some((first, first_results)) = shards.first() else {
        return Err(MergeError::NoShards);
    };
    let (first, header) = (first.clone(), first_results.header.clone());
    let mut count_from: Option<(String, u64)> = None;
    let labels: Vec<String> = shards.iter().map(|(l, _)| l.clone()).collect();
    let mut seen: BTreeMap<u64, usize> = BTreeMap::new();
    let mut outcomes: Vec<SampleOutcome> = Vec::new();
    for (input, (file, results)) in shards.into_iter().enumerate() {
        compare_headers(&first, &header, &file, &results.header)?;
        if let Some(shard) = results.shard {
            let (from, of) = count_from.get_or_insert_with(|| (file.clone(), shard.of));
            if shard.of != *of {
                return Err(MergeError::ShardCount {
                    first: from.clone(),
                    file,
                    got: shard,
                    expected: *of,
                });
            }
        }
        for o in results.outcomes {
            check_index(&o, &file, results.shard, header.total, &seen, &labels)?;
            seen.insert(o.index, input);
            outcomes.push(o);
        }
    }
    let count = header.total - seen.len() as u64;
    if count > 0 {
        let missing: Vec<u64> = (0..header.total)
            .filter(|i| !seen.contains_key(i))
            .take(LIST_MISSING)
            .collect();
        let mut shards: Vec<Shard> = match count_from {
            Some((_, of)) => missing
                .iter()
                .filter_map(|i| Shard::new(i % of + 1, of))
                .collect(),
            None => Vec::new(),
        };
        shards.sort_by_key(|s| s.index);
        shards.dedup();
        return Err(MergeError::Missing {
            missing,
            count,
            total: header.total,
            shards,
        });
    }
    outcomes.sort_by_key(|o| o.index);
    Ok(ShardResults {
        header,
        shard: None,
        outcomes,
    })
}

fn check_index(
    o: &SampleOutcome,
    file: &str,
    shard: Option<Shard>,
    total: u64,
    seen: &BTreeMap<u64, usize>,
    labels: &[String],
) -> Result<(), MergeError> {
    if o.index >= total {
        return Err(MergeError::OutOfRange {
            index: o.index,
            total,
            file: file.to_owned(),
        });
    }
    if let Some(s) = shard.filter(|s| !s.contains(o.index)) {
        return Err(MergeError::NotInShard {
            index: o.index,
            shard: s,
            file: file.to_owned(),
        });
    }
    if let Some(before) = seen.get(&o.index) {
        return Err(MergeError::DuplicateIndex {
            index: o.index,
            first: labels.get(*before).cloned().unwrap_or_default(),
            file: file.to_owned(),
        });
    }
    Ok(())
}

fn compare_headers(
    first: &str,
    expected: &SweepHeader,
    file: &str,
    got: &SweepHeader,
) -> Result<(), MergeError> {
    let differs = |field, e: String, g: String| MergeError::HeaderDiffers {
        first: first.to_owned(),
        file: file.to_owned(),
        field,
        expected: e,
        got: g,
    };
    if expected.scenarios != got.scenarios {
        return Err(differs(
            "scenarios",
            format!("{:?}", expected.scenarios),
            format!("{:?}", got.scenarios),
        ));
    }
    if expected.vary != got.vary {
        return Err(differs(
            "vary",
            format!("{:?}", expected.vary),
            format!("{:?}", got.vary),
        ));
    }
    let numbers = [
        ("samples", expected.samples, got.samples),
        ("seed", expected.seed, got.seed),
        ("total", expected.total, got.total),
    ];
    for (field, e, g) in numbers {
        if e != g {
            return Err(differs(field, e.to_string(), g.to_string()));
        }
    }
    Ok(())
}
