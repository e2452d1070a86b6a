//! `mmots`: the command line of the multi-AUV pursuit-evasion project.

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
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Sim(a) => sim::run(&a),
        Command::Scenario(a) => sim::show_scenario(&a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
