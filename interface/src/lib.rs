//! The contract between the gleb coordinator and its participants (the DEM and beam solvers),
//! the wire types that carry it, and its two transports: iceoryx2 shared memory between
//! processes ([`ipc`]), and plain calls inside one process ([`client::LocalLink`], the monolithic
//! mode).
//!
//! Layers depend one way: [`contract`] (what a solver implements) <- [`wire`] (its encoding) <-
//! [`serve`] (participant side) and [`client`] (coordinator side) <- [`ipc`] (the transport).
//! [`route`] completes a command whose inputs come straight from the partner's replies.

/// A hash of the sources this crate (and so the solver dummies) is built from (this crate's and `interface`'s), set by
/// `build/source_id.rs`: a participant reports it in the handshake, so the coordinator can
/// refuse an executable built from other sources than its own copy of the solver.
pub const SOURCE_ID: u64 = match u64::from_str_radix(env!("GLEB_SOURCE_ID"), 16) {
    Ok(id) => id,
    Err(_) => 0,
};

pub mod client;
pub mod contract;
pub mod dummy;
pub mod ipc;
pub mod parent;
pub mod route;
pub mod scene;
pub mod serve;
pub mod snapshot;
pub mod wire;

pub use client::{CallError, Client, ClientTimes, Link, LinkError, LocalLink};
pub use contract::{Declaration, Field, FieldSet, Participant, ParticipantError, StepOutcome};
pub use scene::{FieldError, SceneError};
