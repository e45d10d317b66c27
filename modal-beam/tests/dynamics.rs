//! Time response: free vibration exact in time at any step size, a damped harmonic drive
//! against the closed-form modal response, and the energy balance of the interface forces.

mod common;

use common::*;
use interface::{Field, Participant};
use modal_beam::{End, ModalBeam};

fn start(b: &mut ModalBeam) -> usize {
    let n = b.declare().vertices.unwrap();
    b.initialize(n).unwrap();
    n
}

fn observable(b: &ModalBeam, name: &str) -> f64 {
    let d = b.declare();
    let mut obs = vec![0.0; d.observables.len()];
    b.observe(&mut obs);
    obs[d.observables.iter().position(|n| n == name).unwrap()]
}

#[test]
fn free_vibration_is_exact_in_time_at_any_step() {
    // A released deflection q0 (every mode excited, rigid ones at rest): w(x, t) = sum
    // phi_n(x) q0_n cos(omega_n t). Steps of a third of the first period down to a small
    // fraction of the highest give the same values to round-off: the error does not depend on
    // dt (tolerance 1e-11 of the amplitude after up to 3000 steps).
    for ends in all_ends() {
        for modes in [4, 15] {
            let mut b = beam(ends, modes, "");
            start(&mut b);
            let q0: Vec<f64> = (1..=modes).map(|n| 1e-3 / (n * n) as f64).collect();
            let period = std::f64::consts::TAU
                / b.modes()
                    .iter()
                    .map(|m| m.omega)
                    .find(|&w| w > 0.0)
                    .unwrap();
            let x = 0.37 * LENGTH;
            let amplitude: f64 = b
                .modes()
                .iter()
                .zip(&q0)
                .map(|(m, q)| (m.eval(x, 0) * q).abs())
                .sum();
            for dt in [period / 3.1, period / 97.0, period / 1000.0] {
                let mut b = b.clone();
                b.set_modal_state(&q0, &vec![0.0; modes]).unwrap();
                let steps = (3.0 * period / dt) as usize;
                for k in 0..steps {
                    b.do_step(k as f64 * dt, dt).unwrap();
                }
                let t = steps as f64 * dt;
                let want: f64 = b
                    .modes()
                    .iter()
                    .zip(&q0)
                    .map(|(m, q)| m.eval(x, 0) * q * (m.omega * t).cos())
                    .sum();
                let got = b.deflection(x);
                assert!(
                    (got - want).abs() < 1e-11 * amplitude,
                    "{ends:?} {modes} modes dt {dt:e}: {got} vs {want}"
                );
            }
        }
    }
}

/// The complete response from rest of `q'' + 2 zeta w q' + w^2 q = p sin(W t)`.
fn driven(p: f64, w: f64, zeta: f64, big_w: f64, t: f64) -> f64 {
    let d = (w * w - big_w * big_w).powi(2) + (2.0 * zeta * w * big_w).powi(2);
    let (a_s, a_c) = (
        p * (w * w - big_w * big_w) / d,
        -p * 2.0 * zeta * w * big_w / d,
    );
    // q_ss = a_s sin(W t) + a_c cos(W t); the transient cancels its value and rate at 0.
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let a = -a_c;
    let bb = (zeta * w * a - a_s * big_w) / wd;
    a_s * (big_w * t).sin()
        + a_c * (big_w * t).cos()
        + (-zeta * w * t).exp() * (a * (wd * t).cos() + bb * (wd * t).sin())
}

#[test]
fn harmonic_drive_matches_the_damped_closed_form_at_second_order() {
    // A point force F sin(W t) at 0.3 L, W between the first two modes, 2 % damping. The beam
    // sees the sine as linear between step ends, so its error is O((W dt)^2): asserted below
    // 1e-3 of the amplitude at 400 steps per drive period, and falling 4x per halving of dt.
    let zeta = 0.02;
    for ends in [
        [End::Clamped, End::Clamped],
        [End::Pinned, End::Free],
        [End::Sliding, End::Clamped],
        [End::Free, End::Free],
    ] {
        let modes = 10;
        let probe = 0.8 * LENGTH;
        let b0 = beam(ends, modes, "");
        let elastic: Vec<f64> = b0
            .modes()
            .iter()
            .filter(|m| !m.is_rigid())
            .map(|m| m.omega)
            .collect();
        let big_w = 0.5 * (elastic[0] + elastic[1]);
        let f_hz = big_w / std::f64::consts::TAU;
        let text = format!(
            "damping_ratio = {zeta}\nprobes = [{probe}]\n[[beam.loads]]\nkind = \"point\"\nx = {}\nfy = 1.5\ntime = {{ kind = \"sine\", frequency = {f_hz} }}",
            0.3 * LENGTH
        );
        let t_end = 6.0 * std::f64::consts::TAU / big_w;
        let mut errors = Vec::new();
        for per_period in [400.0, 800.0, 1600.0] {
            let mut b = beam(ends, modes, &text);
            start(&mut b);
            let dt = std::f64::consts::TAU / big_w / per_period;
            let steps = (t_end / dt).round() as usize;
            let mut worst = 0.0_f64;
            let mut peak = 0.0_f64;
            for k in 0..steps {
                b.do_step(k as f64 * dt, dt).unwrap();
                let t = (k + 1) as f64 * dt;
                let want: f64 = b
                    .modes()
                    .iter()
                    .map(|m| {
                        let p = 1.5 * m.eval(0.3 * LENGTH, 0);
                        let q = if m.is_rigid() {
                            // q'' = p sin(W t) from rest.
                            p * (t / big_w - (big_w * t).sin() / (big_w * big_w))
                        } else {
                            driven(p, m.omega, zeta, big_w, t)
                        };
                        m.eval(probe, 0) * q
                    })
                    .sum();
                let got = observable(&b, &format!("w_at_{probe}"));
                worst = worst.max((got - want).abs());
                peak = peak.max(want.abs());
            }
            errors.push(worst / peak);
        }
        let rates: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        eprintln!("{ends:?}: relative errors {errors:?}, orders {rates:?}");
        assert!(errors[0] < 1e-3, "{ends:?}: {errors:?}");
        for r in rates {
            assert!((r - 2.0).abs() < 0.2, "{ends:?}: order {r}");
        }
    }
}

#[test]
fn interface_work_equals_the_energy_of_an_undamped_beam() {
    // Arbitrary force fields (x and y), held over steps of varying size: K + E = interface_work
    // to round-off (1e-12 of the work), every end pair including those with rigid-body modes.
    let mut seed = 12345_u64;
    let mut rand = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for ends in all_ends() {
        for modes in [3, 25] {
            let mut b = beam(ends, modes, "");
            let n = start(&mut b);
            let mut t = 0.0;
            let mut peak = 0.0_f64;
            for k in 0..200 {
                if k % 7 == 0 {
                    let f: Vec<[f64; 2]> = (0..n).map(|_| [0.05 * rand(), rand()]).collect();
                    b.read(Field::Force, &f).unwrap();
                }
                let dt = 1e-4 * (1.0 + rand());
                b.do_step(t, dt).unwrap();
                t += dt;
                peak = peak.max(observable(&b, "interface_work").abs());
            }
            let w = observable(&b, "interface_work");
            let e = observable(&b, "kinetic_energy") + observable(&b, "elastic_energy");
            assert!(peak > 0.0);
            assert!(
                (w - e).abs() < 1e-12 * peak,
                "{ends:?} {modes}: W {w} vs K + E {e}"
            );
        }
    }
}

#[test]
fn interface_work_is_the_work_on_the_reported_surface() {
    // sum over steps of F . (x(t + dt) - x(t)) with the reported positions, as the protocol
    // defines it: equal to the reported interface_work.
    for ends in [[End::Clamped, End::Free], [End::Free, End::Free]] {
        let mut b = beam(ends, 10, "");
        let n = start(&mut b);
        let f: Vec<[f64; 2]> = (0..n)
            .map(|i| [0.01 * (i as f64).sin(), -0.2 + 0.1 * (i as f64 * 0.3).cos()])
            .collect();
        b.read(Field::Force, &f).unwrap();
        let mut x0 = vec![[0.0; 2]; n];
        b.write(Field::Position, &mut x0).unwrap();
        let mut work = 0.0;
        for k in 0..50 {
            b.do_step(k as f64 * 1e-4, 1e-4).unwrap();
            let mut x1 = vec![[0.0; 2]; n];
            b.write(Field::Position, &mut x1).unwrap();
            work += f
                .iter()
                .zip(x1.iter().zip(&x0))
                .map(|(f, (a, b))| f[0] * (a[0] - b[0]) + f[1] * (a[1] - b[1]))
                .sum::<f64>();
            x0 = x1;
        }
        let reported = observable(&b, "interface_work");
        assert!(
            (work - reported).abs() < 1e-9 * reported.abs(),
            "{ends:?}: {work} vs {reported}"
        );
    }
}

#[test]
fn scene_loads_and_damping_keep_the_balance() {
    // A sine point load and a ramped moment (their work integrated exactly over each step) on
    // an undamped beam: K + E = external_work to round-off. With Rayleigh damping the reported
    // dissipation never decreases, and the run is stable.
    let loads = "[[beam.loads]]\nkind = \"point\"\nx = 0.2\nfy = 3.0\ntime = { kind = \"sine\", frequency = 90.0 }\n\
                 [[beam.loads]]\nkind = \"point\"\nx = 0.4\nmoment = 0.05\ntime = { kind = \"ramp\", duration = 0.004 }\n\
                 [[beam.loads]]\nkind = \"distributed\"\nfy = -4.0\nfrom = 0.1\nto = 0.3";
    for ends in [
        [End::Clamped, End::Clamped],
        [End::Free, End::Sliding],
        [End::Pinned, End::Free],
    ] {
        let mut b = beam(ends, 20, loads);
        start(&mut b);
        for k in 0..400 {
            b.do_step(k as f64 * 5e-5, 5e-5).unwrap();
        }
        let w = observable(&b, "external_work");
        let e = observable(&b, "kinetic_energy") + observable(&b, "elastic_energy");
        assert!(w.abs() > 0.0);
        assert!((w - e).abs() < 1e-11 * e, "{ends:?}: W {w} vs K + E {e}");
        assert!(b.energy_balance_residual().abs() < 1e-11 * e);

        let mut d = beam(
            ends,
            20,
            &format!("damping = {{ alpha = 20.0, beta = 1e-6 }}\n{loads}"),
        );
        start(&mut d);
        let mut last = 0.0;
        for k in 0..400 {
            d.do_step(k as f64 * 5e-5, 5e-5).unwrap();
            let now = observable(&d, "damping_dissipation");
            assert!(
                now >= last - 1e-15 * now.abs(),
                "{ends:?} step {k}: dissipation fell {last} -> {now}"
            );
            last = now;
        }
        assert!(last > 0.0);
    }
}

#[test]
fn a_stepped_sine_settles_on_the_damped_steady_state_at_each_step() {
    // A midspan point force F a_k sin(phase) stepped through 0.8, 1.0 and 1.25 times the first
    // frequency (the forced-vibration study's drive), 5 % damping in every mode. Each dwell is
    // 40 first-mode periods, so the transient left by the step falls by exp(-0.05 * 2 pi * 30)
    // = 8e-5 before the last 10 periods, where the response's amplitude at the drive's own phase
    // (least squares on sin, cos and a constant) must equal the closed-form steady state
    // F |sum_n phi_n(x0) phi_n(xp) / (w_n^2 - W^2 + 2 i zeta w_n W)| within 1e-3 (at 400 steps
    // per first-mode period the sine's linearisation over a step costs about 1e-5, the transient
    // 1e-4). The second sweep at twice the amplitude doubles every step's response.
    let zeta = 0.05;
    let ends = [End::Clamped, End::Clamped];
    let b0 = beam(ends, 10, "");
    let w1 = b0.modes()[0].omega;
    let f1 = w1 / std::f64::consts::TAU;
    let (x0, probe) = (0.5 * LENGTH, 0.3 * LENGTH);
    let ratios = [0.8, 1.0, 1.25];
    let freqs: Vec<f64> = ratios.iter().map(|r| r * f1).collect();
    let dwell = 40.0 / f1;
    let start_t = 0.1 / f1;
    let amps = [1.0, 2.0];
    let freq_list = freqs
        .iter()
        .map(|f| format!("{f:?}"))
        .collect::<Vec<_>>()
        .join(", ");
    let text = format!(
        "damping_ratio = {zeta}\nprobes = [{probe}]\n[[beam.loads]]\nkind = \"point\"\nx = {x0}\nfy = 0.7\n\
         time = {{ kind = \"stepped-sine\", start = {start_t:?}, dwell = {dwell:?}, frequencies = [{freq_list}], amplitudes = [1.0, 2.0] }}"
    );
    let mut b = beam(ends, 10, &text);
    start(&mut b);
    let dt = 1.0 / f1 / 400.0;
    let steps = ((start_t + 6.0 * dwell) / dt).ceil() as usize;
    // Per step of the drive: the normal equations of w = a sin + c cos + d over its last 10
    // periods of the first mode.
    let mut sums = vec![[0.0_f64; 9]; 6];
    for k in 0..steps {
        b.do_step(k as f64 * dt, dt).unwrap();
        let t = (k + 1) as f64 * dt;
        let Some((step, _, _, phase)) =
            modal_beam::loads::stepped_sine_state(start_t, dwell, &freqs, &amps, t)
        else {
            continue;
        };
        if t - start_t - step as f64 * dwell < dwell - 10.0 / f1 {
            continue;
        }
        let w = observable(&b, &format!("w_at_{probe}"));
        let (s, c) = phase.sin_cos();
        let e = &mut sums[step];
        for (i, v) in [s * s, s * c, s, c * c, c, 1.0, s * w, c * w, w]
            .iter()
            .enumerate()
        {
            e[i] += v;
        }
    }
    let mut measured = Vec::new();
    for (step, e) in sums.iter().enumerate() {
        // Solve the 3x3 symmetric system by Cramer's rule.
        let m = [[e[0], e[1], e[2]], [e[1], e[3], e[4]], [e[2], e[4], e[5]]];
        let r = [e[6], e[7], e[8]];
        let det = |m: [[f64; 3]; 3]| {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        };
        let d = det(m);
        let col = |j: usize| {
            let mut mm = m;
            for i in 0..3 {
                mm[i][j] = r[i];
            }
            det(mm) / d
        };
        let amplitude = col(0).hypot(col(1));
        let big_w = std::f64::consts::TAU * freqs[step % 3];
        let (mut re, mut im) = (0.0, 0.0);
        for mode in b0.modes() {
            let g = mode.eval(x0, 0) * mode.eval(probe, 0);
            let (a, c) = (
                mode.omega * mode.omega - big_w * big_w,
                2.0 * zeta * mode.omega * big_w,
            );
            re += g * a / (a * a + c * c);
            im -= g * c / (a * a + c * c);
        }
        let exact = 0.7 * amps[step / 3] * re.hypot(im);
        eprintln!("step {step}: {amplitude:e} m against {exact:e} m");
        assert!(
            (amplitude / exact - 1.0).abs() < 1e-3,
            "step {step} ({} f1, amplitude {}): {amplitude} m against {exact} m",
            ratios[step % 3],
            amps[step / 3]
        );
        measured.push(amplitude);
    }
    for k in 0..3 {
        assert!((measured[k + 3] / measured[k] - 2.0).abs() < 1e-3);
    }
}
