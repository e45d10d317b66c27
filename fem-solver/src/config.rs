//! The scene file's `[beam]` and `[analysis]` tables, as serde structs, and their validation.
//! One file on purpose: it is the schema of the beam's scene keys, each struct beside the checks
//! of its fields, the way docs/fem-solver.md lists them.
//!
//! Parsing (types, missing keys, typos) is serde's job, with `deny_unknown_fields` everywhere so
//! a misspelt key is an error instead of a silently ignored default; [`BeamConfig::validate`] then
//! checks what parses but cannot be simulated, naming the field and the reason.

use interface::scene::{FieldError, in_range, non_negative, positive};
use serde::{Deserialize, Serialize};

/// How one end of the beam is supported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Support {
    /// u, w and theta fixed.
    Clamped,
    /// u and w fixed, theta free.
    Pinned,
    /// Nothing fixed.
    Free,
}

/// Which mass matrix to assemble.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MassKind {
    /// The variationally consistent mass (frequency error O(h^4)).
    #[default]
    Consistent,
    /// Diagonal HRZ lumping: half the element mass on each translation, `mu l^3 / 78` on each
    /// rotation (frequency error O(h^2), cheaper explicit steps).
    Lumped,
}

/// Rayleigh damping `C = alpha M + beta K`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RayleighDamping {
    /// Mass-proportional coefficient, 1/s.
    #[serde(default)]
    pub alpha: f64,
    /// Stiffness-proportional coefficient, s.
    #[serde(default)]
    pub beta: f64,
}

/// A scalar multiplier of a load as a function of time (dimensionless).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TimeFunction {
    /// 1 at all times.
    #[default]
    Constant,
    /// Rises linearly from 0 at `start` to 1 at `start + duration`, then stays at 1.
    Ramp {
        /// Rise time, s.
        duration: f64,
        /// Start of the rise, s (default 0).
        #[serde(default)]
        start: f64,
    },
    /// `sin(2 pi frequency t + phase)`.
    Sine {
        /// Frequency, Hz.
        frequency: f64,
        /// Phase, rad (default 0).
        #[serde(default)]
        phase: f64,
    },
    /// A harmonic drive stepped in frequency, for measuring a resonance curve: from `start`,
    /// each of `frequencies` (Hz) in turn for `dwell` s, the whole list once per entry of
    /// `amplitudes` (the multiplier's amplitude; default `[1]`); 0 before `start` and after the
    /// last step. The phase runs on continuously across the steps, so the force never jumps
    /// within a sweep and each step starts from the previous steady state.
    SteppedSine {
        /// When the first step begins, s.
        start: f64,
        /// How long each frequency is held, s.
        dwell: f64,
        /// The frequencies of one sweep, Hz, in order.
        frequencies: Vec<f64>,
        /// One sweep per amplitude, in order.
        #[serde(default = "unit_amplitude")]
        amplitudes: Vec<f64>,
    },
    /// Piecewise-linear through `points = [[t, value], ...]` (t increasing), held constant
    /// beyond the first and last point.
    Table {
        /// `[t (s), value]` pairs.
        points: Vec<[f64; 2]>,
    },
}

fn unit_amplitude() -> Vec<f64> {
    vec![1.0]
}

/// Where a stepped sine is at time `t`: `(step, amplitude, frequency, phase)` with the step's
/// number over all sweeps and the phase of `sin`; `None` before the start or after the end.
pub fn stepped_sine_state(
    start: f64,
    dwell: f64,
    frequencies: &[f64],
    amplitudes: &[f64],
    t: f64,
) -> Option<(usize, f64, f64, f64)> {
    let n = frequencies.len();
    if t < start || n == 0 || dwell <= 0.0 {
        return None;
    }
    let k = ((t - start) / dwell).floor() as usize;
    if k >= n * amplitudes.len() {
        return None;
    }
    // The phase reached at the step's start: the sum over the earlier steps.
    let before: f64 = (0..k).map(|j| frequencies[j % n]).sum::<f64>() * dwell;
    let f = frequencies[k % n];
    let phase = 2.0 * std::f64::consts::PI * (before + f * (t - start - k as f64 * dwell));
    Some((k, amplitudes[k / n], f, phase))
}

impl TimeFunction {
    /// The multiplier at time `t`.
    pub fn value(&self, t: f64) -> f64 {
        match self {
            TimeFunction::Constant => 1.0,
            TimeFunction::Ramp { duration, start } => ((t - start) / duration).clamp(0.0, 1.0),
            TimeFunction::Sine { frequency, phase } => {
                (2.0 * std::f64::consts::PI * frequency * t + phase).sin()
            }
            TimeFunction::SteppedSine {
                start,
                dwell,
                frequencies,
                amplitudes,
            } => stepped_sine_state(*start, *dwell, frequencies, amplitudes, t)
                .map_or(0.0, |(_, a, _, phase)| a * phase.sin()),
            TimeFunction::Table { points } => {
                let (first, last) = (points[0], points[points.len() - 1]);
                if t <= first[0] {
                    return first[1];
                }
                if t >= last[0] {
                    return last[1];
                }
                let k = points.partition_point(|p| p[0] <= t);
                let ([t0, v0], [t1, v1]) = (points[k - 1], points[k]);
                v0 + (v1 - v0) * (t - t0) / (t1 - t0)
            }
        }
    }

    fn validate(&self) -> Result<(), FieldError> {
        match self {
            TimeFunction::Constant => Ok(()),
            TimeFunction::Ramp { duration, start } => {
                positive("duration", *duration)?;
                finite("start", *start)
            }
            TimeFunction::Sine { frequency, phase } => {
                non_negative("frequency", *frequency)?;
                finite("phase", *phase)
            }
            TimeFunction::SteppedSine {
                start,
                dwell,
                frequencies,
                amplitudes,
            } => {
                finite("start", *start)?;
                positive("dwell", *dwell)?;
                if frequencies.is_empty() {
                    return Err(FieldError::new(
                        "frequencies",
                        "needs at least one frequency",
                    ));
                }
                if amplitudes.is_empty() {
                    return Err(FieldError::new(
                        "amplitudes",
                        "needs at least one amplitude",
                    ));
                }
                for (i, f) in frequencies.iter().enumerate() {
                    positive(&format!("frequencies[{i}]"), *f)?;
                }
                for (i, a) in amplitudes.iter().enumerate() {
                    finite(&format!("amplitudes[{i}]"), *a)?;
                }
                Ok(())
            }
            TimeFunction::Table { points } => {
                if points.is_empty() {
                    return Err(FieldError::new(
                        "points",
                        "needs at least one [t, value] pair",
                    ));
                }
                for (i, p) in points.iter().enumerate() {
                    if !p[0].is_finite() || !p[1].is_finite() {
                        return Err(FieldError::new(format!("points[{i}]"), "must be finite"));
                    }
                    if i > 0 && p[0] <= points[i - 1][0] {
                        return Err(FieldError::new(
                            format!("points[{i}]"),
                            format!(
                                "times must increase strictly, got {} after {}",
                                p[0],
                                points[i - 1][0]
                            ),
                        ));
                    }
                }
                Ok(())
            }
        }
    }
}

/// A load from the scene file (`[[beam.loads]]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum LoadConfig {
    /// Concentrated force and moment on the centreline at `x`.
    Point {
        /// Position from the left end, m.
        x: f64,
        /// Axial force, N.
        #[serde(default)]
        fx: f64,
        /// Transverse force, N (+y up).
        #[serde(default)]
        fy: f64,
        /// Moment, N m (counter-clockwise positive).
        #[serde(default)]
        moment: f64,
        /// Time multiplier (default constant).
        #[serde(default)]
        time: TimeFunction,
    },
    /// Uniform load per unit length on `[from, to]` (default the whole beam).
    Distributed {
        /// Axial load, N/m.
        #[serde(default)]
        fx: f64,
        /// Transverse load, N/m (+y up).
        #[serde(default)]
        fy: f64,
        /// Start, m from the left end (default 0).
        #[serde(default)]
        from: Option<f64>,
        /// End, m from the left end (default the length).
        #[serde(default)]
        to: Option<f64>,
        /// Time multiplier (default constant).
        #[serde(default)]
        time: TimeFunction,
    },
}

impl LoadConfig {
    /// The load's time multiplier.
    pub fn time(&self) -> &TimeFunction {
        match self {
            LoadConfig::Point { time, .. } | LoadConfig::Distributed { time, .. } => time,
        }
    }
}

/// Which nodal degree of freedom a prescribed displacement acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Dof {
    /// Axial displacement, m.
    U,
    /// Transverse displacement, m.
    W,
    /// Rotation, rad.
    Theta,
}

impl Dof {
    /// Offset of this DOF within a node's three.
    pub const fn offset(self) -> usize {
        match self {
            Dof::U => 0,
            Dof::W => 1,
            Dof::Theta => 2,
        }
    }
}

/// A displacement held at a node for all time (`[[beam.prescribed]]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrescribedConfig {
    /// Position of the node, m from the left end; must coincide with a node.
    pub x: f64,
    /// Which DOF.
    pub dof: Dof,
    /// The value, m or rad (default 0: an extra support).
    #[serde(default)]
    pub value: f64,
}

/// The `[beam]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeamConfig {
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
    /// Number of elements.
    pub elements: usize,
    /// Supports of the left and right ends.
    pub ends: [Support; 2],
    /// Non-structural mass per unit length, kg/m.
    #[serde(default)]
    pub added_mass_per_length: f64,
    /// World position of the left end of the centreline, m.
    #[serde(default)]
    pub origin: [f64; 2],
    /// Mass matrix: consistent (default) or lumped.
    #[serde(default)]
    pub mass: MassKind,
    /// Rayleigh damping (default none).
    #[serde(default)]
    pub damping: RayleighDamping,
    /// Loads.
    #[serde(default)]
    pub loads: Vec<LoadConfig>,
    /// Prescribed nodal displacements.
    #[serde(default)]
    pub prescribed: Vec<PrescribedConfig>,
}

fn finite(field: &str, v: f64) -> Result<(), FieldError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(FieldError::new(field, format!("must be finite, got {v}")))
    }
}

/// Largest mesh accepted: beyond this the step cost (linear in the elements) stops being useful
/// for a coupled run and a typo (an extra zero) is the likelier cause.
pub const MAX_ELEMENTS: usize = 1_000_000;

/// A uniform rectangular strip's geometry and material: what [`BeamConfig::strip`] needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strip {
    /// Length, m.
    pub length: f64,
    /// Width (out of plane), m.
    pub width: f64,
    /// Thickness, m.
    pub thickness: f64,
    /// Young's modulus, Pa.
    pub youngs_modulus: f64,
    /// Density, kg/m^3.
    pub density: f64,
}

impl Strip {
    /// The aluminium strip of the CalculiX reference data (`tests/data/README.md`, and
    /// [`crate::scenes::REFERENCE_STRIP`]): 0.5 m x 50 mm x 3 mm, E = 70 GPa, 2700 kg/m^3.
    pub const REFERENCE: Strip = Strip {
        length: 0.5,
        width: 0.05,
        thickness: 0.003,
        youngs_modulus: 70e9,
        density: 2700.0,
    };

    /// The steel strip of the modal analysis's mesh sweeps: 0.37 m x 25 mm x 2 mm, E = 200 GPa,
    /// 7850 kg/m^3.
    pub const STEEL: Strip = Strip {
        length: 0.37,
        width: 0.025,
        thickness: 0.002,
        youngs_modulus: 200e9,
        density: 7850.0,
    };
}

impl BeamConfig {
    /// A bare strip on `elements` elements with `ends`: no added mass, consistent mass, no
    /// damping, loads or prescribed displacements, its left end at the origin.
    pub fn strip(strip: Strip, elements: usize, ends: [Support; 2]) -> Self {
        BeamConfig {
            length: strip.length,
            width: strip.width,
            thickness: strip.thickness,
            youngs_modulus: strip.youngs_modulus,
            density: strip.density,
            elements,
            ends,
            added_mass_per_length: 0.0,
            origin: [0.0, 0.0],
            mass: MassKind::Consistent,
            damping: RayleighDamping::default(),
            loads: Vec::new(),
            prescribed: Vec::new(),
        }
    }

    /// Check what serde cannot: positivity, positions on the beam, nodes of prescribed DOFs.
    /// Field paths are relative to the `[beam]` table; [`FieldError::within`] adds `beam.`.
    pub fn validate(&self) -> Result<(), FieldError> {
        positive("length", self.length)?;
        positive("width", self.width)?;
        positive("thickness", self.thickness)?;
        positive("youngs_modulus", self.youngs_modulus)?;
        positive("density", self.density)?;
        if self.elements == 0 || self.elements > MAX_ELEMENTS {
            return Err(FieldError::new(
                "elements",
                format!("must lie in [1, {MAX_ELEMENTS}], got {}", self.elements),
            ));
        }
        non_negative("added_mass_per_length", self.added_mass_per_length)?;
        finite("origin[0]", self.origin[0])?;
        finite("origin[1]", self.origin[1])?;
        non_negative("damping.alpha", self.damping.alpha)?;
        non_negative("damping.beta", self.damping.beta)?;
        let l = self.length;
        for (i, load) in self.loads.iter().enumerate() {
            let at = |e: FieldError| e.within(&format!("loads[{i}]"));
            match load {
                LoadConfig::Point {
                    x, fx, fy, moment, ..
                } => {
                    in_range("x", *x, 0.0, l).map_err(at)?;
                    finite("fx", *fx).map_err(at)?;
                    finite("fy", *fy).map_err(at)?;
                    finite("moment", *moment).map_err(at)?;
                }
                LoadConfig::Distributed {
                    fx, fy, from, to, ..
                } => {
                    finite("fx", *fx).map_err(at)?;
                    finite("fy", *fy).map_err(at)?;
                    let (a, b) = (from.unwrap_or(0.0), to.unwrap_or(l));
                    in_range("from", a, 0.0, l).map_err(at)?;
                    in_range("to", b, 0.0, l).map_err(at)?;
                    if b <= a {
                        return Err(at(FieldError::new(
                            "to",
                            format!("must exceed `from` ({a} m), got {b} m"),
                        )));
                    }
                }
            }
            load.time().validate().map_err(|e| at(e.within("time")))?;
        }
        let mut fixed = self.support_dofs();
        for (i, p) in self.prescribed.iter().enumerate() {
            let at = |e: FieldError| e.within(&format!("prescribed[{i}]"));
            finite("value", p.value).map_err(at)?;
            let node = self.node_at(p.x).map_err(at)?;
            let dof = 3 * node + p.dof.offset();
            if fixed.contains(&dof) {
                return Err(at(FieldError::new(
                    "dof",
                    format!(
                        "{:?} at x = {} m is already fixed (by an end support or an earlier \
                         prescribed entry); remove one of them",
                        p.dof, p.x
                    ),
                )));
            }
            fixed.push(dof);
        }
        Ok(())
    }

    /// Element length, m.
    pub fn element_length(&self) -> f64 {
        self.length / self.elements as f64
    }

    /// Index of the node at `x` (within 1e-9 of an element length), or an error naming the
    /// nearest nodes.
    pub fn node_at(&self, x: f64) -> Result<usize, FieldError> {
        in_range("x", x, 0.0, self.length)?;
        let h = self.element_length();
        let k = (x / h).round();
        if (x - k * h).abs() <= 1e-9 * h {
            Ok(k as usize)
        } else {
            let below = (x / h).floor() * h;
            Err(FieldError::new(
                "x",
                format!(
                    "{x} m is not at a node; nodes are {h} m apart, the nearest are at {below} m \
                     and {} m",
                    below + h
                ),
            ))
        }
    }

    /// Global DOF indices fixed by the end supports.
    pub fn support_dofs(&self) -> Vec<usize> {
        let last = 3 * self.elements;
        let mut dofs = Vec::new();
        for (support, base) in self.ends.iter().zip([0, last]) {
            match support {
                Support::Clamped => dofs.extend([base, base + 1, base + 2]),
                Support::Pinned => dofs.extend([base, base + 1]),
                Support::Free => {}
            }
        }
        dofs
    }
}

/// The kind of `[analysis]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AnalysisKind {
    /// K d = F.
    Static,
    /// K phi = omega^2 M phi.
    Modal,
    /// Time integration.
    Transient,
}

/// The time integrator of a transient analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SchemeName {
    /// Newmark average acceleration (trapezoidal rule): energy-conserving, second order.
    Newmark,
    /// Chung-Hulbert generalized-alpha with spectral radius `rho_inf` at infinite frequency.
    GeneralizedAlpha,
    /// Explicit central differences, below the critical step only.
    CentralDifference,
}

/// How a transient analysis starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StartKind {
    /// At rest, undeformed (except prescribed displacements).
    #[default]
    Rest,
    /// From the static deflection under the loads (at their t = 0 value), which are then removed:
    /// a free vibration.
    Static,
}

/// The `[analysis]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisConfig {
    /// Static, modal or transient.
    pub kind: AnalysisKind,
    /// Positions (m from the left end) reported in the output.
    #[serde(default)]
    pub probes: Vec<f64>,
    /// Modal: number of modes (default 5).
    pub modes: Option<usize>,
    /// Transient: simulated time, s.
    pub duration: Option<f64>,
    /// Transient: time step, s.
    pub dt: Option<f64>,
    /// Transient: integrator (default newmark).
    pub scheme: Option<SchemeName>,
    /// Transient, generalized-alpha: spectral radius at infinite frequency, in [0, 1] (default 0.8).
    pub rho_inf: Option<f64>,
    /// Transient: interval between output samples, s; a multiple of `dt` (default `dt`).
    pub output_interval: Option<f64>,
    /// Transient: rest (default) or static.
    pub start: Option<StartKind>,
}

/// A whole scene file for the `solve` command.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// The beam.
    pub beam: BeamConfig,
    /// What to compute.
    pub analysis: AnalysisConfig,
}

/// A transient analysis with every option resolved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransientSettings {
    /// Simulated time, s.
    pub duration: f64,
    /// Step, s.
    pub dt: f64,
    /// Integrator.
    pub scheme: SchemeName,
    /// Generalized-alpha's rho_inf.
    pub rho_inf: f64,
    /// Steps between output samples.
    pub output_every: usize,
    /// Start condition.
    pub start: StartKind,
}

/// The default `rho_inf` of generalized-alpha: damps the unresolved modes noticeably while
/// keeping the resolved ones practically undamped.
pub const DEFAULT_RHO_INF: f64 = 0.8;

impl AnalysisConfig {
    /// Check the table against `beam` (probe positions) and its kind's required fields.
    /// Field paths are relative to `[analysis]`.
    pub fn validate(&self, beam: &BeamConfig) -> Result<(), FieldError> {
        for (i, &x) in self.probes.iter().enumerate() {
            in_range(&format!("probes[{i}]"), x, 0.0, beam.length)?;
        }
        let misplaced = |name: &str, present: bool, kind: &str| {
            if present {
                Err(FieldError::new(
                    name,
                    format!("only applies to a {kind} analysis"),
                ))
            } else {
                Ok(())
            }
        };
        if self.kind != AnalysisKind::Modal {
            misplaced("modes", self.modes.is_some(), "modal")?;
        }
        if self.kind != AnalysisKind::Transient {
            for (name, present) in [
                ("duration", self.duration.is_some()),
                ("dt", self.dt.is_some()),
                ("scheme", self.scheme.is_some()),
                ("rho_inf", self.rho_inf.is_some()),
                ("output_interval", self.output_interval.is_some()),
                ("start", self.start.is_some()),
            ] {
                misplaced(name, present, "transient")?;
            }
        }
        match self.kind {
            AnalysisKind::Static => Ok(()),
            AnalysisKind::Modal => {
                let n = self.mode_count();
                let dofs = 3 * (beam.elements + 1);
                if n == 0 || n > dofs {
                    return Err(FieldError::new(
                        "modes",
                        format!("must lie in [1, {dofs}] (the beam's DOF count), got {n}"),
                    ));
                }
                Ok(())
            }
            AnalysisKind::Transient => self.transient().map(|_| ()),
        }
    }

    /// Number of modes of a modal analysis.
    pub fn mode_count(&self) -> usize {
        self.modes.unwrap_or(5)
    }

    /// The resolved transient settings, or the field that is missing or wrong.
    pub fn transient(&self) -> Result<TransientSettings, FieldError> {
        let duration = self
            .duration
            .ok_or_else(|| FieldError::new("duration", "required for a transient analysis (s)"))?;
        let dt = self
            .dt
            .ok_or_else(|| FieldError::new("dt", "required for a transient analysis (s)"))?;
        positive("duration", duration)?;
        positive("dt", dt)?;
        if dt > duration {
            return Err(FieldError::new(
                "dt",
                format!("exceeds the duration ({duration} s), got {dt} s"),
            ));
        }
        let scheme = self.scheme.unwrap_or(SchemeName::Newmark);
        if scheme != SchemeName::GeneralizedAlpha && self.rho_inf.is_some() {
            return Err(FieldError::new(
                "rho_inf",
                "only applies to scheme = \"generalized-alpha\"",
            ));
        }
        let rho_inf = self.rho_inf.unwrap_or(DEFAULT_RHO_INF);
        in_range("rho_inf", rho_inf, 0.0, 1.0)?;
        let interval = self.output_interval.unwrap_or(dt);
        positive("output_interval", interval)?;
        let ratio = interval / dt;
        let output_every = ratio.round();
        if output_every < 1.0 || (ratio - output_every).abs() > 1e-6 * ratio {
            return Err(FieldError::new(
                "output_interval",
                format!("must be a whole multiple of dt = {dt} s, got {interval} s"),
            ));
        }
        Ok(TransientSettings {
            duration,
            dt,
            scheme,
            rho_inf,
            output_every: output_every as usize,
            start: self.start.unwrap_or_default(),
        })
    }
}

impl SceneFile {
    /// Validate both tables; errors carry the full dotted path (`beam.x`, `analysis.y`).
    pub fn validate(&self) -> Result<(), FieldError> {
        self.beam.validate().map_err(|e| e.within("beam"))?;
        self.analysis
            .validate(&self.beam)
            .map_err(|e| e.within("analysis"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_functions() {
        assert_eq!(TimeFunction::Constant.value(123.0), 1.0);
        let ramp = TimeFunction::Ramp {
            duration: 2.0,
            start: 1.0,
        };
        assert_eq!(
            [ramp.value(0.5), ramp.value(2.0), ramp.value(9.0)],
            [0.0, 0.5, 1.0]
        );
        let sine = TimeFunction::Sine {
            frequency: 0.25,
            phase: 0.0,
        };
        assert!((sine.value(1.0) - 1.0).abs() < 1e-15);
        let table = TimeFunction::Table {
            points: vec![[0.0, 0.0], [1.0, 2.0], [3.0, -2.0]],
        };
        let v: Vec<f64> = [-1.0, 0.5, 1.0, 2.0, 5.0]
            .iter()
            .map(|&t| table.value(t))
            .collect();
        assert_eq!(v, [0.0, 1.0, 2.0, 0.0, -2.0]);
        let bad = TimeFunction::Table {
            points: vec![[0.0, 0.0], [0.0, 1.0]],
        };
        assert_eq!(bad.validate().unwrap_err().field, "points[1]");
    }

    /// The stepped sine keeps its phase across steps (no jump in the force), takes each sweep's
    /// amplitude, and is off outside its steps.
    #[test]
    fn a_stepped_sine_is_continuous_and_off_outside_its_steps() {
        let f = TimeFunction::SteppedSine {
            start: 1.0,
            dwell: 0.13,
            frequencies: vec![10.0, 17.0, 23.0],
            amplitudes: vec![1.0, 3.0],
        };
        f.validate().unwrap();
        assert_eq!(f.value(0.99), 0.0);
        assert_eq!(f.value(1.0 + 6.0 * 0.13 + 1e-9), 0.0);
        for k in 1..6 {
            let edge = 1.0 + k as f64 * 0.13;
            let (a, b) = (f.value(edge - 1e-9), f.value(edge + 1e-9));
            let ratio = if k == 3 { 3.0 } else { 1.0 };
            // Across a sweep's boundary only the amplitude changes: b = 3 a.
            assert!((b - ratio * a).abs() < 1e-6, "step {k}: {a} then {b}");
        }
        // Inside the fifth step (second sweep, 17 Hz): amplitude 3 at that frequency.
        let (k, a, fr, _) =
            stepped_sine_state(1.0, 0.13, &[10.0, 17.0, 23.0], &[1.0, 3.0], 1.6).unwrap();
        assert_eq!((k, a, fr), (4, 3.0, 17.0));
        let bad = TimeFunction::SteppedSine {
            start: 0.0,
            dwell: 0.1,
            frequencies: vec![10.0, 0.0],
            amplitudes: vec![1.0],
        };
        assert_eq!(bad.validate().unwrap_err().field, "frequencies[1]");
    }

    #[test]
    fn validation_names_the_field() {
        let text = r#"
            length = 1.0
            width = 0.1
            thickness = 0.01
            youngs_modulus = 1e9
            density = 1000.0
            elements = 10
            ends = ["clamped", "free"]
            [[loads]]
            kind = "distributed"
            fy = 1.0
            from = 0.6
            to = 0.4
        "#;
        let c: BeamConfig = toml::from_str(text).unwrap();
        let e = c.validate().unwrap_err().within("beam");
        assert_eq!(e.field, "beam.loads[0].to");
        assert!(e.reason.contains("0.6"), "{}", e.reason);
        let mut c: BeamConfig = toml::from_str(&text.replace("to = 0.4", "to = 0.8")).unwrap();
        c.validate().unwrap();
        c.prescribed.push(PrescribedConfig {
            x: 0.0,
            dof: Dof::Theta,
            value: 0.0,
        });
        assert_eq!(c.validate().unwrap_err().field, "prescribed[0].dof");
    }
}
