//! The report's signal analysis against synthetic signals whose answers are known exactly.
//!
//! Tolerances sit five to ten times above the scatter that the added noise alone causes (measured
//! over several seeds and quoted at each test), so a failure points at a bias of the method, not
//! at an unlucky noise draw.

use std::f64::consts::PI;

use coordinator::post::signal::{
    FitError, fit_damped_sine, fit_line, fit_line_in, load_cycle, peak, rate, spectrum,
    uniform_prefix,
};

/// Deterministic Gaussian noise: xorshift64* and the Box-Muller transform.
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let bits = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        (bits as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gaussian(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

fn grid(n: usize, dt: f64) -> Vec<f64> {
    (0..n).map(|i| 0.3 + i as f64 * dt).collect()
}

/// `A exp(-zeta w_n tau) cos(w_d tau + phi) + c` with `tau` from the first sample, plus noise.
struct Ringing {
    amplitude: f64,
    frequency_hz: f64,
    zeta: f64,
    phase: f64,
    offset: f64,
    noise: f64,
}

impl Ringing {
    fn sample(&self, t: &[f64], seed: u64) -> Vec<f64> {
        let mut noise = Noise(seed);
        let wn = 2.0 * PI * self.frequency_hz;
        let wd = wn * (1.0 - self.zeta * self.zeta).sqrt();
        t.iter()
            .map(|&ti| {
                let tau = ti - t[0];
                self.amplitude * (-self.zeta * wn * tau).exp() * (wd * tau + self.phase).cos()
                    + self.offset
                    + self.noise * noise.gaussian()
            })
            .collect()
    }
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn spectral_peak_of_a_steady_sine_is_found_between_bins() {
    // 23.7 cycles: the peak falls between FFT bins, so this exercises the interpolation.
    let (f, dt) = (37.3, 1e-3);
    let n = (23.7 / (f * dt)) as usize;
    let t = grid(n, dt);
    let y: Vec<f64> = t
        .iter()
        .map(|ti| 0.7 * (2.0 * PI * f * ti).sin() + 5.0)
        .collect();
    let p = peak(&spectrum(&y, dt, 8), None).unwrap();
    // The padded grid is 1/(8 T) = 0.5 % of f; a log-parabola on a Hann lobe is within a few
    // hundredths of a grid step, so 0.1 % leaves margin only for the method being right.
    assert!(relative(p.frequency_hz, f) < 1e-3, "{p:?}");
    // Amplitude scaling: a bin is at most 1/16 of a natural bin from the true peak, where the
    // Hann lobe has dropped by under 1 %.
    assert!(relative(p.amplitude, 0.7) < 0.02, "{p:?}");
}

#[test]
fn the_spectrum_removes_the_mean_and_reaches_the_nyquist_frequency() {
    let dt = 1e-3;
    let y = vec![3.0; 100];
    let s = spectrum(&y, dt, 4);
    assert!(s.amplitude.iter().all(|a| a.abs() < 1e-12));
    assert!((s.frequency_hz.last().unwrap() - 0.5 / dt).abs() < 1e-9);
    assert!(peak(&s, None).is_none(), "a constant has no peak");
}

#[test]
fn a_band_picks_the_weaker_of_two_modes() {
    let dt = 1e-3;
    let t = grid(4000, dt);
    let y: Vec<f64> = t
        .iter()
        .map(|ti| (2.0 * PI * 10.0 * ti).cos() + 0.3 * (2.0 * PI * 55.0 * ti).cos())
        .collect();
    let s = spectrum(&y, dt, 4);
    let strong = peak(&s, None).unwrap();
    let weak = peak(&s, Some((30.0, 80.0))).unwrap();
    assert!(relative(strong.frequency_hz, 10.0) < 1e-3, "{strong:?}");
    assert!(relative(weak.frequency_hz, 55.0) < 1e-3, "{weak:?}");
    assert!(relative(weak.amplitude, 0.3) < 0.03, "{weak:?}");
}

#[test]
fn damped_sine_fit_recovers_frequency_and_damping_of_twenty_noisy_cycles() {
    // 20 cycles at 40 samples a cycle, noise 2 % of the initial amplitude.
    let ringing = Ringing {
        amplitude: 1.2e-3,
        frequency_hz: 12.5,
        zeta: 0.02,
        phase: 0.7,
        offset: -2.0e-4,
        noise: 2.4e-5,
    };
    let dt = 1.0 / (40.0 * 12.5);
    let t = grid(800, dt);
    for seed in 1..=5 {
        let y = ringing.sample(&t, 0x9E37_79B9_7F4A_7C15 ^ seed);
        let fit = fit_damped_sine(&t, &y).unwrap();
        // With this noise and decay (the last cycles are 8 % of the first), the frequency
        // scatters by about 1e-4 and the damping ratio by about 0.4 % from seed to seed (the
        // Cramer-Rao bounds agree); the tolerances, 0.1 % and 3 %, are five to ten times that.
        assert!(
            relative(fit.natural_frequency_hz, 12.5) < 1e-3,
            "seed {seed}: {fit:?}"
        );
        assert!(
            relative(fit.damping_ratio, 0.02) < 0.03,
            "seed {seed}: {fit:?}"
        );
        assert!(
            relative(fit.amplitude, 1.2e-3) < 0.02,
            "seed {seed}: {fit:?}"
        );
        assert!((fit.phase - 0.7).abs() < 0.02, "seed {seed}: {fit:?}");
        assert!((fit.offset + 2.0e-4).abs() < 3.0e-6, "seed {seed}: {fit:?}");
        // A right fit leaves the noise: rms within 10 % of its standard deviation (800 samples
        // estimate it to 2.5 %).
        assert!(
            relative(fit.rms_residual, 2.4e-5) < 0.1,
            "seed {seed}: {fit:?}"
        );
        let damped = 12.5 * (1.0f64 - 0.02 * 0.02).sqrt();
        assert!(
            relative(fit.frequency_hz, damped) < 1e-3,
            "seed {seed}: {fit:?}"
        );
    }
}

#[test]
fn heavy_damping_is_fitted_from_a_poor_spectral_seed() {
    // zeta = 0.1: the motion dies within a few cycles, the spectral peak is broad and the
    // log decrement of the noise floor is meaningless, so the iteration has to do the work.
    // The fit lands within 5e-4 in frequency and 0.5 % in damping; the tolerances are 4x that.
    let ringing = Ringing {
        amplitude: 2.0,
        frequency_hz: 3.0,
        zeta: 0.1,
        phase: -2.0,
        offset: 0.5,
        noise: 0.01,
    };
    let dt = 1.0 / (50.0 * 3.0);
    let t = grid(1000, dt);
    let y = ringing.sample(&t, 42);
    let fit = fit_damped_sine(&t, &y).unwrap();
    assert!(relative(fit.natural_frequency_hz, 3.0) < 2e-3, "{fit:?}");
    assert!(relative(fit.damping_ratio, 0.1) < 0.02, "{fit:?}");
    assert!(relative(fit.rms_residual, 0.01) < 0.1, "{fit:?}");
}

#[test]
fn the_fit_refuses_what_it_cannot_fit() {
    let t = grid(100, 1e-3);
    assert_eq!(
        fit_damped_sine(&t, &vec![1.0; 100]).unwrap_err(),
        FitError::NoOscillation
    );
    assert!(matches!(
        fit_damped_sine(&t[..3], &[0.0, 1.0, 0.0]),
        Err(FitError::TooFewSamples(3))
    ));
    let mut gap: Vec<f64> = t.iter().map(|ti| (60.0 * ti).sin()).collect();
    gap[10] = f64::NAN; // a cell that did not parse
    assert_eq!(fit_damped_sine(&t, &gap).unwrap_err(), FitError::NonFinite);
    let mut uneven = t.clone();
    uneven[50] += 3e-4;
    let y: Vec<f64> = t.iter().map(|ti| (60.0 * ti).sin()).collect();
    assert_eq!(
        fit_damped_sine(&uneven, &y).unwrap_err(),
        FitError::NonUniform
    );
}

#[test]
fn uniform_prefix_stops_before_an_off_grid_last_row() {
    let mut t = grid(10, 1e-3);
    assert_eq!(uniform_prefix(&t), 10);
    t[9] = t[8] + 0.4e-3; // a run's last step that is not on the output interval
    assert_eq!(uniform_prefix(&t), 9);
}

#[test]
fn a_line_fit_gives_stiffness_and_how_straight_the_data_are() {
    let w: Vec<f64> = (0..20).map(|i| i as f64 * 1e-5).collect();
    let f: Vec<f64> = w.iter().map(|x| 3.0e5 * x + 0.2).collect();
    let exact = fit_line(&w, &f).unwrap();
    assert!(relative(exact.slope, 3.0e5) < 1e-12);
    assert!((exact.intercept - 0.2).abs() < 1e-9);
    assert!((exact.r_squared - 1.0).abs() < 1e-12);

    // A +a, -a, -a, +a scatter is orthogonal to both a constant and a ramp, so the slope and
    // intercept stay exact, and r^2 = explained / total = k^2 Sxx / (k^2 Sxx + n a^2).
    let a = 5.0;
    let noisy: Vec<f64> = f
        .iter()
        .enumerate()
        .map(|(i, v)| v + if i % 4 == 0 || i % 4 == 3 { a } else { -a })
        .collect();
    let fit = fit_line(&w, &noisy).unwrap();
    assert!(relative(fit.slope, 3.0e5) < 1e-9, "{fit:?}");
    assert!((fit.intercept - 0.2).abs() < 1e-9, "{fit:?}");
    let mean = w.iter().sum::<f64>() / 20.0;
    let sxx: f64 = w.iter().map(|x| (x - mean) * (x - mean)).sum();
    let explained = 3.0e5f64.powi(2) * sxx;
    let expected = explained / (explained + 20.0 * a * a);
    assert!(
        (fit.r_squared - expected).abs() < 1e-9,
        "{fit:?} vs {expected}"
    );
    assert!(fit.r_squared < 0.95, "the scatter must show: {fit:?}");
    assert!(
        fit_line(&[1.0, 1.0], &[0.0, 2.0]).is_none(),
        "vertical data have no slope"
    );
}

#[test]
fn a_range_isolates_the_branch_of_interest() {
    // Soft settling (2 N/m) up to x = 1, then the stiff response (5 N/m).
    let x: Vec<f64> = (0..=40).map(|i| i as f64 * 0.05).collect();
    let y: Vec<f64> = x
        .iter()
        .map(|&v| {
            if v <= 1.0 {
                2.0 * v
            } else {
                2.0 + 5.0 * (v - 1.0)
            }
        })
        .collect();
    let stiff = fit_line_in(&x, &y, (1.0, 2.0)).unwrap();
    assert!(relative(stiff.slope, 5.0) < 1e-12, "{stiff:?}");
    assert_eq!(stiff.points, 21);
    let all = fit_line(&x, &y).unwrap();
    assert!(
        all.r_squared < 0.99,
        "the kinked record is not one line: {all:?}"
    );
}

#[test]
fn a_load_cycle_separates_loading_from_unloading() {
    // Load at 1e5 N/m to w = 2 mm (200 N), unload at 4e5 N/m to zero force: the loop is a
    // triangle of area 0.5 * 200 N * (2 mm - 0.5 mm) = 0.15 J.
    let mut w = Vec::new();
    let mut f = Vec::new();
    for i in 0..=20 {
        w.push(i as f64 * 1e-4);
        f.push(1e5 * i as f64 * 1e-4);
    }
    for i in 1..=20 {
        let force = 200.0 * (1.0 - i as f64 / 20.0);
        f.push(force);
        w.push(2e-3 - (200.0 - force) / 4e5);
    }
    let cycle = load_cycle(&w, &f).unwrap();
    assert_eq!(cycle.turning_point, 20);
    assert!(relative(cycle.loading_secant, 1e5) < 1e-12, "{cycle:?}");
    assert!(relative(cycle.unloading_secant, 4e5) < 1e-12, "{cycle:?}");
    assert!(relative(cycle.net_work, 0.15) < 1e-9, "{cycle:?}");
}

#[test]
fn the_rate_of_a_cumulative_impulse_is_the_force() {
    // I(t) = 3 t + 2 t^2: central differences are exact for a quadratic inside, the one-sided
    // ends are off by the curvature term 2 * dt.
    let t = grid(11, 0.1);
    let impulse: Vec<f64> = t.iter().map(|x| 3.0 * x + 2.0 * x * x).collect();
    let force = rate(&t, &impulse);
    for i in 1..10 {
        assert!(
            (force[i] - (3.0 + 4.0 * t[i])).abs() < 1e-12,
            "{i}: {}",
            force[i]
        );
    }
    assert!((force[0] - (3.0 + 4.0 * t[0] + 2.0 * 0.1)).abs() < 1e-12);
}
