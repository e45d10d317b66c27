//! Post processing: everything computed from a finished run's output folder, never during the
//! run. The runtime (scene, schemes, run loop, processes, output) does not depend on it; it reads
//! `scene.toml`, `timeseries.csv`, `summary.json` and the participants' figures (`dem.json`,
//! `fem.json`), so it works on any folder a run left, also one from an outside participant.
//!
//! - [`study`]: the figures of a scene's `[study]` (the paper's experiments), added to
//!   `summary.json` by [`finish`];
//! - [`arches`]: the arch measure of each frame's force network (`arches.csv`);
//! - [`signal`]: spectra, damped-sine and line fits, load cycles;
//! - [`resonance`]: the forced-vibration study's response curves and resonances;
//! - [`report`]: `report.md` and its plots ([`plot`]);
//! - [`compare`]: two runs against each other, series by series;
//! - [`sweep`]: a scene run over a grid of settings, in parallel processes;
//! - [`accuracy`]: the work-precision study of a scene, through the sweep's runner;
//! - [`table`]: the CSV reader all of them use.

pub mod accuracy;
pub mod arches;
pub mod compare;
pub mod plot;
pub mod report;
pub mod resonance;
pub mod signal;
pub mod stability;
pub mod study;
pub mod sweep;
pub mod table;

use std::path::Path;

use interface::scene::SceneError;
use serde_json::{Value, json};

use crate::scene::Scene;
use study::Study;

/// The scene's `[study]`, validated (so a bad one is refused before anything runs), if any.
pub fn study_of(scene: &Scene) -> Result<Option<Study>, SceneError> {
    interface::scene::sub_table(&scene.source, &scene.table, "study")
}

/// Add the figures of the scene's study to the `summary.json` of the run in `out` (a study
/// that cannot be evaluated gets its error there instead) and return the summary.
pub fn finish(scene: &Scene, out: &Path) -> Result<Value, String> {
    let path = out.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut summary: Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    // The per-frame arch measure beside the time series, for any run that wrote frames.
    arches::write_csv(out).map_err(|e| format!("{}: {e}", out.join("arches.csv").display()))?;
    let entry = crate::registry::entry(crate::registry::Role::Beam, scene);
    let own_hz = entry
        .and_then(|e| e.mass_loaded_hz)
        .map(|f| move |kg_per_m: f64| f(scene, kg_per_m));
    let own = match (entry, &own_hz) {
        (Some(e), Some(hz)) => Some(study::OwnFrequency {
            name: e.name,
            hz: hz as &dyn Fn(f64) -> Result<f64, String>,
        }),
        _ => None,
    };
    let force_lag = crate::registry::facts(crate::registry::Role::Beam, scene).force_lag;
    let figures = match study_of(scene).map_err(|e| e.to_string())? {
        Some(s) => study::figures(&s, &scene.table, out, own, force_lag)
            .unwrap_or_else(|e| json!({ "study": s.name(), "error": e })),
        None => Value::Null,
    };
    summary["figures"]["scene"] = figures;
    let text = serde_json::to_string_pretty(&summary).expect("JSON values serialize");
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(summary)
}
