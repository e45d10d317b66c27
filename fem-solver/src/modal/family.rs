//! The two uncoupled families of a straight frame's modes: axial (u) and bending (w, theta).
//!
//! The element matrices of a straight beam have no entry between u and (w, theta), so the
//! eigenproblem splits exactly into a bar problem and a beam problem. Solving them apart keeps
//! each spectrum as narrow as its own physics (the axial modes of a thin strip sit orders of
//! magnitude above the bending modes) and halves the dense work.

use crate::assembly::SymMatrix;
use crate::beam::{Beam, NODE_DOFS};
use crate::error::SolveError;
use std::fmt;

/// Which motion a mode is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Transverse deflection and rotation (w, theta).
    Bending,
    /// Axial displacement (u).
    Axial,
}

impl Family {
    /// Whether local DOF `offset` (0 = u, 1 = w, 2 = theta) of a node belongs to this family.
    fn owns(self, offset: usize) -> bool {
        match self {
            Family::Axial => offset == 0,
            Family::Bending => offset != 0,
        }
    }

    /// The family's name in messages and output.
    pub fn name(self) -> &'static str {
        match self {
            Family::Bending => "bending",
            Family::Axial => "axial",
        }
    }
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One family's eigenproblem over its free DOFs.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Which family.
    pub family: Family,
    /// Stiffness over the family's free DOFs.
    pub k: SymMatrix,
    /// Mass over the family's free DOFs.
    pub m: SymMatrix,
    /// Global DOF of each family DOF.
    pub dofs: Vec<usize>,
    /// Elements of the mesh.
    pub elements: usize,
    /// A positive shift far below the family's first elastic eigenvalue (rad^2/s^2): `K +
    /// shift M` is positive definite even with rigid-body modes free. For bending EI / (mu
    /// L^4), 1/12 of the lowest first eigenvalue of any supports (a cantilever's, 12.36 EI /
    /// (mu L^4); clamped-clamped: 500); for the bar EA / (10 mu L^2), 1/25 of a fixed-free
    /// bar's (pi^2 / 4; fixed-fixed: pi^2).
    pub shift: f64,
}

/// The beam's two problems; an error if its element matrices couple u with (w, theta), which a
/// straight element never does.
pub fn split(beam: &Beam) -> Result<[Problem; 2], SolveError> {
    let (ke, me) = beam.element_matrices();
    let coupled = (0..6).any(|a| {
        (0..6).any(|b| {
            (a % NODE_DOFS == 0) != (b % NODE_DOFS == 0) && (ke[(a, b)] != 0.0 || me[(a, b)] != 0.0)
        })
    });
    if coupled {
        return Err(SolveError::NoConvergence(
            "modal: the element matrices couple the axial and bending DOFs, which the modal \
             analysis of a straight beam does not handle"
                .into(),
        ));
    }
    let s = beam.section();
    let l = beam.length();
    let problem = |family: Family, shift: f64| {
        let mut dofs = Vec::new();
        let keep: Vec<Option<usize>> = (0..beam.dof_count())
            .map(|g| {
                let kept = family.owns(g % NODE_DOFS) && beam.dofs().free_index[g].is_some();
                kept.then(|| {
                    dofs.push(g);
                    dofs.len() - 1
                })
            })
            .collect();
        let n = dofs.len();
        let k = SymMatrix::assemble(&vec![*ke; beam.elements()], &keep, n);
        let m = SymMatrix::assemble(&vec![*me; beam.elements()], &keep, n);
        Problem {
            family,
            k,
            m,
            dofs,
            elements: beam.elements(),
            shift,
        }
    };
    Ok([
        problem(Family::Bending, s.ei / (s.mu * l.powi(4))),
        problem(Family::Axial, s.ea / (10.0 * s.mu * l * l)),
    ])
}
