//! Step rejection: a coupling step that a participant discards, or that the stability guard
//! refuses, is rolled back and retried as 2, 4, ... windows of half, a quarter, ... the step.
//!
//! The output grid stays the scene's (rows, frames and checkpoints at multiples of
//! `coupling.dt`); only the exchange inside a retried step is finer. Both participants are
//! rolled back to the mark the coordinator set at the step's start ([`crate::scheme::STEP_SLOT`]),
//! and with them the interface state, the guard's running values and the implicit scheme's
//! memory, so a retried step is computed as if the first attempt had never been made, the same
//! in both modes. After [`GROW_AFTER`] steps accepted in a row at a level, the next one starts one
//! halving coarser: the step grows back.

use interface::CallError;
use serde_json::{Value, json};

use crate::guard::Violation;

/// `coupling.adaptive = true` with its limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveConfig {
    /// `coupling.max_halvings` (default 4): a step is retried down to `dt / 2^max_halvings`;
    /// what still fails there stops the run as it would without rejection.
    pub max_halvings: u32,
}

impl Default for AdaptiveConfig {
    fn default() -> Self {
        AdaptiveConfig { max_halvings: 4 }
    }
}

/// What step rejection did in a run, for its summary.
#[derive(Debug, Clone)]
pub struct Rejections {
    dt: f64,
    rejected: u64,
    discarded: u64,
    refused: u64,
    refined_steps: u64,
    finest: u32,
    first: Option<(u64, String)>,
    /// Steps accepted in a row at the present level.
    calm: u32,
}

/// Accepted steps in a row after which the next step is tried one halving coarser: a step
/// that needed finer windows is likely to need them for a while (an impact, a solver's own
/// limit), and retrying every step at the full length would double its cost.
pub const GROW_AFTER: u32 = 4;

impl Rejections {
    /// Nothing rejected yet, in a run of coupling step `dt`.
    pub fn new(dt: f64) -> Self {
        Rejections {
            dt,
            rejected: 0,
            discarded: 0,
            refused: 0,
            refined_steps: 0,
            finest: 0,
            first: None,
            calm: 0,
        }
    }

    /// Count an attempt of step `step` (0-based) at `level` halvings that was rejected: by a
    /// participant's discard or by the guard's violation.
    pub fn reject(
        &mut self,
        step: u64,
        why: &Result<Result<(), Violation>, CallError>,
        level: u32,
    ) {
        self.rejected += 1;
        self.calm = 0;
        let reason = match why {
            Err(e) => {
                self.discarded += 1;
                e.to_string()
            }
            Ok(Err(v)) => {
                self.refused += 1;
                format!(
                    "the guard's {} check ({:.3e} over {})",
                    v.metric, v.value, v.limit
                )
            }
            Ok(Ok(())) => return,
        };
        self.first.get_or_insert_with(|| {
            (
                step,
                format!(
                    "{reason}, at {} window(s) of {:.3e} s",
                    1u64 << level,
                    self.dt / f64::from(1u32 << level)
                ),
            )
        });
    }

    /// Count an accepted step taken at `level` halvings; the level the next step starts at.
    pub fn accept(&mut self, level: u32) -> u32 {
        self.finest = self.finest.max(level);
        if level == 0 {
            return 0;
        }
        self.refined_steps += 1;
        self.calm += 1;
        if self.calm >= GROW_AFTER {
            self.calm = 0;
            level - 1
        } else {
            level
        }
    }

    /// `adaptive` for `summary.json`.
    pub fn summary(&self, config: AdaptiveConfig) -> Value {
        json!({
            "max_halvings": config.max_halvings,
            "rejections": self.rejected,
            "discarded": self.discarded,
            "refused_by_guard": self.refused,
            "refined_steps": self.refined_steps,
            "smallest_dt_s": self.dt / f64::from(1u32 << self.finest),
            "first_rejection": self.first.as_ref().map(|(step, why)| json!({
                "step": step + 1,
                "reason": why,
            })),
        })
    }
}
