//! The exact step of one damped modal oscillator under a load linear in time.
//!
//! `q'' + c q' + omega^2 q = f(t)`, with `f` linear from `f0` at the start of the step to `f1`
//! at its end (a held interface force has `f0 = f1`). The solution at the step's end is linear
//! in `(q0, v0, f0, f1)`; its coefficients are functions of `(omega, c, h)` only, computed once per
//! step size. With the impulse response `k` (`k(0) = 0`, `k'(0) = 1`) and its integrals
//! `I0 = int_0^h k`, `I1 = int_0^h u k(u) du`:
//!
//! `q1 = (k' + c k) q0 + k v0 + (I1/h) f0 + (I0 - I1/h) f1`,
//! `v1 = -omega^2 k q0 + k' v0 + (k - I0/h) f0 + (I0/h) f1`.
//!
//! For short steps (`omega h` and `c h` at most 1) `k` and its integrals come from their power
//! series, which converge fast there and avoid the cancellation of the closed forms; otherwise
//! `k` is the closed form of its regime (under-, critically or over-damped) and `I0`, `I1`
//! follow from the oscillator equation integrated once and twice. This covers rigid-body modes
//! (`omega = 0`), with or without mass-proportional damping, in the series branch.

/// Coefficients of the exact step of one mode (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepCoefficients {
    /// `q1 = qq q0 + qv v0 + qf0 f0 + qf1 f1`.
    pub qq: f64,
    /// See [`StepCoefficients::qq`].
    pub qv: f64,
    /// See [`StepCoefficients::qq`].
    pub qf0: f64,
    /// See [`StepCoefficients::qq`].
    pub qf1: f64,
    /// `v1 = vq q0 + vv v0 + vf0 f0 + vf1 f1`.
    pub vq: f64,
    /// See [`StepCoefficients::vq`].
    pub vv: f64,
    /// See [`StepCoefficients::vq`].
    pub vf0: f64,
    /// See [`StepCoefficients::vq`].
    pub vf1: f64,
    /// `int_0^h q dt = iq q0 + iv v0 + if0 f0 + if1 f1` (the work of a load varying over the
    /// step needs it).
    pub iq: f64,
    /// See [`StepCoefficients::iq`].
    pub iv: f64,
    /// See [`StepCoefficients::iq`].
    pub if0: f64,
    /// See [`StepCoefficients::iq`].
    pub if1: f64,
}

/// An oscillator step the closed forms cannot take accurately: a slow mode damped so heavily
/// that `c h > 1` while `omega h < 0.3`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Overdamped {
    /// `omega h`.
    pub omega_h: f64,
    /// `c h`.
    pub c_h: f64,
}

/// The impulse response and its integrals at `h`: `k, k', I0, I1, J0 = int_0^h I0(u) du,
/// J1 = int_0^h u I0(u) du`, by power series (`omega h, c h <= 1`, where 32 terms suffice).
fn series(omega2: f64, c: f64, h: f64) -> [f64; 6] {
    // k(u) = sum_j a_j u^j / j!, a_1 = 1, a_{j+2} = -c a_{j+1} - omega^2 a_j.
    let (mut a_prev, mut a) = (0.0_f64, 1.0_f64); // a_0, a_1
    let mut hj_fact = h; // h^j / j!
    let mut out = [0.0; 6];
    let mut j = 1usize;
    loop {
        let jf = j as f64;
        let terms = [
            a * hj_fact,                                         // k
            a * hj_fact * jf / h,                                // k' = sum a_j h^{j-1}/(j-1)!
            a * hj_fact * h / (jf + 1.0),                        // I0
            a * hj_fact * h * h / (jf + 2.0),                    // I1
            a * hj_fact * h * h / ((jf + 1.0) * (jf + 2.0)),     // J0
            a * hj_fact * h * h * h / ((jf + 1.0) * (jf + 3.0)), // J1
        ];
        for (o, t) in out.iter_mut().zip(terms) {
            *o += t;
        }
        // |a_j h^j| <= (1.62 max(omega h, c h))^j: 32 terms leave less than 1e-26.
        if j == 32 {
            break;
        }
        let a_next = -c * a - omega2 * a_prev;
        a_prev = a;
        a = a_next;
        j += 1;
        hj_fact *= h / j as f64;
    }
    out
}

/// `e^{-c h/2}` times `sin(nu h)/nu` and `cos(nu h)`, with `nu^2 = omega^2 - c^2/4` of any
/// sign (hyperbolic when overdamped, the limit `h`, `1` when critical).
fn free_response(omega2: f64, c: f64, h: f64) -> (f64, f64) {
    let sigma = 0.5 * c;
    let d = omega2 - sigma * sigma;
    let x = d * h * h;
    if x.abs() < 1e-4 {
        // sin(nu h)/nu and cos(nu h) to O(x^3): the error is below 1e-16.
        let decay = (-sigma * h).exp();
        let s = h * (1.0 - x / 6.0 + x * x / 120.0 - x * x * x / 5040.0);
        let co = 1.0 - x / 2.0 + x * x / 24.0 - x * x * x / 720.0;
        (decay * s, decay * co)
    } else if d > 0.0 {
        let nu = d.sqrt();
        let decay = (-sigma * h).exp();
        let (s, co) = (nu * h).sin_cos();
        (decay * s / nu, decay * co)
    } else {
        // Two decaying exponentials, so nothing overflows: e^{-(sigma -+ mu) h}.
        let mu = (-d).sqrt();
        let slow = (-(sigma - mu) * h).exp();
        let fast = (-(sigma + mu) * h).exp();
        (0.5 * (slow - fast) / mu, 0.5 * (slow + fast))
    }
}

impl StepCoefficients {
    /// The exact step of size `h > 0` of the mode with circular frequency `omega` (rad/s) and
    /// damping coefficient `c = 2 zeta omega` (1/s).
    pub fn new(omega: f64, c: f64, h: f64) -> Result<StepCoefficients, Overdamped> {
        let omega2 = omega * omega;
        let (omega_h, c_h) = (omega * h, c * h);
        let (k, kd, i0, i1, iq_k) = if omega_h <= 1.0 && c_h <= 1.0 {
            let [k, kd, i0, i1, j0, j1] = series(omega2, c, h);
            // int_0^h q = q0 (k + c I0) + v0 I0 + f1 J0 + (f0 - f1) J1 / h.
            (k, kd, i0, i1, Some((j0, j1)))
        } else if omega_h >= 0.3 {
            let (s, co) = free_response(omega2, c, h);
            let k = s;
            let kd = co - 0.5 * c * s;
            // The oscillator equation integrated once, and once after multiplying by u.
            let i0 = (1.0 - kd - c * k) / omega2;
            let i1 = (k - h * kd - c * h * k + c * i0) / omega2;
            (k, kd, i0, i1, None)
        } else {
            return Err(Overdamped { omega_h, c_h });
        };
        let mut s = StepCoefficients {
            qq: kd + c * k,
            qv: k,
            qf0: i1 / h,
            qf1: i0 - i1 / h,
            vq: -omega2 * k,
            vv: kd,
            vf0: k - i0 / h,
            vf1: i0 / h,
            iq: 0.0,
            iv: 0.0,
            if0: 0.0,
            if1: 0.0,
        };
        match iq_k {
            Some((j0, j1)) => {
                s.iq = k + c * i0;
                s.iv = i0;
                s.if0 = j1 / h;
                s.if1 = j0 - j1 / h;
            }
            None => {
                // int q = (int f - (v1 - v0) - c (q1 - q0)) / omega^2, int f = h (f0 + f1) / 2.
                s.iq = (-s.vq - c * (s.qq - 1.0)) / omega2;
                s.iv = (-(s.vv - 1.0) - c * s.qv) / omega2;
                s.if0 = (0.5 * h - s.vf0 - c * s.qf0) / omega2;
                s.if1 = (0.5 * h - s.vf1 - c * s.qf1) / omega2;
            }
        }
        Ok(s)
    }

    /// `(q1, v1, int_0^h q dt)` from `(q0, v0)` under a load linear from `f0` to `f1`.
    pub fn apply(&self, q0: f64, v0: f64, f0: f64, f1: f64) -> (f64, f64, f64) {
        (
            self.qq * q0 + self.qv * v0 + self.qf0 * f0 + self.qf1 * f1,
            self.vq * q0 + self.vv * v0 + self.vf0 * f0 + self.vf1 * f1,
            self.iq * q0 + self.iv * v0 + self.if0 * f0 + self.if1 * f1,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The oscillator integrated by classical Runge-Kutta with many substeps, and the integral
    /// of q by Simpson's rule on the same substeps: an independent reference.
    fn reference(omega: f64, c: f64, h: f64, x: [f64; 4]) -> (f64, f64, f64) {
        let [mut q, mut v, f0, f1] = x;
        let n = 20_000;
        let dt = h / n as f64;
        let f = |t: f64| f0 + (f1 - f0) * t / h;
        let acc = |t: f64, q: f64, v: f64| f(t) - c * v - omega * omega * q;
        let mut integral = 0.0;
        for i in 0..n {
            let t = i as f64 * dt;
            let (k1q, k1v) = (v, acc(t, q, v));
            let (k2q, k2v) = (
                v + 0.5 * dt * k1v,
                acc(t + 0.5 * dt, q + 0.5 * dt * k1q, v + 0.5 * dt * k1v),
            );
            let (k3q, k3v) = (
                v + 0.5 * dt * k2v,
                acc(t + 0.5 * dt, q + 0.5 * dt * k2q, v + 0.5 * dt * k2v),
            );
            let (k4q, k4v) = (v + dt * k3v, acc(t + dt, q + dt * k3q, v + dt * k3v));
            let mid = q + 0.5 * dt * k1q + 0.125 * dt * dt * k1v;
            let q1 = q + dt / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
            integral += dt / 6.0 * (q + 4.0 * mid + q1);
            q = q1;
            v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
        (q, v, integral)
    }

    #[test]
    fn matches_runge_kutta_in_every_regime() {
        let h = 1e-3;
        // (omega, c): rigid, rigid damped, slow, fast, under-, critically, over-damped, and the
        // two sides of the series/closed-form switch.
        let cases = [
            (0.0, 0.0),
            (0.0, 300.0),
            (50.0, 0.0),
            (999.0, 0.0),
            (1001.0, 0.0),
            (8000.0, 0.0),
            (8000.0, 400.0),
            (3000.0, 6000.0),
            (3000.0, 20000.0),
            (600.0, 999.0),
            (600.0, 1001.0),
        ];
        for (omega, c) in cases {
            let s = StepCoefficients::new(omega, c, h).unwrap();
            for x in [
                [1e-3, 0.0, 0.0, 0.0],
                [0.0, 1.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, 1.0],
                [2e-4, -0.3, 2.0, -5.0],
            ] {
                let got = s.apply(x[0], x[1], x[2], x[3]);
                let want = reference(omega, c, h, x);
                let scale_q = want
                    .0
                    .abs()
                    .max(1e-3 * (x[0].abs() + h * x[1].abs() + h * h * (x[2].abs() + x[3].abs())));
                let scale_v = want
                    .1
                    .abs()
                    .max(1e-3 * (x[1].abs() + h * (x[2].abs() + x[3].abs()) + omega * x[0].abs()));
                let scale_i = want.2.abs().max(1e-3 * h * scale_q);
                assert!(
                    (got.0 - want.0).abs() <= 1e-9 * scale_q,
                    "q, {omega} {c} {x:?}: {got:?} vs {want:?}"
                );
                assert!(
                    (got.1 - want.1).abs() <= 1e-9 * scale_v,
                    "v, {omega} {c} {x:?}: {got:?} vs {want:?}"
                );
                assert!(
                    (got.2 - want.2).abs() <= 1e-9 * scale_i,
                    "int q, {omega} {c} {x:?}: {got:?} vs {want:?}"
                );
            }
        }
    }

    #[test]
    fn undamped_free_vibration_is_a_rotation() {
        // Many steps of any size reproduce cos(omega t) exactly (to round-off per step).
        let omega = 2.0 * std::f64::consts::PI * 131.0;
        for h in [1e-6, 1.5e-4, 3e-3] {
            let s = StepCoefficients::new(omega, 0.0, h).unwrap();
            let (mut q, mut v) = (1.0, 0.0);
            let n = 1000;
            for _ in 0..n {
                (q, v, _) = s.apply(q, v, 0.0, 0.0);
            }
            let t = n as f64 * h;
            assert!((q - (omega * t).cos()).abs() < 1e-11, "h {h}: {q}");
            assert!(
                (v + omega * (omega * t).sin()).abs() < 1e-11 * omega,
                "h {h}: {v}"
            );
        }
    }

    #[test]
    fn heavy_damping_of_a_slow_mode_is_refused() {
        assert!(StepCoefficients::new(10.0, 5000.0, 1e-3).is_err());
    }
}

/// Generalized-alpha (Chung and Hulbert 1993) for one mode, the opt-in alternative to the exact
/// step: `alpha_m = (2 rho - 1)/(rho + 1)`, `alpha_f = rho/(rho + 1)`, `gamma = 1/2 - alpha_m +
/// alpha_f`, `beta = (1 - alpha_m + alpha_f)^2 / 4` (fem-solver's parameters), the load taken at
/// the `1 - alpha_f` point of the step. Second order; spectral radius `rho_inf` at infinite
/// `omega dt`; `rho_inf = 1` is the trapezoidal rule, whose energy balance closes exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeneralizedAlpha {
    alpha_m: f64,
    alpha_f: f64,
    gamma: f64,
    beta: f64,
}

impl GeneralizedAlpha {
    /// The scheme of spectral radius `rho_inf` in [0, 1].
    pub fn new(rho_inf: f64) -> GeneralizedAlpha {
        let alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
        let alpha_f = rho_inf / (rho_inf + 1.0);
        GeneralizedAlpha {
            alpha_m,
            alpha_f,
            gamma: 0.5 - alpha_m + alpha_f,
            beta: 0.25 * (1.0 - alpha_m + alpha_f).powi(2),
        }
    }

    /// `(q1, v1, a1)` of `q'' + c q' + omega^2 q = f` from `(q0, v0, a0)` over `h`, the load
    /// linear from `f0` to `f1`.
    #[allow(clippy::too_many_arguments)] // the state, the load and the mode, as the formula reads
    pub fn step(
        &self,
        omega: f64,
        c: f64,
        h: f64,
        q0: f64,
        v0: f64,
        a0: f64,
        f0: f64,
        f1: f64,
    ) -> (f64, f64, f64) {
        let GeneralizedAlpha {
            alpha_m: am,
            alpha_f: af,
            gamma,
            beta,
        } = *self;
        let w2 = omega * omega;
        let q_pred = q0 + h * v0 + h * h * (0.5 - beta) * a0;
        let v_pred = v0 + h * (1.0 - gamma) * a0;
        let lhs = (1.0 - am) + (1.0 - af) * (c * gamma * h + w2 * beta * h * h);
        let rhs = (1.0 - af) * f1 + af * f0
            - am * a0
            - c * ((1.0 - af) * v_pred + af * v0)
            - w2 * ((1.0 - af) * q_pred + af * q0);
        let a1 = rhs / lhs;
        (q_pred + beta * h * h * a1, v_pred + gamma * h * a1, a1)
    }
}

#[cfg(test)]
mod generalized_alpha_tests {
    use super::*;

    #[test]
    fn spectral_radius_at_high_frequency_is_rho_inf() {
        for rho in [0.0, 0.3, 0.8, 1.0] {
            let ga = GeneralizedAlpha::new(rho);
            // Free response at omega h = 1e5: the amplitude ratio over many steps.
            let (omega, h) = (1e5, 1.0);
            let (mut q, mut v) = (1.0, 0.0);
            let mut a = -omega * omega * q;
            let mut norms = Vec::new();
            for _ in 0..300 {
                (q, v, a) = ga.step(omega, 0.0, h, q, v, a, 0.0, 0.0);
                norms.push((q * q * omega * omega + v * v + a * a / (omega * omega)).sqrt());
            }
            // At infinite frequency the eigenvalue -rho_inf is triple (a Jordan block: the norm
            // goes like n^2 rho^n), so the ratio over steps 100..300 is rho (300/100)^(1/100):
            // within 1 % of rho. rho_inf = 0 annihilates the state: then the ratio is 0.
            let ratio = if norms[99] > 0.0 {
                (norms[299] / norms[99]).powf(1.0 / 200.0)
            } else {
                0.0
            };
            assert!(
                (ratio - rho).abs() <= 0.012 * rho + 1e-3,
                "rho_inf {rho}: {ratio}"
            );
        }
    }

    #[test]
    fn second_order_in_time() {
        let omega = 2.0 * std::f64::consts::PI;
        let err = |n: usize| {
            let ga = GeneralizedAlpha::new(0.0);
            let h = 1.0 / n as f64;
            let (mut q, mut v, mut a) = (1.0, 0.0, -omega * omega);
            for _ in 0..n {
                (q, v, a) = ga.step(omega, 0.0, h, q, v, a, 0.0, 0.0);
            }
            (q - 1.0_f64).abs() + (v / omega).abs()
        };
        let order = (err(64) / err(128)).log2();
        assert!((order - 2.0).abs() < 0.1, "{order}");
    }
}
