//! The `participant` subcommand every in-tree solver binary shares.

use std::path::PathBuf;
use std::time::Duration;

use super::{Domain, Wait, serve, watch_coordinator};
use crate::Participant;

/// The `participant` subcommand every solver executable offers, so the coordinator can start it:
///
/// ```text
/// <solver> participant --scene FILE --domain PREFIX --name NAME [--out DIR] [--spin-us US]
///                       [--wait poll|spin]
/// ```
///
/// `args` are the arguments after `participant`; `build` makes the participant from the resolved
/// scene table (the same function the coordinator's monolithic mode calls). Returns the process
/// exit status: 0 after `Terminate`, 2 for a bad scene or arguments, 1 for a failure.
pub fn participant_main<P: Participant>(
    args: &[String],
    build: impl FnOnce(&str, &toml::Table, Option<PathBuf>) -> Result<P, crate::SceneError>,
) -> u8 {
    let mut scene = None;
    let mut domain = None;
    let mut name = None;
    let mut out = None;
    let mut spin_us: f64 = 30.0;
    let mut mode = "poll".to_string();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let Some(value) = it.next() else {
            eprintln!("participant: `{flag}` needs a value");
            return 2;
        };
        match flag.as_str() {
            "--scene" => scene = Some(PathBuf::from(value)),
            "--domain" => domain = Some(value.clone()),
            "--name" => name = Some(value.clone()),
            "--out" => out = Some(PathBuf::from(value)),
            "--spin-us" => match value.parse() {
                Ok(v) => spin_us = v,
                Err(_) => {
                    eprintln!("participant: --spin-us takes microseconds, got `{value}`");
                    return 2;
                }
            },
            "--wait" => mode = value.clone(),
            other => {
                eprintln!(
                    "participant: unknown option `{other}`; usage: participant --scene FILE \
                     --domain PREFIX --name NAME [--out DIR] [--spin-us US] [--wait poll|spin]"
                );
                return 2;
            }
        }
    }
    let (Some(scene), Some(domain), Some(name)) = (scene, domain, name) else {
        eprintln!("participant: --scene, --domain and --name are required");
        return 2;
    };
    // Before any heavy work: building the model (a DEM packing) may take long.
    let domain = match Domain::of_participant(&domain) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("participant {name}: {e}");
            return 2;
        }
    };
    watch_coordinator(domain.clone(), name.clone());
    let source = scene.display().to_string();
    let table: toml::Table = match std::fs::read_to_string(&scene)
        .map_err(|e| e.to_string())
        .and_then(|t| t.parse::<toml::Table>().map_err(|e| e.to_string()))
    {
        Ok(t) => t,
        Err(e) => {
            eprintln!("{source}: {e}");
            return 2;
        }
    };
    let participant = match build(&source, &table, out) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{e}");
            return 2;
        }
    };
    let Some(wait) = Wait::parse(&mode, Duration::from_secs_f64(spin_us.max(0.0) * 1e-6)) else {
        eprintln!("participant: --wait takes `poll` or `spin`, got `{mode}`");
        return 2;
    };
    match serve(participant, &domain, &name, wait) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("participant {name}: {e}");
            1
        }
    }
}
