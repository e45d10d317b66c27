//! The conformance suite for beam-side participants, as the tests use it: the suite itself is
//! `coordinator::conform` (also `coordinator conform --beam EXE`); here a failed check panics
//! with the whole report.

use std::path::Path;

pub use coordinator::conform::BeamCase;
use coordinator::conform::Report;
use interface::{Client, Link};

/// Run the suite on a fresh beam participant behind `c` (in process: no routing check);
/// panics with the report if a check fails.
pub fn beam_side<L: Link>(c: &mut Client<L>, scratch: &Path, case: &BeamCase) -> Report {
    let report = coordinator::conform::beam_side(c, scratch, case, None);
    assert!(report.passed(), "conformance failed:\n{report}");
    report
}
