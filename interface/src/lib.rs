//! The contract between the gleb coordinator and its participants (the DEM and beam solvers),
//! the wire types that carry it, and its two transports: iceoryx2 shared memory between
//! processes, and plain calls inside one process (the monolithic mode).

pub mod contract;
pub mod scene;
pub mod snapshot;

pub use contract::{Declaration, Field, FieldSet, Participant, ParticipantError, StepOutcome};
pub use scene::{FieldError, SceneError};
