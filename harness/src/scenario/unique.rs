//! One run, each scenario once: a file named twice (`x.yaml` and `./x.yaml`, a symbolic
//! link) runs once, and two files whose scenarios share a name, and so would write the same
//! recording, are an error naming both.

use std::collections::HashMap;
use std::os::unix::fs::MetadataExt;
use std::path::Path;

use super::error::{ErrorKind, ScenarioError};
use super::steps::Scenario;
use super::text::{escaped, shown};

/// A file's identity: its device and inode (symbolic links followed), if it can be looked at.
fn identity(path: &Path) -> Option<(u64, u64)> {
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

/// Whether `a` and `b` name the same file (through any spelling or link).
pub fn same_file(a: &Path, b: &Path) -> bool {
    a == b || identity(a).is_some_and(|i| identity(b) == Some(i))
}

/// The stem of the recording files of a scenario named `name`, as the recorder spells it
/// (`<out>/<stem>.mcap`, …), lowercased: two names with the same key would overwrite each
/// other's recordings, on a case-insensitive file system too.
pub fn recording_key(name: &str) -> String {
    recorder::file_stem(name).to_ascii_lowercase()
}

/// Of `scenarios` (each with the file it was loaded from), the indices to run: every file
/// once, at its first mention. Two different files whose scenarios map to the same recording
/// (the same name) are an error that names both.
pub fn check_unique<'a>(
    scenarios: impl IntoIterator<Item = (&'a Path, &'a Scenario)>,
) -> Result<Vec<usize>, ScenarioError> {
    let mut keep = Vec::new();
    // A file is known by its identity and the case's name: the cases of a parameterised
    // file share their file.
    let mut files: HashMap<((u64, u64), &'a str), usize> = HashMap::new();
    let mut names: HashMap<String, &'a Path> = HashMap::new();
    for (i, (path, scenario)) in scenarios.into_iter().enumerate() {
        if let Some(id) = identity(path)
            && files.insert((id, scenario.name.as_str()), i).is_some()
        {
            continue;
        }
        let key = recording_key(&scenario.name);
        if let Some(first) = names.get(&key) {
            return Err(duplicate(first, path, &scenario.name, &key));
        }
        names.insert(key, path);
        keep.push(i);
    }
    Ok(keep)
}

fn duplicate(first: &Path, second: &Path, name: &str, key: &str) -> ScenarioError {
    let first = escaped(&first.display().to_string());
    ScenarioError::plain(
        ErrorKind::DuplicateName,
        &escaped(&second.display().to_string()),
        format!(
            "scenario name `{}` is also the name of {first}: both would record to `{key}.mcap`",
            shown(name)
        ),
        format!(
            "give each scenario its own `name` (in {first} or here), or run them in separate \
             runs"
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recording_keys_are_the_recorders_file_names_in_lower_case() {
        for name in ["full-cycle", "Full Cycle", "...", "A/b"] {
            let stem = recorder::file_stem(name);
            assert_eq!(recording_key(name), stem.to_lowercase(), "{name}");
        }
        assert_eq!(recording_key("Grasp"), recording_key("grasp"));
    }
}
