//! `modal-beam`: the modal strip served over iceoryx2 (`modal-beam participant ...`), and a
//! `modes` command that prints a scene's natural frequencies as JSON.

use std::process::ExitCode;

const USAGE: &str = "usage: modal-beam participant --scene FILE --domain PREFIX --name NAME \
                     [--out DIR] [--spin-us US] [--wait poll|spin]\n       \
                     modal-beam modes SCENE.toml [COUNT]";

/// Print the first `count` natural frequencies of the scene's strip.
fn modes(args: &[String]) -> ExitCode {
    let Some(path) = args.first() else {
        eprintln!("{USAGE}");
        return ExitCode::from(2);
    };
    let count = match args.get(1).map(|c| c.parse::<usize>()) {
        None => None,
        Some(Ok(c)) if c > 0 => Some(c),
        Some(_) => {
            eprintln!("modal-beam: COUNT must be a positive integer");
            return ExitCode::from(2);
        }
    };
    let table: toml::Table = match std::fs::read_to_string(path)
        .map_err(|e| e.to_string())
        .and_then(|t| t.parse().map_err(|e: toml::de::Error| e.to_string()))
    {
        Ok(t) => t,
        Err(e) => {
            eprintln!("modal-beam: {path}: {e}");
            return ExitCode::from(2);
        }
    };
    match modal_beam::from_scene_table(path, &table, None) {
        Ok(beam) => {
            let n = count.unwrap_or(beam.modes().len());
            let f = beam.natural_frequencies_hz(n);
            println!("{}", serde_json::json!({ "frequencies_hz": f }));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("modal-beam: {e}");
            ExitCode::from(2)
        }
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        // Started by the coordinator: the same CLI and serve loop as fem-solver's.
        Some("participant") => ExitCode::from(interface::ipc::participant_main(
            &args[1..],
            modal_beam::from_scene_table,
        )),
        Some("modes") => modes(&args[1..]),
        _ => {
            eprintln!("{USAGE}");
            ExitCode::from(2)
        }
    }
}
