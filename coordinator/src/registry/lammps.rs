//! `lammps-dem`: the granular layer on LAMMPS (`lammps_dem`, docs/lammps-dem.md), which reads
//! `[dem]` as dem-solver does.
//!
//! The coordinator links the crate without its `lammps` feature: the scene translation, the
//! layer's mass and the source hash, not LAMMPS. So the entry runs coupled only (its executable,
//! built with `cargo build -p lammps-dem --features lammps`, beside this program), and the
//! monolithic mode refuses it naming `dem.solver`.

use std::path::{Path, PathBuf};

use interface::Participant;
use interface::scene::{FieldError, SceneError};

use super::{Entry, Facts, Launch, Role};
use crate::scene::Scene;

/// The entry.
pub const ENTRY: Entry = Entry {
    name: "lammps-dem",
    role: Role::Dem,
    about: "the same [dem] on LAMMPS (GRANULAR, MPI ranks); linear law only; coupled mode only",
    launch: Launch::Own("lammps-dem"),
    source_id: lammps_dem::SOURCE_ID,
    build,
    validate: |scene| lammps_dem::translate::validate(&scene.source, &scene.table).map(|_| ()),
    facts,
    describe,
    mass_loaded_hz: None,
    usable: Some(usable),
};

/// How to build an executable that runs LAMMPS.
const BUILD: &str = "cargo build -p lammps-dem --features lammps (Debian: apt-get install \
                     liblammps-dev); note that cargo build --workspace builds it without LAMMPS";

fn build(scene: &Scene, _out: Option<PathBuf>) -> Result<Box<dyn Participant>, SceneError> {
    Err(SceneError::field(
        &scene.source,
        FieldError::new(
            "dem.solver",
            "`lammps-dem` runs LAMMPS in its own process, and this program does not link \
             LAMMPS, so the monolithic mode (both solvers in this process) cannot build it; \
             run it with --mode coupled, or choose dem-solver for the monolithic mode",
        ),
    ))
}

/// dem-solver's facts of the same `[dem]` table (the layer's height, substeps and size), so the
/// guard's energy scale is the same on either DEM; none for a table LAMMPS cannot run.
fn facts(scene: &Scene) -> Facts {
    match lammps_dem::translate::validate(&scene.source, &scene.table) {
        Ok(_) => super::dem::facts(scene),
        Err(_) => Facts::default(),
    }
}

/// The layer as lammps-dem builds it (the same disks dem-solver would start from), its mass and
/// its step limit, without LAMMPS.
fn describe(scene: &Scene) -> Result<Facts, SceneError> {
    let plan = lammps_dem::translate::plan(&scene.source, &scene.table)?;
    let mut facts = facts(scene);
    let substeps = plan.substeps;
    let substep = scene.coupling.dt / substeps as f64;
    let max = plan.max_substep();
    if substep > max {
        return Err(SceneError::field(
            &scene.source,
            FieldError::new(
                "dem.substeps",
                format!(
                    "the LAMMPS step coupling.dt / dem.substeps = {substep:.3e} s exceeds the \
                     largest stable step {max:.3e} s; use dem.substeps >= {}",
                    (scene.coupling.dt / max).ceil()
                ),
            ),
        ));
    }
    facts.mass = Some(plan.total_mass());
    facts.lines = vec![
        format!("subcycling: {substeps} LAMMPS steps per coupling step, step {substep:.6e} s"),
        format!(
            "layer: {} disks, {:.6e} kg, on LAMMPS (pair granular hooke, {} walls)",
            plan.disks.len(),
            plan.total_mass(),
            plan.walls.len()
        ),
        format!(
            "LAMMPS: largest accepted step {max:.6e} s; the scene's step is {:.1} % of it",
            100.0 * substep / max
        ),
    ];
    Ok(facts)
}

/// Whether the executable at `exe` was built with LAMMPS (it says so in `--version`).
fn usable(exe: &Path) -> Result<String, String> {
    let out = std::process::Command::new(exe)
        .arg("--version")
        .output()
        .map_err(|e| format!("{}: cannot run it: {e}", exe.display()))?;
    let said = String::from_utf8_lossy(&out.stdout);
    if out.status.success() && said.trim_end().ends_with("built with LAMMPS") {
        Ok(format!("{}: built with LAMMPS", exe.display()))
    } else if said.contains("without LAMMPS") {
        Err(format!(
            "{} was built without LAMMPS; build it with {BUILD}",
            exe.display()
        ))
    } else {
        Err(format!(
            "{} does not say it was built with LAMMPS (`--version`: {:?}); build it with {BUILD}",
            exe.display(),
            said.trim()
        ))
    }
}

#[cfg(test)]
mod tests {
    use crate::Scene;
    use crate::registry::{self, Role};

    const SMALL: &str = include_str!("../../../tests/scenes/small-layer.toml");

    /// The small layer without its rolling resistance (which lammps-dem refuses), on `solver`.
    fn scene(solver: &str) -> Scene {
        let set = [
            "dem.contact.rolling_friction=0.0".to_string(),
            format!("dem.solver=\"{solver}\""),
        ];
        Scene::from_text("small-layer.toml", SMALL, &set).unwrap()
    }

    #[test]
    fn lammps_dem_knows_what_dem_solver_knows_of_the_same_table() {
        let (l, d) = (scene("lammps-dem"), scene("dem-solver"));
        let (fl, fd) = (
            registry::facts(Role::Dem, &l),
            registry::facts(Role::Dem, &d),
        );
        assert!(fl.layer_height.is_some() && fl.substeps == Some(50));
        assert_eq!(fl.layer_height, fd.layer_height);
        assert_eq!(fl.substeps, fd.substeps);
        assert_eq!(fl.disks, fd.disks);
        // The same disks (dem-solver's packing code), so the same mass, for `conform` and
        // `check`.
        let ml = (registry::find("lammps-dem").unwrap().describe)(&l)
            .unwrap()
            .mass;
        let md = (registry::find("dem-solver").unwrap().describe)(&d)
            .unwrap()
            .mass;
        let (ml, md) = (ml.unwrap(), md.unwrap());
        assert!((ml - md).abs() <= 1e-12 * md, "{ml} vs {md}");
        assert_eq!(
            registry::expected_source_id("lammps-dem"),
            Some(lammps_dem::SOURCE_ID)
        );
    }

    #[test]
    fn lammps_dem_refuses_the_monolithic_mode_and_what_lammps_lacks_naming_the_field() {
        let Err(e) = registry::build(Role::Dem, &scene("lammps-dem"), None) else {
            panic!("lammps-dem built in process");
        };
        let e = e.to_string();
        for part in [
            "small-layer.toml",
            "dem.solver",
            "does not link LAMMPS",
            "--mode coupled",
        ] {
            assert!(e.contains(part), "{part}: {e}");
        }
        // A tangential dashpot, which dem-solver has and LAMMPS does not in the same form.
        let set = [
            "dem.contact.rolling_friction=0.0".to_string(),
            "dem.contact.tangential_damping=0.1".to_string(),
            "dem.solver=\"lammps-dem\"".to_string(),
        ];
        let damped = Scene::from_text("small-layer.toml", SMALL, &set).unwrap();
        let e = registry::validate(Role::Dem, &damped)
            .unwrap_err()
            .to_string();
        assert!(e.contains("dem.contact.tangential_damping"), "{e}");
        assert!(registry::facts(Role::Dem, &damped).substeps.is_none());
    }
}
