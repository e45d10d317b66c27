//! Natural frequencies and mode shapes: `K phi = omega^2 M phi` over the free DOFs.
//!
//! A straight frame's axial and bending DOFs are uncoupled, so each [`Family`] is solved on its
//! own (`family.rs`), and the two spectra are merged. Up to [`DENSE_LIMIT`] free DOFs a family is
//! solved densely by shift and invert (all modes, the lowest exact to round-off relative to
//! themselves; `eigen.rs`); larger families by subspace iteration on the sparse factorization
//! (`subspace.rs`). Every pair returned is checked (`verify`): its backward error, the
//! M-orthogonality of the set, and a Sturm count proving that no mode below the highest one
//! returned was missed. A failed check is an error, never a number: the dense solver of the
//! linear algebra crate once returned wrong pairs silently (see `eigen.rs`).

mod bound;
mod eigen;
mod family;
mod sturm;
mod subspace;

pub use bound::{PATCH_ELEMENTS, patch_bound};
pub use family::Family;

use crate::assembly::dot;
use crate::beam::{Beam, NODE_DOFS};
use crate::error::SolveError;
use eigen::Reduction;
use faer::Mat;
use family::Problem;

/// Free DOFs of one family up to which the dense solver is used (a 1000 x 1000 symmetric
/// eigenproblem takes under a second).
pub const DENSE_LIMIT: usize = 1000;

/// Largest accepted normwise backward error `||K x - lambda M x|| / ((||K|| + |lambda| ||M||)
/// ||x||)` of a returned pair. A backward-stable solver gives 1e-16 to 1e-14 on these banded
/// matrices; the defective solver of `eigen.rs` gave 2e-3. 1e-10 separates the two by four
/// decades each way.
pub const BACKWARD_TOLERANCE: f64 = 1e-10;

/// Largest accepted `|x_i^T M x_j - delta_ij|` over the returned set (healthy: 1e-13 or less).
pub const ORTHOGONALITY_TOLERANCE: f64 = 1e-8;

/// Relative accuracy every returned eigenvalue is proved to by a Sturm bracket (1e-6 on
/// omega^2, 5e-7 on a frequency: far below the discretization error of any mesh a user would
/// pick, and above the round-off floor of the meshes the dense path covers).
pub const EIGENVALUE_TOLERANCE: f64 = 1e-6;

/// The lowest modes of a beam.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    /// Angular frequencies, rad/s, increasing.
    pub omega: Vec<f64>,
    /// Mode shapes as global DOF vectors, mass-normalized (`phi^T M phi = 1`), signed so the
    /// largest |w| (|u| for an axial mode) is positive.
    pub shapes: Vec<Vec<f64>>,
    /// The family of each mode.
    pub families: Vec<Family>,
}

impl Modes {
    /// Frequencies in Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.omega
            .iter()
            .map(|w| w / (2.0 * std::f64::consts::PI))
            .collect()
    }

    fn with_capacity(count: usize) -> Self {
        Self {
            omega: Vec::with_capacity(count),
            shapes: Vec::with_capacity(count),
            families: Vec::with_capacity(count),
        }
    }
}

/// Which eigen-solver a family is solved with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Dense for small families or when the modes asked for are a large part of the family,
    /// subspace iteration otherwise (see [`Method::for_family`]).
    Auto,
    /// Dense (all modes); refused above [`DENSE_LIMIT`] free DOFs.
    Dense,
    /// Subspace iteration on the sparse factorization.
    SubspaceIteration,
}

/// Family size up to which [`Method::Auto`] is always dense. Measured for 5 modes of a
/// clamped-clamped strip, both families (`cargo bench -p fem-solver --bench modal`): 10
/// elements 0.06 ms dense against 0.19 ms by subspace iteration, 30 elements 0.5 against 0.9
/// ms, 100 elements 8.7 against 1.6 ms, 450 elements 520 against 10 ms.
pub const DENSE_PREFERRED: usize = 60;

impl Method {
    /// The solver [`Method::Auto`] picks for `count` modes of a family of `n` free DOFs.
    pub fn for_family(self, n: usize, count: usize) -> Method {
        match self {
            Method::Auto if n <= DENSE_PREFERRED => Method::Dense,
            // Subspace iteration works on 2 count vectors; once that is a third of the family
            // the dense solve is both cheaper and exact.
            Method::Auto if n <= DENSE_LIMIT && 6 * count >= n => Method::Dense,
            Method::Auto => Method::SubspaceIteration,
            other => other,
        }
    }

    /// Its name in output.
    pub fn name(self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Dense => "dense",
            Method::SubspaceIteration => "subspace-iteration",
        }
    }
}

/// The lowest `count` modes of the frame, bending and axial together (fewer if the beam has
/// fewer free DOFs).
pub fn solve(beam: &Beam, count: usize) -> Result<Modes, SolveError> {
    solve_by(beam, count, Method::Auto)
}

/// [`solve`] with a chosen eigen-solver (tests and benchmarks compare them).
pub fn solve_by(beam: &Beam, count: usize, method: Method) -> Result<Modes, SolveError> {
    let mut found = Vec::new();
    for problem in family::split(beam)? {
        found.extend(family_modes(beam, &problem, count, method)?);
    }
    // Stable: at equal frequencies bending (solved first) comes first.
    found.sort_by(|a, b| a.0.total_cmp(&b.0));
    found.truncate(count);
    let mut modes = Modes::with_capacity(found.len());
    for (omega, family, shape) in found {
        modes.omega.push(omega);
        modes.families.push(family);
        modes.shapes.push(shape);
    }
    Ok(modes)
}

/// The lowest `count` bending modes (transverse motion), what a beam's "first frequency" means.
pub fn bending(beam: &Beam, count: usize) -> Result<Modes, SolveError> {
    let [bending, _] = family::split(beam)?;
    let mut modes = Modes::with_capacity(count);
    for (omega, family, shape) in family_modes(beam, &bending, count, Method::Auto)? {
        modes.omega.push(omega);
        modes.families.push(family);
        modes.shapes.push(shape);
    }
    Ok(modes)
}

/// The first bending frequency, Hz.
pub fn first_bending_frequency_hz(beam: &Beam) -> Result<f64, SolveError> {
    bending(beam, 1)?
        .frequencies_hz()
        .first()
        .copied()
        .ok_or_else(|| SolveError::NoConvergence("the beam has no free bending DOF".into()))
}

/// Which solver [`solve`] uses for `count` modes of this beam ("dense",
/// "subspace-iteration", or both names joined by "+" when the families differ).
pub fn solver_name(beam: &Beam, count: usize) -> String {
    let Ok(problems) = family::split(beam) else {
        return "none".into();
    };
    let mut names: Vec<&str> = problems
        .iter()
        .filter(|p| !p.dofs.is_empty())
        .map(|p| Method::Auto.for_family(p.dofs.len(), count).name())
        .collect();
    names.dedup();
    names.join("+")
}

/// The lowest `count` modes of one family as `(omega, family, global shape)`, checked.
fn family_modes(
    beam: &Beam,
    p: &Problem,
    count: usize,
    method: Method,
) -> Result<Vec<(f64, Family, Vec<f64>)>, SolveError> {
    let n = p.dofs.len();
    let count = count.min(n);
    if count == 0 {
        return Ok(Vec::new());
    }
    if p.family == Family::Bending && beam.elements() > max_elements() {
        return Err(SolveError::MeshTooFine {
            elements: beam.elements(),
            floor: round_off_floor(p, 500.0 * p.shift),
            max_elements: max_elements(),
        });
    }
    let method = method.for_family(n, count);
    if method == Method::Dense && n > DENSE_LIMIT {
        return Err(SolveError::NoConvergence(format!(
            "modal: {n} free {} DOFs are more than the dense solver takes ({DENSE_LIMIT})",
            p.family
        )));
    }
    let (lambda, x) = if method == Method::Dense {
        let (k, m) = (p.k.to_dense(), p.m.to_dense());
        // Shift and invert resolves the lowest modes best; when the set asked for reaches high
        // into the spectrum, where it loses accuracy, the mass reduction takes over.
        let (lambda, x) = eigen::generalized(&k, &m, p.shift, Reduction::ShiftInvert)?;
        if verify(p, &lambda, &x, count).is_ok() {
            (lambda, x)
        } else {
            let (lambda, x) = eigen::generalized(&k, &m, p.shift, Reduction::Mass)?;
            verify(p, &lambda, &x, count)?;
            (lambda, x)
        }
    } else {
        let (lambda, x) = subspace::lowest(&p.k, &p.m, p.shift, count)?;
        verify(p, &lambda, &x, count)?;
        (lambda, x)
    };
    let own = match p.family {
        Family::Bending => 1,
        Family::Axial => 0,
    };
    Ok((0..count)
        .map(|j| {
            let mut shape = vec![0.0; beam.dof_count()];
            for (i, &g) in p.dofs.iter().enumerate() {
                shape[g] = x[(i, j)];
            }
            let peak = shape
                .iter()
                .skip(own)
                .step_by(NODE_DOFS)
                .fold(0.0_f64, |m, &v| if v.abs() > m.abs() { v } else { m });
            if peak < 0.0 {
                shape.iter_mut().for_each(|v| *v = -*v);
            }
            (lambda[j].max(0.0).sqrt(), p.family, shape)
        })
        .collect())
}

/// Check the lowest `count` of the computed pairs `(lambda, x)` (increasing, all the solver
/// has) of family problem `p`: backward error, M-orthogonality, and the Sturm count at a shift
/// just above the highest returned eigenvalue.
fn verify(p: &Problem, lambda: &[f64], x: &Mat<f64>, count: usize) -> Result<(), SolveError> {
    let n = p.dofs.len();
    let refuse = |what: String| {
        Err(SolveError::EigenCheck(format!(
            "{} modes of a {n}-DOF problem: {what}",
            p.family
        )))
    };
    let (k_norm, m_norm) = (p.k.norm_1(), p.m.norm_1());
    let cols: Vec<Vec<f64>> = (0..count)
        .map(|j| (0..n).map(|i| x[(i, j)]).collect())
        .collect();
    let m_cols: Vec<Vec<f64>> = cols.iter().map(|c| p.m.mul(c)).collect();
    for (j, (c, mc)) in cols.iter().zip(&m_cols).enumerate() {
        let mut r = p.k.mul(c);
        r.iter_mut().zip(mc).for_each(|(r, m)| *r -= lambda[j] * m);
        let eta = dot(&r, &r).sqrt() / ((k_norm + lambda[j].abs() * m_norm) * dot(c, c).sqrt());
        if eta.is_nan() || eta > BACKWARD_TOLERANCE {
            return refuse(format!(
                "mode {} has a backward error of {eta:.1e} (at most {BACKWARD_TOLERANCE:.0e})",
                j + 1
            ));
        }
        for (i, mi) in m_cols.iter().enumerate().take(j + 1) {
            let e = (dot(mi, c) - f64::from(u8::from(i == j))).abs();
            if e.is_nan() || e > ORTHOGONALITY_TOLERANCE {
                return refuse(format!(
                    "modes {} and {} are not M-orthonormal: |x_i^T M x_j - delta_ij| = {e:.1e}",
                    i + 1,
                    j + 1
                ));
            }
        }
    }
    // Eigenvalues closer than this are one cluster (rigid-body modes computed as round-off
    // around zero, repeated frequencies): a Sturm shift never falls inside a cluster.
    let cluster = |l: f64| EIGENVALUE_TOLERANCE * l.abs() + 1e-3 * p.shift;
    let top = lambda[count - 1];
    let shift = match lambda[count..].iter().find(|&&l| l > top + cluster(top)) {
        Some(next) => 0.5 * (top + next),
        None => top + (1e-3 * top.abs()).max(p.shift),
    };
    let expected = lambda.iter().filter(|&&l| l < shift).count();
    let sturm = |s: f64| {
        sturm::count_below(&p.k, &p.m, s).ok_or_else(|| {
            SolveError::EigenCheck(format!(
                "{} modes: the Sturm count at {s:.6e} rad^2/s^2 broke down",
                p.family
            ))
        })
    };
    let below = sturm(shift)?;
    if below != expected {
        return refuse(format!(
            "the Sturm count finds {below} eigenvalues below {shift:.6e} rad^2/s^2, the solver \
             {expected}: a mode was missed or invented"
        ));
    }
    // Each eigenvalue within its tolerance of a true one of the same rank: fewer than j + 1
    // true eigenvalues below lambda_j - delta, at least j + 1 below lambda_j + delta.
    for (j, &l) in lambda.iter().enumerate().take(count) {
        if l.abs() < 0.5 * p.shift {
            // A rigid-body mode, zero to round-off: the count at the shift above covers it.
            continue;
        }
        let delta = cluster(l) + round_off_floor(p, l) * l.abs();
        let (low, high) = (sturm(l - delta)?, sturm(l + delta)?);
        if low > j || high <= j {
            return refuse(format!(
                "mode {} at {l:.9e} rad^2/s^2 is not bracketed by the Sturm count within a \
                 relative {:.1e} ({low} eigenvalues below, {high} below its upper end)",
                j + 1,
                delta / l.abs()
            ));
        }
    }
    Ok(())
}

/// The relative precision to which eigenvalue `lambda` of a family is defined at all in
/// floating point. Rounding each entry of K by eps moves the eigenvalue of a smooth bending mode
/// by about eps N^3.5 relative (N elements; entries N^4 times the eigenvalue's scale, summed
/// with random signs over N rows; measured: the first frequency of a clamped strip drifts by
/// 8e-5 at 2500 elements and 1e-3 at 5000, by subspace iteration), an axial mode by eps N^1.5;
/// lower modes than a clamped-clamped first one (a cantilever's) carry more, as the square
/// root of the ratio. A Sturm bracket cannot be narrower; the factor 10 covers the widest one
/// measured (3.4e-5 needed at 1500 clamped-pinned elements, where eps N^3.5 is 3.2e-5).
fn round_off_floor(p: &Problem, lambda: f64) -> f64 {
    let (exponent, reference) = match p.family {
        Family::Bending => (3.5, 500.0 * p.shift),
        Family::Axial => (1.5, 100.0 * p.shift),
    };
    let scale = (reference / lambda.abs().max(p.shift)).max(1.0).sqrt();
    10.0 * f64::EPSILON * (p.elements.max(1) as f64).powf(exponent) * scale
}

/// The largest round-off floor (`round_off_floor`) of a clamped-clamped first mode a modal analysis accepts:
/// 1e-4 on omega^2 (5e-5 on a frequency), reached at 1106 elements; the discretization error
/// of the first mode is below 1e-12 there, so a finer mesh only adds round-off.
pub const MAX_ROUND_OFF: f64 = 1e-4;

/// The most elements a modal analysis accepts ([`MAX_ROUND_OFF`] for the bending modes).
pub fn max_elements() -> usize {
    (MAX_ROUND_OFF / (10.0 * f64::EPSILON))
        .powf(1.0 / 3.5)
        .floor() as usize
}

/// The highest angular frequency of the mesh, rad/s, and whether it is exact. Exact (dense
/// eigenvalues of each family, confirmed by a Sturm count) when every family is within
/// [`DENSE_LIMIT`]; otherwise the patch bound of [`patch_bound`], which is never below the true
/// value (safe for an explicit step) and 1-22 % above it.
pub fn max_frequency(beam: &Beam) -> (f64, bool) {
    if beam.dofs().free.is_empty() {
        return (0.0, true);
    }
    let exact = family::split(beam).ok().and_then(|problems| {
        let mut top: f64 = 0.0;
        for p in &problems {
            let n = p.dofs.len();
            if n == 0 {
                continue;
            }
            if n > DENSE_LIMIT {
                return None;
            }
            let l = eigen::largest_generalized(&p.k.to_dense(), &p.m.to_dense())?;
            // Every eigenvalue below l (1 + 1e-9): none above the one found.
            let above = l.abs() * (1.0 + 1e-9) + p.shift * 1e-9;
            if sturm::count_below(&p.k, &p.m, above) != Some(n) {
                return None;
            }
            top = top.max(l);
        }
        Some(top)
    });
    match exact {
        Some(top) => (top.max(0.0).sqrt(), true),
        None => (patch_bound(beam, PATCH_ELEMENTS), false),
    }
}

#[cfg(test)]
mod tests;
