//! `dem-solver`: the discrete element layer of disks (`dem_solver`), which owns `[dem]`.

use std::path::PathBuf;

use interface::Participant;
use interface::scene::{FieldError, SceneError};

use super::{Entry, Facts, Launch, Role};
use crate::scene::Scene;

/// The entry.
pub const ENTRY: Entry = Entry {
    name: "dem-solver",
    role: Role::Dem,
    about: "2D disks, linear or Hertz-Mindlin contacts, rolling resistance, Verlet lists",
    launch: Launch::Own("dem-solver"),
    source_id: dem_solver::SOURCE_ID,
    build: |scene, out: Option<PathBuf>| -> Result<Box<dyn Participant>, SceneError> {
        Ok(Box::new(dem_solver::coupled_scene::from_scene_table(
            &scene.source,
            &scene.table,
            out,
        )?))
    },
    validate: |scene| {
        dem_solver::coupled_scene::validate_scene_table(&scene.source, &scene.table).map(|_| ())
    },
    facts,
    describe,
    mass_loaded_hz: None,
    usable: None,
};

pub(super) fn facts(scene: &Scene) -> Facts {
    let Ok((config, substeps)) =
        dem_solver::coupled_scene::validate_scene_table(&scene.source, &scene.table)
    else {
        return Facts::default();
    };
    let field = match &config.packing {
        Some(p) if p.height.is_some() => "dem.packing.height",
        Some(_) => "dem.packing.layers",
        None => "dem.particles",
    };
    let mean_radius = config
        .packing
        .as_ref()
        .and_then(|p| match (p.radius, p.radius_range) {
            (Some(r), _) => Some(r),
            (None, Some([lo, hi])) => Some(0.5 * (lo + hi)),
            _ => None,
        });
    // A packing in rows of disks: the layer's height is the rows times the mean diameter.
    let layer_height = config
        .packing
        .as_ref()
        .and_then(|p| p.layers)
        .zip(mean_radius)
        .map(|(rows, r)| rows as f64 * 2.0 * r);
    // Hertz has no one stiffness: its contacts stiffen with the overlap.
    let contact_stiffness_per_length = match config.contact.law {
        dem_solver::config::LawKind::Linear => config.contact.normal_stiffness,
        dem_solver::config::LawKind::Hertz => None,
    }
    .zip(mean_radius)
    .map(|(k, r)| k / (2.0 * r));
    Facts {
        substeps: Some(substeps),
        layer_height,
        contact_stiffness_per_length,
        disks: Some((config.estimated_disks(), field)),
        ..Facts::default()
    }
}

fn describe(scene: &Scene) -> Result<Facts, SceneError> {
    let dem = dem_solver::coupled_scene::from_scene_table(&scene.source, &scene.table, None)?;
    let mut facts = facts(scene);
    let substeps = facts.substeps.unwrap_or(1);
    let dt = scene.coupling.dt;
    let substep = dt / substeps as f64;
    if substep > dem.max_substep() {
        return Err(SceneError::field(
            &scene.source,
            FieldError::new(
                "dem.substeps",
                format!(
                    "the DEM step coupling.dt / dem.substeps = {substep:.3e} s exceeds the \
                     largest stable step {:.3e} s (critical step {:.3e} s, contact duration \
                     {:.3e} s); use dem.substeps >= {}",
                    dem.max_substep(),
                    dem.critical_step(),
                    dem.contact_duration(),
                    (dt / dem.max_substep()).ceil()
                ),
            ),
        ));
    }
    facts.mass = Some(dem.total_mass());
    facts.lines = vec![
        format!("subcycling: {substeps} DEM substeps per coupling step, DEM step {substep:.6e} s"),
        format!(
            "layer: {} disks, {:.6e} kg",
            dem.simulation().disks.len(),
            dem.total_mass()
        ),
        format!(
            "DEM: contact duration {:.6e} s, critical step {:.6e} s, largest accepted step \
             {:.6e} s; the scene's step {:.6e} s is {:.1} % of the critical step (1/{:.0} of \
             the contact duration)",
            dem.contact_duration(),
            dem.critical_step(),
            dem.max_substep(),
            substep,
            100.0 * substep / dem.critical_step(),
            dem.contact_duration() / substep,
        ),
    ];
    Ok(facts)
}
