//! Chung-Hulbert generalized-alpha (J. Chung, G. M. Hulbert, J. Appl. Mech. 60, 1993).
//!
//! Equilibrium is enforced at intermediate points,
//! `M a(1-am) + C v(1-af) + K d(1-af) = f(1-af)` with `x(1-a) = (1-a) x1 + a x0`, together with
//! the Newmark updates. Choosing `am = (2 rho - 1)/(rho + 1)`, `af = rho/(rho + 1)`,
//! `gamma = 1/2 - am + af`, `beta = (1 - am + af)^2 / 4` gives second order accuracy,
//! unconditional stability and the spectral radius `rho` (= `rho_inf`) as `omega dt -> infinity`,
//! with the least low-frequency damping for that high-frequency damping.

use super::{Advanced, State, StepWork, damping_work};
use crate::assembly::{Cholesky, dot};
use crate::beam::Beam;

/// The scheme's parameters for one `rho_inf`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameters {
    /// Weight of the old acceleration in the inertia term.
    pub alpha_m: f64,
    /// Weight of the old state in the internal and external forces.
    pub alpha_f: f64,
    /// Newmark gamma.
    pub gamma: f64,
    /// Newmark beta.
    pub beta: f64,
}

impl Parameters {
    /// The Chung-Hulbert optimum for spectral radius `rho_inf` in [0, 1].
    pub fn new(rho_inf: f64) -> Self {
        let alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
        let alpha_f = rho_inf / (rho_inf + 1.0);
        let gamma = 0.5 - alpha_m + alpha_f;
        let beta = 0.25 * (1.0 - alpha_m + alpha_f).powi(2);
        Self {
            alpha_m,
            alpha_f,
            gamma,
            beta,
        }
    }

    /// Coefficients `(c_k, c_m, c_c)` of the effective matrix in the unknown `dd = d1 - d0`.
    pub fn effective(&self, dt: f64) -> (f64, f64, f64) {
        let c0 = 1.0 / (self.beta * dt * dt);
        (
            1.0 - self.alpha_f,
            (1.0 - self.alpha_m) * c0,
            (1.0 - self.alpha_f) * self.gamma * dt * c0,
        )
    }
}

/// One step; `chol` factorizes the effective matrix for `dt`.
pub(super) fn step(
    beam: &Beam,
    chol: &Cholesky,
    p: &Parameters,
    s: &State,
    dt: f64,
    f0: &[f64],
    f1: &[f64],
) -> Advanced {
    let Parameters {
        alpha_m,
        alpha_f,
        gamma,
        beta,
    } = *p;
    let n = beam.dof_count();
    let c0 = 1.0 / (beta * dt * dt);
    // a1 = c0 dd + a_pred, v1 = gamma dt c0 dd + v_pred.
    let a_pred: Vec<f64> = (0..n)
        .map(|i| -s.v[i] / (beta * dt) - (0.5 - beta) / beta * s.a[i])
        .collect();
    let v_pred: Vec<f64> = (0..n)
        .map(|i| s.v[i] + dt * (1.0 - gamma) * s.a[i] + gamma * dt * a_pred[i])
        .collect();
    let f_alpha: Vec<f64> = f0
        .iter()
        .zip(f1)
        .map(|(a, b)| alpha_f * a + (1.0 - alpha_f) * b)
        .collect();
    let inertia: Vec<f64> = (0..n)
        .map(|i| (1.0 - alpha_m) * a_pred[i] + alpha_m * s.a[i])
        .collect();
    let damping: Vec<f64> = (0..n)
        .map(|i| (1.0 - alpha_f) * v_pred[i] + alpha_f * s.v[i])
        .collect();
    let mut r = f_alpha.clone();
    beam.stiffness().mul_add(-1.0, &s.d, &mut r);
    beam.mass().mul_add(-1.0, &inertia, &mut r);
    beam.damping().mul_add(-1.0, &damping, &mut r);
    let mut dd_free = beam.dofs().gather(&r);
    chol.solve_in_place(&mut dd_free);
    let mut dd = vec![0.0; n];
    beam.dofs().scatter(&dd_free, &mut dd);
    let mut next = State {
        t: s.t + dt,
        d: Vec::with_capacity(n),
        v: Vec::with_capacity(n),
        a: Vec::with_capacity(n),
    };
    for i in 0..n {
        if beam.dofs().free_index[i].is_none() {
            // Prescribed: held, at rest.
            next.d.push(s.d[i]);
            next.v.push(0.0);
            next.a.push(0.0);
            continue;
        }
        next.d.push(s.d[i] + dd[i]);
        next.v.push(gamma * dt * c0 * dd[i] + v_pred[i]);
        next.a.push(c0 * dd[i] + a_pred[i]);
    }
    let work = StepWork {
        load: dot(&f_alpha, &dd),
        damping: damping_work(beam, &dd, &s.v, &next.v),
    };
    Advanced { state: next, work }
}
