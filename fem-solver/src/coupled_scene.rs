//! Building the beam participant from a coupled scene file (the coordinator's format).
//!
//! The coordinator and the `fem-solver participant` process both call [`from_scene_table`] on
//! the same resolved scene, so the monolithic and the coupled mode build the very same beam.

use std::path::PathBuf;

use interface::scene::{FieldError, SceneError, SceneErrorKind};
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
    value.try_into().map_err(|e: toml::de::Error| SceneError {
        source: source.to_string(),
        kind: SceneErrorKind::Parse(format!("[{key}]: {e}")),
    })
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
    let coupling = BeamCoupling {
        samples_per_element: keys.samples_per_element,
        scheme,
        probes: keys.beam_probes,
    };
    BeamParticipant::new(&beam, &coupling, out_dir).map_err(field)
}
