//! The scene file: serde structs for the DEM keys, validation with errors that name the field,
//! and the construction of a [`Simulation`] from them.
//!
//! Every key and its unit is documented in `docs/dem-solver.md`.

use crate::body::DiskInit;
use crate::contact_law::{
    ContactModel, Hertz, Linear, LinearDamping, NormalModel, Rolling, damping_ratio,
};
use crate::packing::{self, LayerCount, LayerSpec, Packing, PackingKind, RadiusSpec, SettleSpec};
use crate::settle_cache;
use crate::simulation::Simulation;
use interface::scene::{FieldError, in_range, non_negative, positive};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Initial overlap allowed between two disks, as a fraction of the smaller radius: a settled
/// packing overlaps by its weight over the stiffness (up to 1.1 % at the bottom of the peer's 10k
/// bed); deeper than this is a mistake in the scene, not a packing.
pub const OVERLAP_TOLERANCE: f64 = 0.05;

/// The DEM part of a scene (top-level keys).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// Out-of-plane depth of every disk, m.
    pub depth: f64,
    /// Gravity, m/s^2.
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 2],
    /// Simulated time for `dem-solver run`, s (unused when coupled).
    #[serde(default)]
    pub duration: Option<f64>,
    /// Time step, s; default `contact_duration / 50` (coupled: the coupling step / substeps).
    #[serde(default)]
    pub dt: Option<f64>,
    /// Neighbour-list skin, m; default 10 % of the mean disk diameter.
    #[serde(default)]
    pub skin: Option<f64>,
    /// The contact law.
    pub contact: ContactConfig,
    /// Disks given one by one (`[[particles]]`).
    #[serde(default)]
    pub particles: Vec<DiskInit>,
    /// A generated or saved packing instead of (or besides) `particles`.
    #[serde(default)]
    pub packing: Option<PackingConfig>,
    /// Rigid walls.
    #[serde(default)]
    pub walls: Vec<WallConfig>,
    /// Worker threads of the DEM; default 1. The results are the same to the bit for every
    /// count, so this is a matter of speed only.
    #[serde(default = "one_thread", skip_serializing_if = "is_one_thread")]
    pub threads: usize,
    /// Fewest disks per thread worth a split (default [`crate::parallel::DEFAULT_GRAIN`]): a
    /// layer of fewer than `threads * thread_grain` disks runs on fewer threads. Speed only, like
    /// `threads`; a small value makes a small layer split (what the thread tests of a coupled
    /// scene use).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thread_grain: Option<usize>,
}

fn default_gravity() -> [f64; 2] {
    [0.0, -9.81]
}

fn one_thread() -> usize {
    1
}

fn is_one_thread(n: &usize) -> bool {
    *n == 1
}

/// Most worker threads a scene may ask for: more than the cores of any machine this runs on
/// would only add waiting.
pub const MAX_THREADS: usize = 256;

/// Which normal law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LawKind {
    /// Linear spring-dashpot.
    Linear,
    /// Hertz-Mindlin with Tsuji damping.
    Hertz,
}

/// `[contact]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactConfig {
    /// `linear` or `hertz`.
    pub law: LawKind,
    /// Normal stiffness, N/m (linear).
    #[serde(default)]
    pub normal_stiffness: Option<f64>,
    /// Young's modulus, Pa (hertz).
    #[serde(default)]
    pub youngs_modulus: Option<f64>,
    /// Poisson's ratio (hertz).
    #[serde(default)]
    pub poisson_ratio: Option<f64>,
    /// Normal coefficient of restitution, (0, 1].
    #[serde(default)]
    pub restitution: Option<f64>,
    /// Mass-proportional normal dashpot `gamma_n`, 1/s (linear, instead of restitution; LAMMPS's
    /// `gran/hooke/history`).
    #[serde(default)]
    pub normal_damping_rate: Option<f64>,
    /// Coulomb friction coefficient.
    #[serde(default)]
    pub friction: f64,
    /// `kt / kn` (linear); default 2/7.
    #[serde(default)]
    pub tangential_stiffness_ratio: Option<f64>,
    /// Tangential dashpot as a fraction of the normal dashpot; default 0.
    #[serde(default)]
    pub tangential_damping: f64,
    /// Rolling friction coefficient; 0 turns rolling resistance off.
    #[serde(default)]
    pub rolling_friction: f64,
    /// Rolling dashpot damping ratio; default 0.3.
    #[serde(default)]
    pub rolling_damping: Option<f64>,
}

/// `[[walls]]`: a rigid segment, two-sided.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallConfig {
    /// First end point, m.
    pub from: [f64; 2],
    /// Second end point, m.
    pub to: [f64; 2],
    /// The wall's own Coulomb coefficient against the disks; default the contact's `friction`
    /// (a wall of the grains' material).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
}

/// `[packing]`: a generated layer, or a saved one with `file`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PackingConfig {
    /// `hexagonal` or `random`.
    #[serde(default)]
    pub kind: Option<PackingKind>,
    /// A saved packing (JSON, see `docs/dem-solver.md`) to load instead of generating one;
    /// relative to the scene file.
    #[serde(default)]
    pub file: Option<PathBuf>,
    /// Seed of the random layer.
    #[serde(default)]
    pub seed: u64,
    /// x range `[left, right]` of the layer (side walls there while settling), m.
    #[serde(default)]
    pub region: Option<[f64; 2]>,
    /// Width of the layer, m (same as `region = [0, width]`).
    #[serde(default)]
    pub width: Option<f64>,
    /// Height of the flat surface the layer settles on, m.
    #[serde(default)]
    pub floor: f64,
    /// Number of rows.
    #[serde(default)]
    pub layers: Option<usize>,
    /// Height of the layer as placed, m (instead of `layers`).
    #[serde(default)]
    pub height: Option<f64>,
    /// Radius of a monodisperse layer, m.
    #[serde(default)]
    pub radius: Option<f64>,
    /// `[min, max]` radius of a polydisperse layer (uniform), m.
    #[serde(default)]
    pub radius_range: Option<[f64; 2]>,
    /// Density, kg/m^3.
    #[serde(default)]
    pub density: Option<f64>,
    /// Settle under gravity before the run; default true.
    #[serde(default)]
    pub settle: Option<bool>,
    /// Settled when the kinetic energy per disk is below this, J; default
    /// `1e-6 m g r` of the mean disk.
    #[serde(default)]
    pub kinetic_energy_per_disk: Option<f64>,
    /// Longest settling time, s; default 200 sqrt(layer height / g).
    #[serde(default)]
    pub max_settle_time: Option<f64>,
    /// Save the settled packing here (JSON), relative to the scene file.
    #[serde(default)]
    pub save: Option<PathBuf>,
}

impl ContactConfig {
    /// The contact model, or the first field that is wrong.
    pub fn model(&self) -> Result<ContactModel, FieldError> {
        let not_for = |field: &str, v: Option<f64>, law: &str| match v {
            Some(_) => Err(FieldError::new(
                field,
                format!("is not used by the {law} law; remove it"),
            )),
            None => Ok(()),
        };
        let restitution = |required: bool| -> Result<Option<f64>, FieldError> {
            match self.restitution {
                Some(e) => {
                    if !(e > 0.0 && e <= 1.0) {
                        return Err(FieldError::new(
                            "restitution",
                            format!("must lie in (0, 1], got {e}"),
                        ));
                    }
                    Ok(Some(e))
                }
                None if required => Err(FieldError::new(
                    "restitution",
                    "is required (a coefficient in (0, 1])",
                )),
                None => Ok(None),
            }
        };
        let normal = match self.law {
            LawKind::Linear => {
                not_for("youngs_modulus", self.youngs_modulus, "linear")?;
                not_for("poisson_ratio", self.poisson_ratio, "linear")?;
                let kn = self.normal_stiffness.ok_or_else(|| {
                    FieldError::new("normal_stiffness", "is required by the linear law (N/m)")
                })?;
                positive("normal_stiffness", kn)?;
                let ratio = self.tangential_stiffness_ratio.unwrap_or(2.0 / 7.0);
                positive("tangential_stiffness_ratio", ratio)?;
                let damping = match (restitution(false)?, self.normal_damping_rate) {
                    (Some(_), Some(_)) => {
                        return Err(FieldError::new(
                            "normal_damping_rate",
                            "give either restitution or normal_damping_rate, not both",
                        ));
                    }
                    (Some(e), None) => LinearDamping::Restitution {
                        zeta: damping_ratio(e),
                    },
                    (None, Some(g)) => {
                        non_negative("normal_damping_rate", g)?;
                        LinearDamping::MassProportional { gamma_n: g }
                    }
                    (None, None) => {
                        return Err(FieldError::new(
                            "restitution",
                            "is required (or normal_damping_rate, 1/s)",
                        ));
                    }
                };
                NormalModel::Linear(Linear {
                    kn,
                    kt: ratio * kn,
                    damping,
                })
            }
            LawKind::Hertz => {
                not_for("normal_stiffness", self.normal_stiffness, "hertz")?;
                not_for("normal_damping_rate", self.normal_damping_rate, "hertz")?;
                not_for(
                    "tangential_stiffness_ratio",
                    self.tangential_stiffness_ratio,
                    "hertz (the Mindlin stiffness follows from poisson_ratio)",
                )?;
                let e = self.youngs_modulus.ok_or_else(|| {
                    FieldError::new("youngs_modulus", "is required by the hertz law (Pa)")
                })?;
                positive("youngs_modulus", e)?;
                let nu = self.poisson_ratio.ok_or_else(|| {
                    FieldError::new("poisson_ratio", "is required by the hertz law")
                })?;
                in_range("poisson_ratio", nu, 0.0, 0.49)?;
                let rest = restitution(true)?.unwrap_or(1.0);
                NormalModel::Hertz(Hertz::from_material(e, nu, rest))
            }
        };
        non_negative("friction", self.friction)?;
        non_negative("tangential_damping", self.tangential_damping)?;
        non_negative("rolling_friction", self.rolling_friction)?;
        let eta = self.rolling_damping.unwrap_or(0.3);
        in_range("rolling_damping", eta, 0.0, 1.0)?;
        Ok(ContactModel {
            normal,
            friction: self.friction,
            tangential_damping: self.tangential_damping,
            rolling: (self.rolling_friction > 0.0).then_some(Rolling {
                mu_r: self.rolling_friction,
                eta_r: eta,
            }),
        })
    }
}

impl SceneConfig {
    /// How many disks the scene holds, estimated without generating the packing (from above:
    /// the generator's rows times its disks per row); a packing loaded from a file counts 0.
    pub fn estimated_disks(&self) -> f64 {
        self.particles.len() as f64
            + self
                .packing
                .as_ref()
                .and_then(PackingConfig::estimated_disks)
                .unwrap_or(0.0)
    }
}

impl PackingConfig {
    /// How many disks this packing generates, estimated from above without generating it;
    /// `None` for a packing loaded from a file or one that does not validate.
    pub fn estimated_disks(&self) -> Option<f64> {
        if self.file.is_some() {
            return None;
        }
        let spec = self.layer_spec().ok()?;
        let r = spec.radius.max();
        let pitch = 2.0 * r;
        let per_row = ((spec.x1 - spec.x0) / pitch).floor().max(1.0);
        let rows = match spec.count {
            crate::packing::LayerCount::Layers(n) => n as f64,
            // Hexagonal rows rise by sqrt(3) r, random ones by at least the pitch.
            crate::packing::LayerCount::Height(h) => (h / (3f64.sqrt() * r)).ceil() + 1.0,
        };
        Some(per_row * rows)
    }

    fn layer_spec(&self) -> Result<LayerSpec, FieldError> {
        let kind = self.kind.ok_or_else(|| {
            FieldError::new(
                "kind",
                "is required: \"hexagonal\" or \"random\" (or give file)",
            )
        })?;
        let (x0, x1) = match (self.region, self.width) {
            (Some(_), Some(_)) => {
                return Err(FieldError::new(
                    "width",
                    "give either region or width, not both",
                ));
            }
            (Some([a, b]), None) => (a, b),
            (None, Some(w)) => (0.0, w),
            (None, None) => {
                return Err(FieldError::new("region", "is required (or width), m"));
            }
        };
        if !(x1 > x0 && x0.is_finite() && x1.is_finite()) {
            return Err(FieldError::new(
                "region",
                format!("must be [left, right] with left < right, got [{x0}, {x1}]"),
            ));
        }
        let count = match (self.layers, self.height) {
            (Some(_), Some(_)) => {
                return Err(FieldError::new(
                    "height",
                    "give either layers or height, not both",
                ));
            }
            (Some(0), None) => return Err(FieldError::new("layers", "must be at least 1")),
            (Some(n), None) => LayerCount::Layers(n),
            (None, Some(h)) => {
                positive("height", h)?;
                LayerCount::Height(h)
            }
            (None, None) => return Err(FieldError::new("layers", "is required (or height)")),
        };
        let radius = match (kind, self.radius, self.radius_range) {
            (_, Some(_), Some(_)) => {
                return Err(FieldError::new(
                    "radius_range",
                    "give either radius or radius_range, not both",
                ));
            }
            (_, Some(r), None) => {
                positive("radius", r)?;
                RadiusSpec::Mono(r)
            }
            (PackingKind::Random, None, Some([a, b])) => {
                positive("radius_range", a)?;
                if !(b >= a && b.is_finite()) {
                    return Err(FieldError::new(
                        "radius_range",
                        format!("must be [min, max] with min <= max, got [{a}, {b}]"),
                    ));
                }
                RadiusSpec::Uniform(a, b)
            }
            (PackingKind::Hexagonal, None, Some(_)) => {
                return Err(FieldError::new(
                    "radius_range",
                    "a hexagonal packing is monodisperse: give radius",
                ));
            }
            (_, None, None) => return Err(FieldError::new("radius", "is required, m")),
        };
        let density = self
            .density
            .ok_or_else(|| FieldError::new("density", "is required, kg/m^3"))?;
        positive("density", density)?;
        if !self.floor.is_finite() {
            return Err(FieldError::new("floor", "must be finite"));
        }
        Ok(LayerSpec {
            kind,
            seed: self.seed,
            x0,
            x1,
            floor: self.floor,
            count,
            radius,
            density,
        })
    }
}

impl SceneConfig {
    /// Check every value that can be checked without building the scene.
    pub fn validate(&self) -> Result<(), FieldError> {
        positive("depth", self.depth)?;
        for (k, g) in self.gravity.iter().enumerate() {
            if !g.is_finite() {
                return Err(FieldError::new(format!("gravity[{k}]"), "must be finite"));
            }
        }
        if let Some(d) = self.duration {
            non_negative("duration", d)?;
        }
        if let Some(dt) = self.dt {
            positive("dt", dt)?;
        }
        if let Some(s) = self.skin {
            positive("skin", s)?;
        }
        if !(1..=MAX_THREADS).contains(&self.threads) {
            return Err(FieldError::new(
                "threads",
                format!(
                    "must be a whole number from 1 to {MAX_THREADS}, got {}",
                    self.threads
                ),
            ));
        }
        if self.thread_grain == Some(0) {
            return Err(FieldError::new(
                "thread_grain",
                "must be a whole number of disks per thread, at least 1, got 0",
            ));
        }
        self.contact.model().map_err(|e| e.within("contact"))?;
        for (k, p) in self.particles.iter().enumerate() {
            let f = |name: &str| format!("particles[{k}].{name}");
            for (name, v) in [
                ("x", p.x),
                ("y", p.y),
                ("vx", p.vx),
                ("vy", p.vy),
                ("omega", p.omega),
            ] {
                if !v.is_finite() {
                    return Err(FieldError::new(f(name), format!("must be finite, got {v}")));
                }
            }
            positive(&f("radius"), p.radius)?;
            positive(&f("density"), p.density)?;
        }
        for (k, w) in self.walls.iter().enumerate() {
            if w.from.iter().chain(&w.to).any(|v| !v.is_finite()) {
                return Err(FieldError::new(
                    format!("walls[{k}]"),
                    "end points must be finite",
                ));
            }
            if w.from == w.to {
                return Err(FieldError::new(
                    format!("walls[{k}].to"),
                    "equals `from`: a wall needs two distinct end points",
                ));
            }
            if let Some(mu) = w.friction {
                non_negative(&format!("walls[{k}].friction"), mu)?;
            }
        }
        if let Some(p) = &self.packing {
            if p.file.is_none() {
                p.layer_spec().map_err(|e| e.within("packing"))?;
            }
        } else if self.particles.is_empty() {
            return Err(FieldError::new(
                "particles",
                "the scene has no disks: give [[particles]] or [packing]",
            ));
        }
        check_overlaps(&self.particles, "particles")
    }

    /// The contact model.
    pub fn model(&self) -> Result<ContactModel, FieldError> {
        self.contact.model().map_err(|e| e.within("contact"))
    }

    /// All disks of the scene: `particles`, then the packing (generated and settled, or loaded
    /// from `packing.file`, relative to `base`).
    pub fn disks(&self, base: &Path) -> Result<Vec<DiskInit>, FieldError> {
        let mut disks: Vec<DiskInit> = self.particles.clone();
        if let Some(p) = &self.packing {
            let layer = if let Some(file) = &p.file {
                let path = base.join(file);
                let loaded =
                    Packing::load(&path).map_err(|e| FieldError::new("packing.file", e))?;
                if (loaded.depth - self.depth).abs() > 1e-12 * self.depth {
                    return Err(FieldError::new(
                        "packing.file",
                        format!(
                            "{} was made with depth {} m, the scene has depth {} m",
                            path.display(),
                            loaded.depth,
                            self.depth
                        ),
                    ));
                }
                loaded.disks
            } else {
                let spec = p.layer_spec().map_err(|e| e.within("packing"))?;
                let placed = packing::generate(&spec);
                if packing::PROGRESS.load(std::sync::atomic::Ordering::Relaxed) {
                    eprintln!("dem: placed {} disks", placed.len());
                }
                if p.settle.unwrap_or(true) {
                    let settle = SettleSpec {
                        kinetic_energy_per_disk: p.kinetic_energy_per_disk,
                        max_time: p.max_settle_time,
                        dt: None,
                    };
                    let model = self.model()?;
                    let cache = settle_cache::location();
                    settle_cache::settle(
                        &placed,
                        &spec,
                        self.depth,
                        self.gravity,
                        model,
                        &settle,
                        cache.as_deref(),
                    )
                    .map_err(|e| FieldError::new("packing", e))?
                    .0
                } else {
                    placed
                }
            };
            if let Some(save) = &p.save {
                let path = base.join(save);
                Packing {
                    depth: self.depth,
                    disks: layer.clone(),
                }
                .save(&path)
                .map_err(|e| FieldError::new("packing.save", e))?;
            }
            disks.extend(layer);
        }
        check_overlaps(&disks, "particles")?;
        Ok(disks)
    }

    /// Build the simulation (files relative to `base`) and return it with its step: `dt`, or the
    /// default. Refuses a step above the stability limit, with the numbers.
    pub fn build(&self, base: &Path) -> Result<(Simulation, f64), FieldError> {
        self.validate()?;
        let disks = self.disks(base)?;
        let model = self.model()?;
        let mean_d = 2.0 * disks.iter().map(|d| d.radius).sum::<f64>() / disks.len().max(1) as f64;
        let skin = self.skin.unwrap_or(0.1 * mean_d);
        let walls: Vec<_> = self.walls.iter().map(|w| (w.from, w.to)).collect();
        let mut sim = Simulation::new(&disks, self.depth, self.gravity, model, &walls, skin);
        for (k, w) in self.walls.iter().enumerate() {
            if let Some(mu) = w.friction {
                sim.set_wall_friction(k, mu);
            }
        }
        sim.set_threads(self.threads)
            .map_err(|e| FieldError::new("threads", e))?;
        if let Some(g) = self.thread_grain {
            sim.set_grain(g);
        }
        let dt = check_step(&sim, self.dt, "dt")?;
        Ok((sim, dt))
    }
}

/// The step to use: `dt` if given and stable, else the default; `field` names it in errors.
pub fn check_step(sim: &Simulation, dt: Option<f64>, field: &str) -> Result<f64, FieldError> {
    let lim = sim.step_limits();
    match dt {
        None => Ok(lim.default_step),
        Some(dt) if dt <= lim.max_step => Ok(dt),
        Some(dt) => Err(FieldError::new(
            field,
            format!(
                "{dt:e} s is above the stability limit {:e} s = {} x 2/omega_max, omega_max = \
                 {:e} rad/s for the stiffest contact of the lightest pair (m_eff = {:e} kg); the \
                 shortest contact lasts {:e} s. Use dt <= {:e} s, or leave dt out for {:e} s",
                lim.max_step,
                crate::integrator::SAFETY,
                lim.omega_max,
                lim.m_eff,
                lim.contact_duration,
                lim.max_step,
                lim.default_step
            ),
        )),
    }
}

/// Refuse disks that overlap by more than [`OVERLAP_TOLERANCE`] of the smaller radius; `what`
/// names the list in the error (`particles[3]`).
pub fn check_overlaps(disks: &[DiskInit], what: &str) -> Result<(), FieldError> {
    if disks.len() < 2 {
        return Ok(());
    }
    let rmax = disks.iter().map(|d| d.radius).fold(0.0, f64::max);
    let cell = 2.0 * rmax;
    let mut keyed: Vec<(i64, i64, usize)> = disks
        .iter()
        .enumerate()
        .map(|(k, d)| ((d.x / cell).floor() as i64, (d.y / cell).floor() as i64, k))
        .collect();
    keyed.sort_unstable();
    let find = |cx: i64, cy: i64| {
        let lo = keyed.partition_point(|&(x, y, _)| (x, y) < (cx, cy));
        let hi = keyed.partition_point(|&(x, y, _)| (x, y) <= (cx, cy));
        &keyed[lo..hi]
    };
    for &(cx, cy, a) in &keyed {
        for ox in -1..=1 {
            for oy in -1..=1 {
                for &(_, _, b) in find(cx + ox, cy + oy) {
                    if b <= a {
                        continue;
                    }
                    let (p, q) = (&disks[a], &disks[b]);
                    let overlap = p.radius + q.radius - (p.x - q.x).hypot(p.y - q.y);
                    let tol = OVERLAP_TOLERANCE * p.radius.min(q.radius);
                    if overlap > tol {
                        return Err(FieldError::new(
                            format!("{what}[{b}]"),
                            format!(
                                "overlaps {what}[{a}] by {overlap:e} m, more than the tolerance \
                                 {tol:e} m ({} of the smaller radius); move them apart",
                                OVERLAP_TOLERANCE
                            ),
                        ));
                    }
                }
            }
        }
    }
    Ok(())
}
