//! The scene's own loads (`[[beam.loads]]`, the same table as fem-solver's) projected on the
//! modes: a load with time multiplier `g(t)` contributes `g(t) p_n` to the modal force of mode
//! `n`, with `p_n` its work on the mode shape.

use interface::scene::{FieldError, non_negative, positive};
use serde::{Deserialize, Serialize};

use crate::modes::Mode;
use crate::quadrature;

/// A scalar multiplier of a load as a function of time (dimensionless).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TimeFunction {
    /// 1 at all times.
    #[default]
    Constant,
    /// 0 before `start`, linear to 1 at `start + duration` (s), then 1.
    Ramp {
        /// Rise time, s.
        duration: f64,
        /// Start of the rise, s.
        #[serde(default)]
        start: f64,
    },
    /// `sin(2 pi frequency t + phase)`, Hz and rad.
    Sine {
        /// Frequency, Hz.
        frequency: f64,
        /// Phase, rad.
        #[serde(default)]
        phase: f64,
    },
    /// A harmonic drive stepped in frequency (fem-solver's `stepped-sine`, the forced-vibration
    /// study's drive): from `start`, each of `frequencies` (Hz) in turn for `dwell` s, the whole
    /// list once per entry of `amplitudes` (default `[1]`); 0 before `start` and after the last
    /// step. The phase runs on continuously across the steps, so the force does not jump within
    /// a sweep.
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
    /// Piecewise linear through `[t, value]` pairs, held beyond the first and the last.
    Table {
        /// `[t (s), value]`, times strictly increasing.
        points: Vec<[f64; 2]>,
    },
}

fn unit_amplitude() -> Vec<f64> {
    vec![1.0]
}

/// Where a stepped sine is at time `t`: `(step, amplitude, frequency, phase)`, the step numbered
/// over all sweeps and the phase that of `sin`; `None` before the start or after the end. The
/// same arithmetic as fem-solver's `stepped_sine_state` (the crates share no code; a test in
/// `tests/tests/forced_vibration.rs` holds the two to the same bits).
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
    /// The multiplier at `t`.
    pub fn at(&self, t: f64) -> f64 {
        match self {
            TimeFunction::Constant => 1.0,
            TimeFunction::Ramp { duration, start } => ((t - start) / duration).clamp(0.0, 1.0),
            TimeFunction::Sine { frequency, phase } => {
                (std::f64::consts::TAU * frequency * t + phase).sin()
            }
            TimeFunction::SteppedSine {
                start,
                dwell,
                frequencies,
                amplitudes,
            } => stepped_sine_state(*start, *dwell, frequencies, amplitudes, t)
                .map_or(0.0, |(_, a, _, phase)| a * phase.sin()),
            TimeFunction::Table { points } => {
                let i = points.partition_point(|p| p[0] <= t);
                if i == 0 {
                    points[0][1]
                } else if i == points.len() {
                    points[i - 1][1]
                } else {
                    let ([t0, v0], [t1, v1]) = (points[i - 1], points[i]);
                    v0 + (v1 - v0) * (t - t0) / (t1 - t0)
                }
            }
        }
    }

    /// Whether it is 1 at all times (its load then does no work varying over a step).
    pub fn is_constant(&self) -> bool {
        matches!(self, TimeFunction::Constant)
    }

    fn validate(&self) -> Result<(), FieldError> {
        let finite = |name: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(FieldError::new(name, format!("must be finite, got {v}")))
            }
        };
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
                    finite(&format!("points[{i}]"), p[0] + p[1])?;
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

/// A load of the scene (`[[beam.loads]]`), as fem-solver reads it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum LoadConfig {
    /// A force and a moment on the centreline at `x`.
    Point {
        /// Position from the left end, m.
        x: f64,
        /// Axial force, N: must be 0 (the strip has no axial model).
        #[serde(default)]
        fx: f64,
        /// Transverse force, N (+y up).
        #[serde(default)]
        fy: f64,
        /// Moment, N m (counter-clockwise positive).
        #[serde(default)]
        moment: f64,
        /// Time multiplier.
        #[serde(default)]
        time: TimeFunction,
    },
    /// A uniform load per length on `[from, to]` (default the whole strip).
    Distributed {
        /// Axial load, N/m: must be 0.
        #[serde(default)]
        fx: f64,
        /// Transverse load, N/m (+y up).
        #[serde(default)]
        fy: f64,
        /// Start, m from the left end.
        #[serde(default)]
        from: Option<f64>,
        /// End, m from the left end.
        #[serde(default)]
        to: Option<f64>,
        /// Time multiplier.
        #[serde(default)]
        time: TimeFunction,
    },
}

impl LoadConfig {
    /// Check against a strip of `length`; field paths relative to the load's table.
    pub fn validate(&self, length: f64) -> Result<(), FieldError> {
        let (fx, time) = match self {
            LoadConfig::Point {
                x,
                fx,
                fy,
                moment,
                time,
            } => {
                interface::scene::in_range("x", *x, 0.0, length)?;
                for (n, v) in [("fy", fy), ("moment", moment)] {
                    if !v.is_finite() {
                        return Err(FieldError::new(n, format!("must be finite, got {v}")));
                    }
                }
                (*fx, time)
            }
            LoadConfig::Distributed {
                fx,
                fy,
                from,
                to,
                time,
            } => {
                if !fy.is_finite() {
                    return Err(FieldError::new("fy", format!("must be finite, got {fy}")));
                }
                let (a, b) = (from.unwrap_or(0.0), to.unwrap_or(length));
                interface::scene::in_range("from", a, 0.0, length)?;
                interface::scene::in_range("to", b, 0.0, length)?;
                if b < a {
                    return Err(FieldError::new(
                        "to",
                        format!("must not lie before from = {a}, got {b}"),
                    ));
                }
                (*fx, time)
            }
        };
        if fx != 0.0 {
            return Err(FieldError::new(
                "fx",
                "modal-beam models bending only (no axial motion), so an axial load does no \
                 work on it; remove it or use fem-solver",
            ));
        }
        time.validate().map_err(|e| e.within("time"))
    }

    fn time(&self) -> &TimeFunction {
        match self {
            LoadConfig::Point { time, .. } | LoadConfig::Distributed { time, .. } => time,
        }
    }

    /// The load's generalized force on `mode` at a multiplier of 1, N kg^{-1/2}.
    fn on_mode(&self, mode: &Mode, length: f64) -> f64 {
        match self {
            LoadConfig::Point { x, fy, moment, .. } => {
                fy * mode.eval(*x, 0) + moment * mode.eval(*x, 1)
            }
            LoadConfig::Distributed { fy, from, to, .. } => {
                let (a, b) = (from.unwrap_or(0.0), to.unwrap_or(length));
                fy * quadrature::integrate(a, b, mode.beta_l.max(1.0), |x| mode.eval(x, 0))
            }
        }
    }
}

/// The scene loads projected on a set of modes.
#[derive(Debug, Clone)]
pub struct ModalLoads {
    /// Per load: its time multiplier and its modal forces at multiplier 1.
    loads: Vec<(TimeFunction, Vec<f64>)>,
}

impl ModalLoads {
    /// Project `loads` on `modes` of a strip of `length`.
    pub fn new(loads: &[LoadConfig], modes: &[Mode], length: f64) -> ModalLoads {
        ModalLoads {
            loads: loads
                .iter()
                .map(|l| {
                    (
                        l.time().clone(),
                        modes.iter().map(|m| l.on_mode(m, length)).collect(),
                    )
                })
                .collect(),
        }
    }

    /// Whether there are no loads.
    pub fn is_empty(&self) -> bool {
        self.loads.is_empty()
    }

    /// Add the modal forces at time `t` to `out`.
    pub fn add_at(&self, t: f64, out: &mut [f64]) {
        for (time, p) in &self.loads {
            let g = time.at(t);
            if g != 0.0 {
                for (o, p) in out.iter_mut().zip(p) {
                    *o += g * p;
                }
            }
        }
    }
}
