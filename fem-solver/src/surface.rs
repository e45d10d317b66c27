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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{BeamConfig, Strip, Support};

    /// Consistent kinematics: for any surface forces F_i and any nodal displacement d, the work
    /// of the mapped nodal loads on d equals the work of F_i on the surface displacements S_i d
    /// (to round-off, 1e-12 relative), over pseudo-random cases and sample densities.
    #[test]
    fn force_mapping_is_the_transpose_of_sampling() {
        let beam = Beam::new(&BeamConfig {
            origin: [0.3, 0.1],
            ..BeamConfig::strip(
                Strip {
                    length: 0.7,
                    width: 0.02,
                    thickness: 0.01,
                    youngs_modulus: 1e9,
                    density: 1000.0,
                },
                7,
                [Support::Free, Support::Free],
            )
        })
        .unwrap();
        let mut state: u64 = 12345;
        let mut random = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for per_element in 1..5 {
            let points = samples(&beam, per_element);
            assert_eq!(points.len(), 7 * per_element + 1);
            for _ in 0..20 {
                let d: Vec<f64> = (0..beam.dof_count()).map(|_| random()).collect();
                let forces: Vec<[f64; 2]> = points.iter().map(|_| [random(), random()]).collect();
                let mut nodal = vec![0.0; beam.dof_count()];
                let mut surface_work = 0.0;
                for (p, f) in points.iter().zip(&forces) {
                    p.add_force(&beam, *f, &mut nodal);
                    let u = p.displacement(&beam, &d);
                    surface_work += f[0] * u[0] + f[1] * u[1];
                }
                let nodal_work = crate::assembly::dot(&nodal, &d);
                assert!((nodal_work - surface_work).abs() < 1e-12 * surface_work.abs().max(1.0));
            }
        }
    }

    /// A rigid rotation by a small angle a about the left end moves the surface point above x
    /// by (-a h/2, a x): the offset-point rows see the section rotate.
    #[test]
    fn surface_follows_a_rigid_rotation() {
        let beam = Beam::new(&BeamConfig::strip(
            Strip {
                length: 1.0,
                width: 0.1,
                thickness: 0.2,
                youngs_modulus: 1e9,
                density: 1000.0,
            },
            4,
            [Support::Free, Support::Free],
        ))
        .unwrap();
        let a = 1e-3;
        let mut d = vec![0.0; beam.dof_count()];
        for i in 0..beam.nodes() {
            d[3 * i + 1] = a * beam.node_x(i);
            d[3 * i + 2] = a;
        }
        for x in [0.0, 0.13, 0.5, 0.77, 1.0] {
            let u = SurfacePoint::new(&beam, x).displacement(&beam, &d);
            assert!(
                (u[0] + a * 0.1).abs() < 1e-15 && (u[1] - a * x).abs() < 1e-15,
                "{x}: {u:?}"
            );
        }
    }
}
