//! Building the DEM participant from a coupled scene file (the coordinator's format).
//!
//! The coordinator and the `dem-solver participant` process both call [`from_scene_table`] on
//! the same resolved scene, so the monolithic and the coupled mode build the very same layer.

use std::path::PathBuf;

use interface::scene::{FieldError, SceneError};

use crate::config::SceneConfig;
use crate::participant::DemParticipant;

/// Tables of a coupled scene that belong to others (the coordinator, the beam, the dummies,
/// the study).
const FOREIGN: [&str; 6] = ["beam", "coupling", "output", "dummy", "study", "guard"];

/// Build the DEM participant from the scene `table` (its top-level DEM keys, and
/// `coupling.dem_substeps`); `source` names the scene in errors.
pub fn from_scene_table(
    source: &str,
    table: &toml::Table,
    out_dir: Option<PathBuf>,
) -> Result<DemParticipant, SceneError> {
    let (config, substeps) = validate_scene_table(source, table)?;
    DemParticipant::new(&config, substeps, out_dir).map_err(|e| SceneError::field(source, e))
}

/// Parse and validate the DEM's part of the scene `table` without building the layer (no
/// packing is generated or settled): what the coordinator checks before it starts anything.
/// Returns the configuration and the substeps per coupling step.
pub fn validate_scene_table(
    source: &str,
    table: &toml::Table,
) -> Result<(SceneConfig, usize), SceneError> {
    let mut own = table.clone();
    for key in FOREIGN {
        own.remove(key);
    }
    let config: SceneConfig = interface::scene::from_value(source, "", toml::Value::Table(own))?;
    let substeps = match table.get("coupling").and_then(|c| c.get("dem_substeps")) {
        None => 1,
        Some(toml::Value::Integer(n)) if *n >= 1 => *n as usize,
        Some(other) => {
            return Err(SceneError::field(
                source,
                FieldError::new(
                    "coupling.dem_substeps",
                    format!("must be a whole number of at least 1, got {other}"),
                ),
            ));
        }
    };
    config
        .validate()
        .map_err(|e| SceneError::field(source, e))?;
    Ok((config, substeps))
}
