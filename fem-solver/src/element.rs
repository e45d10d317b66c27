//! The 2-node frame element: a linear bar for the axial displacement u and an Euler-Bernoulli
//! beam with cubic Hermite interpolation for the deflection w and the rotation theta = dw/dx.
//!
//! Element DOFs, in this order: `[u1, w1, theta1, u2, w2, theta2]`. The element lies along +x
//! (the beam is straight and horizontal), so local and global frames coincide.

use nalgebra::{Matrix6, SymmetricEigen, Vector6};

/// Section and material properties of a uniform element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Axial stiffness E A, N.
    pub ea: f64,
    /// Bending stiffness E I, N m^2.
    pub ei: f64,
    /// Mass per unit length including non-structural mass, kg/m.
    pub mu: f64,
}

/// Stiffness matrix of an element of length `l`.
pub fn stiffness(s: &Section, l: f64) -> Matrix6<f64> {
    let a = s.ea / l;
    let b = s.ei / (l * l * l);
    let (l2, l1) = (l * l, l);
    #[rustfmt::skip]
    let k = Matrix6::new(
         a,  0.0,          0.0,         -a,  0.0,          0.0,
        0.0, 12.0 * b,     6.0 * l1 * b, 0.0, -12.0 * b,     6.0 * l1 * b,
        0.0, 6.0 * l1 * b, 4.0 * l2 * b, 0.0, -6.0 * l1 * b, 2.0 * l2 * b,
        -a,  0.0,          0.0,          a,  0.0,          0.0,
        0.0, -12.0 * b,    -6.0 * l1 * b, 0.0, 12.0 * b,    -6.0 * l1 * b,
        0.0, 6.0 * l1 * b, 2.0 * l2 * b, 0.0, -6.0 * l1 * b, 4.0 * l2 * b,
    );
    k
}

/// Consistent mass matrix (the same Hermite and linear functions as the stiffness). Rotary
/// inertia of the section is neglected, as in Euler-Bernoulli theory.
pub fn consistent_mass(s: &Section, l: f64) -> Matrix6<f64> {
    let a = s.mu * l / 6.0;
    let b = s.mu * l / 420.0;
    let l2 = l * l;
    #[rustfmt::skip]
    let m = Matrix6::new(
        2.0 * a, 0.0,           0.0,           a,       0.0,           0.0,
        0.0,     156.0 * b,     22.0 * l * b,  0.0,     54.0 * b,      -13.0 * l * b,
        0.0,     22.0 * l * b,  4.0 * l2 * b,  0.0,     13.0 * l * b,  -3.0 * l2 * b,
        a,       0.0,           0.0,           2.0 * a, 0.0,           0.0,
        0.0,     54.0 * b,      13.0 * l * b,  0.0,     156.0 * b,     -22.0 * l * b,
        0.0,     -13.0 * l * b, -3.0 * l2 * b, 0.0,     -22.0 * l * b, 4.0 * l2 * b,
    );
    m
}

/// HRZ-lumped mass: the consistent diagonal scaled so each translation carries half the element
/// mass; the rotations get `mu l^3 / 78`, which keeps the matrix positive definite.
pub fn lumped_mass(s: &Section, l: f64) -> Matrix6<f64> {
    let t = s.mu * l / 2.0;
    let r = s.mu * l * l * l / 78.0;
    Matrix6::from_diagonal(&Vector6::new(t, t, r, t, t, r))
}

/// Interpolation rows at element coordinate `xi` in [0, 1] of an element of length `l`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// u(xi) = `axial . q`.
    pub axial: Vector6<f64>,
    /// w(xi) = `deflection . q` (cubic Hermite).
    pub deflection: Vector6<f64>,
    /// theta(xi) = dw/dx = `rotation . q`.
    pub rotation: Vector6<f64>,
    /// dtheta/dx = d^2w/dx^2 = `curvature . q`.
    pub curvature: Vector6<f64>,
}

impl Shape {
    /// The rows at `xi` for an element of length `l`.
    pub fn at(xi: f64, l: f64) -> Self {
        let (x2, x3) = (xi * xi, xi * xi * xi);
        let n1 = 1.0 - 3.0 * x2 + 2.0 * x3;
        let n2 = l * (xi - 2.0 * x2 + x3);
        let n3 = 3.0 * x2 - 2.0 * x3;
        let n4 = l * (x3 - x2);
        let d1 = (6.0 * x2 - 6.0 * xi) / l;
        let d2 = 1.0 - 4.0 * xi + 3.0 * x2;
        let d3 = (6.0 * xi - 6.0 * x2) / l;
        let d4 = 3.0 * x2 - 2.0 * xi;
        let c1 = (12.0 * xi - 6.0) / (l * l);
        let c2 = (6.0 * xi - 4.0) / l;
        let c3 = (6.0 - 12.0 * xi) / (l * l);
        let c4 = (6.0 * xi - 2.0) / l;
        Shape {
            axial: Vector6::new(1.0 - xi, 0.0, 0.0, xi, 0.0, 0.0),
            deflection: Vector6::new(0.0, n1, n2, 0.0, n3, n4),
            rotation: Vector6::new(0.0, d1, d2, 0.0, d3, d4),
            curvature: Vector6::new(0.0, c1, c2, 0.0, c3, c4),
        }
    }

    /// Rows of the displacement (x, y) of a point at height `z` above the centreline: the section
    /// stays plane and normal to the deflected axis, so it moves by `(u - z theta, w)`.
    pub fn offset_point(&self, z: f64) -> [Vector6<f64>; 2] {
        [self.axial - self.rotation * z, self.deflection]
    }
}

/// Largest angular frequency (rad/s) of the unsupported element, `sqrt(max eig(K, M))`. By the
/// Irons-Treharne theorem it bounds the assembled mesh's highest frequency from above, so a
/// step from it is a safe explicit step.
pub fn max_frequency(k: &Matrix6<f64>, m: &Matrix6<f64>) -> f64 {
    // M = L L^T; eig(K, M) = eig(L^-1 K L^-T).
    let chol = m
        .cholesky()
        .expect("element mass matrices are positive definite");
    let l_inv = chol
        .l()
        .try_inverse()
        .expect("a Cholesky factor is invertible");
    let a = l_inv * k * l_inv.transpose();
    let a = (a + a.transpose()) * 0.5;
    let eig = SymmetricEigen::new(a);
    eig.eigenvalues.max().max(0.0).sqrt()
}

/// Gauss-Legendre points and weights on [0, 1] (3 points: exact for degree 5, so for the
/// cubic shape functions times a linear load).
pub const GAUSS3: [(f64, f64); 3] = [
    (0.112_701_665_379_258_31, 5.0 / 18.0),
    (0.5, 8.0 / 18.0),
    (0.887_298_334_620_741_7, 5.0 / 18.0),
];

#[cfg(test)]
mod tests {
    use super::*;

    fn section() -> Section {
        Section {
            ea: 2.0,
            ei: 3.0,
            mu: 5.0,
        }
    }

    /// The matrices are the energies of the shape functions: 1/2 q.Kq equals the integral of
    /// (EA u'^2 + EI w''^2)/2 and 1/2 q.Mq the integral of mu (u^2 + w^2)/2 for a random q.
    #[test]
    fn stiffness_and_mass_match_their_shape_functions() {
        let (s, l): (Section, f64) = (section(), 0.7);
        let q = Vector6::new(0.3, -0.2, 0.5, 0.1, 0.4, -0.6);
        // w'' is linear, so its square is exact with 3 Gauss points; u' is constant.
        let mut strain = 0.5 * s.ea * ((q[3] - q[0]) / l).powi(2) * l;
        for &(xi, wt) in &GAUSS3 {
            strain += wt * l * 0.5 * s.ei * Shape::at(xi, l).curvature.dot(&q).powi(2);
        }
        let k = stiffness(&s, l);
        assert!((0.5 * q.dot(&(k * q)) - strain).abs() < 1e-12 * strain);
        // w^2 is of degree 6: midpoint rule with 2000 cells, relative error ~ 1e-7.
        let n = 2000;
        let kinetic: f64 = (0..n)
            .map(|i| {
                let sh = Shape::at((i as f64 + 0.5) / n as f64, l);
                l / n as f64
                    * 0.5
                    * s.mu
                    * (sh.deflection.dot(&q).powi(2) + sh.axial.dot(&q).powi(2))
            })
            .sum();
        let m = consistent_mass(&s, l);
        assert!((0.5 * q.dot(&(m * q)) - kinetic).abs() < 1e-6 * kinetic);
    }

    #[test]
    fn rotation_is_the_derivative_of_deflection() {
        let l = 0.3;
        let q = Vector6::new(0.0, 0.2, -1.0, 0.0, 0.5, 2.0);
        for xi in [0.0, 0.2, 0.5, 0.9, 1.0] {
            let e = 1e-6;
            let (a, b) = (Shape::at(xi - e, l), Shape::at(xi + e, l));
            let fd = (b.deflection.dot(&q) - a.deflection.dot(&q)) / (2.0 * e * l);
            // Central difference of a cubic: error e^2 * w''' ~ 1e-12.
            assert!((fd - Shape::at(xi, l).rotation.dot(&q)).abs() < 1e-8);
        }
    }

    #[test]
    fn lumped_mass_keeps_the_total_mass() {
        let (s, l) = (section(), 0.4);
        let m = lumped_mass(&s, l);
        let c = consistent_mass(&s, l);
        let translation =
            |m: &Matrix6<f64>, i: usize, j: usize| m[(i, i)] + m[(i, j)] + m[(j, i)] + m[(j, j)];
        assert!((translation(&m, 1, 4) - s.mu * l).abs() < 1e-14);
        assert!((translation(&c, 1, 4) - s.mu * l).abs() < 1e-14);
    }
}
