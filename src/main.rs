//! The `uavreg` command line.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let (ours, ros) = uavreg::ros::rcl::args::split_ros_args(std::env::args().collect());
    let mut cli = uavreg::cli::Cli::parse_from(ours);
    cli.ros_args = ros;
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
