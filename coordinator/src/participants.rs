//! Which participant serves each side of a scene, and how to build it in this process.
//!
//! The monolithic mode builds participants here and calls them directly; the coupled mode starts
//! a process per participant, which builds itself from the same resolved scene file with the same
//! function. Either way one builder per solver decides how a scene becomes a participant.

use std::path::{Path, PathBuf};

use interface::Participant;
use interface::dummy::{DummyBeam, DummyLayer, Fault, FaultOutcome};
use interface::scene::{FieldError, SceneError, positive};
use serde::Deserialize;

use crate::scene::Scene;

/// The two sides of the interface.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The structure: provides surface kinematics, needs forces.
    Beam,
    /// The granular layer: needs the boundary window, provides forces.
    Dem,
}

impl Role {
    /// The role's name: the participant's service name and its column prefix.
    pub fn name(self) -> &'static str {
        match self {
            Role::Beam => "beam",
            Role::Dem => "dem",
        }
    }

    /// The scene's choice of solver for this role.
    pub fn solver(self, scene: &Scene) -> &str {
        match self {
            Role::Beam => &scene.coupling.beam_solver,
            Role::Dem => &scene.coupling.dem_solver,
        }
    }
}

/// `[dummy]`: parameters of the solver dummies (a two-mass oscillator with a closed form).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DummyConfig {
    /// Mass of the rigid plate standing in for the beam, kg.
    pub plate_mass: f64,
    /// Spring supporting the plate, N/m.
    pub plate_stiffness: f64,
    /// Width of the plate, m.
    #[serde(default = "one")]
    pub width: f64,
    /// Interface vertices.
    #[serde(default = "five")]
    pub vertices: usize,
    /// Mass of the lumped layer, kg.
    pub layer_mass: f64,
    /// Contact spring between layer and plate, N/m.
    pub contact_stiffness: f64,
    /// Gravity on the layer, m/s^2 (negative is down).
    #[serde(default)]
    pub gravity: f64,
    /// Initial height of the layer relative to the plate at rest, m (negative: pressed in).
    #[serde(default)]
    pub height: f64,
    /// A failure planted in one dummy (`[dummy.fault]`), for testing how a run stops.
    #[serde(default)]
    pub fault: Option<FaultConfig>,
    /// Whether the dummies' processes take routed inputs (their handshake's routes
    /// capability); `false` stands in for an outside participant that cannot route.
    #[serde(default = "yes")]
    pub routes: bool,
}

fn yes() -> bool {
    true
}

/// `[dummy.fault]`: from simulated time `at` on, the dummy `in` fails its steps with `outcome`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultConfig {
    /// Which dummy fails: `"beam"` or `"layer"`.
    #[serde(rename = "in")]
    pub side: FaultySide,
    /// Simulated time, s: the first step whose window reaches past it fails.
    pub at: f64,
    /// `"error"` or `"discard"`.
    pub outcome: FaultOutcome,
}

/// The dummy a [`FaultConfig`] is planted in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FaultySide {
    /// The plate (`dummy-beam`).
    Beam,
    /// The lumped layer (`dummy-layer`).
    Layer,
}

fn one() -> f64 {
    1.0
}
fn five() -> usize {
    5
}

impl DummyConfig {
    fn from_scene(scene: &Scene) -> Result<DummyConfig, SceneError> {
        let table = scene.table.get("dummy").cloned().ok_or_else(|| {
            SceneError::field(
                &scene.source,
                FieldError::new("dummy", "the dummy participants need a [dummy] table"),
            )
        })?;
        let c: DummyConfig = interface::scene::from_value(&scene.source, "dummy", table)?;
        let check = || -> Result<(), FieldError> {
            positive("dummy.plate_mass", c.plate_mass)?;
            positive("dummy.plate_stiffness", c.plate_stiffness)?;
            positive("dummy.width", c.width)?;
            positive("dummy.layer_mass", c.layer_mass)?;
            positive("dummy.contact_stiffness", c.contact_stiffness)?;
            if c.vertices < 2 {
                return Err(FieldError::new("dummy.vertices", "must be at least 2"));
            }
            if let Some(f) = &c.fault
                && !(f.at.is_finite() && f.at >= 0.0)
            {
                return Err(FieldError::new(
                    "dummy.fault.at",
                    format!("must be a time >= 0, got {}", f.at),
                ));
            }
            Ok(())
        };
        check().map_err(|e| SceneError::field(&scene.source, e))?;
        Ok(c)
    }

    /// The fault planted in the dummy of `side`, if any.
    fn fault_in(&self, side: FaultySide) -> Option<Fault> {
        let f = self.fault.as_ref().filter(|f| f.side == side)?;
        Some(Fault {
            at: f.at,
            outcome: f.outcome,
        })
    }
}

/// Build the participant for `role` in this process, as the scene asks.
pub fn build(
    role: Role,
    scene: &Scene,
    out: Option<&Path>,
) -> Result<Box<dyn Participant>, SceneError> {
    let out: Option<PathBuf> = out.map(Path::to_path_buf);
    let solver = role.solver(scene);
    match (role, solver) {
        (Role::Beam, "dummy-beam") => {
            let c = DummyConfig::from_scene(scene)?;
            let mut beam = DummyBeam::new(c.plate_mass, c.plate_stiffness, c.width, c.vertices);
            beam.fault = c.fault_in(FaultySide::Beam);
            Ok(Box::new(beam))
        }
        (Role::Dem, "dummy-layer") => {
            let c = DummyConfig::from_scene(scene)?;
            let mut layer = DummyLayer::new(
                c.layer_mass,
                c.contact_stiffness,
                c.gravity,
                scene.coupling.dem_substeps,
                c.height,
            );
            layer.fault = c.fault_in(FaultySide::Layer);
            Ok(Box::new(layer))
        }
        (Role::Beam, "fem-solver") => Ok(Box::new(fem_solver::coupled_scene::from_scene_table(
            &scene.source,
            &scene.table,
            out,
        )?)),
        (Role::Dem, "dem-solver") => Ok(Box::new(dem_solver::coupled_scene::from_scene_table(
            &scene.source,
            &scene.table,
            out,
        )?)),
        (role, other) => Err(SceneError::field(
            &scene.source,
            FieldError::new(
                format!("coupling.{}_solver", role.name()),
                format!(
                    "`{other}` cannot run in one process; the monolithic mode runs the built-in \
                     solvers (fem-solver, dem-solver, dummy-beam, dummy-layer); run an external \
                     participant with --mode coupled"
                ),
            ),
        )),
    }
}

/// Validate `role`'s part of `scene` as its solver would, without the heavy work: the beam is
/// built (its matrices are quick), the DEM's tables are parsed and validated but no packing is
/// generated or settled, the dummies are built. An outside executable validates its own tables
/// when it starts; here only its path is checked.
pub fn validate(role: Role, scene: &Scene) -> Result<(), SceneError> {
    match (role, role.solver(scene)) {
        (Role::Dem, "dem-solver") => {
            dem_solver::coupled_scene::validate_scene_table(&scene.source, &scene.table).map(|_| ())
        }
        (_, solver) if is_builtin(solver) => build(role, scene, None).map(|_| ()),
        (role, path) => {
            if std::path::Path::new(path).is_file() {
                Ok(())
            } else {
                Err(SceneError::field(
                    &scene.source,
                    FieldError::new(
                        format!("coupling.{}_solver", role.name()),
                        format!(
                            "`{path}` is neither a built-in solver (fem-solver, dem-solver, \
                             dummy-beam, dummy-layer) nor an executable file"
                        ),
                    ),
                ))
            }
        }
    }
}

/// The source hash the built-in `solver` must report in its handshake: that of the code this
/// coordinator links (`None` for an outside executable, which is not checked).
pub fn expected_source_id(solver: &str) -> Option<u64> {
    match solver {
        "fem-solver" => Some(fem_solver::SOURCE_ID),
        "dem-solver" => Some(dem_solver::SOURCE_ID),
        "dummy-beam" | "dummy-layer" => Some(interface::SOURCE_ID),
        _ => None,
    }
}

/// Whether `solver` is one this program knows by name (rather than an external executable).
pub fn is_builtin(solver: &str) -> bool {
    matches!(
        solver,
        "fem-solver" | "dem-solver" | "dummy-beam" | "dummy-layer"
    )
}
