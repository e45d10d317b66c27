//! Force kernels: the contact law in the contact frame ([`resolve`]), which the disk-disk sweep
//! ([`crate::pairs`]) and the disk-boundary kernel here share. The kernels are generic over the
//! normal law and a `ROLL` flag, so the dispatch happens once per step outside the loops and a
//! scene without rolling resistance does no rolling work.

use crate::body::DiskSet;
use crate::boundary::{Feature, MAX_TOUCHES, SegmentSet, Touch};
use crate::broad_phase::BroadPhase;
use crate::contact::{Body, BoundaryContact, CompletedContact, History, Track};
use crate::contact_law::NormalLaw;
use crate::energy::{Dissipation, Stored};
use serde::{Deserialize, Serialize};

/// Friction and damping coefficients of the kernels (the scene's [`crate::contact_law::ContactModel`]
/// flattened).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Coefficients {
    /// Coulomb coefficient.
    pub mu: f64,
    /// Tangential dashpot as a fraction of the normal one.
    pub ct_ratio: f64,
    /// Rolling friction coefficient.
    pub mu_r: f64,
    /// Rolling damping ratio.
    pub eta_r: f64,
}

/// The kinematics of one contact in its frame.
#[derive(Debug, Clone, Copy)]
pub struct Kinematics {
    /// Overlap, m.
    pub overlap: f64,
    /// Normal relative velocity (negative when approaching), m/s.
    pub vn: f64,
    /// Tangential slip velocity of the contact point, m/s.
    pub vt: f64,
    /// Relative rotation rate (rolling), rad/s.
    pub wr: f64,
    /// Effective mass, kg.
    pub m_eff: f64,
    /// Effective radius, m.
    pub r_eff: f64,
    /// Rolling inertia `I_r`, kg m^2 (only used with rolling resistance).
    pub roll_inertia: f64,
}

/// The contact law in the contact frame: updates the history and returns the normal force,
/// the tangential force (along `t = perp(n)`) and the rolling moment on the first body.
///
/// Dashpot energy is booked with the trapezoidal rule over the step's increment, `-(F_old +
/// F_new) / 2 * v dt`, as the integrator applies forces; so are the spring resets on sliding and
/// rolling. This is what makes the energy balance close to O(dt^2).
#[inline(always)]
pub fn resolve<L: NormalLaw, const ROLL: bool>(
    law: &L,
    c: &Coefficients,
    k: &Kinematics,
    h: &mut History,
    dt: f64,
    d: &mut Dissipation,
) -> (f64, f64, f64) {
    let resp = law.respond(k.overlap, k.m_eff, k.r_eff);
    let dash_n = -resp.damping * k.vn;
    let fnormal = resp.force + dash_n;
    d.damping -= 0.5 * (h.dashpot_n + dash_n) * k.vn * dt;
    h.dashpot_n = dash_n;
    let s0 = h.spring;
    let mut s = s0 + k.vt * dt;
    let mut dash_t = -c.ct_ratio * resp.damping * k.vt;
    let mut ft = -resp.kt * s + dash_t;
    let cap = c.mu * fnormal.abs();
    if ft.abs() > cap {
        // Slip: the force is the Coulomb cap, carried by the spring alone (reset onto the
        // cone; the dashpot is off while sliding). The energy lost is the trapezoidal work of
        // the spring force over the slipped part of the increment.
        let capped = cap.copysign(ft);
        let reset = -capped / resp.kt;
        d.sliding += 0.5 * resp.kt * (s0 + reset) * (s - reset);
        s = reset;
        ft = capped;
        dash_t = 0.0;
    }
    if c.ct_ratio > 0.0 {
        d.damping -= 0.5 * (h.extra.dashpot_t + dash_t) * k.vt * dt;
        h.extra.dashpot_t = dash_t;
    }
    h.spring = s;
    let mut moment = 0.0;
    if ROLL {
        let kr = 2.25 * resp.kn * c.mu_r * c.mu_r * k.r_eff * k.r_eff;
        let th0 = h.extra.roll;
        let mut th = th0 + k.wr * dt;
        let spring_moment = -kr * th;
        let limit = c.mu_r * k.r_eff * fnormal.abs();
        let dash_r;
        if spring_moment.abs() > limit {
            // Full mobilisation: the spring sits on its plastic limit, the dashpot is off.
            let capped = limit.copysign(spring_moment);
            let reset = -capped / kr;
            d.rolling += 0.5 * kr * (th0 + reset) * (th - reset);
            th = reset;
            moment = capped;
            dash_r = 0.0;
        } else {
            // The dashpot is limited too, so the total never exceeds the plastic limit:
            // otherwise a disk that starts rolling would be braked far beyond mu_r R N while
            // its spring loads.
            let cr = c.eta_r * 2.0 * (k.roll_inertia * kr).sqrt();
            let total = spring_moment - cr * k.wr;
            moment = if total.abs() > limit {
                limit.copysign(total)
            } else {
                total
            };
            dash_r = moment - spring_moment;
        }
        d.damping -= 0.5 * (h.extra.dashpot_r + dash_r) * k.wr * dt;
        h.extra.dashpot_r = dash_r;
        h.extra.roll = th;
    }
    (fnormal, ft, moment)
}

/// A contact has just ended: book the second half of the trapezoid of its last dashpot forces
/// (`vn`, `vt`, `wr` are the relative velocities now, in the last contact frame), and the
/// energy left in its tangential and rolling springs, which separation releases (as sliding and
/// rolling losses; exact for the linear law, whose stiffnesses do not depend on the overlap).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn book_separation<L: NormalLaw, const ROLL: bool>(
    law: &L,
    c: &Coefficients,
    h: &History,
    m_eff: f64,
    r_eff: f64,
    vel: [f64; 3],
    dt: f64,
    d: &mut Dissipation,
) {
    let [vn, vt, wr] = vel;
    let resp = law.respond(0.0, m_eff, r_eff);
    d.damping -= 0.5 * h.dashpot_n * vn * dt;
    d.sliding += 0.5 * resp.kt * h.spring * h.spring;
    if c.ct_ratio > 0.0 {
        d.damping -= 0.5 * h.extra.dashpot_t * vt * dt;
    }
    if ROLL {
        d.damping -= 0.5 * h.extra.dashpot_r * wr * dt;
        let kr = 2.25 * resp.kn * c.mu_r * c.mu_r * r_eff * r_eff;
        d.rolling += 0.5 * kr * h.extra.roll * h.extra.roll;
    }
}

/// Where boundary reactions go: per rigid wall and per deformable-boundary vertex, N.
pub struct Reactions<'a> {
    /// Force the disks exert on each rigid wall.
    pub walls: &'a mut [[f64; 2]],
    /// Force the disks exert on each deformable-boundary vertex.
    pub vertices: &'a mut [[f64; 2]],
}

/// Disk-boundary forces over the candidate groups. `old` holds last step's contacts (sorted by
/// disk and set); this step's are written to `new` with their history carried over, including
/// when a contact moves to an adjacent feature (a disk rolling across a joint).
#[allow(clippy::too_many_arguments)]
pub fn boundary_forces<L: NormalLaw, const ROLL: bool>(
    law: &L,
    c: &Coefficients,
    disks: &mut DiskSet,
    sets: [&SegmentSet; 2],
    bp: &BroadPhase,
    old: &[BoundaryContact],
    new: &mut Vec<BoundaryContact>,
    out: &mut Reactions,
    dt: f64,
    time: f64,
    d: &mut Dissipation,
    completed: &mut Vec<CompletedContact>,
) {
    new.clear();
    let finish = |o: &BoundaryContact,
                  completed: &mut Vec<CompletedContact>,
                  disks: &DiskSet,
                  d: &mut Dissipation| {
        let i = o.disk as usize;
        let set = sets[o.set as usize];
        let (dx, dy) = (
            disks.packed[i].x - o.point[0],
            disks.packed[i].y - o.point[1],
        );
        let l = dx.hypot(dy).max(1e-300);
        let (nx, ny) = (dx / l, dy / l);
        let (w, spin) = match o.feature {
            Feature::Corner(v) => (set.velocities[v as usize], 0.0),
            Feature::Face(k) => {
                let [a, b] = set.segments[k as usize];
                let (va, vb) = (set.velocities[a as usize], set.velocities[b as usize]);
                ([0.5 * (va[0] + vb[0]), 0.5 * (va[1] + vb[1])], 0.0)
            }
        };
        let (dvx, dvy) = (disks.packed[i].vx - w[0], disks.packed[i].vy - w[1]);
        let vn = dvx * nx + dvy * ny;
        let vt = dvy * nx - dvx * ny - disks.packed[i].radius * disks.packed[i].omega;
        let vel = [vn, vt, disks.packed[i].omega - spin];
        let (m, r) = (disks.mass[i], disks.packed[i].radius);
        book_separation::<L, ROLL>(law, c, &o.history, m, r, vel, dt, d);
        let b = if o.set == 0 {
            Body::Wall(sets[0].owner_of(o.feature))
        } else {
            Body::Boundary(o.feature)
        };
        completed.push(CompletedContact::new(
            Body::Disk(disks.id[o.disk as usize]),
            b,
            &o.track,
            time,
        ));
    };
    let mut o = 0;
    let mut touches = [Touch {
        feature: Feature::Corner(0),
        point: [0.0; 2],
        distance: 0.0,
        t: 0.0,
    }; MAX_TOUCHES];
    for g in &bp.groups {
        let key = (g.disk, g.set);
        while o < old.len() && (old[o].disk, old[o].set) < key {
            finish(&old[o], completed, disks, d);
            o += 1;
        }
        let o_lo = o;
        while o < old.len() && (old[o].disk, old[o].set) == key {
            o += 1;
        }
        let prev = &old[o_lo..o];
        let mut used = 0u64;
        let set = sets[g.set as usize];
        let i = g.disk as usize;
        let ci = [disks.packed[i].x, disks.packed[i].y];
        let ri = disks.packed[i].radius;
        let segs = &bp.segments[g.lo as usize..g.hi as usize];
        let nt = set.touches(ci, ri, segs, &mut touches);
        for t in &touches[..nt] {
            // History: the same feature, else an adjacent one (the contact moved across a joint).
            let matched = (0..prev.len())
                .find(|&m| used & (1 << m) == 0 && prev[m].feature == t.feature)
                .or_else(|| {
                    (0..prev.len())
                        .find(|&m| used & (1 << m) == 0 && set.adjacent(prev[m].feature, t.feature))
                });
            let (mut history, mut tr) = (History::default(), Track::IDLE);
            if let Some(m) = matched.filter(|&m| m < 64) {
                used |= 1 << m;
                history = prev[m].history;
                tr = prev[m].track;
            }
            let dist = t.distance;
            let (nx, ny) = if dist > 0.0 {
                ((ci[0] - t.point[0]) / dist, (ci[1] - t.point[1]) / dist)
            } else {
                (0.0, 1.0)
            };
            let (w, spin) = set.touch_velocity(t);
            let (dvx, dvy) = (disks.packed[i].vx - w[0], disks.packed[i].vy - w[1]);
            let kin = Kinematics {
                overlap: ri - dist,
                vn: dvx * nx + dvy * ny,
                vt: dvy * nx - dvx * ny - ri * disks.packed[i].omega,
                wr: disks.packed[i].omega - spin,
                m_eff: disks.mass[i],
                r_eff: ri,
                roll_inertia: 1.0 / (disks.packed[i].inv_inertia / 3.0),
            };
            // A wall with its own friction: the contact model's coefficients with its mu.
            let own = set
                .friction_of(t.feature)
                .map(|mu| Coefficients { mu, ..*c });
            let coefficients = own.as_ref().unwrap_or(c);
            let (fnormal, ft, moment) =
                resolve::<L, ROLL>(law, coefficients, &kin, &mut history, dt, d);
            tr.update(time, kin.overlap, fnormal);
            let fxk = fnormal * nx - ft * ny;
            let fyk = fnormal * ny + ft * nx;
            let f = &mut disks.force[i].0;
            f[0] += fxk;
            f[1] += fyk;
            f[2] += -ri * ft + moment;
            if g.set == 0 {
                let w = set.owner_of(t.feature) as usize;
                out.walls[w][0] -= fxk;
                out.walls[w][1] -= fyk;
            } else {
                for (v, wgt) in set.split(t) {
                    out.vertices[v as usize][0] -= wgt * fxk;
                    out.vertices[v as usize][1] -= wgt * fyk;
                }
            }
            new.push(BoundaryContact {
                disk: g.disk,
                set: g.set,
                feature: t.feature,
                history,
                track: tr,
                point: t.point,
                normal_force: fnormal,
                tangential_force: ft,
            });
        }
        for (m, p) in prev.iter().enumerate() {
            if m >= 64 || used & (1 << m) == 0 {
                finish(p, completed, disks, d);
            }
        }
    }
    for p in &old[o..] {
        finish(p, completed, disks, d);
    }
}

/// One disk-disk contact as seen at the current state (forces recomputed from the current
/// velocities, without touching the history).
#[derive(Debug, Clone, Copy)]
pub struct PairContact {
    /// Slots of the two disks.
    pub i: usize,
    /// Second slot.
    pub j: usize,
    /// Normal from `j` to `i`.
    pub normal: [f64; 2],
    /// Normal force on `i`, N.
    pub normal_force: f64,
    /// Tangential force on `i` along `perp(normal)`, N.
    pub tangential_force: f64,
    /// Overlap, m.
    pub overlap: f64,
}

/// Visit every disk-disk contact; returns the energy stored in their springs.
pub fn visit_pairs<L: NormalLaw>(
    law: &L,
    c: &Coefficients,
    disks: &DiskSet,
    bp: &BroadPhase,
    mut f: impl FnMut(&PairContact),
) -> Stored {
    let mut stored = Stored::default();
    let p = &bp.pairs;
    let n = disks.len();
    for i in 0..n.min(p.start.len().saturating_sub(1)) {
        for k in p.start[i] as usize..p.start[i + 1] as usize {
            if !p.state[k].active() {
                continue;
            }
            let j = p.j[k] as usize;
            let (dx, dy) = (
                disks.packed[i].x - disks.packed[j].x,
                disks.packed[i].y - disks.packed[j].y,
            );
            let rsum = disks.packed[i].radius + disks.packed[j].radius;
            let r = dx.hypot(dy);
            if r >= rsum {
                continue;
            }
            let (nx, ny) = (dx / r, dy / r);
            let (ri, rj) = (disks.packed[i].radius, disks.packed[j].radius);
            let m_eff = 1.0 / (disks.packed[i].inv_mass + disks.packed[j].inv_mass);
            let r_eff = ri * rj / rsum;
            let overlap = rsum - r;
            let resp = law.respond(overlap, m_eff, r_eff);
            let (dvx, dvy) = (
                disks.packed[i].vx - disks.packed[j].vx,
                disks.packed[i].vy - disks.packed[j].vy,
            );
            let vn = dvx * nx + dvy * ny;
            let vt =
                dvy * nx - dvx * ny - (ri * disks.packed[i].omega + rj * disks.packed[j].omega);
            let fabs = (resp.force - resp.damping * vn).abs();
            stored.normal += law.normal_energy(overlap, r_eff);
            let spring = p.state[k].spring;
            stored.tangential += 0.5 * resp.kt * spring * spring;
            if c.mu_r > 0.0 {
                let kr = 2.25 * resp.kn * c.mu_r * c.mu_r * r_eff * r_eff;
                let th = p.extra[k].roll;
                stored.rolling += 0.5 * kr * th * th;
            }
            f(&PairContact {
                i,
                j,
                normal: [nx, ny],
                normal_force: resp.force - resp.damping * vn,
                tangential_force: (-resp.kt * spring - c.ct_ratio * resp.damping * vt)
                    .clamp(-c.mu * fabs, c.mu * fabs),
                overlap,
            });
        }
    }
    stored
}

/// Energy stored in the springs of the boundary contacts, J.
pub fn boundary_stored<L: NormalLaw>(
    law: &L,
    c: &Coefficients,
    disks: &DiskSet,
    contacts: &[BoundaryContact],
) -> Stored {
    let mut stored = Stored::default();
    for b in contacts {
        let i = b.disk as usize;
        let r = disks.packed[i].radius;
        let dist = (disks.packed[i].x - b.point[0]).hypot(disks.packed[i].y - b.point[1]);
        let overlap = (r - dist).max(0.0);
        let resp = law.respond(overlap, disks.mass[i], r);
        stored.normal += law.normal_energy(overlap, r);
        let h = &b.history;
        stored.tangential += 0.5 * resp.kt * h.spring * h.spring;
        if c.mu_r > 0.0 {
            let kr = 2.25 * resp.kn * c.mu_r * c.mu_r * r * r;
            stored.rolling += 0.5 * kr * h.extra.roll * h.extra.roll;
        }
    }
    stored
}
