//! The `twin` command line. `main.rs` only calls [`main`], so tests can drive [`run`]
//! in-process with their own input and output.

mod fit;
pub mod model;
mod mounting_map;
pub mod serve;

use clap::{Parser, Subcommand};
use std::io::{BufRead, Write};
use std::process::ExitCode;
use thiserror::Error;

/// Exit code: success.
pub const EXIT_OK: u8 = 0;
/// Exit code: an I/O failure on stdin/stdout.
pub const EXIT_IO: u8 = 1;
/// Exit code: invalid usage, configuration or input rows.
pub const EXIT_INVALID: u8 = 2;
/// Exit code: the bus is unavailable (no interface, down, bus-off, no CAN in the kernel).
pub const EXIT_BUS: u8 = 3;

/// The digital twin of the three-finger tendon-driven gripper.
#[derive(Debug, Parser)]
#[command(name = "twin", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Evaluate the pure model: kinematics, tendon stroke, envelope, chamfer study.
    Model(model::ModelArgs),
    /// Serve the virtual boards on a CAN interface in real time, until SIGINT/SIGTERM.
    Serve(serve::ServeArgs),
    /// Estimate twin parameters from bench logs (runs `harness fit`, which replays each
    /// log's scenario; `twin fit --help` is its help): `twin fit LOG… --scenario FILE
    /// --param PATH … --out fitted.yaml`.
    #[command(disable_help_flag = true)]
    Fit(fit::FitArgs),
}

/// Why a command failed.
#[derive(Debug, Error)]
pub enum CliError {
    /// The configuration could not be loaded.
    #[error(transparent)]
    Config(#[from] crate::model::ConfigError),
    /// A row of stdin is malformed.
    #[error("stdin line {line}: {message}")]
    Input {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The flags do not make sense together.
    #[error("{0}")]
    Usage(String),
    /// The CAN bus failed (the message says what to do).
    #[error("{0}")]
    Bus(String),
    /// Reading stdin or writing stdout failed.
    #[error("failed to read or write: {0}")]
    Io(#[from] std::io::Error),
    /// A command this one ran (`harness fit`) ended with this code; it said why itself.
    #[error("exit {0}")]
    Exited(u8),
}

impl CliError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Io(_) => EXIT_IO,
            CliError::Bus(_) => EXIT_BUS,
            CliError::Exited(code) => *code,
            _ => EXIT_INVALID,
        }
    }
}

/// Runs a parsed command line against the given input and output.
pub fn run(cli: Cli, input: &mut dyn BufRead, out: &mut dyn Write) -> Result<(), CliError> {
    match cli.command {
        Command::Model(args) => model::run(args, input, out),
        Command::Serve(args) => serve::run(args, out),
        Command::Fit(args) => fit::run(args),
    }
}

/// The binary's entry point: parses `std::env::args`, runs, maps errors to exit codes.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() {
                EXIT_INVALID
            } else {
                EXIT_OK
            });
        }
    };
    let stdin = std::io::stdin();
    let mut input = stdin.lock();
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let result = run(cli, &mut input, &mut out).and_then(|()| out.flush().map_err(CliError::from));
    match result {
        Ok(()) => ExitCode::from(EXIT_OK),
        // The reader went away (`twin model … | head -1`): nothing left to do, quietly.
        Err(CliError::Io(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            ExitCode::from(EXIT_OK)
        }
        Err(CliError::Exited(code)) => ExitCode::from(code),
        Err(e) => {
            // A closed stderr too: the exit code still says what happened.
            let _ = writeln!(std::io::stderr(), "error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
