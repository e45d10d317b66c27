//! Building the beam participant from a coupled scene file (the coordinator's format).
//!
//! The coordinator and the `fem-solver participant` process both call [`from_scene_table`] on
//! the same resolved scene, so the monolithic and the coupled mode build the very same beam.

use std::path::PathBuf;

use interface::scene::{FieldError, SceneError};
use serde::Deserialize;

use crate::config::BeamConfig;
use crate::participant::{BeamCoupling, BeamParticipant, TimeScheme};

/// The keys of `[coupling]` the beam reads; the others belong to the coordinator.
#[derive(Debug, Deserialize)]
struct CouplingKeys {
    #[serde(default = "default_samples")]
    samples_per_element: usize,
    #[serde(default)]
    beam_scheme: Option<String>,
    #[serde(default)]
    beam_rho_inf: Option<f64>,
    #[serde(default)]
    beam_probes: Vec<f64>,
}

fn default_samples() -> usize {
    2
}

fn parse<T: serde::de::DeserializeOwned>(
    source: &str,
    table: &toml::Table,
    key: &str,
) -> Result<T, SceneError> {
    let value = table.get(key).cloned().ok_or_else(|| {
        SceneError::field(
            source,
            FieldError::new(key, format!("missing table [{key}]")),
        )
    })?;
    interface::scene::from_value(source, key, value)
}

/// Build the beam participant from the scene `table` (`[beam]` and the beam's keys of
/// `[coupling]`); `source` names the scene in errors.
pub fn from_scene_table(
    source: &str,
    table: &toml::Table,
    out_dir: Option<PathBuf>,
) -> Result<BeamParticipant, SceneError> {
    // A coupled run gives each solver one core (the DEM needs the other): keep faer's
    // factorizations and solves on this thread, in both modes alike.
    faer::set_global_parallelism(faer::Par::Seq);
    let beam: BeamConfig = parse(source, table, "beam")?;
    let keys: CouplingKeys = parse(source, table, "coupling")?;
    // `validate`'s paths are relative to [beam]; `from_names` and `BeamParticipant::new` already
    // give full ones (`coupling.beam_scheme`, `beam.thickness`).
    let field = |e: FieldError| SceneError::field(source, e);
    beam.validate().map_err(|e| field(e.within("beam")))?;
    let scheme =
        TimeScheme::from_names(keys.beam_scheme.as_deref(), keys.beam_rho_inf).map_err(field)?;
    // Found by the scene fuzz (coordinator/tests/bad_input.rs): a huge count overflowed the
    // sample count instead of being refused.
    if !(1..=1000).contains(&keys.samples_per_element) {
        return Err(field(FieldError::new(
            "coupling.samples_per_element",
            format!("must lie in [1, 1000], got {}", keys.samples_per_element),
        )));
    }
    let coupling = BeamCoupling {
        samples_per_element: keys.samples_per_element,
        scheme,
        probes: keys.beam_probes,
    };
    BeamParticipant::new(&beam, &coupling, out_dir).map_err(field)
}
