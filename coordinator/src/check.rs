//! `coordinator check`: validate a scene by building both participants from it, and print what
//! follows from it (steps, subcycling, and each solver's own stability figures).

use std::fmt::Write;

use interface::SceneError;

use crate::registry::{self, Role};
use crate::scene::Scene;

/// Validate `scene` and describe it, or return the first error (naming file, field and reason).
pub fn report(scene: &Scene) -> Result<String, SceneError> {
    // Every table, then the size, before anything heavy (the DEM's packing) is built.
    for role in [Role::Beam, Role::Dem] {
        registry::validate(role, scene)?;
    }
    let size = crate::estimate::check_size(scene)?;
    let c = &scene.coupling;
    let mut s = String::new();
    let _ = writeln!(s, "scene: {} (valid)", scene.source);
    let _ = writeln!(s, "{size}");
    let _ = writeln!(
        s,
        "duration: {:.6e} s in {} coupling steps",
        scene.duration,
        scene.steps()
    );
    let _ = writeln!(
        s,
        "coupling: dt = {:.6e} s, scheme {}",
        c.dt,
        c.scheme.name()
    );
    let _ = writeln!(
        s,
        "beam side: {}; granular side: {}",
        scene.solver(Role::Beam),
        scene.solver(Role::Dem)
    );
    // Describing a registered solver builds it, which runs its own validation of its table.
    let beam = registry::entry(Role::Beam, scene);
    let mut layer_mass = None;
    for role in [Role::Dem, Role::Beam] {
        let Some(entry) = registry::entry(role, scene) else {
            let _ = writeln!(
                s,
                "{} side: an outside executable; it validates its table when it starts",
                role.name()
            );
            continue;
        };
        let facts = (entry.describe)(scene)?;
        if role == Role::Dem {
            layer_mass = facts.mass;
        }
        for line in facts.lines {
            let _ = writeln!(s, "{line}");
        }
    }
    let length = scene
        .table
        .get("beam")
        .and_then(|b| b.get("length"))
        .and_then(toml::Value::as_float);
    if let (Some(f), Some(m), Some(length)) =
        (beam.and_then(|b| b.mass_loaded_hz), layer_mass, length)
    {
        // The same prediction the free-vibration study reports.
        match f(scene, m / length) {
            Ok(f) => {
                let _ = writeln!(
                    s,
                    "mass-loaded beam (layer mass {:.4e} kg/m added): first frequency {f:.3} Hz, \
                     {:.0} coupling steps per period",
                    m / length,
                    1.0 / (f * c.dt)
                );
            }
            Err(e) => {
                let _ = writeln!(s, "mass-loaded beam: no frequency: {e}");
            }
        }
    }
    Ok(s)
}
