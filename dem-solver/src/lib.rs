//! A 2D discrete element solver for disks (cylinders of a common out-of-plane depth) with
//! history-dependent contact laws, rigid walls and a deformable polyline boundary through which
//! a beam FEM sees the granular layer.
//!
//! The crate is organised by responsibility:
//! - [`config`]: the scene file (serde structs and validation);
//! - [`body`]: the disk set, stored as structure-of-arrays;
//! - [`contact_law`]: linear and Hertz normal laws, tangential and rolling springs, closed forms;
//! - [`boundary`]: rigid walls and the deformable polyline, as segment sets with vertex features;
//! - [`contact`]: persistent contact state (springs, dashpots, bookkeeping) of listed pairs and
//!   boundary contacts, which both phases use;
//! - [`broad_phase`]: cell grid, spatial sort and the Verlet half list, carrying contact state
//!   over at rebuilds;
//! - [`narrow_phase`]: the contact law in the contact frame and the disk-boundary kernel;
//! - [`pairs`]: the disk-disk sweep, on one thread or several with the same bits;
//! - [`parallel`]: the worker threads and the fixed partition of the rows;
//! - [`integrator`]: velocity Verlet and the critical time step;
//! - [`energy`]: the energy ledger whose balance closes;
//! - [`simulation`]: the state and the time loop that ties the above together;
//! - [`packing`]: hexagonal and random layers, settling, save and load; [`settle_cache`]: settled
//!   layers reused across runs;
//! - [`participant`]: the coupling contract ([`interface::Participant`]);
//! - [`coupled_scene`]: the participant built from a coupled scene file;
//! - [`output`]: JSON report and ParaView frames; [`frames_csv`]: CSV frames for the report;
//! - [`cli`]: the `dem-solver` command line.

/// A hash of the sources the DEM solver is built from (this crate's and `interface`'s), set by
/// `build/source_id.rs`: a participant reports it in the handshake, so the coordinator can
/// refuse an executable built from other sources than its own copy of the solver.
pub const SOURCE_ID: u64 = match u64::from_str_radix(env!("GLEB_SOURCE_ID"), 16) {
    Ok(id) => id,
    Err(_) => 0,
};

/// The coupled scene `coordinator conform --dem dem-solver` runs the DEM with by default: a
/// small walled layer on a 5 cm strip (`scenes/conformance.toml`).
pub const CONFORMANCE_SCENE: &str = include_str!("../scenes/conformance.toml");

pub mod body;
pub mod boundary;
pub mod broad_phase;
pub mod cli;
pub mod config;
pub mod contact;
pub mod contact_law;
pub mod coupled_scene;
pub mod energy;
pub mod frames_csv;
pub mod integrator;
pub mod narrow_phase;
pub mod output;
pub mod packing;
pub mod pairs;
pub mod parallel;
pub mod participant;
pub mod settle_cache;
pub mod simulation;

pub use config::SceneConfig;
pub use participant::DemParticipant;
pub use simulation::Simulation;
