//! The gleb coordinator: it owns the co-simulation time loop of a DEM granular layer on a beam,
//! enforces the common coupling step and the DEM subcycling, and runs the participants either as
//! separate processes over iceoryx2 shared memory (coupled) or in this process (monolithic).
//!
//! The runtime is [`scene`] (the file and who owns which table), [`registry`] (the participants
//! known by name), [`scheme`] (one coupling step; [`implicit`] iterates one), [`mod@run`] (the
//! time loop), [`guard`] (the stability guard), [`rejection`] (retrying a refused step),
//! [`launch`] and [`placement`] (processes and CPUs), [`output`], [`checkpoint`], [`check`],
//! [`estimate`] and [`conform`] (the conformance suite). [`post`] reads finished runs: studies,
//! signals, reports, plots, comparisons and sweeps; the runtime never calls it.

pub mod builtin;
pub mod check;
pub mod checkpoint;
pub mod conform;
pub mod estimate;
pub mod guard;
pub mod implicit;
pub mod launch;
pub mod output;
pub mod placement;
pub mod post;
pub mod registry;
pub mod rejection;
pub mod run;
pub mod scene;
pub mod scheme;

pub use run::{Mode, RunError, RunOptions, RunReport, run};
pub use scene::{CouplingScheme, Scene};
