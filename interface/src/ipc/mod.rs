//! The iceoryx2 transport between the coordinator and a participant process.
//!
//! Per participant there are two publish-subscribe services carrying `[f64]` with a [`Header`](crate::wire::Header)
//! as user header (`<name>/command`, `<name>/reply`) and two event services that wake a blocked
//! receiver. All services of one run live under a unique file prefix (a [`Domain`]), so
//! concurrent runs and parallel tests never see each other.
//!
//! A wait ([`Wait`]) sleeps through most of its predicted length, polls near its end, and then
//! blocks on the event with a short timeout, checking between timeouts that the partner is still
//! alive: the coordinator asks the operating system about its child, the participant watches its
//! parent. A dead partner is noticed within [`LIVENESS_PERIOD`] of the wait's blocking. Every
//! message carries the time it was published, so the coordinator can report how long delivery
//! took.
//!
//! A participant told to [`Kind::Connect`](crate::wire::Kind::Connect) also subscribes to its partner's replies (each reply
//! service has two subscribers, the coordinator and the partner) and completes the commands that
//! route inputs from them ([`crate::route`]) before its solver sees them.
//!
//! Writes go straight into the loaned sample and reads come straight from the received sample
//! (zero-copy); routing a field from one participant to the other copies it once.

mod cli;
mod domain;
mod fake;
mod link;
mod serve;
mod services;
#[cfg(test)]
mod tests;
mod wait;

pub use cli::*;
pub use domain::*;
pub use fake::*;
pub use link::*;
pub use serve::*;
use services::*;
pub use wait::*;
