//! Work-equivalent nodal loads: every load is mapped with the element's own shape functions, so
//! the nodal load does the same virtual work as the load itself on any displacement field of
//! the mesh (a point load between nodes is not moved to the nearest node).

use crate::beam::Beam;
use crate::config::LoadConfig;
use crate::element::{GAUSS3, Shape};

/// Add a point force `(fx, fy)` and a moment on the centreline at `x` to the nodal vector `f`.
pub fn add_point(beam: &Beam, x: f64, fx: f64, fy: f64, moment: f64, f: &mut [f64]) {
    let (e, xi) = beam.locate(x);
    let s = Shape::at(xi, beam.element_length());
    // Virtual work fx du + fy dw + M dtheta, each interpolated with the element's functions.
    let row = s.axial * fx + s.deflection * fy + s.rotation * moment;
    beam.scatter_element(e, &row, 1.0, f);
}

/// Add a uniform load `(qx, qy)` per unit length over `[a, b]` to the nodal vector `f`.
pub fn add_distributed(beam: &Beam, a: f64, b: f64, qx: f64, qy: f64, f: &mut [f64]) {
    let h = beam.element_length();
    let (first, _) = beam.locate(a);
    let (last, _) = beam.locate(b);
    for e in first..=last {
        let x0 = e as f64 * h;
        let lo = a.max(x0);
        let hi = b.min(x0 + h);
        if hi <= lo {
            continue;
        }
        // Three Gauss points over the covered part: exact for cubic shape functions.
        for &(g, w) in &GAUSS3 {
            let x = lo + g * (hi - lo);
            let s = Shape::at((x - x0) / h, h);
            let row = s.axial * qx + s.deflection * qy;
            beam.scatter_element(e, &row, w * (hi - lo), f);
        }
    }
}

/// The nodal vector of one scene load at unit time multiplier.
pub fn load_vector(beam: &Beam, load: &LoadConfig) -> Vec<f64> {
    let mut f = vec![0.0; beam.dof_count()];
    match *load {
        LoadConfig::Point {
            x, fx, fy, moment, ..
        } => add_point(beam, x, fx, fy, moment, &mut f),
        LoadConfig::Distributed {
            fx, fy, from, to, ..
        } => add_distributed(
            beam,
            from.unwrap_or(0.0),
            to.unwrap_or(beam.length()),
            fx,
            fy,
            &mut f,
        ),
    }
    f
}

/// The scene's loads, pre-mapped to nodal vectors, each with its time multiplier.
#[derive(Debug, Clone)]
pub struct SceneLoads {
    loads: Vec<(Vec<f64>, crate::config::TimeFunction)>,
    n: usize,
}

impl SceneLoads {
    /// Map every `[[beam.loads]]` entry of `beam`.
    pub fn new(beam: &Beam) -> Self {
        let loads = beam
            .config()
            .loads
            .iter()
            .map(|l| (load_vector(beam, l), l.time().clone()))
            .collect();
        Self {
            loads,
            n: beam.dof_count(),
        }
    }

    /// No loads at all.
    pub fn none(beam: &Beam) -> Self {
        Self {
            loads: Vec::new(),
            n: beam.dof_count(),
        }
    }

    /// The nodal load vector at time `t`.
    pub fn at(&self, t: f64) -> Vec<f64> {
        let mut f = vec![0.0; self.n];
        self.add_at(t, &mut f);
        f
    }

    /// Add the nodal loads at time `t` to `f`.
    pub fn add_at(&self, t: f64, f: &mut [f64]) {
        for (v, time) in &self.loads {
            let s = time.value(t);
            if s != 0.0 {
                for (fi, vi) in f.iter_mut().zip(v) {
                    *fi += s * vi;
                }
            }
        }
    }

    /// The nodal load vector with every time multiplier taken as 1 (the loads' amplitudes).
    pub fn amplitudes(&self) -> Vec<f64> {
        let mut f = vec![0.0; self.n];
        for (v, _) in &self.loads {
            for (fi, vi) in f.iter_mut().zip(v) {
                *fi += vi;
            }
        }
        f
    }

    /// Whether there are no loads.
    pub fn is_empty(&self) -> bool {
        self.loads.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{BeamConfig, Strip, Support};

    fn beam() -> Beam {
        Beam::new(&BeamConfig::strip(
            Strip {
                length: 1.3,
                width: 0.1,
                thickness: 0.01,
                youngs_modulus: 1e9,
                density: 1000.0,
            },
            5,
            [Support::Free, Support::Free],
        ))
        .unwrap()
    }

    /// Work-equivalence on the rigid motions (which the elements represent exactly): the nodal
    /// loads must have the load's resultant force and its moment about the left end, to
    /// round-off, for loads between nodes and on partial spans.
    fn resultants(beam: &Beam, f: &[f64]) -> [f64; 3] {
        let mut r = [0.0; 3];
        for i in 0..beam.nodes() {
            r[0] += f[3 * i];
            r[1] += f[3 * i + 1];
            r[2] += f[3 * i + 1] * beam.node_x(i) + f[3 * i + 2];
        }
        r
    }

    #[test]
    fn nodal_loads_keep_force_and_moment_resultants() {
        let b = beam();
        let mut f = vec![0.0; b.dof_count()];
        add_point(&b, 0.37, 2.0, -3.0, 0.5, &mut f);
        let [fx, fy, m] = resultants(&b, &f);
        assert!((fx - 2.0).abs() < 1e-14 && (fy + 3.0).abs() < 1e-14);
        assert!((m - (-3.0 * 0.37 + 0.5)).abs() < 1e-14, "{m}");
        let mut f = vec![0.0; b.dof_count()];
        let (a, e, q) = (0.11, 0.93, 4.0);
        add_distributed(&b, a, e, 1.5, q, &mut f);
        let [fx, fy, m] = resultants(&b, &f);
        assert!((fx - 1.5 * (e - a)).abs() < 1e-14);
        assert!((fy - q * (e - a)).abs() < 1e-14);
        assert!((m - q * (e * e - a * a) / 2.0).abs() < 1e-14, "{m}");
    }
}
