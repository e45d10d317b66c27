//! Linear statics: `K_ff d_f = f_f - K_fp d_p`.

use crate::beam::Beam;
use crate::error::SolveError;

/// The displacement vector (all DOFs, prescribed ones at their values) under nodal loads `f`.
pub fn solve(beam: &Beam, f: &[f64]) -> Result<Vec<f64>, SolveError> {
    let chol = beam
        .factorize(1.0, 0.0, 0.0)
        .map_err(|_| SolveError::Mechanism { analysis: "static" })?;
    let mut d = beam.dofs().prescribed_vector();
    let mut r = beam.free_residual(f, &d);
    chol.solve_in_place(&mut r);
    beam.dofs().scatter(&r, &mut d);
    Ok(d)
}
