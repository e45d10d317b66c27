//! The energy in the normal springs and the largest overlap, from the geometry LAMMPS integrates
//! (pure Rust, built and tested without LAMMPS).
//!
//! `pair granular hooke` and `fix wall/gran` push with `kn delta` along the normal, `delta` the
//! overlap of the two radii (of the radius and the plane for a wall), so the energy stored in the
//! normal springs is `sum 1/2 kn delta^2` over the disk pairs, the disks on the boundary
//! particles and the disks on the walls, and needs no contact history. The tangential springs
//! live in LAMMPS's contact history, which the library interface does not hand back: their
//! energy is not in the sum (docs/lammps-dem.md).

use std::collections::HashMap;

use crate::translate::{PlaneWall, Side};

/// What [`normal_springs`] finds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Springs {
    /// `sum 1/2 kn delta^2` over every contact, J.
    pub stored: f64,
    /// The largest overlap over the smaller radius of a disk pair, or over the disk's radius
    /// against the boundary (dem-solver's `max_overlap_ratio`; walls are not in it there either).
    pub max_overlap_ratio: f64,
}

/// A grid of square cells of side `cell` holding the indices of `points`.
fn grid(points: impl Iterator<Item = [f64; 2]>, cell: f64) -> HashMap<(i64, i64), Vec<usize>> {
    let mut g: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (i, p) in points.enumerate() {
        g.entry(key(p, cell)).or_default().push(i);
    }
    g
}

fn key(p: [f64; 2], cell: f64) -> (i64, i64) {
    ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64)
}

/// The indices in the 3 x 3 cells around `p`.
fn around(g: &HashMap<(i64, i64), Vec<usize>>, p: [f64; 2], cell: f64) -> Vec<usize> {
    let (cx, cy) = key(p, cell);
    let mut out = Vec::new();
    for dx in -1..=1 {
        for dy in -1..=1 {
            if let Some(v) = g.get(&(cx + dx, cy + dy)) {
                out.extend_from_slice(v);
            }
        }
    }
    out
}

/// The normal springs of disks `(x, y, radius)` against each other, against the boundary
/// particles (centres `boundary`, radius `boundary_radius`) and against the `walls`, all of
/// stiffness `kn`.
pub fn normal_springs(
    disks: &[[f64; 3]],
    boundary: &[[f64; 2]],
    boundary_radius: f64,
    walls: &[PlaneWall],
    kn: f64,
) -> Springs {
    let mut s = Springs::default();
    let mut spring = |delta: f64, radius: f64, counted: bool| {
        if delta > 0.0 {
            s.stored += 0.5 * kn * delta * delta;
            if counted {
                s.max_overlap_ratio = s.max_overlap_ratio.max(delta / radius);
            }
        }
    };
    let r_max = disks.iter().map(|d| d[2]).fold(0.0, f64::max);
    if r_max > 0.0 {
        // Two disks touch only within 2 r_max of each other: the neighbouring cells.
        let cell = 2.0 * r_max;
        let g = grid(disks.iter().map(|d| [d[0], d[1]]), cell);
        for (i, a) in disks.iter().enumerate() {
            for j in around(&g, [a[0], a[1]], cell) {
                if j <= i {
                    continue;
                }
                let b = disks[j];
                let dist = (a[0] - b[0]).hypot(a[1] - b[1]);
                spring(a[2] + b[2] - dist, a[2].min(b[2]), true);
            }
        }
        let cell = boundary_radius + r_max;
        let g = grid(boundary.iter().copied(), cell);
        for a in disks {
            for k in around(&g, [a[0], a[1]], cell) {
                let b = boundary[k];
                let dist = (a[0] - b[0]).hypot(a[1] - b[1]);
                spring(a[2] + boundary_radius - dist, a[2], true);
            }
        }
    }
    for w in walls {
        let axis = usize::from(w.axis == 'y');
        for a in disks {
            let gap = match w.side {
                Side::Lo => a[axis] - w.at,
                Side::Hi => w.at - a[axis],
            };
            spring(a[2] - gap, a[2], false);
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pair, without the grid.
    fn brute(disks: &[[f64; 3]], boundary: &[[f64; 2]], rb: f64, kn: f64) -> Springs {
        let mut s = Springs::default();
        for (i, a) in disks.iter().enumerate() {
            for b in &disks[i + 1..] {
                let d = a[2] + b[2] - (a[0] - b[0]).hypot(a[1] - b[1]);
                if d > 0.0 {
                    s.stored += 0.5 * kn * d * d;
                    s.max_overlap_ratio = s.max_overlap_ratio.max(d / a[2].min(b[2]));
                }
            }
            for b in boundary {
                let d = a[2] + rb - (a[0] - b[0]).hypot(a[1] - b[1]);
                if d > 0.0 {
                    s.stored += 0.5 * kn * d * d;
                    s.max_overlap_ratio = s.max_overlap_ratio.max(d / a[2]);
                }
            }
        }
        s
    }

    #[test]
    fn one_overlap_of_each_kind_stores_half_kn_delta_squared() {
        let kn = 2e4;
        // Two disks 1e-5 m into each other.
        let pair = normal_springs(&[[0.0, 0.0, 1e-3], [1.99e-3, 0.0, 1e-3]], &[], 1.0, &[], kn);
        assert!((pair.stored - 0.5 * kn * 1e-10).abs() < 1e-20, "{pair:?}");
        assert!((pair.max_overlap_ratio - 1e-2).abs() < 1e-12);
        // A disk 4e-8 m into a boundary particle of radius 12.5 mm below it.
        let on = normal_springs(
            &[[0.0, 1e-3 - 4e-8, 1e-3]],
            &[[0.0, -12.5e-3]],
            12.5e-3,
            &[],
            kn,
        );
        assert!(
            (on.stored - 0.5 * kn * 16e-16).abs() < 1e-9 * on.stored,
            "{on:?}"
        );
        assert!((on.max_overlap_ratio - 4e-5).abs() < 1e-10);
        // A disk 2e-6 m into a wall on its left; walls are not in the overlap ratio.
        let wall = PlaneWall {
            axis: 'x',
            at: -0.01,
            side: Side::Lo,
            mu: 0.5,
        };
        let w = normal_springs(&[[-0.01 + 0.998e-3, 0.5, 1e-3]], &[], 1.0, &[wall], kn);
        assert!(
            (w.stored - 0.5 * kn * 4e-12).abs() < 1e-9 * w.stored,
            "{w:?}"
        );
        assert_eq!(w.max_overlap_ratio, 0.0);
        // Apart: nothing.
        let apart = normal_springs(&[[0.0, 0.0, 1e-3], [2.01e-3, 0.0, 1e-3]], &[], 1.0, &[], kn);
        assert_eq!(apart, Springs::default());
    }

    #[test]
    fn the_grid_finds_every_contact() {
        // A jammed heap of disks of two sizes on a chain, against every pair (a fixed
        // pseudo-random sequence).
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let disks: Vec<[f64; 3]> = (0..400)
            .map(|_| {
                let r = if next() < 0.5 { 1e-3 } else { 1.5e-3 };
                [0.04 * next() - 0.02, 0.02 * next(), r]
            })
            .collect();
        let rb = 12.5e-3;
        let boundary: Vec<[f64; 2]> = (0..33)
            .map(|k| [-0.02 + 1.25e-3 * k as f64, -rb + 1e-3])
            .collect();
        let g = normal_springs(&disks, &boundary, rb, &[], 2e4);
        let b = brute(&disks, &boundary, rb, 2e4);
        assert!(b.stored > 0.0 && b.max_overlap_ratio > 0.0);
        assert!(
            (g.stored - b.stored).abs() <= 1e-12 * b.stored,
            "{g:?} {b:?}"
        );
        assert_eq!(g.max_overlap_ratio, b.max_overlap_ratio);
    }
}
