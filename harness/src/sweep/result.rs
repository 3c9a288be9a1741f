//! What each sample of a sweep leaves: its [`SampleOutcome`], a shard's results file (a
//! [`SweepHeader`] and the outcomes, JSON) and the table of all samples (CSV).
//!
//! JSON writes a margin or value that is not finite as `null` and reads `null` back as
//! NaN; the statistics leave such values out.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Deserializer, Serialize};

use super::plan::Shard;

/// Largest results file read, bytes (1 GiB): a million samples with a dozen margins each
/// take about 400 MB of JSON.
pub const RESULTS_MAX_BYTES: u64 = 1 << 30;

/// Why results were not written or read.
#[derive(Debug, thiserror::Error)]
pub enum ResultError {
    /// A results file that could not be read.
    #[error("read sweep results: {0}")]
    Read(#[from] recorder::files::FileError),
    /// A results file or table that could not be written.
    #[error("write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Text that is not a results file.
    #[error("read sweep results{}: {source}", at(path.as_deref()))]
    Json {
        /// The file, if the text came from one.
        path: Option<PathBuf>,
        /// Why.
        source: serde_json::Error,
    },
    /// The table could not be written.
    #[error("write the sweep table: {0}")]
    Csv(#[from] csv::Error),
}

fn at(path: Option<&Path>) -> String {
    path.map(|p| format!(" from {}", p.display()))
        .unwrap_or_default()
}

/// One sample's run: its values, its verdict and each check's margin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleOutcome {
    /// Its index in the whole plan.
    pub index: u64,
    /// The seed it ran with.
    pub seed: u64,
    /// The scenario it ran, as [`SweepHeader::scenarios`] names it.
    pub scenario: String,
    /// The parameter values, aligned with [`SweepHeader::vary`].
    #[serde(deserialize_with = "nan_vec")]
    pub values: Vec<f64>,
    /// Whether every check passed.
    pub passed: bool,
    /// The names of the checks that failed (a run that could not finish names a
    /// pseudo-check such as `run`, so that a failure always has a name).
    pub failed_checks: Vec<String>,
    /// Each check's margin by `CHECK.QUANTITY_UNIT`, e.g.
    /// `interference.finger_clearance_mm` ([`super::margins`]): positive is inside the limit. A margin
    /// that could not be computed is left out (not NaN).
    #[serde(deserialize_with = "nan_map")]
    pub margins: BTreeMap<String, f64>,
}

/// What a sweep was: the same for every shard of it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SweepHeader {
    /// The scenarios run: their files, as found from the command line (a folder's in
    /// sorted order), each with its case's name when a file holds several. Sample `i` runs
    /// scenario `i / (total / scenarios.len())`.
    pub scenarios: Vec<String>,
    /// The `PATH=DIST` texts, in order.
    pub vary: Vec<String>,
    /// `--samples`: samples per list/grid combination.
    pub samples: u64,
    /// `--seed`.
    pub seed: u64,
    /// Samples in the whole plan.
    pub total: u64,
}

impl SweepHeader {
    /// The parameters' paths: each `--vary` text up to its `=`, trimmed.
    pub fn parameters(&self) -> Vec<String> {
        self.vary
            .iter()
            .map(|v| {
                v.split_once('=')
                    .map_or(v.as_str(), |(p, _)| p)
                    .trim()
                    .to_owned()
            })
            .collect()
    }
}

/// One shard's results file, or all of a sweep's after [`super::merge()`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardResults {
    /// The sweep.
    pub header: SweepHeader,
    /// Which shard these are; `None` for a whole sweep.
    pub shard: Option<Shard>,
    /// The outcomes, in any order.
    pub outcomes: Vec<SampleOutcome>,
}

impl ShardResults {
    /// The JSON text.
    pub fn to_json(&self) -> Result<String, ResultError> {
        serde_json::to_string_pretty(self)
            .map_err(|source| ResultError::Json { path: None, source })
    }

    /// Reads JSON text.
    pub fn from_json(text: &str) -> Result<Self, ResultError> {
        serde_json::from_str(text).map_err(|source| ResultError::Json { path: None, source })
    }

    /// Writes the JSON to `path`.
    pub fn write_json(&self, path: &Path) -> Result<(), ResultError> {
        let text = self.to_json()?;
        std::fs::write(path, text).map_err(|source| ResultError::Write {
            path: path.to_owned(),
            source,
        })
    }

    /// Reads a results file (only a regular file, at most [`RESULTS_MAX_BYTES`]).
    pub fn read_json(path: &Path) -> Result<Self, ResultError> {
        let bytes = recorder::files::read_regular(path, RESULTS_MAX_BYTES)?;
        serde_json::from_slice(&bytes).map_err(|source| ResultError::Json {
            path: Some(path.to_owned()),
            source,
        })
    }
}

fn nan_vec<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let v: Vec<Option<f64>> = Deserialize::deserialize(d)?;
    Ok(v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
}

fn nan_map<'de, D: Deserializer<'de>>(d: D) -> Result<BTreeMap<String, f64>, D::Error> {
    let m: BTreeMap<String, Option<f64>> = Deserialize::deserialize(d)?;
    Ok(m.into_iter()
        .map(|(k, x)| (k, x.unwrap_or(f64::NAN)))
        .collect())
}

/// Every margin name any of `outcomes` has, sorted.
pub fn margin_names<'a>(outcomes: impl IntoIterator<Item = &'a SampleOutcome>) -> Vec<String> {
    let names: BTreeSet<&String> = outcomes
        .into_iter()
        .flat_map(|o| o.margins.keys())
        .collect();
    names.into_iter().cloned().collect()
}

/// `outcomes` sorted by index.
pub fn by_index(outcomes: &[SampleOutcome]) -> Vec<&SampleOutcome> {
    let mut v: Vec<&SampleOutcome> = outcomes.iter().collect();
    v.sort_by_key(|o| o.index);
    v
}

/// Writes the table of all samples to `out`, one row per sample in index order: `index`,
/// `seed`, `scenario`, each parameter by its path, `passed` (`true`/`false`), `failed_checks` (joined
/// by `;`), then each margin by name (empty where a sample has none). Numbers are written
/// in Rust's shortest form that reads back exactly; fields are quoted as RFC 4180 says.
pub fn write_csv(
    header: &SweepHeader,
    outcomes: &[SampleOutcome],
    out: impl Write,
) -> Result<(), ResultError> {
    let params = header.parameters();
    let margins = margin_names(outcomes);
    let mut w = csv::Writer::from_writer(out);
    let mut head = vec!["index".to_owned(), "seed".to_owned(), "scenario".to_owned()];
    head.extend(params.iter().cloned());
    head.extend(["passed".to_owned(), "failed_checks".to_owned()]);
    head.extend(margins.iter().cloned());
    w.write_record(&head)?;
    for o in by_index(outcomes) {
        let mut row = vec![o.index.to_string(), o.seed.to_string(), o.scenario.clone()];
        row.extend(
            (0..params.len()).map(|i| o.values.get(i).map(f64::to_string).unwrap_or_default()),
        );
        row.extend([o.passed.to_string(), o.failed_checks.join(";")]);
        row.extend(
            margins
                .iter()
                .map(|m| o.margins.get(m).map(f64::to_string).unwrap_or_default()),
        );
        w.write_record(&row)?;
    }
    w.flush().map_err(csv::Error::from)?;
    Ok(())
}

/// Writes the table ([`write_csv`]) to the file `path`.
pub fn write_csv_file(
    header: &SweepHeader,
    outcomes: &[SampleOutcome],
    path: &Path,
) -> Result<(), ResultError> {
    let file = std::fs::File::create(path).map_err(|source| ResultError::Write {
        path: path.to_owned(),
        source,
    })?;
    write_csv(header, outcomes, std::io::BufWriter::new(file))
}
