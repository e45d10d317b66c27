//! Velocity Verlet for translation and rotation, and the critical time step.
//!
//! A step is: half kick with the old forces, drift, new forces (computed with the positions at
//! the end of the step and the half-step velocities, which is what the dashpots and the spring
//! increments use), half kick. Both kicks of one force are applied, so the impulse of a force
//! over a run is the trapezoidal sum of its samples: this is what the boundary impulses report.

use crate::body::{DiskSet, Packed, Wrench};
use crate::contact_law::ContactModel;
use crate::parallel::Parallel;
use rayon::prelude::*;

/// Kick and drift, then the forces reset to the weight (one pass over the disks); returns the
/// largest squared displacement since `ref_x/ref_y`. The kick is the step's first half kick, or
/// with `carried` also the previous step's second half kick (the same forces), which
/// [`crate::Simulation::advance`] defers to save a pass over the disks. Disks are independent,
/// so the threads of `par` take contiguous ranges (the maximum is the same in any order).
#[allow(clippy::too_many_arguments)]
pub fn kick_drift(
    disks: &mut DiskSet,
    ref_x: &[f64],
    ref_y: &[f64],
    dt: f64,
    g: [f64; 2],
    carried: bool,
    par: &Parallel,
) -> f64 {
    let h = if carried { dt } else { 0.5 * dt };
    let n = disks.len();
    let DiskSet {
        packed,
        force,
        theta,
        mass,
        ..
    } = disks;
    let threads = par.threads_for(n);
    if threads <= 1 {
        return kick_drift_range(
            &mut packed[..n],
            &mut force[..n],
            &mut theta[..n],
            &mass[..n],
            &ref_x[..n],
            &ref_y[..n],
            [h, dt],
            g,
        );
    }
    let chunk = n.div_ceil(threads);
    par.run(|| {
        packed[..n]
            .par_chunks_mut(chunk)
            .zip(force[..n].par_chunks_mut(chunk))
            .zip(theta[..n].par_chunks_mut(chunk))
            .zip(mass[..n].par_chunks(chunk))
            .zip(
                ref_x[..n]
                    .par_chunks(chunk)
                    .zip(ref_y[..n].par_chunks(chunk)),
            )
            .map(|((((p, f), t), m), (rx, ry))| kick_drift_range(p, f, t, m, rx, ry, [h, dt], g))
            .reduce(|| 0.0, f64::max)
    })
}

/// [`kick_drift`] of one range of disks: kick by `h`, drift by `dt` (`[h, dt]`).
#[allow(clippy::too_many_arguments)]
#[inline]
fn kick_drift_range(
    packed: &mut [Packed],
    force: &mut [Wrench],
    theta: &mut [f64],
    mass: &[f64],
    ref_x: &[f64],
    ref_y: &[f64],
    [h, dt]: [f64; 2],
    g: [f64; 2],
) -> f64 {
    let n = packed.len();
    let (force, theta, mass) = (&mut force[..n], &mut theta[..n], &mass[..n]);
    let (ref_x, ref_y) = (&ref_x[..n], &ref_y[..n]);
    let mut max_d2 = 0.0_f64;
    for k in 0..n {
        let f = force[k].0;
        let p = &mut packed[k];
        p.vx += h * f[0] * p.inv_mass;
        p.vy += h * f[1] * p.inv_mass;
        p.omega += h * f[2] * p.inv_inertia;
        p.x += dt * p.vx;
        p.y += dt * p.vy;
        theta[k] += dt * p.omega;
        force[k].0 = [mass[k] * g[0], mass[k] * g[1], 0.0];
        let (dx, dy) = (p.x - ref_x[k], p.y - ref_y[k]);
        max_d2 = max_d2.max(dx * dx + dy * dy);
    }
    max_d2
}

/// Second half kick.
pub fn kick(disks: &mut DiskSet, dt: f64, par: &Parallel) {
    let h = 0.5 * dt;
    fn range(packed: &mut [Packed], force: &[Wrench], h: f64) {
        for (p, Wrench(f)) in packed.iter_mut().zip(force) {
            p.vx += h * f[0] * p.inv_mass;
            p.vy += h * f[1] * p.inv_mass;
            p.omega += h * f[2] * p.inv_inertia;
        }
    }
    let (n, threads) = (disks.len(), par.threads_for(disks.len()));
    if threads <= 1 {
        range(&mut disks.packed, &disks.force, h);
        return;
    }
    let chunk = n.div_ceil(threads);
    let DiskSet { packed, force, .. } = disks;
    par.run(|| {
        packed[..n]
            .par_chunks_mut(chunk)
            .zip(force[..n].par_chunks(chunk))
            .for_each(|(p, f)| range(p, f, h))
    });
}

/// Set every force to the disk's weight and every torque to zero.
pub fn reset_forces(disks: &mut DiskSet, g: [f64; 2]) {
    for (f, m) in disks.force.iter_mut().zip(&disks.mass) {
        f.0 = [m * g[0], m * g[1], 0.0];
    }
}

/// Stability figures of a scene's contact law.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StepLimits {
    /// Highest contact angular frequency (stiffest contact, lightest pair), rad/s.
    pub omega_max: f64,
    /// Verlet's stability limit of that one contact, `2 / omega_max`, s.
    pub critical_step: f64,
    /// The largest step a scene may use, `SAFETY * critical_step`, s: several contacts per disk
    /// raise the frequency above the single-contact one.
    pub max_step: f64,
    /// Shortest contact duration (lightest pair), s.
    pub contact_duration: f64,
    /// The default step, `contact_duration / 50`, s.
    pub default_step: f64,
    /// Effective mass of the lightest pair, kg.
    pub m_eff: f64,
    /// Impact speed the Hertz estimates assume, m/s.
    pub impact_speed: f64,
}

/// Fraction of the single-contact critical step a scene may use.
pub const SAFETY: f64 = 0.3;

/// Contact durations per default step.
pub const STEPS_PER_CONTACT: f64 = 50.0;

/// Stability figures for the lightest pair of `disks` (two smallest-mass disks; a wall contact of
/// the lightest disk is softer in frequency, `m_eff = m`) at impact speed `v` (Hertz only).
pub fn step_limits(model: &ContactModel, disks: &DiskSet, v: f64) -> StepLimits {
    let mut k = (0..disks.len()).collect::<Vec<_>>();
    k.sort_by(|&a, &b| disks.mass[a].total_cmp(&disks.mass[b]));
    let (m_eff, r_eff) = match k.as_slice() {
        [] => (1.0, 1.0),
        [a] => (disks.mass[*a], disks.packed[*a].radius),
        [a, b, ..] => {
            let (ma, mb) = (disks.mass[*a], disks.mass[*b]);
            let (ra, rb) = (disks.packed[*a].radius, disks.packed[*b].radius);
            (ma * mb / (ma + mb), ra * rb / (ra + rb))
        }
    };
    let v = v.max(1e-3);
    let omega_max = model.max_frequency(m_eff, r_eff, v);
    let critical_step = 2.0 / omega_max;
    let contact_duration = model.contact_duration(m_eff, r_eff, v);
    StepLimits {
        omega_max,
        critical_step,
        max_step: SAFETY * critical_step,
        contact_duration,
        default_step: (contact_duration / STEPS_PER_CONTACT).min(SAFETY * critical_step),
        m_eff,
        impact_speed: v,
    }
}
