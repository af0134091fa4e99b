//! `sph`: the command-line simulator. Parses the arguments and hands each
//! subcommand to its module; errors become one `error: ...` line on stderr
//! and an exit code (2 bad input, 1 simulation failure, 130 Ctrl-C).

mod bench;
mod cli;
mod font;
mod measure;
mod output;
mod progress;
mod render;
mod resume;
mod run;
mod surface;
mod sweep;
mod validate;

use clap::Parser;
use cli::{Cli, Command, RunArgs, DEFAULT_SCENE};
use sph_cli::{error, scenes};
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Run(args)) => run::run(&args),
        None => run::run(&RunArgs::defaults_for(DEFAULT_SCENE)),
        Some(Command::Scenes) => scenes::list(),
        Some(Command::Bench(args)) => bench::bench(&args),
        Some(Command::Sweep(args)) => sweep::sweep(&args),
        Some(Command::Render(args)) => render::command::render_frames(&args),
        Some(Command::Surface(args)) => surface::surface(&args),
        Some(Command::Validate(args)) => validate::validate(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
