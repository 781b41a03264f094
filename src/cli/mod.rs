//! Command-line interface: one file per subcommand; each prints one clear line and exits with
//! code 2 on bad input.

mod ablate;
mod apply_edits;
mod camera_caster;
mod check;
mod check_report;
mod convert;
mod eval;
mod generate;
mod generate_progress;
mod info;
mod info_format;
mod merge;
mod quality;
mod quality_table;
mod render;
mod review;
mod scene;
mod synth;
mod view;
mod visibility;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Occ3D Studio: inspect, evaluate and generate 3D semantic occupancy labels of driving scenes.
#[derive(Parser, Debug)]
#[command(name = "occ3d-studio", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    Info(info::InfoArgs),
    Eval(eval::EvalArgs),
    Synth(synth::SynthArgs),
    Render(render::RenderArgs),
    Generate(generate::GenerateArgs),
    Merge(merge::MergeArgs),
    Check(check::CheckArgs),
    Ablate(ablate::AblateArgs),
    Quality(quality::QualityArgs),
    View(view::ViewArgs),
    ApplyEdits(apply_edits::ApplyEditsArgs),
    Scene(scene::SceneArgs),
    Visibility(visibility::VisibilityArgs),
    Review(review::ReviewArgs),
    Convert(convert::ConvertArgs),
}

/// Parses the arguments and runs the subcommand.
pub fn run() -> ExitCode {
    let cli = Cli::parse();
    let command = cli
        .command
        .unwrap_or(Command::View(view::ViewArgs { path: None }));
    let result = match command {
        Command::Info(a) => info::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Synth(a) => synth::run(a),
        Command::Render(a) => render::run(a),
        Command::Generate(a) => generate::run(a),
        Command::Merge(a) => merge::run(a),
        Command::Check(a) => check::run(a),
        Command::Ablate(a) => ablate::run(a),
        Command::Quality(a) => quality::run(a),
        Command::View(a) => view::run(a),
        Command::ApplyEdits(a) => apply_edits::run(a),
        Command::Scene(a) => scene::run(a),
        Command::Visibility(a) => visibility::run(a),
        Command::Review(a) => review::run(a),
        Command::Convert(a) => convert::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
