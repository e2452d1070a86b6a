//! `mmots`: the command line of the multi-AUV pursuit-evasion project.

/// `println!` for the command line's output: a reader that has gone (`mmots ... | head -1`)
/// ends the command quietly, with status 0, instead of the panic `println!` gives.
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::say_line(format_args!($($arg)*))
    };
}

mod pipeline;
mod share;
mod sim;

use clap::{Parser, Subcommand};

/// Multi-AUV underwater pursuit-evasion: simulator, offline-RL pipeline and dataset registry.
#[derive(Debug, Parser)]
#[command(name = "mmots", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run episodes of the game with built-in policies and write them to Parquet.
    Sim(sim::SimArgs),
    /// Print a scenario preset, resolved, as JSON.
    Scenario(sim::ScenarioArgs),
    /// Run an experiment spec: every stage instance that is not in the store.
    Run(pipeline::RunArgs),
    /// List a spec's stage instances: cached, or why they would run.
    Status(pipeline::StatusArgs),
    /// Cancel the Slurm jobs of a spec's run (a detached one, or one whose submitter died).
    Cancel(pipeline::StatusArgs),
    /// List the output files of a spec's last run and where they are in the store.
    Outputs(pipeline::StatusArgs),
    /// Recompute instances from their stored inputs (into a scratch area) and compare every
    /// output digest with the lockfile's; exits non-zero if any differs.
    Verify(pipeline::VerifyArgs),
    /// The numeric environment libtorch computes in, read back from inside the process, as
    /// JSON (mode, versions, MKL's branch, ATen's kernels, threads, processor).
    Numeric(pipeline::NumericArg),
    /// Check or clean the artifact store.
    #[command(subcommand)]
    Store(pipeline::StoreCmd),
    /// The data-set registry.
    #[command(subcommand)]
    Datasets(pipeline::DatasetsCmd),
    /// Named remotes (S3-compatible storage or a folder) for data sets and the artifact cache.
    #[command(subcommand)]
    Remote(share::RemoteCmd),
}

/// Write one line to stdout; see [`say!`].
pub(crate) fn say_line(line: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_fmt(line).and_then(|()| out.write_all(b"\n")) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => {
            eprintln!("error: writing to stdout: {e}");
            std::process::exit(1)
        }
    }
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Sim(a) => sim::run(&a),
        Command::Scenario(a) => sim::show_scenario(&a),
        Command::Run(a) => pipeline::run(&a),
        Command::Status(a) => pipeline::status(&a, &Default::default()),
        Command::Outputs(a) => pipeline::outputs(&a),
        Command::Cancel(a) => pipeline::cancel(&a),
        Command::Verify(a) => pipeline::verify(&a),
        Command::Numeric(a) => pipeline::numeric(&a),
        Command::Store(c) => pipeline::store_cmd(&c),
        Command::Datasets(c) => pipeline::datasets_cmd(&c),
        Command::Remote(c) => share::remote_cmd(&c),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
