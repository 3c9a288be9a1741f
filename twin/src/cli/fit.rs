//! `twin fit`: calibration from bench logs, where the twin's users look for it. The fit
//! replays each log's scenario through the harness (its readers, its runner's timing), and
//! the twin crate does not depend on the harness, so this runs `harness fit` — the binary
//! next to this one — with the same arguments and its exit code.

use std::ffi::OsString;
use std::process::Command;

use super::CliError;

/// Arguments for `harness fit` (see `harness fit --help`).
#[derive(Debug, clap::Args)]
pub struct FitArgs {
    /// `LOG… --scenario FILE --param PATH … --out fitted.yaml`, as `harness fit` takes them.
    #[arg(
        trailing_var_arg = true,
        allow_hyphen_values = true,
        value_name = "ARGS"
    )]
    args: Vec<OsString>,
}

/// Runs `harness fit ARGS` next to this binary.
pub fn run(args: FitArgs) -> Result<(), CliError> {
    let exe = std::env::current_exe()
        .map_err(|e| CliError::Usage(format!("cannot find the twin binary: {e}")))?;
    let harness = exe.with_file_name("harness");
    if !harness.is_file() {
        return Err(CliError::Usage(format!(
            "twin fit runs `harness fit`, and there is no `harness` binary at {} (build it: \
             cargo build -p harness, same profile)",
            harness.display()
        )));
    }
    let status = Command::new(&harness)
        .arg("fit")
        .args(&args.args)
        .status()
        .map_err(|e| CliError::Usage(format!("cannot run {}: {e}", harness.display())))?;
    match status.code() {
        Some(0) => Ok(()),
        Some(code) => Err(CliError::Exited(u8::try_from(code).unwrap_or(EXIT_FAILED))),
        None => Err(CliError::Exited(EXIT_FAILED)),
    }
}

/// The exit code when `harness fit` ended without one (a signal).
const EXIT_FAILED: u8 = 1;
