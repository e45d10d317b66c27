//! The size of a run, estimated before any heavy work, and the refusal of what cannot fit.
//!
//! `check` and `run` print the estimate (disks, memory, coupling and DEM steps, a rough time)
//! and refuse, naming the field that sets the size, a scene whose estimated memory exceeds the
//! memory this machine has available, or whose layer exceeds [`MAX_DISKS`] (`--allow-large`
//! passes the cap, never the memory). Nothing is generated to estimate: the disk count comes
//! from the packing's rows and disks per row.

use std::sync::atomic::{AtomicBool, Ordering};

use interface::{FieldError, SceneError};

use crate::registry::Role;
use crate::scene::Scene;

/// The documented cap on the disks of a layer (`--allow-large` passes it).
pub const MAX_DISKS: f64 = 200_000.0;

/// Memory of one disk with its neighbour list and contact history, bytes: a generous bound (a
/// 492-disk scene runs in 11 MB resident in all).
pub const BYTES_PER_DISK: f64 = 4096.0;

/// Memory besides the disks (the program, the beam, buffers), bytes.
pub const BASE_BYTES: f64 = 64e6;

/// DEM disk-steps per second: measured on a 2-vCPU VM (`tests/scenes/small-layer.toml`, 75
/// disks, 50 substeps, 1000 coupling steps: 0.50 s monolithic), rounded down.
pub const DISK_STEPS_PER_S: f64 = 5e6;

/// Set by `--allow-large`: pass [`MAX_DISKS`].
pub static ALLOW_LARGE: AtomicBool = AtomicBool::new(false);

/// What a run of a scene will take, roughly.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Disks of the layer (0 for another granular solver).
    pub disks: f64,
    /// Memory, bytes.
    pub memory_bytes: f64,
    /// Coupling steps.
    pub steps: u64,
    /// DEM steps (coupling steps times substeps).
    pub dem_steps: f64,
    /// Time of the time loop, s (settling the packing comes on top).
    pub seconds: f64,
    /// The field that sets the size (`dem.packing.layers`, `dem.packing.height`, `dem.particles`).
    pub field: &'static str,
}

impl std::fmt::Display for Estimate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "estimate: {:.0} disks, {:.0} MB, {} coupling steps ({:.3e} DEM steps), about {:.0} s \
             of time loop at {:.0e} disk-steps/s (settling the packing comes on top)",
            self.disks,
            self.memory_bytes / 1e6,
            self.steps,
            self.dem_steps,
            self.seconds,
            DISK_STEPS_PER_S
        )
    }
}

/// The memory this machine has available, bytes (`MemAvailable` of `/proc/meminfo`).
pub fn available_memory() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Estimate `scene` (its tables validated already).
pub fn estimate(scene: &Scene) -> Result<Estimate, SceneError> {
    let steps = scene.steps();
    let facts = crate::registry::facts(Role::Dem, scene);
    let substeps = facts.substeps.unwrap_or(1).max(1) as f64;
    let (disks, field) = facts.disks.unwrap_or((0.0, "dem.particles"));
    let dem_steps = steps as f64 * substeps;
    Ok(Estimate {
        disks,
        memory_bytes: BASE_BYTES + disks * BYTES_PER_DISK,
        steps,
        dem_steps,
        seconds: disks * dem_steps / DISK_STEPS_PER_S,
        field,
    })
}

/// Estimate `scene` and refuse it if it cannot fit this machine's memory, or exceeds
/// [`MAX_DISKS`] without `--allow-large`; the error names the field and the estimate.
pub fn check_size(scene: &Scene) -> Result<Estimate, SceneError> {
    let e = estimate(scene)?;
    let refuse = |why: String| {
        SceneError::field(
            &scene.source,
            FieldError::new(e.field, format!("{why}; {e}")),
        )
    };
    if let Some(free) = available_memory()
        && e.memory_bytes > free
    {
        return Err(refuse(format!(
            "the run needs about {:.0} MB, more than the {:.0} MB this machine has available \
             (not passed by --allow-large)",
            e.memory_bytes / 1e6,
            free / 1e6
        )));
    }
    if e.disks > MAX_DISKS && !ALLOW_LARGE.load(Ordering::Relaxed) {
        return Err(refuse(format!(
            "{:.0} disks exceed the cap of {MAX_DISKS:.0} (pass --allow-large to run it anyway)",
            e.disks
        )));
    }
    Ok(e)
}
