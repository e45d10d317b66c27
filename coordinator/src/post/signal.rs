//! Signal analysis for the report: spectra, the ringing of free vibration, and stiffness from
//! force-deflection data.
//!
//! The paper's two experiments reduce to a few numbers: in free vibration, the frequency and
//! damping of the midspan deflection (compared with a mass-loaded beam); in quasi-static bending,
//! the slope of push-up force against midspan deflection (compared with the bare beam), and how
//! loading and unloading differ. Everything here works on plain slices so it is easy to test
//! against synthetic signals with known answers.

use std::f64::consts::PI;

use nalgebra::{SMatrix, SVector};
use rustfft::FftPlanner;
use rustfft::num_complex::Complex;

/// A one-sided amplitude spectrum on a uniform frequency grid.
#[derive(Debug, Clone)]
pub struct Spectrum {
    /// Frequencies of the bins, Hz (from 0 to the Nyquist frequency).
    pub frequency_hz: Vec<f64>,
    /// Amplitude of each bin, scaled so a steady sinusoid of amplitude `a` peaks near `a`.
    pub amplitude: Vec<f64>,
}

/// A spectral peak located between bins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Interpolated peak frequency, Hz.
    pub frequency_hz: f64,
    /// Amplitude at the peak bin.
    pub amplitude: f64,
}

/// The Hann window: it trades a wider main lobe for side lobes low enough that a weak mode next
/// to a strong one stays visible, and it tapers a decaying signal's truncation.
fn hann(n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![1.0];
    }
    (0..n)
        .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / (n - 1) as f64).cos())
        .collect()
}

/// The amplitude spectrum of `signal` sampled every `dt` seconds: mean removed, Hann windowed,
/// zero padded to at least `pad` times its length (rounded up to a power of two). Padding does not
/// add resolution; it samples the windowed transform finely so the peak interpolation is accurate.
pub fn spectrum(signal: &[f64], dt: f64, pad: usize) -> Spectrum {
    let n = signal.len();
    if n == 0 || dt <= 0.0 {
        return Spectrum {
            frequency_hz: Vec::new(),
            amplitude: Vec::new(),
        };
    }
    let mean = signal.iter().sum::<f64>() / n as f64;
    let window = hann(n);
    let len = (n * pad.max(1)).next_power_of_two();
    let mut buffer: Vec<Complex<f64>> = signal
        .iter()
        .zip(&window)
        .map(|(s, w)| Complex::new((s - mean) * w, 0.0))
        .collect();
    buffer.resize(len, Complex::new(0.0, 0.0));
    FftPlanner::new().plan_fft_forward(len).process(&mut buffer);
    // A sinusoid of amplitude a puts a * sum(w) / 2 into its positive-frequency bin.
    let gain = 2.0 / window.iter().sum::<f64>();
    let bins = len / 2 + 1;
    Spectrum {
        frequency_hz: (0..bins).map(|k| k as f64 / (len as f64 * dt)).collect(),
        amplitude: buffer[..bins].iter().map(|c| c.norm() * gain).collect(),
    }
}

/// The highest peak of `spectrum` with frequency in `band` (Hz; the whole spectrum above the zero
/// bin if `None`), its frequency refined by a parabola through the logarithms of the three bins
/// around the maximum. A Hann main lobe is close to a Gaussian, whose logarithm is a parabola, so
/// this is nearly unbiased where a parabola through the amplitudes themselves is not.
pub fn peak(spectrum: &Spectrum, band: Option<(f64, f64)>) -> Option<Peak> {
    let (lo, hi) = band.unwrap_or((0.0, f64::INFINITY));
    let f = &spectrum.frequency_hz;
    let a = &spectrum.amplitude;
    let k = (1..a.len())
        .filter(|&k| f[k] >= lo && f[k] <= hi && a[k].is_finite())
        .max_by(|&i, &j| a[i].total_cmp(&a[j]))?;
    if a[k] <= 0.0 {
        return None;
    }
    let df = f.get(1).copied().unwrap_or(0.0);
    let offset = if k + 1 < a.len() && a[k - 1] > 0.0 && a[k + 1] > 0.0 {
        parabola_vertex(a[k - 1].ln(), a[k].ln(), a[k + 1].ln())
    } else {
        0.0
    };
    Some(Peak {
        frequency_hz: f[k] + offset * df,
        amplitude: a[k],
    })
}

/// Abscissa (in units of the spacing, relative to the middle point) of the vertex of the parabola
/// through (-1, l), (0, m), (1, r).
fn parabola_vertex(l: f64, m: f64, r: f64) -> f64 {
    let curvature = l - 2.0 * m + r;
    if curvature >= 0.0 {
        return 0.0;
    }
    (0.5 * (l - r) / curvature).clamp(-0.5, 0.5)
}

/// How many leading samples of `t` are uniformly spaced (to one part in 10^6 of the first
/// spacing). A run's last time-series row may fall off the output grid; spectra need the grid.
pub fn uniform_prefix(t: &[f64]) -> usize {
    if t.len() < 3 {
        return t.len();
    }
    let dt = t[1] - t[0];
    if dt <= 0.0 {
        return 1;
    }
    let off_grid = t
        .windows(2)
        .position(|w| ((w[1] - w[0]) - dt).abs() > 1e-6 * dt);
    off_grid.map_or(t.len(), |i| i + 1)
}

/// The free vibration `y = A exp(-zeta omega_n tau) cos(omega_d tau + phi) + c`, with `tau`
/// measured from the first sample and `omega_d = omega_n sqrt(1 - zeta^2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DampedSine {
    /// Amplitude `A` at the first sample.
    pub amplitude: f64,
    /// Damped frequency `omega_d / 2 pi`, Hz: the frequency seen in the signal.
    pub frequency_hz: f64,
    /// Undamped natural frequency `omega_n / 2 pi`, Hz.
    pub natural_frequency_hz: f64,
    /// Damping ratio `zeta` (fraction of critical).
    pub damping_ratio: f64,
    /// Phase `phi` at the first sample, rad, in (-pi, pi].
    pub phase: f64,
    /// Offset `c` (the equilibrium the motion decays to).
    pub offset: f64,
    /// Root-mean-square residual of the fit, in the signal's unit.
    pub rms_residual: f64,
    /// Levenberg-Marquardt iterations taken.
    pub iterations: usize,
}

/// Why a fit could not be made.
#[derive(Debug, Clone, PartialEq)]
pub enum FitError {
    /// Too few samples for the parameters, or mismatched lengths.
    TooFewSamples(usize),
    /// The samples do not lie on a uniform time grid.
    NonUniform,
    /// The signal has no oscillation to fit (constant, or no spectral peak).
    NoOscillation,
    /// The iteration produced a non-finite value.
    Diverged,
    /// A sample is not a finite number.
    NonFinite,
}

impl std::fmt::Display for FitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FitError::TooFewSamples(n) => write!(f, "too few samples to fit ({n})"),
            FitError::NonUniform => write!(f, "the samples are not uniformly spaced in time"),
            FitError::NoOscillation => write!(f, "the signal has no oscillation to fit"),
            FitError::Diverged => write!(f, "the fit diverged"),
            FitError::NonFinite => write!(f, "a sample is not a finite number"),
        }
    }
}

impl std::error::Error for FitError {}

/// Parameters `[A, sigma, omega_d, phi, c]` with `sigma = zeta omega_n` the decay rate: in this
/// form the model is smooth and well scaled, where `zeta` and `omega_n` are entangled.
type Params = SVector<f64, 5>;

fn damped_sine_terms(p: &Params, tau: f64) -> (f64, f64, f64) {
    let decay = (-p[1] * tau).exp();
    let angle = p[2] * tau + p[3];
    (decay, angle.cos(), angle.sin())
}

/// Residuals `model - y` and their sum of squares.
fn residuals(p: &Params, tau: &[f64], y: &[f64], r: &mut Vec<f64>) -> f64 {
    r.clear();
    r.extend(tau.iter().zip(y).map(|(&t, &yi)| {
        let (e, c, _) = damped_sine_terms(p, t);
        p[0] * e * c + p[4] - yi
    }));
    r.iter().map(|x| x * x).sum()
}

/// The normal equations `J^T J` and `J^T r` of the model's analytic Jacobian.
fn normal_equations(p: &Params, tau: &[f64], r: &[f64]) -> (SMatrix<f64, 5, 5>, Params) {
    let mut jtj = SMatrix::<f64, 5, 5>::zeros();
    let mut jtr = Params::zeros();
    for (&t, &ri) in tau.iter().zip(r) {
        let (e, c, s) = damped_sine_terms(p, t);
        let a = p[0];
        let row = Params::new(e * c, -t * a * e * c, -t * a * e * s, -a * e * s, 1.0);
        jtj += row * row.transpose();
        jtr += row * ri;
    }
    (jtj, jtr)
}

/// Minimize the sum of squared residuals from `p` by Levenberg-Marquardt with Marquardt's
/// diagonal scaling (so the damping is invariant to the parameters' units).
fn levenberg_marquardt(
    mut p: Params,
    tau: &[f64],
    y: &[f64],
) -> Result<(Params, f64, usize), FitError> {
    let mut r = Vec::with_capacity(y.len());
    let mut cost = residuals(&p, tau, y, &mut r);
    let mut lambda = 1e-3;
    let mut trial_r = Vec::with_capacity(y.len());
    for iteration in 1..=200 {
        let (jtj, jtr) = normal_equations(&p, tau, &r);
        let mut improved = false;
        while lambda < 1e12 {
            let mut a = jtj;
            for i in 0..5 {
                a[(i, i)] += lambda * jtj[(i, i)].max(1e-300);
            }
            let Some(chol) = a.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let trial = p - chol.solve(&jtr);
            let trial_cost = residuals(&trial, tau, y, &mut trial_r);
            if trial_cost.is_finite() && trial_cost <= cost {
                let relative_gain = (cost - trial_cost) / cost.max(f64::MIN_POSITIVE);
                p = trial;
                cost = trial_cost;
                std::mem::swap(&mut r, &mut trial_r);
                lambda = (lambda / 3.0).max(1e-12);
                improved = true;
                if relative_gain < 1e-14 {
                    return Ok((p, cost, iteration));
                }
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            return Ok((p, cost, iteration));
        }
    }
    if p.iter().all(|v| v.is_finite()) {
        Ok((p, cost, 200))
    } else {
        Err(FitError::Diverged)
    }
}

/// The decay rate `sigma` from the log decrement over many cycles: the largest excursion from
/// `offset` in each period-long window, a straight line through their logarithms. Using every
/// window instead of two successive peaks makes it robust to noise.
fn decay_rate_seed(tau: &[f64], y: &[f64], offset: f64, period: f64) -> f64 {
    let mut centres = Vec::new();
    let mut logs = Vec::new();
    let mut start = 0;
    while start < tau.len() {
        let end = tau[start..]
            .iter()
            .position(|&t| t >= tau[start] + period)
            .map_or(tau.len(), |i| start + i);
        if end == tau.len() && start > 0 {
            break; // a partial last window underestimates its envelope
        }
        let excursion = y[start..end]
            .iter()
            .map(|v| (v - offset).abs())
            .fold(0.0, f64::max);
        if excursion > 0.0 {
            centres.push(0.5 * (tau[start] + tau[end - 1]));
            logs.push(excursion.ln());
        }
        start = end;
    }
    fit_line(&centres, &logs).map_or(0.0, |l| (-l.slope).max(0.0))
}

/// Amplitude and phase for given `sigma` and `omega_d`: with those fixed the model is linear in
/// `A cos phi`, `A sin phi` and `c`, so a 3x3 least-squares solve gives them exactly.
fn linear_seed(tau: &[f64], y: &[f64], sigma: f64, omega: f64) -> Option<(f64, f64, f64)> {
    let mut ata = SMatrix::<f64, 3, 3>::zeros();
    let mut aty = SVector::<f64, 3>::zeros();
    for (&t, &yi) in tau.iter().zip(y) {
        let e = (-sigma * t).exp();
        let row = SVector::<f64, 3>::new(e * (omega * t).cos(), -e * (omega * t).sin(), 1.0);
        ata += row * row.transpose();
        aty += row * yi;
    }
    let x = ata.cholesky()?.solve(&aty);
    Some((x[0].hypot(x[1]), x[1].atan2(x[0]), x[2]))
}

/// Fit a damped sine to uniformly sampled `(t, y)`, seeded from the spectral peak (frequency), the
/// log decrement (decay) and a linear solve (amplitude, phase, offset), then refined by
/// Levenberg-Marquardt on all five parameters. Fit a window that holds one dominant mode.
pub fn fit_damped_sine(t: &[f64], y: &[f64]) -> Result<DampedSine, FitError> {
    if t.len() != y.len() || t.len() < 8 {
        return Err(FitError::TooFewSamples(t.len().min(y.len())));
    }
    if t.iter().chain(y).any(|v| !v.is_finite()) {
        return Err(FitError::NonFinite);
    }
    if uniform_prefix(t) != t.len() {
        return Err(FitError::NonUniform);
    }
    let dt = t[1] - t[0];
    let tau: Vec<f64> = t.iter().map(|ti| ti - t[0]).collect();
    let frequency = peak(&spectrum(y, dt, 8), None)
        .ok_or(FitError::NoOscillation)?
        .frequency_hz;
    if frequency <= 0.0 {
        return Err(FitError::NoOscillation);
    }
    let omega = 2.0 * PI * frequency;
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let sigma = decay_rate_seed(&tau, y, mean, 1.0 / frequency);
    let (amplitude, phase, offset) =
        linear_seed(&tau, y, sigma, omega).ok_or(FitError::NoOscillation)?;
    let seed = Params::new(amplitude, sigma, omega, phase, offset);
    let (p, cost, iterations) = levenberg_marquardt(seed, &tau, y)?;
    if !p.iter().all(|v| v.is_finite()) {
        return Err(FitError::Diverged);
    }
    Ok(damped_sine_from(p, cost, y.len(), iterations))
}

/// Report the parameters in the engineer's terms, with a positive amplitude and frequency.
fn damped_sine_from(p: Params, cost: f64, n: usize, iterations: usize) -> DampedSine {
    let (mut amplitude, sigma, omega_d, mut phase, offset) = (p[0], p[1], p[2].abs(), p[3], p[4]);
    if p[2] < 0.0 {
        phase = -phase; // cos(-w t + phi) = cos(w t - phi)
    }
    if amplitude < 0.0 {
        amplitude = -amplitude;
        phase += PI;
    }
    let omega_n = sigma.hypot(omega_d);
    DampedSine {
        amplitude,
        frequency_hz: omega_d / (2.0 * PI),
        natural_frequency_hz: omega_n / (2.0 * PI),
        damping_ratio: sigma / omega_n,
        phase: wrap_phase(phase),
        offset,
        rms_residual: (cost / n as f64).sqrt(),
        iterations,
    }
}

fn wrap_phase(phi: f64) -> f64 {
    let wrapped = phi.rem_euclid(2.0 * PI);
    if wrapped > PI {
        wrapped - 2.0 * PI
    } else {
        wrapped
    }
}

/// A straight line `y = slope x + intercept` fitted by least squares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearFit {
    /// Slope (for force against deflection: the bending stiffness, N/m).
    pub slope: f64,
    /// Intercept.
    pub intercept: f64,
    /// Coefficient of determination (1 for points on a line).
    pub r_squared: f64,
    /// Points used.
    pub points: usize,
}

/// The least-squares line through `(x, y)`; `None` with fewer than two distinct `x`.
pub fn fit_line(x: &[f64], y: &[f64]) -> Option<LinearFit> {
    let n = x.len().min(y.len());
    if n < 2 {
        return None;
    }
    let mx = x[..n].iter().sum::<f64>() / n as f64;
    let my = y[..n].iter().sum::<f64>() / n as f64;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for (xi, yi) in x[..n].iter().zip(&y[..n]) {
        let (dx, dy) = (xi - mx, yi - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let r_squared = if syy > 0.0 {
        sxy * sxy / (sxx * syy)
    } else {
        1.0
    };
    Some(LinearFit {
        slope,
        intercept: my - slope * mx,
        r_squared,
        points: n,
    })
}

/// The stiffness line of a force-controlled record: force against deflection, fitted as the
/// deflection against the force. The applied force is known exactly and the deflection carries
/// the beam's ringing, so the least squares must take the deflection as the noisy variable;
/// fitting the force against a ringing deflection attenuates the slope by the ringing's share of
/// the deflection's variance (regression dilution: 2.4 % low on `gleb-bending` at a coupling step
/// of 3.75e-5 s, where the beam's numerical damping no longer calms it). The returned line is
/// `force = slope * deflection + intercept`; `None` with fewer than two distinct forces or a
/// deflection that does not change with the force.
pub fn stiffness_fit(deflection: &[f64], force: &[f64]) -> Option<LinearFit> {
    let compliance = fit_line(force, deflection)?;
    if compliance.slope == 0.0 || !compliance.slope.is_finite() {
        return None;
    }
    Some(LinearFit {
        slope: 1.0 / compliance.slope,
        intercept: -compliance.intercept / compliance.slope,
        ..compliance
    })
}

/// The least-squares line through the points whose `x` lies in `[lo, hi]`: the stiffness over a
/// chosen deflection range, away from the settling at the start and any yielding at the end.
pub fn fit_line_in(x: &[f64], y: &[f64], (lo, hi): (f64, f64)) -> Option<LinearFit> {
    let (xs, ys): (Vec<f64>, Vec<f64>) = x
        .iter()
        .zip(y)
        .filter(|(xi, _)| **xi >= lo.min(hi) && **xi <= lo.max(hi))
        .map(|(a, b)| (*a, *b))
        .unzip();
    fit_line(&xs, &ys)
}

/// One load cycle of a force-deflection record: loading up to the largest deflection, then
/// unloading. Granular layers stiffen on reloading and dissipate by friction, so the two
/// branches' secants differ and the loop encloses the work lost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadCycle {
    /// Index of the largest deflection magnitude (the turning point).
    pub turning_point: usize,
    /// Secant stiffness of the loading branch (first point to turning point), N/m.
    pub loading_secant: f64,
    /// Secant stiffness of the unloading branch (turning point to last point), N/m; `NaN` when
    /// the record stops at the turning point.
    pub unloading_secant: f64,
    /// Work put in over the cycle, `integral of force d(deflection)` (J for N and m): the area of
    /// the hysteresis loop when the record returns to its start.
    pub net_work: f64,
}

fn secant(x: &[f64], y: &[f64], i: usize, j: usize) -> f64 {
    let dx = x[j] - x[i];
    if dx == 0.0 {
        f64::NAN
    } else {
        (y[j] - y[i]) / dx
    }
}

/// Split a force-deflection record at its largest deflection magnitude and measure both branches.
pub fn load_cycle(deflection: &[f64], force: &[f64]) -> Option<LoadCycle> {
    let n = deflection.len().min(force.len());
    if n < 2 {
        return None;
    }
    let (x, y) = (&deflection[..n], &force[..n]);
    let turning_point = (0..n).max_by(|&i, &j| x[i].abs().total_cmp(&x[j].abs()))?;
    let net_work = x
        .windows(2)
        .zip(y.windows(2))
        .map(|(dx, f)| 0.5 * (f[0] + f[1]) * (dx[1] - dx[0]))
        .sum();
    Some(LoadCycle {
        turning_point,
        loading_secant: secant(x, y, 0, turning_point),
        unloading_secant: secant(x, y, turning_point, n - 1),
        net_work,
    })
}

/// The rate of change of a cumulative quantity (an impulse, a work) sampled at `t`, by central
/// differences inside and one-sided ones at the ends: impulse to force, work to power.
pub fn rate(t: &[f64], cumulative: &[f64]) -> Vec<f64> {
    let n = t.len().min(cumulative.len());
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let dt = t[b] - t[a];
            if dt > 0.0 {
                (cumulative[b] - cumulative[a]) / dt
            } else {
                0.0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parabola_vertex_finds_a_known_vertex() {
        // y = -(x - 0.25)^2 at -1, 0, 1.
        let f = |x: f64| -(x - 0.25) * (x - 0.25);
        assert!((parabola_vertex(f(-1.0), f(0.0), f(1.0)) - 0.25).abs() < 1e-12);
    }

    #[test]
    fn a_ringing_deflection_does_not_bias_the_stiffness() {
        // A load ramp to 1 N on a 1400 N/m spring, the deflection ringing at 44 Hz by 50 um (the
        // 3.75e-5 s bending run rings by 32 um rms on a 0.7 mm push): the force-on-deflection fit
        // reads low by the ringing's share of the variance (3 %); the deflection-on-force fit
        // reads the spring.
        let k = 1400.0;
        let n = 2000;
        let (mut w, mut p) = (Vec::new(), Vec::new());
        for i in 0..n {
            let t = 0.5 * i as f64 / n as f64;
            let load = 2.0 * t;
            p.push(load);
            w.push(load / k + 5e-5 * (2.0 * PI * 44.0 * t).cos());
        }
        let diluted = fit_line(&w, &p).unwrap().slope;
        let fit = stiffness_fit(&w, &p).unwrap();
        assert!((fit.slope - k).abs() < 1e-3 * k, "{}", fit.slope);
        assert!(diluted < 0.98 * k, "the naive fit is diluted: {diluted}");
        // The same line: the intercept puts the mean point on it.
        let (mw, mp) = (
            w.iter().sum::<f64>() / n as f64,
            p.iter().sum::<f64>() / n as f64,
        );
        assert!((fit.intercept + fit.slope * mw - mp).abs() < 1e-9);
        assert!(
            stiffness_fit(&w, &vec![0.5; n]).is_none(),
            "a constant load says nothing"
        );
    }

    #[test]
    fn phase_wraps_into_the_half_open_interval() {
        assert!((wrap_phase(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_phase(-0.5) + 0.5).abs() < 1e-12);
    }
}
