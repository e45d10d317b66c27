//! Helpers shared by the physics tests: small scenes built through the library API.
#![allow(dead_code)]

use dem_solver::Simulation;
use dem_solver::body::DiskInit;
use dem_solver::contact_law::{
    ContactModel, Hertz, Linear, LinearDamping, NormalModel, Rolling, damping_ratio,
};

/// Depth of every test disk, m.
pub const DEPTH: f64 = 0.01;
/// Density of every test disk (quartz), kg/m^3.
pub const RHO: f64 = 2650.0;

/// A disk of radius `r` at `(x, y)` moving at `(vx, vy)` and spinning at `omega`.
pub fn disk(x: f64, y: f64, r: f64, vx: f64, vy: f64, omega: f64) -> DiskInit {
    DiskInit {
        x,
        y,
        radius: r,
        density: RHO,
        vx,
        vy,
        omega,
    }
}

/// Mass of a test disk of radius `r`, kg.
pub fn mass(r: f64) -> f64 {
    RHO * std::f64::consts::PI * r * r * DEPTH
}

/// Linear law with restitution `e`, friction `mu`, `kt = ratio kn`.
pub fn linear(kn: f64, e: f64, mu: f64, ratio: f64) -> ContactModel {
    ContactModel {
        normal: NormalModel::Linear(Linear {
            kn,
            kt: ratio * kn,
            damping: LinearDamping::Restitution {
                zeta: damping_ratio(e),
            },
        }),
        friction: mu,
        tangential_damping: 0.0,
        rolling: None,
    }
}

/// Hertz law of a material with restitution `e`, friction `mu`.
pub fn hertz(young: f64, nu: f64, e: f64, mu: f64) -> ContactModel {
    ContactModel {
        normal: NormalModel::Hertz(Hertz::from_material(young, nu, e)),
        friction: mu,
        tangential_damping: 0.0,
        rolling: None,
    }
}

/// `model` with rolling resistance `mu_r` (damping ratio 0.3).
pub fn with_rolling(mut model: ContactModel, mu_r: f64) -> ContactModel {
    model.rolling = Some(Rolling { mu_r, eta_r: 0.3 });
    model
}

/// A simulation with the given walls and gravity; skin 1e-4 m.
pub fn sim(
    disks: &[DiskInit],
    model: ContactModel,
    walls: &[([f64; 2], [f64; 2])],
    gravity: [f64; 2],
) -> Simulation {
    Simulation::new(disks, DEPTH, gravity, model, walls, 1e-4)
}

/// The floor y = 0 from x = -1 to 1 m.
pub const FLOOR: [([f64; 2], [f64; 2]); 1] = [([-1.0, 0.0], [1.0, 0.0])];

/// Slot of scene disk `id`.
pub fn slot(s: &Simulation, id: usize) -> usize {
    s.slots()[id]
}

/// Step until `done` or `max` steps; returns the number of steps taken.
pub fn run_until(
    s: &mut Simulation,
    dt: f64,
    max: usize,
    mut done: impl FnMut(&Simulation) -> bool,
) -> usize {
    for k in 0..max {
        if done(s) {
            return k;
        }
        s.step(dt);
    }
    max
}
