//! `fem-solver`: the finite element frame beam (`fem_solver`), which owns `[beam]`.

use std::path::PathBuf;

use fem_solver::config::{BeamConfig, LoadConfig};
use fem_solver::{Beam, TimeScheme, modal};
use interface::Participant;
use interface::scene::SceneError;

use super::{Entry, Facts, Launch, Role};
use crate::scene::Scene;

/// The entry.
pub const ENTRY: Entry = Entry {
    name: "fem-solver",
    role: Role::Beam,
    about: "2D Euler-Bernoulli frame elements, Newmark / generalized-alpha / central differences",
    launch: Launch::Own("fem-solver"),
    source_id: fem_solver::SOURCE_ID,
    build,
    validate: |scene| build(scene, None).map(|_| ()),
    facts,
    describe,
    mass_loaded_hz: Some(|scene, kg_per_m| {
        let (beam, _) = fem_solver::coupled_scene::beam_tables(&scene.source, &scene.table)
            .map_err(|e| e.to_string())?;
        first_frequency(&beam, kg_per_m)
    }),
    usable: None,
};

fn build(scene: &Scene, out: Option<PathBuf>) -> Result<Box<dyn Participant>, SceneError> {
    Ok(Box::new(fem_solver::coupled_scene::from_scene_table(
        &scene.source,
        &scene.table,
        out,
    )?))
}

/// The first bending frequency of `beam` with `added` kg/m of non-structural mass and no loads,
/// Hz: the mass-loaded beam of the free-vibration study, and (with none added) the bare beam.
pub fn first_frequency(beam: &BeamConfig, added: f64) -> Result<f64, String> {
    let mut cfg = beam.clone();
    cfg.loads.clear();
    cfg.added_mass_per_length += added;
    let b = Beam::new(&cfg).map_err(|e| e.to_string())?;
    modal::first_bending_frequency_hz(&b).map_err(|e| e.to_string())
}

fn facts(scene: &Scene) -> Facts {
    let Ok((beam, coupling)) = fem_solver::coupled_scene::beam_tables(&scene.source, &scene.table)
    else {
        return Facts::default();
    };
    Facts {
        mass: Some(
            (beam.density * beam.width * beam.thickness + beam.added_mass_per_length) * beam.length,
        ),
        length: Some(beam.length),
        first_frequency_hz: first_frequency(&beam, 0.0).ok(),
        // Newmark has no numerical dissipation, nor has generalized-alpha at rho_inf = 1.
        undamped: Some(match coupling.scheme {
            TimeScheme::Newmark => true,
            TimeScheme::GeneralizedAlpha { rho_inf } => rho_inf >= 1.0,
            TimeScheme::CentralDifference => false,
        }),
        force_lag: Some(coupling.scheme.force_lag()),
        point_loads: Some(beam.loads),
        ..Facts::default()
    }
}

fn describe(scene: &Scene) -> Result<Facts, SceneError> {
    let beam = fem_solver::coupled_scene::from_scene_table(&scene.source, &scene.table, None)?;
    let dt = scene.coupling.dt;
    let freqs = match beam.natural_frequencies_hz(3) {
        Ok(f) => {
            let f: Vec<String> = f.iter().map(|f| format!("{f:.3}")).collect();
            format!("lowest frequencies {} Hz", f.join(", "))
        }
        Err(e) => format!("no frequencies: {e}"),
    };
    let mut facts = facts(scene);
    facts.lines = vec![
        format!(
            "beam: mass {:.6e} kg, {} interface vertices, {freqs}",
            beam.total_mass(),
            beam.vertex_count(),
        ),
        format!(
            "beam: critical explicit (central-difference) step {:.6e} s; the coupling step is \
             {:.1}x it",
            beam.critical_time_step(),
            dt / beam.critical_time_step()
        ),
    ];
    Ok(facts)
}

/// The vertical point load `loads` apply at time `t`, N.
pub fn applied_point_load(loads: &[LoadConfig], t: f64) -> f64 {
    loads
        .iter()
        .map(|l| match l {
            LoadConfig::Point { fy, time, .. } => fy * time.value(t),
            LoadConfig::Distributed { .. } => 0.0,
        })
        .sum()
}
