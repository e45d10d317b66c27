//! Failures of an analysis that are not scene-file errors.

use std::fmt;

/// Why an analysis or a step could not be carried out.
#[derive(Debug, Clone, PartialEq)]
pub enum SolveError {
    /// The stiffness (or effective) matrix is not positive definite: the supports leave a
    /// rigid-body motion free.
    Mechanism {
        /// Which analysis needed the factorization.
        analysis: &'static str,
    },
    /// An explicit step above the stability limit.
    StepTooLarge {
        /// The requested step, s.
        dt: f64,
        /// The critical step, s.
        limit: f64,
    },
    /// A step size that is not positive and finite.
    InvalidStep {
        /// The requested step, s.
        dt: f64,
    },
    /// The state became NaN or infinite.
    NonFinite {
        /// Time at which it was detected, s.
        t: f64,
    },
    /// An eigen solver that did not converge.
    NoConvergence(String),
    /// A mesh so fine that round-off in its stiffness matrix, not the elements, limits the
    /// accuracy of the lowest modes.
    MeshTooFine {
        /// The mesh's element count.
        elements: usize,
        /// The relative precision of the lowest eigenvalues on it.
        floor: f64,
        /// The most elements a modal analysis accepts.
        max_elements: usize,
    },
    /// Eigenpairs that failed their check (residual, orthogonality or Sturm count): refused
    /// rather than reported.
    EigenCheck(String),
}

impl fmt::Display for SolveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SolveError::Mechanism { analysis } => write!(
                f,
                "{analysis}: the stiffness matrix is singular because the supports leave a \
                 rigid-body motion free; clamp or pin an end (beam.ends) or add \
                 beam.prescribed entries"
            ),
            SolveError::StepTooLarge { dt, limit } => write!(
                f,
                "central differences are unstable at dt = {dt:e} s: the critical step of this \
                 mesh is {limit:e} s (2 / omega_max); use dt <= {limit:e} s, fewer elements, \
                 lumped mass, or an implicit scheme (newmark, generalized-alpha)"
            ),
            SolveError::InvalidStep { dt } => {
                write!(f, "the time step must be positive and finite, got {dt} s")
            }
            SolveError::NonFinite { t } => write!(
                f,
                "the beam's state became non-finite at t = {t:e} s; check the loads and the \
                 time step"
            ),
            SolveError::NoConvergence(m) => f.write_str(m),
            SolveError::MeshTooFine {
                elements,
                floor,
                max_elements,
            } => write!(
                f,
                "modal analysis refused at {elements} elements: round-off in the stiffness \
                 matrix, which grows as the element count to the power 3.5, limits the lowest \
                 frequencies to a relative {:.1e} or worse; use at most {max_elements} \
                 elements (beam.elements), where the first mode's discretization error is \
                 already below 1e-12",
                floor / 2.0
            ),
            SolveError::EigenCheck(m) => write!(
                f,
                "modal analysis refused, the eigen solver's result failed its check: {m}; \
                 please report this beam"
            ),
        }
    }
}

impl std::error::Error for SolveError {}
