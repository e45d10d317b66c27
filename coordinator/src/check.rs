//! `coordinator check`: validate a scene by building both participants from it, and print what
//! follows from it (steps, subcycling, and each solver's own stability figures).

use std::fmt::Write;

use interface::{FieldError, SceneError};

use crate::participants::{self, Role};
use crate::scene::Scene;

/// Validate `scene` and describe it, or return the first error (naming file, field and reason).
pub fn report(scene: &Scene) -> Result<String, SceneError> {
    // Every table, then the size, before anything heavy (the DEM's packing) is built.
    for role in [Role::Beam, Role::Dem] {
        participants::validate(role, scene)?;
    }
    let size = crate::estimate::check_size(scene)?;
    // Building the participants runs every solver's own validation of its tables (the built-in
    // solvers are built once, below, where their figures are read).
    if scene.coupling.beam_solver != "fem-solver" {
        participants::build(Role::Beam, scene, None)?;
    }
    if scene.coupling.dem_solver != "dem-solver" {
        participants::build(Role::Dem, scene, None)?;
    }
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
    let c = &scene.coupling;
    let mut layer_mass = None;
    if c.dem_solver == "dem-solver" {
        let dem = dem_solver::coupled_scene::from_scene_table(&scene.source, &scene.table, None)?;
        let substep = c.dt / c.dem_substeps as f64;
        layer_mass = Some(dem.total_mass());
        lines.push(format!(
            "layer: {} disks, {:.6e} kg",
            dem.simulation().disks.len(),
            dem.total_mass()
        ));
        if substep > dem.max_substep() {
            return Err(SceneError::field(
                &scene.source,
                FieldError::new(
                    "coupling.dem_substeps",
                    format!(
                        "the DEM step dt / dem_substeps = {substep:.3e} s exceeds the largest \
                         stable step {:.3e} s (critical step {:.3e} s, contact duration {:.3e} \
                         s); use dem_substeps >= {}",
                        dem.max_substep(),
                        dem.critical_step(),
                        dem.contact_duration(),
                        (c.dt / dem.max_substep()).ceil()
                    ),
                ),
            ));
        }
        lines.push(format!(
            "DEM: contact duration {:.6e} s, critical step {:.6e} s, largest accepted step \
             {:.6e} s; the scene's step {:.6e} s is {:.1} % of the critical step (1/{:.0} of \
             the contact duration)",
            dem.contact_duration(),
            dem.critical_step(),
            dem.max_substep(),
            substep,
            100.0 * substep / dem.critical_step(),
            dem.contact_duration() / substep,
        ));
    }
    if c.beam_solver == "fem-solver" {
        let beam = fem_solver::coupled_scene::from_scene_table(&scene.source, &scene.table, None)?;
        let freqs = match beam.natural_frequencies_hz(3) {
            Ok(f) => {
                let f: Vec<String> = f.iter().map(|f| format!("{f:.3}")).collect();
                format!("lowest frequencies {} Hz", f.join(", "))
            }
            Err(e) => format!("no frequencies: {e}"),
        };
        lines.push(format!(
            "beam: mass {:.6e} kg, {} interface vertices, {freqs}",
            beam.total_mass(),
            beam.vertex_count(),
        ));
        lines.push(format!(
            "beam: critical explicit (central-difference) step {:.6e} s; the coupling step is {:.1}x it",
            beam.critical_time_step(),
            c.dt / beam.critical_time_step()
        ));
        if let (Some(m), Some(cfg)) = (layer_mass, &scene.beam) {
            // The same prediction the free-vibration study reports.
            match crate::study::first_frequency(cfg, m / cfg.length) {
                Ok(f) => lines.push(format!(
                    "mass-loaded beam (layer mass {:.4e} kg/m added): first frequency {f:.3} Hz, \
                     {:.0} coupling steps per period",
                    m / cfg.length,
                    1.0 / (f * c.dt)
                )),
                Err(e) => lines.push(format!("mass-loaded beam: no frequency: {e}")),
            }
        }
    }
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
