//! Building the DEM participant from a coupled scene file (the coordinator's format).
//!
//! The DEM owns the scene's `[dem]` table: its [`SceneConfig`] keys (contact, packing, particles,
//! walls, skin) and `substeps`, the DEM steps per coupling step. `solver` is the coordinator's
//! choice of participant and is not read here. `depth` and `gravity` are stated once at the top
//! of the scene, for both solvers. The DEM step is the coupling step over `substeps`, so a
//! `[dem]` table has no `dt` or `duration`. The coordinator and the `dem-solver participant`
//! process both call [`from_scene_table`] on the same resolved scene, so the monolithic and the
//! coupled mode build the very same layer.

use std::path::PathBuf;

use interface::scene::{FieldError, SceneError};

use crate::config::SceneConfig;
use crate::participant::DemParticipant;

/// The keys of `[dem]`.
const KEYS: [&str; 9] = [
    "solver",
    "substeps",
    "skin",
    "contact",
    "packing",
    "particles",
    "walls",
    "threads",
    "thread_grain",
];

/// The shared values of the top of a coupled scene that the DEM reads.
const SHARED: [&str; 2] = ["depth", "gravity"];

/// Build the DEM participant from the scene `table`'s `[dem]` and shared values; `source` names
/// the scene in errors.
pub fn from_scene_table(
    source: &str,
    table: &toml::Table,
    out_dir: Option<PathBuf>,
) -> Result<DemParticipant, SceneError> {
    let (config, substeps) = validate_scene_table(source, table)?;
    DemParticipant::new(&config, substeps, out_dir)
        .map_err(|e| SceneError::field(source, within_dem(e)))
}

/// Parse and validate the DEM's part of the scene `table` without building the layer (no
/// packing is generated or settled): what the coordinator checks before it starts anything.
/// Returns the configuration and the substeps per coupling step.
pub fn validate_scene_table(
    source: &str,
    table: &toml::Table,
) -> Result<(SceneConfig, usize), SceneError> {
    let field = |e: FieldError| SceneError::field(source, e);
    let mut own = match table.get("dem") {
        Some(toml::Value::Table(t)) => t.clone(),
        Some(_) => return Err(field(FieldError::new("dem", "must be a table"))),
        None => return Err(field(FieldError::new("dem", "missing table [dem]"))),
    };
    own.remove("solver");
    for key in SHARED {
        if own.contains_key(key) {
            return Err(field(FieldError::new(
                format!("dem.{key}"),
                format!("`{key}` is stated once, at the top of the scene, for both solvers"),
            )));
        }
        if let Some(v) = table.get(key) {
            own.insert(key.into(), v.clone());
        }
    }
    for key in ["dt", "duration"] {
        if own.contains_key(key) {
            return Err(field(FieldError::new(
                format!("dem.{key}"),
                "a coupled DEM steps coupling.dt / dem.substeps over the scene's duration; \
                 remove it",
            )));
        }
    }
    let substeps = match own.remove("substeps") {
        None => 1,
        Some(v) => interface::scene::count("dem.substeps", &v).map_err(field)?,
    };
    let config: SceneConfig = interface::scene::from_value(source, "dem", toml::Value::Table(own))
        .map_err(|e| interface::scene::accepting(shared(e), &KEYS))?;
    config.validate().map_err(|e| field(within_dem(e)))?;
    Ok((config, substeps))
}

/// A field of the DEM's configuration as the scene names it: `dem.packing.layers`, but `depth`
/// and `gravity[1]` at the top.
fn within_dem(e: FieldError) -> FieldError {
    if e.field.starts_with("dem.") || SHARED.iter().any(|k| e.field.starts_with(k)) {
        e
    } else {
        e.within("dem")
    }
}

/// [`within_dem`] for an error of the parse, which named every field under `dem`.
fn shared(mut e: SceneError) -> SceneError {
    if let interface::scene::SceneErrorKind::Field(f) = &mut e.kind
        && let Some(rest) = f.field.strip_prefix("dem.")
        && SHARED.iter().any(|k| rest.starts_with(k))
    {
        f.field = rest.to_string();
    }
    e
}
