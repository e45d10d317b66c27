//! The disk set. What the pair kernel reads of a disk (position, velocity, spin, radius,
//! inverse mass and inertia) is one 64-byte record, so a neighbour costs one cache line; the
//! forces are one record per disk; the rest (rotation angle, density, mass, scene id) are plain
//! arrays.
//!
//! Disks are cylinders of the scene's common `depth`: mass `rho pi r^2 depth`, moment of inertia
//! about the axis `I = m r^2 / 2`. The arrays are kept in cell order (see
//! [`crate::broad_phase`]); `id` maps each slot back to the disk's index in the scene.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A disk's kinematic state and constants, in one cache line.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[repr(C, align(64))]
pub struct Packed {
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Velocity x, m/s.
    pub vx: f64,
    /// Velocity y, m/s.
    pub vy: f64,
    /// Angular velocity (counter-clockwise), rad/s.
    pub omega: f64,
    /// Radius, m.
    pub radius: f64,
    /// 1 / mass, 1/kg.
    pub inv_mass: f64,
    /// 1 / I = 2 / (m r^2), 1/(kg m^2).
    pub inv_inertia: f64,
}

impl Packed {
    /// 1 / (I + m r^2) = 1 / (3 I): inverse rolling inertia about the contact point.
    #[inline]
    pub fn inv_roll_inertia(&self) -> f64 {
        self.inv_inertia * (1.0 / 3.0)
    }
}

/// Force x, force y (N) and torque (N m) on a disk, aligned so no record straddles two cache
/// lines.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[repr(C, align(32))]
pub struct Wrench(pub [f64; 3]);

/// All disks of a scene.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct DiskSet {
    /// Kinematics and constants, one record per disk.
    pub packed: Vec<Packed>,
    /// Force x, force y (including gravity), N, and torque, N m.
    pub force: Vec<Wrench>,
    /// Rotation angle (counter-clockwise) since the start, rad.
    pub theta: Vec<f64>,
    /// Density, kg/m^3.
    pub density: Vec<f64>,
    /// Mass, kg.
    pub mass: Vec<f64>,
    /// Index of the disk in the scene.
    pub id: Vec<u32>,
}

/// One disk's initial state: a scene's `[[particles]]` entry, a packing's disk.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiskInit {
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Radius, m.
    pub radius: f64,
    /// Density, kg/m^3.
    pub density: f64,
    /// Velocity x, m/s.
    #[serde(default)]
    pub vx: f64,
    /// Velocity y, m/s.
    #[serde(default)]
    pub vy: f64,
    /// Angular velocity (counter-clockwise), rad/s.
    #[serde(default)]
    pub omega: f64,
}

impl DiskSet {
    /// Number of disks.
    pub fn len(&self) -> usize {
        self.packed.len()
    }

    /// Whether there are no disks.
    pub fn is_empty(&self) -> bool {
        self.packed.is_empty()
    }

    /// The set of `disks` as cylinders of `depth` (m); ids are positions in the slice.
    pub fn new(disks: &[DiskInit], depth: f64) -> Self {
        let n = disks.len();
        let mut s = DiskSet {
            packed: Vec::with_capacity(n),
            force: Vec::with_capacity(n),
            theta: Vec::with_capacity(n),
            density: Vec::with_capacity(n),
            mass: Vec::with_capacity(n),
            id: Vec::with_capacity(n),
        };
        for (k, d) in disks.iter().enumerate() {
            let m = d.density * PI * d.radius * d.radius * depth;
            s.packed.push(Packed {
                x: d.x,
                y: d.y,
                vx: d.vx,
                vy: d.vy,
                omega: d.omega,
                radius: d.radius,
                inv_mass: 1.0 / m,
                inv_inertia: 2.0 / (m * d.radius * d.radius),
            });
            s.force.push(Wrench([0.0; 3]));
            s.theta.push(0.0);
            s.density.push(d.density);
            s.mass.push(m);
            s.id.push(k as u32);
        }
        s
    }

    /// Reorder so that slot `k` holds what slot `order[k]` held.
    pub fn permute(&mut self, order: &[u32]) {
        fn apply<T: Copy>(v: &mut [T], order: &[u32]) {
            let tmp: Vec<T> = order.iter().map(|&k| v[k as usize]).collect();
            v.copy_from_slice(&tmp);
        }
        apply(&mut self.packed, order);
        apply(&mut self.force, order);
        apply(&mut self.theta, order);
        apply(&mut self.density, order);
        apply(&mut self.mass, order);
        apply(&mut self.id, order);
    }

    /// Slot of each scene index (the inverse of `id`).
    pub fn slots_by_id(&self) -> Vec<usize> {
        let mut slot = vec![0; self.len()];
        for (k, &id) in self.id.iter().enumerate() {
            slot[id as usize] = k;
        }
        slot
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// Translational and rotational kinetic energy, J.
    pub fn kinetic_energy(&self) -> (f64, f64) {
        let mut trans = 0.0;
        let mut rot = 0.0;
        for (p, m) in self.packed.iter().zip(&self.mass) {
            trans += 0.5 * m * (p.vx * p.vx + p.vy * p.vy);
            rot += 0.5 * p.omega * p.omega / p.inv_inertia;
        }
        (trans, rot)
    }

    /// `sum m (g . x)`, J: minus the gravitational potential energy.
    pub fn gravity_potential(&self, g: [f64; 2]) -> f64 {
        self.packed
            .iter()
            .zip(&self.mass)
            .map(|(p, m)| m * (g[0] * p.x + g[1] * p.y))
            .sum()
    }

    /// Whether every position and velocity is finite.
    pub fn is_finite(&self) -> bool {
        self.packed
            .iter()
            .all(|p| (p.x + p.y + p.vx + p.vy + p.omega).is_finite())
    }
}
