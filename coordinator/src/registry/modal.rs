//! `modal-beam`: the closed-form modal strip (`modal_beam`), which reads the same `[beam]` as
//! fem-solver plus its own `modes`, `damping_ratio` and `integration` (docs/modal-beam.md).

use std::path::PathBuf;

use interface::Participant;
use interface::scene::SceneError;

use super::{Entry, Facts, Launch, Role};
use crate::scene::Scene;

/// The entry.
pub const ENTRY: Entry = Entry {
    name: "modal-beam",
    role: Role::Beam,
    about: "uniform Euler-Bernoulli strip by its closed-form modes, stepped exactly or by generalized-alpha",
    launch: Launch::Own("modal-beam"),
    source_id: modal_beam::SOURCE_ID,
    build,
    validate: |scene| build(scene, None).map(|_| ()),
    facts,
    describe,
    mass_loaded_hz: Some(|scene, kg_per_m| {
        let mut table = scene.table.clone();
        let beam = table
            .get_mut("beam")
            .and_then(toml::Value::as_table_mut)
            .ok_or("no [beam] table")?;
        let added = beam
            .get("added_mass_per_length")
            .and_then(toml::Value::as_float)
            .unwrap_or(0.0);
        beam.insert(
            "added_mass_per_length".into(),
            toml::Value::Float(added + kg_per_m),
        );
        let b =
            modal_beam::from_scene_table(&scene.source, &table, None).map_err(|e| e.to_string())?;
        b.natural_frequencies_hz(1)
            .first()
            .copied()
            .ok_or_else(|| "no elastic mode".to_string())
    }),
    usable: None,
};

fn build(scene: &Scene, out: Option<PathBuf>) -> Result<Box<dyn Participant>, SceneError> {
    Ok(Box::new(modal_beam::from_scene_table(
        &scene.source,
        &scene.table,
        out,
    )?))
}

fn facts(scene: &Scene) -> Facts {
    let Ok(beam) = modal_beam::from_scene_table(&scene.source, &scene.table, None) else {
        return Facts::default();
    };
    // The loads are read in fem-solver's documented form, the same table.
    let point_loads = scene
        .table
        .get("beam")
        .and_then(|b| b.get("loads"))
        .map_or(Some(Vec::new()), |l| l.clone().try_into().ok());
    Facts {
        mass: Some(beam.total_mass()),
        length: Some(beam.config().length),
        first_frequency_hz: beam.natural_frequencies_hz(1).first().copied(),
        undamped: Some(match beam.config().integration {
            modal_beam::config::Integration::Exact => true,
            modal_beam::config::Integration::GeneralizedAlpha { rho_inf } => rho_inf >= 1.0,
        }),
        force_lag: Some(beam.config().integration.force_lag()),
        point_loads,
        ..Facts::default()
    }
}

fn describe(scene: &Scene) -> Result<Facts, SceneError> {
    let beam = modal_beam::from_scene_table(&scene.source, &scene.table, None)?;
    let freqs: Vec<String> = beam
        .natural_frequencies_hz(3)
        .iter()
        .map(|f| format!("{f:.3}"))
        .collect();
    let mut facts = facts(scene);
    facts.lines = vec![format!(
        "beam: modal, {} modes, mass {:.6e} kg, {} interface vertices, lowest frequencies {} Hz",
        beam.modes().len(),
        beam.total_mass(),
        beam.vertex_count(),
        freqs.join(", ")
    )];
    Ok(facts)
}
