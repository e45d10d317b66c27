//! The `[beam]` table as the modal beam reads it.
//!
//! The same table as fem-solver's, so a scene runs with nothing but `solver` changed: fem-solver's
//! time scheme (`scheme` = `generalized-alpha` or `newmark`, with `rho_inf`) sets how each mode
//! is stepped unless the table has the modal beam's own `integration`; `mass` is accepted and
//! ignored; `elements` sets the sampling grid of the surface. Any other unknown key is refused.

use interface::scene::{FieldError, SceneError, in_range, non_negative, positive};
use serde::Deserialize;

use crate::ends::End;
use crate::loads::LoadConfig;

/// Default number of modes: enough for the gleb scenes' first frequencies to converge (the
/// 20th clamped-clamped mode of the reference strip is above 100 kHz).
pub const DEFAULT_MODES: usize = 20;
/// Largest number of modes.
pub const MAX_MODES: usize = 500;
/// Largest `vertices x modes` (each of the two sampled tables: 160 MB).
pub const MAX_SAMPLED_VALUES: usize = 20_000_000;
/// Default interface samples per element, as fem-solver's.
pub const DEFAULT_SAMPLES_PER_ELEMENT: usize = 2;

/// Rayleigh damping `C = alpha M + beta K`, as fem-solver's `[beam.damping]`: modal damping
/// coefficient `alpha + beta omega^2`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rayleigh {
    /// Mass-proportional coefficient, 1/s.
    #[serde(default)]
    pub alpha: f64,
    /// Stiffness-proportional coefficient, s.
    #[serde(default)]
    pub beta: f64,
}

/// How each mode is advanced over a step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Integration {
    /// The exact solution for the held interface force and linear scene loads.
    #[default]
    Exact,
    /// Generalized-alpha (Chung-Hulbert) per mode, spectral radius `rho_inf` at infinite
    /// frequency: second order, no longer exact, but it damps the response to the one-step-lagged
    /// force of a staggered exchange with a heavy layer, which the exact step does not
    /// (docs/modal-beam.md, "Coupled stability").
    GeneralizedAlpha {
        /// Spectral radius at infinite frequency, in [0, 1] (1: the trapezoidal rule).
        rho_inf: f64,
    },
}

impl Integration {
    /// How much later than its middle the integration takes the force held over a step, in
    /// steps (fem-solver's `Scheme::force_lag`): `1/2 - alpha_f` for generalized-alpha, none
    /// for the exact step.
    pub fn force_lag(&self) -> f64 {
        match *self {
            Integration::Exact => 0.0,
            Integration::GeneralizedAlpha { rho_inf } => 0.5 - rho_inf / (rho_inf + 1.0),
        }
    }
}

/// Every key of `[beam]` the modal beam accepts.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModalBeamConfig {
    /// Which beam solver runs the scene (read by the coordinator; accepted here).
    #[serde(default)]
    pub solver: Option<String>,
    /// Length, m.
    pub length: f64,
    /// Section width (out of plane), m.
    pub width: f64,
    /// Section thickness (in plane), m.
    pub thickness: f64,
    /// Young's modulus, Pa.
    pub youngs_modulus: f64,
    /// Density, kg/m^3.
    pub density: f64,
    /// Sampling grid: the surface has `elements * samples_per_element + 1` stations.
    pub elements: usize,
    /// End conditions, left and right.
    pub ends: [End; 2],
    /// Uniform non-structural mass per length, kg/m (added to `rho A`).
    #[serde(default)]
    pub added_mass_per_length: f64,
    /// World position of the left end of the centreline, m.
    #[serde(default)]
    pub origin: [f64; 2],
    /// Rayleigh damping, applied exactly per mode.
    #[serde(default)]
    pub damping: Option<Rayleigh>,
    /// Scene loads.
    #[serde(default)]
    pub loads: Vec<LoadConfig>,
    /// Interface samples per element.
    #[serde(default = "default_samples")]
    pub samples_per_element: usize,
    /// Positions (m from the left end) observed as `w_at_<x>` besides midspan.
    #[serde(default)]
    pub probes: Vec<f64>,
    /// Number of modes (rigid-body modes included).
    #[serde(default = "default_modes")]
    pub modes: usize,
    /// Modal damping ratio of every elastic mode, added to the Rayleigh damping.
    #[serde(default)]
    pub damping_ratio: f64,
    /// How each mode is stepped (default exact).
    #[serde(default)]
    pub integration: Integration,
    /// fem-solver's mass matrix (`"consistent"`/`"lumped"`): ignored, the modes use the
    /// continuous mass.
    #[serde(default)]
    pub mass: Option<String>,
    /// fem-solver's time scheme: without `integration`, `generalized-alpha` and `newmark` set it
    /// (see [`ModalBeamConfig::from_scene_table`]); `central-difference` is ignored.
    #[serde(default)]
    pub scheme: Option<String>,
    /// fem-solver's generalized-alpha spectral radius (see `scheme`).
    #[serde(default)]
    pub rho_inf: Option<f64>,
    /// Whether `integration` was taken from fem-solver's `scheme` and `rho_inf`.
    #[serde(skip)]
    pub scheme_followed: bool,
}

/// fem-solver's default spectral radius of generalized-alpha, taken when a scene names the
/// scheme without `rho_inf`.
const FEM_DEFAULT_RHO_INF: f64 = 0.8;

fn default_samples() -> usize {
    DEFAULT_SAMPLES_PER_ELEMENT
}

fn default_modes() -> usize {
    DEFAULT_MODES
}

impl ModalBeamConfig {
    /// Read `[beam]` of a resolved scene; `source` names the scene in errors, which name the
    /// field as `beam.<key>`.
    pub fn from_scene_table(source: &str, scene: &toml::Table) -> Result<Self, SceneError> {
        let beam = scene.get("beam").cloned().ok_or_else(|| {
            SceneError::field(source, FieldError::new("beam", "missing table [beam]"))
        })?;
        if beam.get("prescribed").is_some() {
            return Err(SceneError::field(
                source,
                FieldError::new(
                    "beam.prescribed",
                    "modal-beam supports the strip at its ends only (its modes are those of \
                     `ends`); displacements held along the span need fem-solver",
                ),
            ));
        }
        let own_integration = beam.get("integration").is_some();
        let mut config: ModalBeamConfig = interface::scene::from_value(source, "beam", beam)?;
        config
            .validate()
            .map_err(|e| SceneError::field(source, e.within("beam")))?;
        // A scene written for fem-solver keeps its time scheme: generalized-alpha per mode with
        // the same rho_inf, Newmark as its special case rho_inf = 1 (the trapezoidal rule). So
        // `[beam] solver = "modal-beam"` is the only change a gleb scene needs. An explicit
        // `integration` wins.
        if !own_integration {
            match config.scheme.as_deref() {
                Some("generalized-alpha") => {
                    config.integration = Integration::GeneralizedAlpha {
                        rho_inf: config.rho_inf.unwrap_or(FEM_DEFAULT_RHO_INF),
                    }
                }
                Some("newmark") => {
                    config.integration = Integration::GeneralizedAlpha { rho_inf: 1.0 }
                }
                _ => {}
            }
        }
        config.scheme_followed = !own_integration
            && matches!(
                config.scheme.as_deref(),
                Some("generalized-alpha" | "newmark")
            );
        Ok(config)
    }

    /// Mass per length, kg/m.
    pub fn mass_per_length(&self) -> f64 {
        self.density * self.width * self.thickness + self.added_mass_per_length
    }

    /// Bending stiffness `E b h^3 / 12`, N m^2.
    pub fn bending_stiffness(&self) -> f64 {
        self.youngs_modulus * self.width * self.thickness.powi(3) / 12.0
    }

    /// The keys present that set only fem-solver's numerics and are ignored here, with why.
    pub fn ignored_keys(&self) -> Vec<(&'static str, &'static str)> {
        let mut out = Vec::new();
        if self.scheme.is_some() && !self.scheme_followed {
            out.push((
                "scheme",
                "the modal beam's own `integration` sets how each mode is stepped",
            ));
        }
        if self.rho_inf.is_some() && !self.scheme_followed {
            out.push((
                "rho_inf",
                "the modal beam's own `integration` sets how each mode is stepped",
            ));
        }
        if self.mass.is_some() {
            out.push(("mass", "the modes are those of the continuous mass"));
        }
        out
    }

    /// Check the values; paths relative to `[beam]`.
    pub fn validate(&self) -> Result<(), FieldError> {
        positive("length", self.length)?;
        positive("width", self.width)?;
        positive("thickness", self.thickness)?;
        positive("youngs_modulus", self.youngs_modulus)?;
        positive("density", self.density)?;
        non_negative("added_mass_per_length", self.added_mass_per_length)?;
        if !(1..=1_000_000).contains(&self.elements) {
            return Err(FieldError::new(
                "elements",
                format!("must lie in [1, 1000000], got {}", self.elements),
            ));
        }
        if !(1..=1000).contains(&self.samples_per_element) {
            return Err(FieldError::new(
                "samples_per_element",
                format!("must lie in [1, 1000], got {}", self.samples_per_element),
            ));
        }
        if self.elements.saturating_mul(self.samples_per_element) > 1_000_000 {
            return Err(FieldError::new(
                "samples_per_element",
                format!(
                    "{} elements x {} samples is more than 1000000 interface vertices",
                    self.elements, self.samples_per_element
                ),
            ));
        }
        // Building normalizes each mode by quadrature, O(modes^2) work: 500 modes take about a
        // second.
        if !(1..=MAX_MODES).contains(&self.modes) {
            return Err(FieldError::new(
                "modes",
                format!("must lie in [1, {MAX_MODES}], got {}", self.modes),
            ));
        }
        // The sampled shapes and slopes are two tables of vertices x modes doubles.
        let vertices = self.elements * self.samples_per_element + 1;
        if vertices.saturating_mul(self.modes) > MAX_SAMPLED_VALUES {
            return Err(FieldError::new(
                "modes",
                format!(
                    "{} modes sampled at {vertices} interface vertices is more than \
                     {MAX_SAMPLED_VALUES} values per table; use fewer modes or a coarser \
                     sampling (elements, samples_per_element)",
                    self.modes
                ),
            ));
        }
        for (i, v) in self.origin.iter().enumerate() {
            if !v.is_finite() {
                return Err(FieldError::new(format!("origin[{i}]"), "must be finite"));
            }
        }
        for (i, &x) in self.probes.iter().enumerate() {
            in_range(&format!("probes[{i}]"), x, 0.0, self.length)?;
        }
        non_negative("damping_ratio", self.damping_ratio)?;
        if let Some(d) = self.damping {
            non_negative("damping.alpha", d.alpha)?;
            non_negative("damping.beta", d.beta)?;
        }
        if let Some(m) = &self.mass
            && m != "consistent"
            && m != "lumped"
        {
            return Err(FieldError::new(
                "mass",
                format!("must be \"consistent\" or \"lumped\", got `{m}`"),
            ));
        }
        if let Some(s) = &self.scheme
            && !["newmark", "generalized-alpha", "central-difference"].contains(&s.as_str())
        {
            return Err(FieldError::new(
                "scheme",
                format!(
                    "unknown scheme `{s}`; use newmark, generalized-alpha or central-difference"
                ),
            ));
        }
        if let Some(r) = self.rho_inf {
            in_range("rho_inf", r, 0.0, 1.0)?;
        }
        if let Integration::GeneralizedAlpha { rho_inf } = self.integration {
            in_range("integration.rho_inf", rho_inf, 0.0, 1.0)?;
        }
        for (i, l) in self.loads.iter().enumerate() {
            l.validate(self.length)
                .map_err(|e| e.within(&format!("loads[{i}]")))?;
        }
        Ok(())
    }
}
