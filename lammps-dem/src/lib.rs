//! A granular participant that drives LAMMPS (its GRANULAR package) through the C library
//! interface, for layers past what one core of dem-solver handles: the same `[dem]` table, the
//! same protocol, the beam as LAMMPS's deformable boundary (docs/lammps-dem.md).
//!
//! - [`translate`]: the scene in LAMMPS terms and the refusals, pure Rust (always built);
//! - [`springs`]: the normal springs' energy and the largest overlap, from the geometry
//!   (always built);
//! - `lammps` (feature `lammps`): the few C calls, declared by hand;
//! - `participant` (feature `lammps`): [`interface::Participant`] for the granular role;
//! - `mpi`, `ranks` (feature `lammps`): under `mpirun`, rank 0 serves the protocol and
//!   broadcasts each call; the other ranks follow.

pub mod springs;
pub mod translate;

/// A hash of the sources lammps-dem is built from (this crate's and `interface`'s), set by
/// `build/source_id.rs`, the same with or without the `lammps` feature: the participant reports
/// it in the handshake, and the coordinator, which links this crate without LAMMPS, compares.
pub const SOURCE_ID: u64 = match u64::from_str_radix(env!("GLEB_SOURCE_ID"), 16) {
    Ok(id) => id,
    Err(_) => 0,
};

#[cfg(feature = "lammps")]
mod lammps;
#[cfg(feature = "lammps")]
pub mod mpi;
#[cfg(feature = "lammps")]
pub mod participant;
#[cfg(feature = "lammps")]
pub mod ranks;

#[cfg(feature = "lammps")]
pub use participant::LammpsParticipant;

/// Finalize MPI at the end of the process (no LAMMPS instance may be opened after).
#[cfg(feature = "lammps")]
pub fn finalize() {
    lammps::finalize()
}

/// Build the participant from the resolved scene `table` (the `participant` subcommand's
/// builder, as `dem_solver::coupled_scene::from_scene_table` is dem-solver's).
#[cfg(feature = "lammps")]
pub fn from_scene_table(
    source: &str,
    table: &toml::Table,
    out_dir: Option<std::path::PathBuf>,
) -> Result<LammpsParticipant, interface::SceneError> {
    let plan = translate::plan(source, table)?;
    Ok(LammpsParticipant::new(plan, out_dir))
}
