//! The participants this program knows by name, in one table.
//!
//! Each in-tree solver is one [`Entry`]: its name and role, how to build it in this process (the
//! monolithic mode, `check`), how to start it as a process (the coupled mode), the source hash its
//! handshake must report, and what it can tell before a run (its [`Facts`], for `check`, the
//! stability guard and the studies). Adding a solver is one entry and a Cargo line. A scene
//! names a participant with `[beam] solver` or `[dem] solver`: an entry's name, or the path of an
//! executable that speaks the participant protocol (docs/protocol.md), which is launched and
//! checked through the protocol alone.

mod dem;
mod dummy;
mod fem;
mod lammps;
mod modal;

use std::path::{Path, PathBuf};

use interface::Participant;
use interface::scene::{FieldError, SceneError};

pub use dummy::{DummyConfig, FaultConfig, FaultySide, two_mass_frequencies};
pub use fem::{applied_point_load, first_frequency};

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
    /// The role's name: its scene table, its service name and its column prefix.
    pub fn name(self) -> &'static str {
        match self {
            Role::Beam => "beam",
            Role::Dem => "dem",
        }
    }

    /// The solver a scene gets for this role when its table names none.
    pub fn default_solver(self) -> &'static str {
        match self {
            Role::Beam => "fem-solver",
            Role::Dem => "dem-solver",
        }
    }
}

/// How the coupled mode starts a registered solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Launch {
    /// Its own executable, `EXE participant ...`, found beside this program.
    Own(&'static str),
    /// This program, `coordinator participant --kind NAME ...` (the dummies).
    Coordinator,
}

/// What a solver can say about a scene before it runs. Every figure is optional: a solver
/// states what its model knows.
#[derive(Debug, Clone, Default)]
pub struct Facts {
    /// Lines for `coordinator check` (sizes, stability figures, frequencies).
    pub lines: Vec<String>,
    /// Its mass, kg: the beam's own, or the layer's.
    pub mass: Option<f64>,
    /// The beam's length, m: with its mass, the mass per length the layer's contacts act on.
    pub length: Option<f64>,
    /// The layer's normal contact stiffness per length of the surface under it, N/m per m: the
    /// linear law's stiffness over the mean grain diameter (one bottom-row contact per grain).
    pub contact_stiffness_per_length: Option<f64>,
    /// The beam's first bending frequency, Hz.
    pub first_frequency_hz: Option<f64>,
    /// Whether the beam integrates without numerical dissipation.
    pub undamped: Option<bool>,
    /// How much later than the window's middle the beam takes the window-averaged force, in
    /// windows (`1/2 - alpha_f` for generalized-alpha; 0 for a scheme that delivers the held
    /// force's impulse over the step): what the coupling's damping adds to the exchange's own
    /// delay.
    pub force_lag: Option<f64>,
    /// The granular layer's thickness, m.
    pub layer_height: Option<f64>,
    /// DEM steps per coupling step.
    pub substeps: Option<usize>,
    /// Gravitational acceleration it applies (magnitude), m/s^2, when its table states it.
    pub gravity: Option<f64>,
    /// The beam's loads, when the solver reads them in the documented `[[beam.loads]]` form:
    /// the coordinator writes their vertical point load as the `beam.load` column.
    pub point_loads: Option<Vec<fem_solver::config::LoadConfig>>,
    /// The layer's estimated number of disks and the field that sets it (the size check).
    pub disks: Option<(f64, &'static str)>,
}

/// Builds a participant in this process from the resolved scene; frames and figures go to the
/// folder.
pub type Builder = fn(&Scene, Option<PathBuf>) -> Result<Box<dyn Participant>, SceneError>;

/// A beam's first bending frequency with `kg_per_m` of mass spread along it, Hz.
pub type MassLoaded = fn(&Scene, f64) -> Result<f64, String>;

/// Whether the executable found for an entry can serve it: `Ok` says what it was built with,
/// `Err` why it cannot serve and how to build one that can.
pub type Usable = fn(&Path) -> Result<String, String>;

/// One in-tree solver.
pub struct Entry {
    /// The name a scene chooses it by.
    pub name: &'static str,
    /// The side it serves.
    pub role: Role,
    /// One line on what it is.
    pub about: &'static str,
    /// How the coupled mode starts it.
    pub launch: Launch,
    /// The source hash its handshake must report: that of the code this program links.
    pub source_id: u64,
    /// Build it in this process from the resolved scene; frames and figures go to the folder.
    pub build: Builder,
    /// Validate its table without the heavy work (a DEM packing is not generated).
    pub validate: fn(&Scene) -> Result<(), SceneError>,
    /// What it knows from its table alone, cheaply (for the stability guard and the column of
    /// applied loads).
    pub facts: fn(&Scene) -> Facts,
    /// What `check` prints: built, with its stability figures; errors are the scene's.
    pub describe: fn(&Scene) -> Result<Facts, SceneError>,
    /// A beam's first bending frequency with `kg_per_m` of non-structural mass spread along it,
    /// Hz (the mass-loaded prediction of the free-vibration study), if its model can say.
    pub mass_loaded_hz: Option<MassLoaded>,
    /// Whether its executable can serve, when a build of it may not (lammps-dem without
    /// LAMMPS): asked by `coordinator solvers` and before the coupled mode starts it. `None`:
    /// any build can.
    pub usable: Option<Usable>,
}

/// Every registered solver.
pub const ENTRIES: &[Entry] = &[
    fem::ENTRY,
    modal::ENTRY,
    dem::ENTRY,
    lammps::ENTRY,
    dummy::BEAM,
    dummy::LAYER,
];

/// The entry called `name`, if any.
pub fn find(name: &str) -> Option<&'static Entry> {
    ENTRIES.iter().find(|e| e.name == name)
}

/// The registered names for `role`, for messages.
pub fn names(role: Role) -> String {
    let names: Vec<&str> = ENTRIES
        .iter()
        .filter(|e| e.role == role)
        .map(|e| e.name)
        .collect();
    names.join(", ")
}

/// The participant a scene chose for a role.
#[derive(Debug, Clone, Copy)]
pub enum Choice<'a> {
    /// A registered solver.
    Registered(&'static Entry),
    /// An outside executable, by path.
    Executable(&'a Path),
}

impl std::fmt::Debug for Entry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Entry({})", self.name)
    }
}

/// What `scene` chose for `role`: a registered solver of that role or an executable file.
pub fn choice(role: Role, scene: &Scene) -> Result<Choice<'_>, SceneError> {
    let solver = scene.solver(role);
    let refuse = |reason: String| {
        SceneError::field(
            &scene.source,
            FieldError::new(format!("{}.solver", role.name()), reason),
        )
    };
    match find(solver) {
        Some(e) if e.role == role => Ok(Choice::Registered(e)),
        Some(e) => Err(refuse(format!(
            "`{solver}` serves the {} side, not the {} side (the {} solvers are {})",
            e.role.name(),
            role.name(),
            role.name(),
            names(role)
        ))),
        None if Path::new(solver).is_file() => Ok(Choice::Executable(Path::new(solver))),
        None => Err(refuse(format!(
            "`{solver}` is neither a registered {} solver ({}) nor an executable file",
            role.name(),
            names(role)
        ))),
    }
}

/// The registered solver `scene` chose for `role`, if it chose one (not an executable).
pub fn entry(role: Role, scene: &Scene) -> Option<&'static Entry> {
    match choice(role, scene) {
        Ok(Choice::Registered(e)) => Some(e),
        _ => None,
    }
}

/// Build the participant for `role` in this process, as the scene asks.
pub fn build(
    role: Role,
    scene: &Scene,
    out: Option<&Path>,
) -> Result<Box<dyn Participant>, SceneError> {
    match choice(role, scene)? {
        Choice::Registered(e) => (e.build)(scene, out.map(Path::to_path_buf)),
        Choice::Executable(path) => Err(SceneError::field(
            &scene.source,
            FieldError::new(
                format!("{}.solver", role.name()),
                format!(
                    "`{}` is an outside executable and cannot run in this process; the \
                     monolithic mode runs registered solvers ({}); run it with --mode coupled",
                    path.display(),
                    names(role)
                ),
            ),
        )),
    }
}

/// Validate `role`'s part of `scene` as its solver would, without the heavy work. An outside
/// executable validates its own table when it starts; here only its path is checked.
pub fn validate(role: Role, scene: &Scene) -> Result<(), SceneError> {
    match choice(role, scene)? {
        Choice::Registered(e) => (e.validate)(scene),
        Choice::Executable(_) => Ok(()),
    }
}

/// What the solver chosen for `role` knows of the scene; nothing for an outside executable.
pub fn facts(role: Role, scene: &Scene) -> Facts {
    entry(role, scene).map_or_else(Facts::default, |e| (e.facts)(scene))
}

/// The source hash the participant `solver` must report: that of the code this program links
/// (`None` for an outside executable, which is not checked).
pub fn expected_source_id(solver: &str) -> Option<u64> {
    find(solver).map(|e| e.source_id)
}

/// The magnitude of the scene's top-level `gravity`, m/s^2, if it states one.
pub fn gravity(scene: &Scene) -> Option<f64> {
    let g = scene.table.get("gravity")?.as_array()?;
    let c: Vec<f64> = g.iter().filter_map(toml::Value::as_float).collect();
    (c.len() == 2).then(|| c[0].hypot(c[1]))
}
