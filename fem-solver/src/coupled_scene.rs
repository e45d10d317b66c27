//! Building the beam participant from a coupled scene file (the coordinator's format).
//!
//! The beam owns the scene's `[beam]` table: the strip and its mesh ([`BeamConfig`]), plus how it
//! is coupled and integrated (`samples_per_element`, `scheme`, `rho_inf`, `probes`). `solver` is
//! the coordinator's choice of participant and is not read here. The coordinator and the
//! `fem-solver participant` process both call [`from_scene_table`] on the same resolved scene,
//! so the monolithic and the coupled mode build the very same beam.

use std::path::PathBuf;

use interface::scene::{FieldError, SceneError};
use serde::Deserialize;

use crate::config::BeamConfig;
use crate::participant::{BeamCoupling, BeamParticipant, TimeScheme};

/// The keys of `[beam]` that say how the beam is coupled and integrated, beside its
/// [`BeamConfig`].
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CouplingKeys {
    #[serde(default = "default_samples")]
    samples_per_element: usize,
    #[serde(default)]
    scheme: Option<String>,
    #[serde(default)]
    rho_inf: Option<f64>,
    #[serde(default)]
    probes: Vec<f64>,
}

const COUPLING_KEYS: [&str; 4] = ["samples_per_element", "scheme", "rho_inf", "probes"];

/// The keys of [`BeamConfig`], and the coordinator's `solver`.
const BEAM_KEYS: [&str; 14] = [
    "solver",
    "length",
    "width",
    "thickness",
    "youngs_modulus",
    "density",
    "elements",
    "ends",
    "added_mass_per_length",
    "origin",
    "mass",
    "damping",
    "loads",
    "prescribed",
];

fn default_samples() -> usize {
    2
}

/// The scene's `[beam]` split into the strip ([`BeamConfig`], validated) and how it is coupled.
pub fn beam_tables(
    source: &str,
    table: &toml::Table,
) -> Result<(BeamConfig, BeamCoupling), SceneError> {
    let field = |e: FieldError| SceneError::field(source, e);
    let mut strip = match table.get("beam") {
        Some(toml::Value::Table(t)) => t.clone(),
        Some(_) => return Err(field(FieldError::new("beam", "must be a table"))),
        None => return Err(field(FieldError::new("beam", "missing table [beam]"))),
    };
    strip.remove("solver");
    let mut coupling = toml::Table::new();
    for key in COUPLING_KEYS {
        if let Some(v) = strip.remove(key) {
            coupling.insert(key.into(), v);
        }
    }
    let accepting = |e| {
        let mut keys = BEAM_KEYS.to_vec();
        keys.extend(COUPLING_KEYS);
        interface::scene::accepting(e, &keys)
    };
    let beam: BeamConfig = interface::scene::from_value(source, "beam", toml::Value::Table(strip))
        .map_err(accepting)?;
    let keys: CouplingKeys =
        interface::scene::from_value(source, "beam", toml::Value::Table(coupling))?;
    // `validate`'s paths are relative to [beam]; `from_names` and `BeamParticipant::new` already
    // give full ones (`beam.scheme`, `beam.thickness`).
    beam.validate().map_err(|e| field(e.within("beam")))?;
    let scheme = TimeScheme::from_names(keys.scheme.as_deref(), keys.rho_inf).map_err(field)?;
    // Found by the scene fuzz (coordinator/tests/bad_input.rs): a huge count overflowed the
    // sample count instead of being refused.
    if !(1..=1000).contains(&keys.samples_per_element) {
        return Err(field(FieldError::new(
            "beam.samples_per_element",
            format!("must lie in [1, 1000], got {}", keys.samples_per_element),
        )));
    }
    let coupling = BeamCoupling {
        samples_per_element: keys.samples_per_element,
        scheme,
        probes: keys.probes,
    };
    Ok((beam, coupling))
}

/// Build the beam participant from the scene `table`'s `[beam]`; `source` names the scene in
/// errors.
pub fn from_scene_table(
    source: &str,
    table: &toml::Table,
    out_dir: Option<PathBuf>,
) -> Result<BeamParticipant, SceneError> {
    // A coupled run gives each solver one core (the DEM needs the other): keep faer's
    // factorizations and solves on this thread, in both modes alike.
    faer::set_global_parallelism(faer::Par::Seq);
    let (beam, coupling) = beam_tables(source, table)?;
    BeamParticipant::new(&beam, &coupling, out_dir).map_err(|e| SceneError::field(source, e))
}
