//! The beam of gleb: a 2D Euler-Bernoulli frame FEM (axial bar plus cubic Hermite bending,
//! 3 DOFs per node) with static, modal and transient analyses, and the coupling participant
//! that exposes the beam's top surface to the granular solver.
//!
//! Library map: [`config`] parses and validates the `[beam]` and `[analysis]` tables; [`Beam`]
//! assembles the global matrices ([`element`] blocks into [`assembly`]'s sparse matrices);
//! [`loads`] maps loads with the element shape functions; [`static_analysis`], [`modal`] and
//! [`transient`] solve; [`surface`] samples the top surface; [`participant`] implements
//! [`interface::Participant`]; [`output`] writes JSON and VTK; [`scenes`] holds the built-in
//! scenes of the command line.

/// A hash of the sources the beam solver is built from (this crate's and `interface`'s), set by
/// `build/source_id.rs`: a participant reports it in the handshake, so the coordinator can
/// refuse an executable built from other sources than its own copy of the solver.
pub const SOURCE_ID: u64 = match u64::from_str_radix(env!("GLEB_SOURCE_ID"), 16) {
    Ok(id) => id,
    Err(_) => 0,
};

pub mod analysis;
pub mod assembly;
pub mod beam;
pub mod config;
pub mod coupled_scene;
pub mod element;
pub mod error;
pub mod loads;
pub mod modal;
pub mod output;
pub mod participant;
pub mod scenes;
pub mod static_analysis;
pub mod surface;
pub mod transient;

pub use beam::Beam;
pub use config::{BeamConfig, SceneFile};
pub use error::SolveError;
pub use participant::{BeamCoupling, BeamParticipant, TimeScheme};
pub use transient::{Integrator, Scheme, State};
