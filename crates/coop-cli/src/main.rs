//! The `coop` binary: the CLI of [`coop_cli::main`].

use std::process::ExitCode;

fn main() -> ExitCode {
    ExitCode::from(coop_cli::main(std::env::args_os()))
}
