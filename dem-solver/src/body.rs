//! The disk set: the state as structure-of-arrays, plus a packed copy of what the pair kernel
//! reads of a neighbour (one 64-byte cache line per disk, refreshed by the drift) and the forces
//! as one record per disk, so a neighbour costs two cache lines instead of ten.
//!
//! Disks are cylinders of the scene's common `depth`: mass `rho pi r^2 depth`, moment of inertia
//! about the axis `m r^2 / 2`. The arrays are kept in cell order (see [`crate::broad_phase`]);
//! `id` maps each slot back to the disk's index in the scene.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// What the pair kernel reads of a disk, in one cache line.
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
    /// Angular velocity, rad/s.
    pub omega: f64,
    /// Radius, m.
    pub radius: f64,
    /// 1 / mass, 1/kg.
    pub inv_mass: f64,
    /// 1 / (I + m r^2), 1/(kg m^2).
    pub inv_roll_inertia: f64,
}

/// All disks of a scene.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct DiskSet {
    /// Centre x, m.
    pub x: Vec<f64>,
    /// Centre y, m.
    pub y: Vec<f64>,
    /// Velocity x, m/s.
    pub vx: Vec<f64>,
    /// Velocity y, m/s.
    pub vy: Vec<f64>,
    /// Rotation angle (counter-clockwise), rad.
    pub theta: Vec<f64>,
    /// Angular velocity (counter-clockwise), rad/s.
    pub omega: Vec<f64>,
    /// Force x, force y (including gravity), N, and torque, N m.
    pub force: Vec<[f64; 3]>,
    /// The kernel's copy of positions, velocities and constants (see [`Packed`]).
    pub packed: Vec<Packed>,
    /// Radius, m.
    pub radius: Vec<f64>,
    /// Density, kg/m^3.
    pub density: Vec<f64>,
    /// Mass, kg.
    pub mass: Vec<f64>,
    /// 1 / mass, 1/kg.
    pub inv_mass: Vec<f64>,
    /// 1 / (m r^2 / 2), 1/(kg m^2).
    pub inv_inertia: Vec<f64>,
    /// 1 / (I + m r^2): inverse rolling inertia about the contact point (rolling dashpot).
    pub inv_roll_inertia: Vec<f64>,
    /// Index of the disk in the scene.
    pub id: Vec<u32>,
}

/// One disk's initial state, as given by a scene or a packing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
    /// Angular velocity, rad/s.
    #[serde(default)]
    pub omega: f64,
}

impl DiskSet {
    /// Number of disks.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are no disks.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The set of `disks` as cylinders of `depth` (m); ids are positions in the slice.
    pub fn new(disks: &[DiskInit], depth: f64) -> Self {
        let mut s = DiskSet::default();
        for (k, d) in disks.iter().enumerate() {
            let m = d.density * PI * d.radius * d.radius * depth;
            let inertia = 0.5 * m * d.radius * d.radius;
            s.x.push(d.x);
            s.y.push(d.y);
            s.vx.push(d.vx);
            s.vy.push(d.vy);
            s.theta.push(0.0);
            s.omega.push(d.omega);
            s.force.push([0.0; 3]);
            s.radius.push(d.radius);
            s.density.push(d.density);
            s.mass.push(m);
            s.inv_mass.push(1.0 / m);
            s.inv_inertia.push(1.0 / inertia);
            s.inv_roll_inertia
                .push(1.0 / (inertia + m * d.radius * d.radius));
            s.id.push(k as u32);
        }
        s.pack();
        s
    }

    /// Reorder so that slot `k` holds what slot `order[k]` held.
    pub fn permute(&mut self, order: &[u32], scratch: &mut Vec<f64>) {
        fn apply<T: Copy>(v: &mut [T], order: &[u32], tmp: &mut Vec<T>) {
            tmp.clear();
            tmp.extend(order.iter().map(|&k| v[k as usize]));
            v.copy_from_slice(tmp);
        }
        for v in [
            &mut self.x,
            &mut self.y,
            &mut self.vx,
            &mut self.vy,
            &mut self.theta,
            &mut self.omega,
            &mut self.radius,
            &mut self.density,
            &mut self.mass,
            &mut self.inv_mass,
            &mut self.inv_inertia,
            &mut self.inv_roll_inertia,
        ] {
            apply(v, order, scratch);
        }
        let mut ids = Vec::with_capacity(order.len());
        apply(&mut self.id, order, &mut ids);
        let mut forces = Vec::with_capacity(order.len());
        apply(&mut self.force, order, &mut forces);
        self.pack();
    }

    /// Refresh [`DiskSet::packed`] from the arrays.
    pub fn pack(&mut self) {
        let n = self.len();
        self.packed.resize(n, Packed::default());
        for k in 0..n {
            self.packed[k] = Packed {
                x: self.x[k],
                y: self.y[k],
                vx: self.vx[k],
                vy: self.vy[k],
                omega: self.omega[k],
                radius: self.radius[k],
                inv_mass: self.inv_mass[k],
                inv_roll_inertia: self.inv_roll_inertia[k],
            };
        }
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
        for k in 0..self.len() {
            trans += 0.5 * self.mass[k] * (self.vx[k] * self.vx[k] + self.vy[k] * self.vy[k]);
            rot += 0.5 * self.omega[k] * self.omega[k] / self.inv_inertia[k];
        }
        (trans, rot)
    }

    /// `sum m (g . x)`, J: minus the gravitational potential energy.
    pub fn gravity_potential(&self, g: [f64; 2]) -> f64 {
        (0..self.len())
            .map(|k| self.mass[k] * (g[0] * self.x[k] + g[1] * self.y[k]))
            .sum()
    }

    /// Whether every position and velocity is finite.
    pub fn is_finite(&self) -> bool {
        let all = |v: &[f64]| v.iter().all(|a| a.is_finite());
        all(&self.x) && all(&self.y) && all(&self.vx) && all(&self.vy) && all(&self.omega)
    }
}
