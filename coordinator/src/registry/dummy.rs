//! The solver dummies' entries: a rigid plate on a spring (`dummy-beam`) and a lumped mass on a
//! contact spring (`dummy-layer`), a two-mass oscillator with a closed form, both set by
//! `[dummy]`. They run in this program (`coordinator participant --kind NAME`).

use std::fmt::Write;
use std::path::PathBuf;

use interface::Participant;
use interface::dummy::{DummyBeam, DummyLayer, Fault, FaultOutcome};
use interface::scene::{FieldError, SceneError, positive};
use serde::Deserialize;

use super::{Entry, Facts, Launch, Role};
use crate::scene::Scene;

/// `[dummy]`: parameters of the solver dummies (a two-mass oscillator with a closed form).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DummyConfig {
    /// Mass of the rigid plate standing in for the beam, kg.
    pub plate_mass: f64,
    /// Spring supporting the plate, N/m.
    pub plate_stiffness: f64,
    /// Width of the plate, m.
    #[serde(default = "one")]
    pub width: f64,
    /// Interface vertices.
    #[serde(default = "five")]
    pub vertices: usize,
    /// Mass of the lumped layer, kg.
    pub layer_mass: f64,
    /// Contact spring between layer and plate, N/m.
    pub contact_stiffness: f64,
    /// Gravity on the layer, m/s^2 (negative is down).
    #[serde(default)]
    pub gravity: f64,
    /// Initial height of the layer relative to the plate at rest, m (negative: pressed in).
    #[serde(default)]
    pub height: f64,
    /// Initial displacement of the plate from its unloaded rest position, m (default 0).
    #[serde(default)]
    pub plate_height: f64,
    /// Whether the contact spring also pulls (the layer glued to the plate): a linear system at
    /// any amplitude, for measuring a scheme's growth per step against the linear analysis.
    #[serde(default)]
    pub bonded: bool,
    /// The plate's integrator: absent, the trapezoidal rule (no numerical damping); a value in
    /// [0, 1], generalized-alpha at that spectral radius at infinite step, as `beam.rho_inf`.
    #[serde(default)]
    pub rho_inf: Option<f64>,
    /// Damping ratio of the contact dashpot, `c = 2 zeta sqrt(kc m)` (default 0: elastic).
    #[serde(default)]
    pub contact_damping_ratio: f64,
    /// A failure planted in one dummy (`[dummy.fault]`), for testing how a run stops.
    #[serde(default)]
    pub fault: Option<FaultConfig>,
    /// A stall planted in the plate (`[dummy.stall]`), for testing a kill in that phase.
    #[serde(default)]
    pub stall: Option<StallConfig>,
    /// Whether the dummies' processes take routed inputs (their handshake's routes
    /// capability); `false` stands in for an outside participant that cannot route.
    #[serde(default = "yes")]
    pub routes: bool,
}

fn yes() -> bool {
    true
}

/// `[dummy.fault]`: from simulated time `at` on, the dummy `in` fails its steps with `outcome`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultConfig {
    /// Which dummy fails: `"beam"` or `"layer"`.
    #[serde(rename = "in")]
    pub side: FaultySide,
    /// Simulated time, s: the first step whose window reaches past it fails.
    pub at: f64,
    /// `"error"` or `"discard"`.
    pub outcome: FaultOutcome,
    /// Only steps longer than this fail, s (default: every step from `at`).
    #[serde(default)]
    pub longer_than: Option<f64>,
}

/// `[dummy.stall]`: the plate's first call of `during` (`"initialize"`, `"frame"`, `"save"`,
/// `"terminate"`) sleeps `seconds` first.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StallConfig {
    /// The call.
    pub during: interface::dummy::StallPhase,
    /// How long, s (0 to 3600).
    pub seconds: f64,
}

/// The dummy a [`FaultConfig`] is planted in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FaultySide {
    /// The plate (`dummy-beam`).
    Beam,
    /// The lumped layer (`dummy-layer`).
    Layer,
}

fn one() -> f64 {
    1.0
}
fn five() -> usize {
    5
}

impl DummyConfig {
    /// The scene's `[dummy]`, validated.
    pub fn from_scene(scene: &Scene) -> Result<DummyConfig, SceneError> {
        let table = scene.table.get("dummy").cloned().ok_or_else(|| {
            SceneError::field(
                &scene.source,
                FieldError::new("dummy", "the dummy participants need a [dummy] table"),
            )
        })?;
        let c: DummyConfig = interface::scene::from_value(&scene.source, "dummy", table)?;
        let check = || -> Result<(), FieldError> {
            positive("dummy.plate_mass", c.plate_mass)?;
            positive("dummy.plate_stiffness", c.plate_stiffness)?;
            positive("dummy.width", c.width)?;
            positive("dummy.layer_mass", c.layer_mass)?;
            positive("dummy.contact_stiffness", c.contact_stiffness)?;
            for (key, v) in [
                ("dummy.gravity", c.gravity),
                ("dummy.height", c.height),
                ("dummy.plate_height", c.plate_height),
            ] {
                if !v.is_finite() {
                    return Err(FieldError::new(key, format!("must be finite, got {v}")));
                }
            }
            if !(c.contact_damping_ratio.is_finite() && c.contact_damping_ratio >= 0.0) {
                return Err(FieldError::new(
                    "dummy.contact_damping_ratio",
                    format!("must be >= 0 and finite, got {}", c.contact_damping_ratio),
                ));
            }
            if let Some(rho) = c.rho_inf
                && !(0.0..=1.0).contains(&rho)
            {
                return Err(FieldError::new(
                    "dummy.rho_inf",
                    format!("must lie in [0, 1], got {rho}"),
                ));
            }
            if c.vertices < 2 {
                return Err(FieldError::new("dummy.vertices", "must be at least 2"));
            }
            if let Some(l) = c.fault.as_ref().and_then(|f| f.longer_than) {
                positive("dummy.fault.longer_than", l)?;
            }
            if let Some(f) = &c.fault
                && !(f.at.is_finite() && f.at >= 0.0)
            {
                return Err(FieldError::new(
                    "dummy.fault.at",
                    format!("must be a time >= 0, got {}", f.at),
                ));
            }
            if let Some(s) = &c.stall
                && !(0.0..=3600.0).contains(&s.seconds)
            {
                return Err(FieldError::new(
                    "dummy.stall.seconds",
                    format!("must lie in [0, 3600] s, got {}", s.seconds),
                ));
            }
            Ok(())
        };
        check().map_err(|e| SceneError::field(&scene.source, e))?;
        Ok(c)
    }

    /// The fault planted in the dummy of `side`, if any.
    fn fault_in(&self, side: FaultySide) -> Option<Fault> {
        let f = self.fault.as_ref().filter(|f| f.side == side)?;
        Some(Fault {
            at: f.at,
            outcome: f.outcome,
            longer_than: f.longer_than,
        })
    }
}

/// `dummy-beam`: the plate.
pub const BEAM: Entry = Entry {
    name: "dummy-beam",
    role: Role::Beam,
    about: "a rigid plate on a spring, set by [dummy] (with dummy-layer: a two-mass oscillator)",
    launch: Launch::Coordinator,
    source_id: interface::SOURCE_ID,
    build: build_beam,
    validate: |scene| build_beam(scene, None).map(|_| ()),
    facts: |scene| {
        let c = DummyConfig::from_scene(scene).ok();
        Facts {
            mass: c.as_ref().map(|c| c.plate_mass),
            // The trapezoidal rule delivers the held force's impulse; generalized-alpha takes it
            // at its 1 - alpha_f point, as fem-solver's does.
            force_lag: c.map(|c| {
                c.rho_inf.map_or(0.0, |rho_inf| {
                    fem_solver::TimeScheme::GeneralizedAlpha { rho_inf }.force_lag()
                })
            }),
            ..Facts::default()
        }
    },
    describe: |scene| describe(scene, Role::Beam),
    mass_loaded_hz: None,
    usable: None,
};

/// `dummy-layer`: the lumped layer.
pub const LAYER: Entry = Entry {
    name: "dummy-layer",
    role: Role::Dem,
    about: "a lumped mass on a contact spring over the plate, set by [dummy]",
    launch: Launch::Coordinator,
    source_id: interface::SOURCE_ID,
    build: build_layer,
    validate: |scene| build_layer(scene, None).map(|_| ()),
    facts: |scene| Facts {
        gravity: DummyConfig::from_scene(scene).ok().map(|c| c.gravity.abs()),
        substeps: substeps(scene).ok(),
        ..Facts::default()
    },
    describe: |scene| describe(scene, Role::Dem),
    mass_loaded_hz: None,
    usable: None,
};

fn build_beam(scene: &Scene, _out: Option<PathBuf>) -> Result<Box<dyn Participant>, SceneError> {
    let c = DummyConfig::from_scene(scene)?;
    let mut beam = DummyBeam::new(c.plate_mass, c.plate_stiffness, c.width, c.vertices);
    beam.start_at(c.plate_height);
    beam.rho_inf = c.rho_inf;
    beam.fault = c.fault_in(FaultySide::Beam);
    beam.stall = c.stall.as_ref().map(|s| interface::dummy::Stall {
        during: s.during,
        seconds: s.seconds,
    });
    Ok(Box::new(beam))
}

fn build_layer(scene: &Scene, _out: Option<PathBuf>) -> Result<Box<dyn Participant>, SceneError> {
    let c = DummyConfig::from_scene(scene)?;
    let mut layer = DummyLayer::new(
        c.layer_mass,
        c.contact_stiffness,
        c.gravity,
        substeps(scene)?,
        c.height,
    );
    layer.bonded = c.bonded;
    layer.damping = 2.0 * c.contact_damping_ratio * (c.contact_stiffness * c.layer_mass).sqrt();
    layer.fault = c.fault_in(FaultySide::Layer);
    Ok(Box::new(layer))
}

/// The layer's `[dem] substeps` (default 1).
fn substeps(scene: &Scene) -> Result<usize, SceneError> {
    match scene.table.get("dem").and_then(|d| d.get("substeps")) {
        None => Ok(1),
        Some(v) => interface::scene::count("dem.substeps", v)
            .map_err(|e| SceneError::field(&scene.source, e)),
    }
}

/// The oscillator's two frequencies, printed once: by the plate, or by the layer on another beam.
fn describe(scene: &Scene, role: Role) -> Result<Facts, SceneError> {
    let c = DummyConfig::from_scene(scene)?;
    let mut facts = Facts::default();
    if role == Role::Dem {
        facts.mass = Some(c.layer_mass);
    }
    if role == Role::Beam || scene.solver(Role::Beam) != BEAM.name {
        let (f1, f2) = two_mass_frequencies(
            c.plate_mass,
            c.plate_stiffness,
            c.layer_mass,
            c.contact_stiffness,
        );
        let mut line = String::new();
        let _ = write!(
            line,
            "dummy oscillator: frequencies {f1:.4} Hz and {f2:.4} Hz"
        );
        facts.lines.push(line);
    }
    Ok(facts)
}

/// Undamped frequencies (Hz) of a mass `m` on a contact spring `kc` on a mass `big_m` on a
/// spring `k`: the roots of `(k + kc - M w^2)(kc - m w^2) = kc^2`.
pub fn two_mass_frequencies(big_m: f64, k: f64, m: f64, kc: f64) -> (f64, f64) {
    // M m w^4 - (M kc + m (k + kc)) w^2 + k kc = 0
    let a = big_m * m;
    let b = -(big_m * kc + m * (k + kc));
    let c = k * kc;
    let disc = (b * b - 4.0 * a * c).sqrt();
    let w2 = [(-b - disc) / (2.0 * a), (-b + disc) / (2.0 * a)];
    let f = |w2: f64| w2.sqrt() / (2.0 * std::f64::consts::PI);
    (f(w2[0]), f(w2[1]))
}
