//! `fem-solver`: run a beam scene file and print one JSON object on stdout.

use clap::{Parser, Subcommand};
use fem_solver::analysis;
use fem_solver::config::SceneFile;
use fem_solver::scenes;
use interface::scene::{SceneError, load_toml, parse_toml};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "fem-solver",
    version,
    about = "2D Euler-Bernoulli beam FEM of gleb"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the analysis of a scene file (or of a built-in scene) and print the result as JSON.
    Solve {
        /// The scene file (TOML with [beam] and [analysis]).
        #[arg(required_unless_present = "builtin", conflicts_with = "builtin")]
        file: Option<PathBuf>,
        /// Run a built-in scene instead (see `fem-solver scenes`).
        #[arg(long)]
        builtin: Option<String>,
    },
    /// Run a built-in scene (the same as `solve --builtin NAME`).
    Builtin {
        /// The scene's name.
        name: String,
        /// Print the scene's TOML instead of running it.
        #[arg(long)]
        print: bool,
    },
    /// List the built-in scenes.
    Scenes,
}

/// A failure to report on stderr, with the exit code.
struct Failure(String, u8);

fn builtin(name: &str) -> Result<&'static scenes::BuiltinScene, Failure> {
    scenes::find(name).ok_or_else(|| {
        let names: Vec<&str> = scenes::SCENES.iter().map(|s| s.name).collect();
        Failure(
            format!(
                "no built-in scene `{name}`; the built-in scenes are: {}",
                names.join(", ")
            ),
            2,
        )
    })
}

fn solve(source: &str, scene: Result<SceneFile, SceneError>) -> Result<(), Failure> {
    let scene = scene.map_err(|e| Failure(e.to_string(), 2))?;
    let out = analysis::run(&scene).map_err(|e| {
        let code = match e {
            analysis::RunError::Field(_) => 2,
            analysis::RunError::Solve(_) => 1,
        };
        Failure(format!("{source}: {e}"), code)
    })?;
    println!("{out}");
    Ok(())
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Solve {
            file: Some(path), ..
        } => solve(&path.display().to_string(), load_toml(&path)),
        Command::Solve {
            builtin: Some(name),
            ..
        }
        | Command::Builtin { name, print: false } => {
            let s = builtin(&name)?;
            solve(s.name, parse_toml(s.name, s.toml))
        }
        Command::Builtin { name, print: true } => {
            print!("{}", builtin(&name)?.toml);
            Ok(())
        }
        Command::Solve { .. } => unreachable!("clap requires a file or --builtin"),
        Command::Scenes => {
            for s in &scenes::SCENES {
                println!("{:<20} {}", s.name, s.description);
            }
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    // Started by the coordinator: serve the beam over iceoryx2 (see `interface::ipc`).
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("participant") {
        return ExitCode::from(interface::ipc::participant_main(
            &args[1..],
            fem_solver::coupled_scene::from_scene_table,
        ));
    }
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure(message, code)) => {
            eprintln!("fem-solver: {message}");
            ExitCode::from(code)
        }
    }
}
