//! Command-line interface: one file per subcommand; each prints one clear line and exits with
//! code 2 on bad input.

mod eval;
mod format;
mod info;
mod render;
mod synth;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Occ3D Studio: inspect, evaluate and generate 3D semantic occupancy labels of driving scenes.
#[derive(Parser, Debug)]
#[command(name = "occ3d-studio", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    Info(info::InfoArgs),
    Eval(eval::EvalArgs),
    Synth(synth::SynthArgs),
    Render(render::RenderArgs),
}

/// Parses the arguments and runs the subcommand.
pub fn run() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info(a) => info::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Synth(a) => synth::run(a),
        Command::Render(a) => render::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
