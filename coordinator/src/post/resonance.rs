//! The forced-vibration study: the beam driven at midspan by a stepped sine
//! (`time = { kind = "stepped-sine", ... }`), its steady response at each frequency (amplitude
//! and phase lag of `beam.w_mid` against the force), and the resonance of each sweep.
//!
//! Each step is analysed over the last `window` of its dwell, where the transient left by the
//! frequency change has decayed: `w = a sin(phi) + b cos(phi) + c` by least squares, `phi` the
//! drive's own phase, so amplitude and lag need no frequency estimate. The resonance is the
//! maximum of the single-degree-of-freedom curve fitted through the steps near the peak:
//! `1 / A^2 = c0 + c1 f^2 + c2 f^4` is exactly that curve's form and linear in `c`.

use std::fmt::Write as _;
use std::path::Path;

use fem_solver::config::{LoadConfig, TimeFunction, stepped_sine_state};
use serde_json::{Value, json};

use super::table::Table;

/// The steady response at one step of the drive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Which sweep (drive amplitude) it belongs to.
    pub sweep: usize,
    /// Drive force amplitude, N.
    pub force: f64,
    /// Drive frequency, Hz.
    pub frequency_hz: f64,
    /// Displacement amplitude at midspan, m.
    pub amplitude_m: f64,
    /// Its error: the residual's standard error and half the change between the window's two
    /// halves (what is left of the transient) in quadrature, m.
    pub amplitude_error_m: f64,
    /// Lag of the displacement behind the force, rad (pi/2 at a viscous resonance).
    pub phase_lag_rad: f64,
    /// Its error, as for the amplitude, rad.
    pub phase_lag_error_rad: f64,
    /// The mean displacement over the window, m.
    pub mean_m: f64,
    /// Rows analysed.
    pub samples: usize,
}

/// The resonance of one sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resonance {
    /// Frequency of the fitted curve's maximum, Hz.
    pub frequency_hz: f64,
    /// Its error (jackknife over the steps used and the settling error, in quadrature), Hz.
    pub frequency_error_hz: f64,
    /// The fitted curve's maximum, m.
    pub peak_m: f64,
    /// Its error, m.
    pub peak_error_m: f64,
    /// The damping ratio of the fitted single-degree-of-freedom curve.
    pub damping_ratio: f64,
    /// Steps the fit used.
    pub steps: usize,
    /// The rms of the fit's relative misfit at those steps.
    pub misfit: f64,
    /// How the figures were found: `"single-mode fit"`, or `"largest step"` when the curve is
    /// no single-mode peak (no maximum, or a misfit above [`MAX_MISFIT`], e.g. a layer lifting
    /// off), then with
    /// half the step spacing as the frequency's error and the step's own error for the peak.
    pub method: &'static str,
}

/// The largest rms relative misfit at which the single-mode fit is trusted: the bare beam and
/// the layer-loaded beam below lift-off fit to better than 2 % (gleb-forced-vibration's 2 and
/// 10 mN sweeps: 1.8 %); its 30 mN sweep, whose top the lifting layer flattens, misses by 8 %.
pub const MAX_MISFIT: f64 = 0.05;

/// The scene's stepped-sine drive: `(force amplitude scale, start, dwell, frequencies,
/// amplitudes)` of its first point load with one.
type Drive<'a> = (f64, f64, f64, &'a [f64], &'a [f64]);

fn drive(loads: &[LoadConfig]) -> Option<Drive<'_>> {
    loads.iter().find_map(|l| match l {
        LoadConfig::Point {
            fy,
            time:
                TimeFunction::SteppedSine {
                    start,
                    dwell,
                    frequencies,
                    amplitudes,
                },
            ..
        } => Some((
            *fy,
            *start,
            *dwell,
            frequencies.as_slice(),
            amplitudes.as_slice(),
        )),
        _ => None,
    })
}

/// Least squares of `y = a sin(phi) + b cos(phi) + c`: `(a, b, c, rms residual)`.
fn fit_harmonic(phi: &[f64], y: &[f64]) -> Option<(f64, f64, f64, f64)> {
    let n = phi.len();
    if n < 4 {
        return None;
    }
    let mut m = [[0.0; 3]; 3];
    let mut r = [0.0; 3];
    for (p, v) in phi.iter().zip(y) {
        let basis = [p.sin(), p.cos(), 1.0];
        for i in 0..3 {
            r[i] += basis[i] * v;
            for j in 0..3 {
                m[i][j] += basis[i] * basis[j];
            }
        }
    }
    let x = solve3(m, r)?;
    let rss: f64 = phi
        .iter()
        .zip(y)
        .map(|(p, v)| (v - x[0] * p.sin() - x[1] * p.cos() - x[2]).powi(2))
        .sum();
    Some((x[0], x[1], x[2], (rss / (n as f64 - 3.0).max(1.0)).sqrt()))
}

/// Solve a 3x3 system by Gaussian elimination with partial pivoting.
fn solve3(mut m: [[f64; 3]; 3], mut r: [f64; 3]) -> Option<[f64; 3]> {
    for c in 0..3 {
        let p = (c..3).max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs()))?;
        m.swap(c, p);
        r.swap(c, p);
        if m[c][c].abs() < 1e-300 {
            return None;
        }
        for k in c + 1..3 {
            let f = m[k][c] / m[c][c];
            let pivot = m[c];
            for (x, p) in m[k][c..].iter_mut().zip(&pivot[c..]) {
                *x -= f * p;
            }
            r[k] -= f * r[c];
        }
    }
    let mut x = [0.0; 3];
    for c in (0..3).rev() {
        let s: f64 = (c + 1..3).map(|j| m[c][j] * x[j]).sum();
        x[c] = (r[c] - s) / m[c][c];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Amplitude and lag from `(a, b)` of [`fit_harmonic`]: `w = A sin(phi - lag)`.
fn amplitude_lag(a: f64, b: f64) -> (f64, f64) {
    (a.hypot(b), (-b).atan2(a))
}

/// The steady response at every step of the drive in `loads`, from the rows `(t, w)`; `window`
/// is the fraction of each dwell analysed, at its end.
pub fn steps(loads: &[LoadConfig], t: &[f64], w: &[f64], window: f64) -> Result<Vec<Step>, String> {
    let (fy, start, dwell, freqs, amps) =
        drive(loads).ok_or("the forced-vibration study needs a point load with a stepped-sine time function in [[beam.loads]]")?;
    let mut out = Vec::new();
    for k in 0..freqs.len() * amps.len() {
        let (lo, hi) = (
            start + (k as f64 + 1.0 - window) * dwell,
            start + (k as f64 + 1.0) * dwell,
        );
        let (mut phi, mut y) = (Vec::new(), Vec::new());
        for (ti, wi) in t.iter().zip(w) {
            if *ti >= lo
                && *ti < hi
                && let Some((step, _, _, p)) = stepped_sine_state(start, dwell, freqs, amps, *ti)
                && step == k
            {
                phi.push(p);
                y.push(*wi);
            }
        }
        let Some((a, b, c, rms)) = fit_harmonic(&phi, &y) else {
            if t.last().is_some_and(|end| *end < hi) {
                break; // the run ended before this step did
            }
            return Err(format!("step {k}: too few rows ({}) to fit", phi.len()));
        };
        let (amp, lag) = amplitude_lag(a, b);
        let half = phi.len() / 2;
        let halves = (
            fit_harmonic(&phi[..half], &y[..half]),
            fit_harmonic(&phi[half..], &y[half..]),
        );
        let (settle_a, settle_lag) = match halves {
            (Some((a1, b1, ..)), Some((a2, b2, ..))) => {
                let (x1, l1) = amplitude_lag(a1, b1);
                let (x2, l2) = amplitude_lag(a2, b2);
                (0.5 * (x1 - x2).abs(), 0.5 * wrap(l1 - l2).abs())
            }
            _ => (0.0, 0.0),
        };
        // Standard error of a sinusoid's amplitude from n samples of residual rms s: s sqrt(2/n).
        let se = rms * (2.0 / phi.len() as f64).sqrt();
        out.push(Step {
            sweep: k / freqs.len(),
            force: fy * amps[k / freqs.len()],
            frequency_hz: freqs[k % freqs.len()],
            amplitude_m: amp,
            amplitude_error_m: se.hypot(settle_a),
            phase_lag_rad: lag,
            phase_lag_error_rad: (se / amp.max(1e-300)).hypot(settle_lag),
            mean_m: c,
            samples: phi.len(),
        });
    }
    Ok(out)
}

fn wrap(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    a - tau * (a / tau).round()
}

/// Weighted least squares of `1/A^2 = c0 + c1 u + c2 u^2`, `u = f^2`, weights `A^4` (equal
/// relative amplitude errors); the maximum `(f, A, zeta)`.
fn peak_of(points: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let [c0, c1, c2] = coefficients(points)?;
    if c2 <= 0.0 {
        return None;
    }
    let u = -c1 / (2.0 * c2);
    let min = c0 + c1 * u + c2 * u * u;
    if u <= 0.0 || min <= 0.0 {
        return None;
    }
    // 1/A^2 is proportional to (f0^2 - f^2)^2 + (2 zeta f0 f)^2: c0/c2 = f0^4 and
    // c1/c2 = (4 zeta^2 - 2) f0^2.
    let f0_sq = (c0 / c2).sqrt();
    let zeta = ((c1 / c2 / f0_sq + 2.0) / 4.0).max(0.0).sqrt();
    Some((u.sqrt(), 1.0 / min.sqrt(), zeta))
}

/// The coefficients `c` of the weighted fit `1/A^2 = c0 + c1 f^2 + c2 f^4`.
fn coefficients(points: &[(f64, f64)]) -> Option<[f64; 3]> {
    let mut m = [[0.0; 3]; 3];
    let mut r = [0.0; 3];
    for &(f, a) in points {
        let u = f * f;
        let basis = [1.0, u, u * u];
        let wt = a.powi(4);
        let y = 1.0 / (a * a);
        for i in 0..3 {
            r[i] += wt * basis[i] * y;
            for j in 0..3 {
                m[i][j] += wt * basis[i] * basis[j];
            }
        }
    }
    solve3(m, r)
}

/// The resonance of one sweep's steps (in frequency order): the fit through the steps whose
/// amplitude is at least 40 % of the largest (at least five around it); `Err` says why there is
/// none (the peak at an end of the sweep is not bracketed).
pub fn resonance(steps: &[Step]) -> Result<Resonance, String> {
    let mut s: Vec<&Step> = steps.iter().collect();
    s.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    let imax = (0..s.len())
        .max_by(|&a, &b| s[a].amplitude_m.total_cmp(&s[b].amplitude_m))
        .ok_or("no steps")?;
    if imax == 0 || imax + 1 == s.len() {
        return Err(format!(
            "the largest response is at the sweep's end ({} Hz): the resonance is not bracketed",
            s[imax].frequency_hz
        ));
    }
    let big = 0.4 * s[imax].amplitude_m;
    let (mut lo, mut hi) = (imax, imax);
    while lo > 0 && s[lo - 1].amplitude_m >= big {
        lo -= 1;
    }
    while hi + 1 < s.len() && s[hi + 1].amplitude_m >= big {
        hi += 1;
    }
    while hi - lo + 1 < 5 && (lo > 0 || hi + 1 < s.len()) {
        if lo > 0 && (hi + 1 == s.len() || imax - lo <= hi - imax) {
            lo -= 1;
        } else {
            hi += 1;
        }
    }
    let used = &s[lo..=hi];
    let pts = |pick: &dyn Fn(&Step) -> f64| -> Vec<(f64, f64)> {
        used.iter().map(|p| (p.frequency_hz, pick(p))).collect()
    };
    let all = pts(&|p| p.amplitude_m);
    let fitted = peak_of(&all);
    let misfit = (all
        .iter()
        .map(|&(fi, ai)| (model(&all, fi).unwrap_or(f64::NAN) / ai - 1.0).powi(2))
        .sum::<f64>()
        / all.len() as f64)
        .sqrt();
    let Some((f, a, zeta)) = fitted.filter(|_| misfit <= MAX_MISFIT) else {
        let top = s[imax];
        let spacing = if imax + 1 < s.len() {
            s[imax + 1].frequency_hz - top.frequency_hz
        } else {
            top.frequency_hz - s[imax - 1].frequency_hz
        };
        return Ok(Resonance {
            frequency_hz: top.frequency_hz,
            frequency_error_hz: 0.5 * spacing.abs(),
            peak_m: top.amplitude_m,
            peak_error_m: top.amplitude_error_m,
            damping_ratio: f64::NAN,
            steps: 1,
            misfit,
            method: "largest step",
        });
    };
    // Jackknife over the steps used.
    let n = all.len();
    let (mut jf, mut ja) = (Vec::new(), Vec::new());
    if n > 3 {
        for i in 0..n {
            let mut rest = all.clone();
            rest.remove(i);
            if let Some((fi, ai, _)) = peak_of(&rest) {
                jf.push(fi);
                ja.push(ai);
            }
        }
    }
    let jack = |v: &[f64]| {
        if v.len() < 2 {
            return 0.0;
        }
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let k = v.len() as f64;
        ((k - 1.0) / k * v.iter().map(|x| (x - m).powi(2)).sum::<f64>()).sqrt()
    };
    // The settling error: the curve through the amplitudes moved by their errors, up and down
    // in a tilt (the worst case for the peak's position) and all together (for its height).
    let shifted = |sign: f64, tilt: bool| {
        let pts: Vec<(f64, f64)> = used
            .iter()
            .map(|p| {
                let s = if tilt && p.frequency_hz < f {
                    -sign
                } else {
                    sign
                };
                (p.frequency_hz, p.amplitude_m + s * p.amplitude_error_m)
            })
            .collect();
        peak_of(&pts)
    };
    let mut ef: f64 = 0.0;
    let mut ea: f64 = 0.0;
    for sign in [-1.0, 1.0] {
        if let Some((fs, _, _)) = shifted(sign, true) {
            ef = ef.max((fs - f).abs());
        }
        if let Some((_, as_, _)) = shifted(sign, false) {
            ea = ea.max((as_ - a).abs());
        }
    }
    Ok(Resonance {
        frequency_hz: f,
        frequency_error_hz: jack(&jf).hypot(ef),
        peak_m: a,
        peak_error_m: jack(&ja).hypot(ea),
        damping_ratio: zeta,
        steps: n,
        misfit,
        method: "single-mode fit",
    })
}

/// The fitted single-mode curve's amplitude at `f`, refitted through `points`.
fn model(points: &[(f64, f64)], f: f64) -> Option<f64> {
    let [c0, c1, c2] = coefficients(points)?;
    let u = f * f;
    let v = c0 + c1 * u + c2 * u * u;
    (v > 0.0).then(|| 1.0 / v.sqrt())
}

/// The frequency at which the lag crosses pi/2, by linear interpolation between steps.
fn phase_crossing(steps: &[Step]) -> Option<f64> {
    let mut s: Vec<&Step> = steps.iter().collect();
    s.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    let q = std::f64::consts::FRAC_PI_2;
    s.windows(2).find_map(|p| {
        let (a, b) = (p[0], p[1]);
        let (la, lb) = (
            a.phase_lag_rad.rem_euclid(std::f64::consts::TAU),
            b.phase_lag_rad.rem_euclid(std::f64::consts::TAU),
        );
        (la <= q && lb > q && lb < std::f64::consts::PI * 1.5)
            .then(|| a.frequency_hz + (q - la) / (lb - la) * (b.frequency_hz - a.frequency_hz))
    })
}

/// Write `DIR/resonance.csv`: one row per step.
pub fn write_csv(dir: &Path, steps: &[Step]) -> std::io::Result<()> {
    let mut s = String::from(
        "sweep,drive_amplitude_n,frequency_hz,amplitude_m,amplitude_error_m,phase_lag_rad,phase_lag_error_rad,compliance_m_per_n,mean_m,samples\n",
    );
    for p in steps {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{}",
            p.sweep,
            p.force,
            p.frequency_hz,
            p.amplitude_m,
            p.amplitude_error_m,
            p.phase_lag_rad,
            p.phase_lag_error_rad,
            p.amplitude_m / p.force.abs(),
            p.mean_m,
            p.samples
        );
    }
    std::fs::write(dir.join("resonance.csv"), s)
}

/// Read back `DIR/resonance.csv` (for the report).
pub fn read_csv(dir: &Path) -> Option<Vec<Step>> {
    let t = Table::read(&dir.join("resonance.csv")).ok()?;
    let col = |n: &str| t.numbers(n);
    let (sw, f, fr, a, ea, l, el, m, n) = (
        col("sweep")?,
        col("drive_amplitude_n")?,
        col("frequency_hz")?,
        col("amplitude_m")?,
        col("amplitude_error_m")?,
        col("phase_lag_rad")?,
        col("phase_lag_error_rad")?,
        col("mean_m")?,
        col("samples")?,
    );
    Some(
        (0..sw.len())
            .map(|i| Step {
                sweep: sw[i] as usize,
                force: f[i],
                frequency_hz: fr[i],
                amplitude_m: a[i],
                amplitude_error_m: ea[i],
                phase_lag_rad: l[i],
                phase_lag_error_rad: el[i],
                mean_m: m[i],
                samples: n[i] as usize,
            })
            .collect(),
    )
}

/// The study's figures for the run in `dir` (writes `resonance.csv` there): per sweep the
/// resonance, its peak, their errors and ratio to `mass_loaded_hz`, the lag's pi/2 crossing, the
/// peak acceleration in g; the shift of the resonance from the first sweep to the last.
pub fn figures(
    loads: &[LoadConfig],
    dir: &Path,
    window: f64,
    mass_loaded_hz: f64,
    g: f64,
    out: &mut serde_json::Map<String, Value>,
) -> Result<(), String> {
    let s = Table::read(&dir.join("timeseries.csv")).map_err(|e| format!("timeseries.csv: {e}"))?;
    let t = s.numbers("t").ok_or("no column t")?;
    let w = s.numbers("beam.w_mid").ok_or("no column beam.w_mid")?;
    let all = steps(loads, &t, &w, window)?;
    write_csv(dir, &all).map_err(|e| format!("resonance.csv: {e}"))?;
    let sweeps = all.iter().map(|p| p.sweep + 1).max().unwrap_or(0);
    let mut rows: Vec<Value> = Vec::new();
    let mut found: Vec<(f64, f64)> = Vec::new();
    for k in 0..sweeps {
        let mine: Vec<Step> = all.iter().filter(|p| p.sweep == k).copied().collect();
        let force = mine[0].force;
        let mut row = serde_json::Map::new();
        row.insert("drive_amplitude_n".into(), json!(force));
        row.insert(
            "phase_crossing_frequency_hz".into(),
            json!(phase_crossing(&mine)),
        );
        match resonance(&mine) {
            Ok(r) => {
                let omega = std::f64::consts::TAU * r.frequency_hz;
                row.insert("resonance_frequency_hz".into(), json!(r.frequency_hz));
                row.insert(
                    "resonance_frequency_error_hz".into(),
                    json!(r.frequency_error_hz),
                );
                row.insert("peak_amplitude_m".into(), json!(r.peak_m));
                row.insert("peak_amplitude_error_m".into(), json!(r.peak_error_m));
                row.insert(
                    "peak_compliance_m_per_n".into(),
                    json!(r.peak_m / force.abs()),
                );
                row.insert(
                    "resonance_ratio".into(),
                    json!(r.frequency_hz / mass_loaded_hz),
                );
                row.insert(
                    "resonance_ratio_error".into(),
                    json!(r.frequency_error_hz / mass_loaded_hz),
                );
                row.insert("damping_ratio".into(), json!(r.damping_ratio));
                row.insert("resonance_method".into(), json!(r.method));
                row.insert("fit_misfit".into(), json!(r.misfit));
                row.insert("steps_fitted".into(), json!(r.steps));
                row.insert(
                    "peak_acceleration_g".into(),
                    json!(omega * omega * r.peak_m / g.abs()),
                );
                found.push((r.frequency_hz, r.frequency_error_hz));
            }
            Err(e) => {
                row.insert("error".into(), json!(e));
            }
        }
        rows.push(Value::Object(row));
    }
    let pick = |key: &str| -> Value {
        Value::Array(
            rows.iter()
                .map(|r| r.get(key).cloned().unwrap_or(Value::Null))
                .collect(),
        )
    };
    for key in [
        "drive_amplitude_n",
        "resonance_frequency_hz",
        "resonance_frequency_error_hz",
        "peak_amplitude_m",
        "peak_amplitude_error_m",
        "resonance_ratio",
        "resonance_ratio_error",
        "peak_acceleration_g",
    ] {
        out.insert(key.into(), pick(key));
    }
    if let Some(first) = rows.first() {
        for (key, value) in first.as_object().into_iter().flatten() {
            out.insert(format!("first_sweep_{key}"), value.clone());
        }
    }
    if let (Some(a), Some(b)) = (found.first(), found.last())
        && found.len() > 1
    {
        out.insert("resonance_shift".into(), json!((b.0 - a.0) / a.0));
        out.insert("resonance_shift_error".into(), json!(a.1.hypot(b.1) / a.0));
    }
    out.insert("sweeps".into(), Value::Array(rows));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A single-degree-of-freedom curve sampled at steps: the fit's maximum is the curve's.
    #[test]
    fn the_resonance_fit_finds_a_viscous_oscillators_peak() {
        let (f0, zeta, g) = (44.0_f64, 0.03_f64, 1e-3_f64);
        let steps: Vec<Step> = (0..13)
            .map(|i| {
                let f = 38.0 + i as f64;
                let a = g / ((f0 * f0 - f * f).powi(2) + (2.0 * zeta * f0 * f).powi(2)).sqrt();
                Step {
                    sweep: 0,
                    force: 1.0,
                    frequency_hz: f,
                    amplitude_m: a,
                    amplitude_error_m: 0.0,
                    phase_lag_rad: (2.0 * zeta * f0 * f).atan2(f0 * f0 - f * f),
                    phase_lag_error_rad: 0.0,
                    mean_m: 0.0,
                    samples: 100,
                }
            })
            .collect();
        let r = resonance(&steps).unwrap();
        let f_peak = f0 * (1.0 - 2.0 * zeta * zeta).sqrt();
        let a_peak = g / (2.0 * zeta * f0 * f0 * (1.0 - zeta * zeta).sqrt());
        assert!((r.frequency_hz - f_peak).abs() < 1e-9, "{r:?}");
        assert!((r.peak_m / a_peak - 1.0).abs() < 1e-9, "{r:?}");
        assert!((r.damping_ratio - zeta).abs() < 1e-9, "{r:?}");
        let crossing = phase_crossing(&steps).unwrap();
        assert!((crossing - f0).abs() < 0.05, "{crossing}");
        assert_eq!(r.method, "single-mode fit");
        assert!(r.misfit < 1e-9);
        // Not bracketed: refused.
        assert!(resonance(&steps[..6]).is_err());
        // A flattened top (a layer lifting off caps the response): the largest step, said so.
        let mut flat = steps.clone();
        for p in flat
            .iter_mut()
            .filter(|p| p.frequency_hz >= 42.0 && p.frequency_hz <= 47.0)
        {
            p.amplitude_m = flat_cap(p.frequency_hz);
        }
        let r = resonance(&flat).unwrap();
        assert_eq!(
            (r.method, r.frequency_hz, r.frequency_error_hz),
            ("largest step", 42.0, 0.5)
        );
    }

    /// A plateau falling slowly from 42 Hz, as the 30 mN sweep of gleb-forced-vibration.
    fn flat_cap(f: f64) -> f64 {
        3e-4 * (1.0 - 0.02 * (f - 42.0))
    }

    #[test]
    fn the_harmonic_fit_reads_amplitude_and_lag() {
        let phi: Vec<f64> = (0..200).map(|i| 0.1 * i as f64).collect();
        let y: Vec<f64> = phi.iter().map(|p| 2e-4 * (p - 0.7).sin() - 1e-3).collect();
        let (a, b, c, rms) = fit_harmonic(&phi, &y).unwrap();
        let (amp, lag) = amplitude_lag(a, b);
        assert!(
            (amp - 2e-4).abs() < 1e-15 && (lag - 0.7).abs() < 1e-12 && (c + 1e-3).abs() < 1e-15
        );
        assert!(rms < 1e-15);
    }
}
