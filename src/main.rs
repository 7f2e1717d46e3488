//! `continuum`: the command line of the Continuum rover autonomy stack.
//!
//! Exit codes: 0 on success, 2 when the input (arguments, files, evidence) is wrong, 1 when a
//! valid request fails while running.

mod cli;
mod report;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| {
                // ros2-client warns on every request of the "enhanced" service mapping,
                // which carries no related sample identity by design.
                tracing_subscriber::EnvFilter::new(
                    "warn,rustdds=off,ros2_client::distributions=error,\
                     ros2_client::service::wrappers=error",
                )
            }),
        )
        .init();
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("error: {:#}", failure.error);
            ExitCode::from(failure.code)
        }
    }
}
