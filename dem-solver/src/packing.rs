//! Packings: hexagonal close-packed monodisperse layers and random polydisperse layers placed
//! without overlap above a flat surface between two side walls, settled under gravity until the
//! kinetic energy per disk is below a threshold, and saved to / loaded from a JSON file.
//!
//! The file is `{"format": "gleb-dem-packing", "version": 1, "depth": D, "disks": [{"x", "y",
//! "radius", "density", "vx", "vy", "omega"}, ...]}` in SI units (see `docs/dem-solver.md`).

use crate::body::DiskInit;
use crate::contact_law::ContactModel;
use crate::simulation::Simulation;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The arrangement of a generated layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PackingKind {
    /// Hexagonal close packing of equal disks (rows offset by a radius).
    Hexagonal,
    /// Disks of random radii, one per site of a square lattice, jittered within their site.
    Random,
}

/// How tall a layer is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum LayerCount {
    /// This many rows.
    Layers(usize),
    /// Rows while they fit below this height above the floor, m.
    Height(f64),
}

/// Disk radii of a layer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum RadiusSpec {
    /// All disks of this radius, m.
    Mono(f64),
    /// Radii uniform in `[min, max]`, m.
    Uniform(f64, f64),
}

impl RadiusSpec {
    /// The largest radius, m.
    pub fn max(&self) -> f64 {
        match *self {
            RadiusSpec::Mono(r) => r,
            RadiusSpec::Uniform(_, b) => b,
        }
    }
}

/// A layer to generate above the floor `y = floor`, between side walls at `x0` and `x1`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LayerSpec {
    /// Arrangement.
    pub kind: PackingKind,
    /// Seed of the random generator (random layers).
    pub seed: u64,
    /// Left side wall, m.
    pub x0: f64,
    /// Right side wall, m.
    pub x1: f64,
    /// Floor height, m.
    pub floor: f64,
    /// Rows or height.
    pub count: LayerCount,
    /// Radii.
    pub radius: RadiusSpec,
    /// Density, kg/m^3.
    pub density: f64,
}

/// A small, fast, reproducible generator (SplitMix64): the packings depend on the seed alone.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// Whether building and settling a packing reports its progress on stderr (at its start, then
/// at most once a second, and at its end): settling thousands of disks takes minutes, which
/// without a sign of life looks like a hang. Set by the coordinator when it shows progress
/// (in process), and from [`PROGRESS_ENV`] in a participant process.
pub static PROGRESS: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The environment variable (`1`) through which the coordinator asks a participant process to
/// report the progress of its set-up.
pub const PROGRESS_ENV: &str = "GLEB_PROGRESS";

pub(crate) fn progress() -> bool {
    PROGRESS.load(std::sync::atomic::Ordering::Relaxed)
}

/// Relative gap left between placed disks so that none overlap before settling.
const GAP: f64 = 1e-3;

/// Place the disks of a layer (no overlap, at rest).
pub fn generate(spec: &LayerSpec) -> Vec<DiskInit> {
    let mut out = Vec::new();
    let width = spec.x1 - spec.x0;
    let disk = |x: f64, y: f64, r: f64| DiskInit {
        x,
        y,
        radius: r,
        density: spec.density,
        vx: 0.0,
        vy: 0.0,
        omega: 0.0,
    };
    let fits = |row: usize, top: f64| match spec.count {
        LayerCount::Layers(n) => row < n,
        LayerCount::Height(h) => top <= spec.floor + h,
    };
    match spec.kind {
        PackingKind::Hexagonal => {
            let r = spec.radius.max();
            let d = 2.0 * r * (1.0 + GAP);
            let rise = d * 3f64.sqrt() / 2.0;
            for row in 0.. {
                let y = spec.floor + r * (1.0 + GAP) + row as f64 * rise;
                if !fits(row, y + r) {
                    break;
                }
                let shift = if row % 2 == 1 { 0.5 * d } else { 0.0 };
                let mut x = spec.x0 + r * (1.0 + GAP) + shift;
                while x + r * (1.0 + GAP) <= spec.x0 + width {
                    out.push(disk(x, y, r));
                    x += d;
                }
            }
        }
        PackingKind::Random => {
            let mut rng = SplitMix64::new(spec.seed);
            let pitch = 2.0 * spec.radius.max() * (1.0 + 10.0 * GAP);
            let per_row = ((width / pitch).floor() as usize).max(1);
            for row in 0.. {
                let cy = spec.floor + (row as f64 + 0.5) * pitch;
                if !fits(row, cy + 0.5 * pitch) {
                    break;
                }
                for col in 0..per_row {
                    let r = match spec.radius {
                        RadiusSpec::Mono(r) => r,
                        RadiusSpec::Uniform(a, b) => a + (b - a) * rng.uniform(),
                    };
                    let cx = spec.x0 + (col as f64 + 0.5) * pitch;
                    // Jitter inside the site so the disk never leaves it: no overlaps.
                    let room = 0.5 * pitch - r * (1.0 + GAP);
                    let jx = room * (2.0 * rng.uniform() - 1.0);
                    let jy = room * (2.0 * rng.uniform() - 1.0);
                    out.push(disk(cx + jx, cy + jy, r));
                }
            }
        }
    }
    out
}

/// When a layer counts as settled.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SettleSpec {
    /// Kinetic energy per disk below which the layer is settled, J; default `1e-6 m g r` of the
    /// mean disk.
    pub kinetic_energy_per_disk: Option<f64>,
    /// Longest settling time, s; default `200 sqrt(H / g)` with H the layer height.
    pub max_time: Option<f64>,
    /// Step, s; default the scene default.
    pub dt: Option<f64>,
}

/// A settled layer and how it got there.
#[derive(Debug, Clone)]
pub struct Settled {
    /// The disks at rest (velocities as they were at the end).
    pub disks: Vec<DiskInit>,
    /// Settling time, s.
    pub time: f64,
    /// Kinetic energy per disk at the end, J.
    pub kinetic_energy_per_disk: f64,
}

/// Settle `disks` under `gravity` on a flat floor `y = spec.floor` between side walls at
/// `spec.x0` and `spec.x1` (temporary walls, not part of any scene) with the contact `model`,
/// until the kinetic energy per disk drops below the threshold. Errors if it does not within
/// the longest settling time.
pub fn settle(
    disks: &[DiskInit],
    spec: &LayerSpec,
    depth: f64,
    gravity: [f64; 2],
    model: ContactModel,
    how: &SettleSpec,
) -> Result<Settled, String> {
    if disks.is_empty() {
        return Err("no disks to settle".into());
    }
    let top = disks
        .iter()
        .map(|d| d.y + d.radius)
        .fold(spec.floor, f64::max);
    let tall = spec.floor + 4.0 * (top - spec.floor) + 1.0;
    let walls = [
        ([spec.x0, spec.floor], [spec.x1, spec.floor]),
        ([spec.x0, spec.floor], [spec.x0, tall]),
        ([spec.x1, spec.floor], [spec.x1, tall]),
    ];
    let n = disks.len() as f64;
    let mean_r = disks.iter().map(|d| d.radius).sum::<f64>() / n;
    let mut sim = Simulation::new(disks, depth, gravity, model, &walls, 0.2 * mean_r);
    let g = gravity[0].hypot(gravity[1]);
    let mean_m = sim.disks.total_mass() / n;
    let threshold = how
        .kinetic_energy_per_disk
        .unwrap_or(1e-6 * mean_m * g * mean_r);
    let height = (top - spec.floor).max(mean_r);
    let max_time = how.max_time.unwrap_or(if g > 0.0 {
        200.0 * (height / g).sqrt()
    } else {
        0.0
    });
    let dt = how.dt.unwrap_or(sim.step_limits().default_step);
    // Check every ~ 1/20 of a fall time, but at least once per 50 steps.
    let chunk = if g > 0.0 {
        (((0.05 * (height / g).sqrt()) / dt) as usize).max(50)
    } else {
        100
    };
    let mut falling = true;
    let wall = std::time::Instant::now();
    let mut reported = wall;
    if progress() {
        eprintln!(
            "dem: settling {} disks (at most {max_time:.3} s simulated, step {dt:.2e} s)",
            disks.len()
        );
    }
    while sim.time < max_time || falling {
        sim.advance(chunk, dt);
        let (t, r) = sim.disks.kinetic_energy();
        let ke = (t + r) / n;
        if progress() && reported.elapsed().as_secs_f64() >= 1.0 {
            reported = std::time::Instant::now();
            eprintln!(
                "dem: settling {} disks: t = {:.3} s of at most {max_time:.3} s, kinetic energy \
                 per disk {ke:.2e} J (settled below {threshold:.2e} J), {:.0} s so far",
                disks.len(),
                sim.time,
                wall.elapsed().as_secs_f64()
            );
        }
        // Wait until the layer has hit the floor once before trusting a low kinetic energy.
        falling = falling && sim.contact_count() == 0 && sim.time < max_time;
        if !falling && ke < threshold {
            if progress() {
                eprintln!(
                    "dem: settled {} disks at t = {:.3} s in {:.1} s",
                    disks.len(),
                    sim.time,
                    wall.elapsed().as_secs_f64()
                );
            }
            return Ok(Settled {
                disks: snapshot(&sim),
                time: sim.time,
                kinetic_energy_per_disk: ke,
            });
        }
        if !sim.disks.is_finite() {
            return Err(format!(
                "settling blew up at t = {:e} s: the step {dt:e} s is too large for this law",
                sim.time
            ));
        }
        if sim.time >= max_time && !falling {
            return Err(format!(
                "not settled after {:e} s: kinetic energy per disk {ke:e} J is above {threshold:e} \
                 J; raise max_settle_time or the damping",
                sim.time
            ));
        }
    }
    unreachable!("the loop returns")
}

/// The disks of a simulation, in scene order, as initial states.
pub fn snapshot(sim: &Simulation) -> Vec<DiskInit> {
    let d = &sim.disks;
    sim.slots()
        .into_iter()
        .map(|k| DiskInit {
            x: d.packed[k].x,
            y: d.packed[k].y,
            radius: d.packed[k].radius,
            density: d.density[k],
            vx: d.packed[k].vx,
            vy: d.packed[k].vy,
            omega: d.packed[k].omega,
        })
        .collect()
}

/// A saved packing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Packing {
    /// Depth the masses were computed with, m.
    pub depth: f64,
    /// The disks.
    pub disks: Vec<DiskInit>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PackingFile {
    format: String,
    version: u32,
    depth: f64,
    disks: Vec<DiskInit>,
}

const FORMAT: &str = "gleb-dem-packing";

impl Packing {
    /// Write as JSON (numbers round-trip exactly).
    pub fn save(&self, path: &Path) -> Result<(), String> {
        let file = PackingFile {
            format: FORMAT.into(),
            version: 1,
            depth: self.depth,
            disks: self.disks.clone(),
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        let text = serde_json::to_string(&file).map_err(|e| e.to_string())?;
        std::fs::write(path, text).map_err(|e| format!("{}: cannot write: {e}", path.display()))
    }

    /// Read a file written by [`Packing::save`].
    pub fn load(path: &Path) -> Result<Packing, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
        let file: PackingFile = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a packing file: {e}", path.display()))?;
        if file.format != FORMAT || file.version != 1 {
            return Err(format!(
                "{}: format {:?} version {}, expected {FORMAT:?} version 1",
                path.display(),
                file.format,
                file.version
            ));
        }
        Ok(Packing {
            depth: file.depth,
            disks: file.disks,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_layers_do_not_overlap_and_stay_inside() {
        for kind in [PackingKind::Hexagonal, PackingKind::Random] {
            let spec = LayerSpec {
                kind,
                seed: 7,
                x0: -0.01,
                x1: 0.02,
                floor: 0.001,
                count: LayerCount::Layers(5),
                radius: if kind == PackingKind::Random {
                    RadiusSpec::Uniform(4e-4, 6e-4)
                } else {
                    RadiusSpec::Mono(5e-4)
                },
                density: 2500.0,
            };
            let d = generate(&spec);
            assert!(d.len() > 50, "{kind:?}: {}", d.len());
            crate::config::check_overlaps(&d, "layer").unwrap();
            for p in &d {
                assert!(p.x - p.radius > spec.x0 && p.x + p.radius < spec.x1);
                assert!(p.y - p.radius > spec.floor);
            }
        }
    }
}
