//! The beam's top surface (`y = +thickness/2` above the centreline) as the coupling sees it:
//! positions and velocities of sample points, and the transpose of the same interpolation that
//! turns forces on those points into nodal loads. Using one linear map both ways makes the
//! coupling conservative: the work of surface forces on surface displacements equals the work of
//! the nodal loads on the nodal displacements, exactly.

use crate::beam::Beam;
use crate::element::Shape;
use nalgebra::Vector6;

/// A point on the top surface: its element and the two interpolation rows of its displacement.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfacePoint {
    /// Position along the undeformed beam, m from the left end.
    pub x: f64,
    element: usize,
    rows: [Vector6<f64>; 2],
}

impl SurfacePoint {
    /// The top-surface point above centreline position `x`.
    pub fn new(beam: &Beam, x: f64) -> Self {
        let (element, xi) = beam.locate(x);
        Self::at_element(beam, element, xi)
    }

    /// The top-surface point at coordinate `xi` of `element`.
    pub fn at_element(beam: &Beam, element: usize, xi: f64) -> Self {
        let h = beam.element_length();
        let rows = Shape::at(xi, h).offset_point(0.5 * beam.thickness());
        Self {
            x: (element as f64 + xi) * h,
            element,
            rows,
        }
    }

    /// Displacement of the point for the global DOF vector `d` (or velocity for a velocity
    /// vector: the map is linear).
    pub fn displacement(&self, beam: &Beam, d: &[f64]) -> [f64; 2] {
        let q = beam.element_dofs(self.element, d);
        [self.rows[0].dot(&q), self.rows[1].dot(&q)]
    }

    /// Undeformed world position of the point, m.
    pub fn reference(&self, beam: &Beam) -> [f64; 2] {
        let o = beam.config().origin;
        [o[0] + self.x, o[1] + 0.5 * beam.thickness()]
    }

    /// Deformed world position of the point, m.
    pub fn position(&self, beam: &Beam, d: &[f64]) -> [f64; 2] {
        let r = self.reference(beam);
        let u = self.displacement(beam, d);
        [r[0] + u[0], r[1] + u[1]]
    }

    /// Add the nodal loads equivalent to force `f` (N) on this point to `nodal`.
    pub fn add_force(&self, beam: &Beam, f: [f64; 2], nodal: &mut [f64]) {
        beam.scatter_element(self.element, &self.rows[0], f[0], nodal);
        beam.scatter_element(self.element, &self.rows[1], f[1], nodal);
    }
}

/// The coupling's sample points: `per_element` per element at element coordinates `k /
/// per_element`, then the right end; `elements * per_element + 1` points, left to right.
pub fn samples(beam: &Beam, per_element: usize) -> Vec<SurfacePoint> {
    let mut points = Vec::with_capacity(beam.elements() * per_element + 1);
    for e in 0..beam.elements() {
        for k in 0..per_element {
            points.push(SurfacePoint::at_element(
                beam,
                e,
                k as f64 / per_element as f64,
            ));
        }
    }
    points.push(SurfacePoint::at_element(beam, beam.elements() - 1, 1.0));
    points
}
