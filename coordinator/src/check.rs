//! `coordinator check`: validate a scene by building both participants from it, and print what
//! follows from it (steps, subcycling, and each solver's own stability figures).

use std::fmt::Write;

use interface::SceneError;

use crate::participants::{self, Role};
use crate::scene::Scene;

/// Validate `scene` and describe it, or return the first error (naming file, field and reason).
pub fn report(scene: &Scene) -> Result<String, SceneError> {
    // Building the participants runs every solver's own validation of its tables.
    participants::build(Role::Beam, scene, None)?;
    participants::build(Role::Dem, scene, None)?;
    let c = &scene.coupling;
    let mut s = String::new();
    let _ = writeln!(s, "scene: {} (valid)", scene.source);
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
        "subcycling: {} DEM substeps per coupling step, DEM step {:.6e} s",
        c.dem_substeps,
        c.dt / c.dem_substeps as f64
    );
    let _ = writeln!(
        s,
        "beam side: {}; granular side: {}",
        c.beam_solver, c.dem_solver
    );
    for line in solver_figures(scene)? {
        let _ = writeln!(s, "{line}");
    }
    Ok(s)
}

fn solver_figures(scene: &Scene) -> Result<Vec<String>, SceneError> {
    let mut lines = Vec::new();
    let dummies =
        scene.coupling.beam_solver == "dummy-beam" || scene.coupling.dem_solver == "dummy-layer";
    if dummies
        && let Some(Ok(d)) = scene
            .table
            .get("dummy")
            .map(|t| t.clone().try_into::<participants::DummyConfig>())
    {
        let (f1, f2) = two_mass_frequencies(
            d.plate_mass,
            d.plate_stiffness,
            d.layer_mass,
            d.contact_stiffness,
        );
        lines.push(format!(
            "dummy oscillator: frequencies {f1:.4} Hz and {f2:.4} Hz"
        ));
    }
    Ok(lines)
}

/// Undamped frequencies (Hz) of a mass `m` on a contact spring `kc` on a mass `big_m` on a
/// spring `k`: the roots of `(k + kc - M w^2)(kc - m w^2) = kc^2`.
pub fn two_mass_frequencies(big_m: f64, k: f64, m: f64, kc: f64) -> (f64, f64) {
    // M m w^4 - (M kc + m (k + kc)) w^2 + k kc = 0
    let a = big_m * m;
    let b = -(big_m * kc + m * (k + kc));
    let c = k * kc;
    let disc = (b * b - 4.0 * a * c).sqrt();
    let w2 = [(-b - disc) / (2.0 * a), (-b + disc) / (2.0 * a)];
    let f = |w2: f64| w2.sqrt() / (2.0 * std::f64::consts::PI);
    (f(w2[0]), f(w2[1]))
}
