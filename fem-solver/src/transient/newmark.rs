//! Newmark average acceleration in its midpoint form.
//!
//! With `dd = d1 - d0`, the scheme is `dd / dt = (v0 + v1) / 2` and
//! `M (v1 - v0) / dt = f_avg - K (d0 + d1) / 2 - C (v0 + v1) / 2`, where `f_avg` is the load
//! averaged over the step (the trapezoid of the end values; for the coupling, the window-average
//! force). For a linear system this is the trapezoidal rule, i.e. Newmark with beta = 1/4,
//! gamma = 1/2, and it delivers exactly the impulse `f_avg dt`. Multiplying the momentum
//! equation by `dd` gives the discrete energy balance
//! `dT + dU = f_avg . dd - dd^T C dd / dt` with no error term: the scheme conserves energy.

use super::{Advanced, State, StepWork, damping_work};
use crate::assembly::{Cholesky, dot};
use crate::beam::Beam;

/// Coefficients `(c_k, c_m, c_c)` of the effective matrix `K + 2/dt C + 4/dt^2 M`.
pub fn effective(dt: f64) -> (f64, f64, f64) {
    (1.0, 4.0 / (dt * dt), 2.0 / dt)
}

/// One step; `chol` factorizes the effective matrix for `dt`.
pub(super) fn step(
    beam: &Beam,
    chol: &Cholesky,
    s: &State,
    dt: f64,
    f0: &[f64],
    f1: &[f64],
) -> Advanced {
    let f_avg: Vec<f64> = f0.iter().zip(f1).map(|(a, b)| 0.5 * (a + b)).collect();
    // (K + 2/dt C + 4/dt^2 M) dd = 2 (f_avg - K d0) + 4/dt M v0
    let mut r: Vec<f64> = f_avg.iter().map(|x| 2.0 * x).collect();
    beam.stiffness().mul_add(-2.0, &s.d, &mut r);
    beam.mass().mul_add(4.0 / dt, &s.v, &mut r);
    let mut dd_free = beam.dofs().gather(&r);
    chol.solve_in_place(&mut dd_free);
    let mut dd = vec![0.0; beam.dof_count()];
    beam.dofs().scatter(&dd_free, &mut dd);
    // Prescribed DOFs have dd = v0 = a0 = 0 and stay so.
    let v1: Vec<f64> = dd
        .iter()
        .zip(&s.v)
        .map(|(dd, v0)| 2.0 * dd / dt - v0)
        .collect();
    let next = State {
        t: s.t + dt,
        d: s.d.iter().zip(&dd).map(|(d0, dd)| d0 + dd).collect(),
        a: (0..dd.len())
            .map(|i| 2.0 * (v1[i] - s.v[i]) / dt - s.a[i])
            .collect(),
        v: v1,
    };
    let work = StepWork {
        load: dot(&f_avg, &dd),
        damping: damping_work(beam, &dd, &s.v, &next.v),
    };
    Advanced { state: next, work }
}
