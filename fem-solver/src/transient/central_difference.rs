//! Explicit central differences, as the explicit Newmark scheme (beta = 0, gamma = 1/2):
//!
//! `d1 = d0 + dt v0 + dt^2/2 a0`, `(M + dt/2 C) a1 = f1 - K d1 - C (v0 + dt/2 a0)`,
//! `v1 = v0 + dt/2 (a0 + a1)`.
//!
//! The displacements are those of the classical central difference formula; velocities and
//! accelerations live at the same instants as the displacements, so steps may change size. The
//! start acceleration `a0` is recomputed from the step's own start load, so a load held constant
//! over the step delivers the impulse `f dt`. Stable for `omega_max dt <= 2`; the integrator
//! refuses larger steps.

use super::{Advanced, State, StepWork, damping_work, equilibrium_acceleration};
use crate::assembly::{Cholesky, dot};
use crate::beam::Beam;

/// Coefficients `(c_k, c_m, c_c)` of the matrix `M + dt/2 C` solved for the new acceleration.
pub fn effective(dt: f64) -> (f64, f64, f64) {
    (0.0, 1.0, 0.5 * dt)
}

/// One step; `chol` factorizes `M + dt/2 C`, `mass` the free mass matrix.
pub(super) fn step(
    beam: &Beam,
    chol: &Cholesky,
    mass: &Cholesky,
    s: &State,
    dt: f64,
    f0: &[f64],
    f1: &[f64],
) -> Advanced {
    let n = beam.dof_count();
    let a0 = equilibrium_acceleration(beam, mass, f0, &s.d, &s.v);
    let d1: Vec<f64> = (0..n)
        .map(|i| s.d[i] + dt * s.v[i] + 0.5 * dt * dt * a0[i])
        .collect();
    let v_pred: Vec<f64> = (0..n).map(|i| s.v[i] + 0.5 * dt * a0[i]).collect();
    let mut r = f1.to_vec();
    beam.stiffness().mul_add(-1.0, &d1, &mut r);
    beam.damping().mul_add(-1.0, &v_pred, &mut r);
    let mut a_free = beam.dofs().gather(&r);
    chol.solve_in_place(&mut a_free);
    let mut a1 = vec![0.0; n];
    beam.dofs().scatter(&a_free, &mut a1);
    let v1: Vec<f64> = (0..n).map(|i| v_pred[i] + 0.5 * dt * a1[i]).collect();
    let dd: Vec<f64> = (0..n).map(|i| d1[i] - s.d[i]).collect();
    let f_avg: Vec<f64> = f0.iter().zip(f1).map(|(a, b)| 0.5 * (a + b)).collect();
    let work = StepWork {
        load: dot(&f_avg, &dd),
        damping: damping_work(beam, &dd, &s.v, &v1),
    };
    Advanced {
        state: State {
            t: s.t + dt,
            d: d1,
            v: v1,
            a: a1,
        },
        work,
    }
}
