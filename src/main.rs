//! The `uavreg` command line.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = uavreg::cli::Cli::parse();
    match uavreg::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if uavreg::cli::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            // One line: the error and its causes, joined.
            eprintln!("uavreg: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
