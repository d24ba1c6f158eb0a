//! `coop`: run, validate, sweep and inspect coop scenarios.
//!
//! Exit codes: 0 success; 2 bad input (a scenario that does not load, a
//! missing file, bad arguments); 1 a failure while running or writing;
//! 130 interrupted (Ctrl-C). A failed or interrupted run never leaves a
//! partial file at the output path: logs are written to a temporary file
//! beside it and renamed into place only when complete.

mod inspect;
mod output;
mod run;
mod sweep;

use std::io::Write;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Cooperative search and asynchronous swarm simulation.
#[derive(Parser)]
#[command(name = "coop", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run every variant of a scenario and print a comparison table.
    Run(run::RunArgs),
    /// Check a scenario without running it.
    Validate(run::ValidateArgs),
    /// Run every variant over many seeds and summarise the final metrics.
    Sweep(sweep::SweepArgs),
    /// Tell what a coop MCAP log holds.
    Inspect(inspect::InspectArgs),
}

/// An error with its exit code.
pub struct Failure {
    /// Process exit code.
    pub code: u8,
    /// One or more lines to print after `error: `.
    pub message: String,
}

impl Failure {
    /// Bad input: exit code 2.
    pub fn input(message: impl Into<String>) -> Self {
        Self {
            code: 2,
            message: message.into(),
        }
    }

    /// A failure while running: exit code 1.
    pub fn runtime(message: impl Into<String>) -> Self {
        Self {
            code: 1,
            message: message.into(),
        }
    }

    /// Interrupted: exit code 130.
    pub fn interrupted() -> Self {
        Self {
            code: 130,
            message: "interrupted; no output was written".into(),
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match output::check_stdout() {
        Err(f) => Err(f),
        Ok(()) => dispatch(cli),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            // An unwritable stderr (`2>/dev/full`) cannot be told; the exit
            // code still says what happened.
            let mut err = std::io::stderr().lock();
            for line in f.message.lines() {
                let _ = writeln!(err, "error: {line}");
            }
            ExitCode::from(f.code)
        }
    }
}

fn dispatch(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Run(a) => run::run(a),
        Command::Validate(a) => run::validate(a),
        Command::Sweep(a) => sweep::sweep(a),
        Command::Inspect(a) => inspect::inspect(a),
    }
}
