//! The gleb coordinator: it owns the co-simulation time loop of a DEM granular layer on a beam,
//! enforces the common coupling step and the DEM subcycling, and runs the participants either as
//! separate processes over iceoryx2 shared memory (coupled) or in this process (monolithic).

pub mod analysis;
pub mod builtin;
pub mod check;
pub mod compare;
pub mod conform;
pub mod estimate;
pub mod guard;
pub mod launch;
pub mod output;
pub mod participants;
pub mod placement;
pub mod plot;
pub mod report;
pub mod run;
pub mod scene;
pub mod scheme;
pub mod study;
pub mod sweep;

pub use run::{Mode, RunError, RunOptions, RunReport, run};
pub use scene::{Scene, Scheme};
