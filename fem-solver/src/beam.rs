//! The discretized beam: mesh, section, supports and the assembled global matrices.

use crate::assembly::{Cholesky, DofMap, NotPositiveDefinite, SymMatrix, Symbolic, dot};
use crate::config::{BeamConfig, MassKind};
use crate::element::{self, Section, Shape};
use interface::scene::FieldError;
use nalgebra::{Matrix6, Vector6};

/// Number of DOFs per node: u, w, theta.
pub const NODE_DOFS: usize = 3;

/// A validated, assembled beam. Immutable: time integrators keep their own state.
#[derive(Debug, Clone)]
pub struct Beam {
    config: BeamConfig,
    section: Section,
    h: f64,
    dofs: DofMap,
    element_stiffness: Matrix6<f64>,
    element_mass: Matrix6<f64>,
    /// Full matrices over all DOFs (energies, reactions, right-hand sides).
    k: SymMatrix,
    m: SymMatrix,
    c: SymMatrix,
    /// The same restricted to the free DOFs (the systems actually solved).
    k_ff: SymMatrix,
    m_ff: SymMatrix,
    c_ff: SymMatrix,
    symbolic: Symbolic,
}

impl Beam {
    /// Validate `config` and assemble. Errors name the field relative to `[beam]`.
    pub fn new(config: &BeamConfig) -> Result<Self, FieldError> {
        config.validate()?;
        let b = config.width;
        let t = config.thickness;
        let e = config.youngs_modulus;
        let section = Section {
            ea: e * b * t,
            ei: e * b * t * t * t / 12.0,
            mu: config.density * b * t + config.added_mass_per_length,
        };
        let h = config.element_length();
        let ke = element::stiffness(&section, h);
        let me = match config.mass {
            MassKind::Consistent => element::consistent_mass(&section, h),
            MassKind::Lumped => element::lumped_mass(&section, h),
        };
        let n_el = config.elements;
        let total = NODE_DOFS * (n_el + 1);
        let mut prescribed: Vec<(usize, f64)> = config
            .support_dofs()
            .into_iter()
            .map(|d| (d, 0.0))
            .collect();
        for p in &config.prescribed {
            let node = config.node_at(p.x).expect("validated");
            prescribed.push((NODE_DOFS * node + p.dof.offset(), p.value));
        }
        let dofs = DofMap::new(total, prescribed);
        let k_blocks = vec![ke; n_el];
        let m_blocks = vec![me; n_el];
        let all: Vec<Option<usize>> = (0..total).map(Some).collect();
        let k = SymMatrix::assemble(&k_blocks, &all, total);
        let m = SymMatrix::assemble(&m_blocks, &all, total);
        let k_ff = SymMatrix::assemble(&k_blocks, &dofs.free_index, dofs.free.len());
        let m_ff = SymMatrix::assemble(&m_blocks, &dofs.free_index, dofs.free.len());
        let (alpha, beta) = (config.damping.alpha, config.damping.beta);
        let c = SymMatrix::combine(&[(alpha, &m), (beta, &k)]);
        let c_ff = SymMatrix::combine(&[(alpha, &m_ff), (beta, &k_ff)]);
        let symbolic = Symbolic::new(&k_ff);
        Ok(Self {
            config: config.clone(),
            section,
            h,
            dofs,
            element_stiffness: ke,
            element_mass: me,
            k,
            m,
            c,
            k_ff,
            m_ff,
            c_ff,
            symbolic,
        })
    }

    /// The configuration it was built from.
    pub fn config(&self) -> &BeamConfig {
        &self.config
    }

    /// Section properties (EA, EI, mass per length).
    pub fn section(&self) -> &Section {
        &self.section
    }

    /// Number of elements.
    pub fn elements(&self) -> usize {
        self.config.elements
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.config.elements + 1
    }

    /// Number of DOFs (3 per node).
    pub fn dof_count(&self) -> usize {
        self.dofs.total
    }

    /// Free and prescribed DOFs.
    pub fn dofs(&self) -> &DofMap {
        &self.dofs
    }

    /// Length, m.
    pub fn length(&self) -> f64 {
        self.config.length
    }

    /// Element length, m.
    pub fn element_length(&self) -> f64 {
        self.h
    }

    /// Thickness, m.
    pub fn thickness(&self) -> f64 {
        self.config.thickness
    }

    /// Position of node `i` from the left end, m.
    pub fn node_x(&self, i: usize) -> f64 {
        if i == self.elements() {
            self.length()
        } else {
            i as f64 * self.h
        }
    }

    /// The element containing `x` (m from the left end, clamped to the beam) and the element
    /// coordinate in [0, 1] there. Node positions belong to the element on their left, except
    /// the left end.
    pub fn locate(&self, x: f64) -> (usize, f64) {
        let x = x.clamp(0.0, self.length());
        let e = ((x / self.h).ceil() as usize).clamp(1, self.elements()) - 1;
        let xi = ((x - e as f64 * self.h) / self.h).clamp(0.0, 1.0);
        (e, xi)
    }

    /// The six DOFs of element `e` gathered from a global vector.
    pub fn element_dofs(&self, e: usize, global: &[f64]) -> Vector6<f64> {
        Vector6::from_column_slice(&global[NODE_DOFS * e..NODE_DOFS * e + 6])
    }

    /// Add `rows^T s` into the element's DOFs of a global vector (the transpose of sampling).
    pub fn scatter_element(&self, e: usize, row: &Vector6<f64>, s: f64, global: &mut [f64]) {
        for (g, r) in global[NODE_DOFS * e..NODE_DOFS * e + 6]
            .iter_mut()
            .zip(row.iter())
        {
            *g += r * s;
        }
    }

    /// `(u, w, theta)` of the centreline at `x` for the global displacement vector `d`.
    pub fn centreline(&self, x: f64, d: &[f64]) -> [f64; 3] {
        let (e, xi) = self.locate(x);
        let q = self.element_dofs(e, d);
        let s = Shape::at(xi, self.h);
        [s.axial.dot(&q), s.deflection.dot(&q), s.rotation.dot(&q)]
    }

    /// Total mass including the added mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.section.mu * self.length()
    }

    /// Full stiffness matrix.
    pub fn stiffness(&self) -> &SymMatrix {
        &self.k
    }

    /// Full mass matrix.
    pub fn mass(&self) -> &SymMatrix {
        &self.m
    }

    /// Full Rayleigh damping matrix.
    pub fn damping(&self) -> &SymMatrix {
        &self.c
    }

    /// Free-DOF stiffness.
    pub fn stiffness_free(&self) -> &SymMatrix {
        &self.k_ff
    }

    /// Free-DOF mass.
    pub fn mass_free(&self) -> &SymMatrix {
        &self.m_ff
    }

    /// Free-DOF damping.
    pub fn damping_free(&self) -> &SymMatrix {
        &self.c_ff
    }

    /// Rayleigh coefficients `(alpha, beta)`.
    pub fn rayleigh(&self) -> (f64, f64) {
        (self.config.damping.alpha, self.config.damping.beta)
    }

    /// Factorize `c_k K + c_m M + c_c C` over the free DOFs with the mesh's symbolic analysis.
    pub fn factorize(&self, c_k: f64, c_m: f64, c_c: f64) -> Result<Cholesky, NotPositiveDefinite> {
        let a = SymMatrix::combine(&[(c_k, &self.k_ff), (c_m, &self.m_ff), (c_c, &self.c_ff)]);
        self.symbolic.factorize(&a)
    }

    /// Elastic (strain) energy `d^T K d / 2`, J.
    pub fn elastic_energy(&self, d: &[f64]) -> f64 {
        self.k.energy(d)
    }

    /// Kinetic energy `v^T M v / 2`, J.
    pub fn kinetic_energy(&self, v: &[f64]) -> f64 {
        self.m.energy(v)
    }

    /// Rate of damping dissipation `v^T C v`, W.
    pub fn damping_power(&self, v: &[f64]) -> f64 {
        dot(v, &self.c.mul(v))
    }

    /// The element stiffness and mass blocks (all elements are equal).
    pub fn element_matrices(&self) -> (&Matrix6<f64>, &Matrix6<f64>) {
        (&self.element_stiffness, &self.element_mass)
    }

    /// Highest angular frequency of a single element, rad/s: an upper bound of the mesh's.
    pub fn element_max_frequency(&self) -> f64 {
        element::max_frequency(&self.element_stiffness, &self.element_mass)
    }

    /// The lowest `count` natural frequencies, Hz (bending and axial modes together).
    pub fn natural_frequencies_hz(&self, count: usize) -> Result<Vec<f64>, crate::SolveError> {
        Ok(crate::modal::solve(self, count)?.frequencies_hz())
    }

    /// The critical step of explicit central differences, `2 / omega_max`, s.
    pub fn critical_step(&self) -> f64 {
        crate::transient::critical_step(self)
    }

    /// Nodal loads equivalent to forces on top-surface points `(x, [fx, fy])` (N), by the
    /// transpose of the surface interpolation (see [`crate::surface`]).
    pub fn surface_forces_to_nodal(&self, forces: &[(f64, [f64; 2])]) -> Vec<f64> {
        let mut f = vec![0.0; self.dof_count()];
        for &(x, force) in forces {
            crate::surface::SurfacePoint::new(self, x).add_force(self, force, &mut f);
        }
        f
    }

    /// `r = f - K d` restricted to the free DOFs: the right-hand side of a static solve, with the
    /// prescribed displacements (held in `d`) moved to the load side.
    pub fn free_residual(&self, f: &[f64], d: &[f64]) -> Vec<f64> {
        let mut r = f.to_vec();
        self.k.mul_add(-1.0, d, &mut r);
        self.dofs.gather(&r)
    }
}
