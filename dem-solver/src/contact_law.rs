//! Contact laws and their closed forms.
//!
//! A contact has three springs, all evaluated in the contact frame (normal `n` from the other
//! body to the disk, tangent `t = perp(n)`):
//! - normal: linear spring-dashpot or Hertz with a Tsuji-type dashpot. The normal force is not
//!   clamped at zero (the dashpot may pull slightly at the end of a contact, as in the classic
//!   Cundall-Strack model and LAMMPS); this is what makes the rebound ratio exactly the
//!   restitution coefficient the damping was derived from;
//! - tangential: a spring on the accumulated tangential displacement `s` (the contact history),
//!   optional dashpot, Coulomb cap `mu |F_n|`; on slip the force is the cap, carried by the
//!   spring reset onto the cone (the dashpot is off while sliding; LAMMPS instead keeps it and
//!   shortens the spring by it, which is the same law when the tangential dashpot is off, as in
//!   the peer's model);
//! - rolling (optional): the elastic-plastic spring-dashpot of Ai, Chen, Rotter & Ooi (2011),
//!   their type C, on the accumulated relative rotation.
//!
//! The normal laws implement [`NormalLaw`] so the kernels are monomorphised per law and a law
//! that is off costs nothing.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Damping ratio `zeta` of a linear spring-dashpot whose restitution is `e`:
/// `e = exp(-pi zeta / sqrt(1 - zeta^2))`.
pub fn damping_ratio(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    let l = e.ln();
    -l / (PI * PI + l * l).sqrt()
}

/// Restitution of a linear spring-dashpot with damping ratio `zeta < 1` (inverse of
/// [`damping_ratio`]).
pub fn linear_restitution(zeta: f64) -> f64 {
    (-PI * zeta / (1.0 - zeta * zeta).sqrt()).exp()
}

/// Duration of a linear spring-dashpot contact: `pi / (omega_0 sqrt(1 - zeta^2))`, s.
pub fn linear_contact_duration(kn: f64, m_eff: f64, zeta: f64) -> f64 {
    PI / ((kn / m_eff).sqrt() * (1.0 - zeta * zeta).sqrt())
}

/// How the linear law's normal dashpot is set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum LinearDamping {
    /// `c = 2 zeta sqrt(kn m_eff)` per pair, so every pair rebounds with the same restitution.
    Restitution {
        /// Damping ratio from [`damping_ratio`].
        zeta: f64,
    },
    /// `c = gamma_n m_eff` (LAMMPS `gran/hooke/history`), restitution varies with the pair mass.
    MassProportional {
        /// Rate `gamma_n`, 1/s.
        gamma_n: f64,
    },
}

/// Linear spring-dashpot normal law with a constant tangential stiffness.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Linear {
    /// Normal stiffness, N/m.
    pub kn: f64,
    /// Tangential stiffness, N/m.
    pub kt: f64,
    /// Normal dashpot.
    pub damping: LinearDamping,
}

/// Hertz normal law in the sphere form with the pair's effective radius,
/// `F = 4/3 E* sqrt(R*) delta^(3/2)` (a common 2D DEM convention; the out-of-plane depth does not
/// enter), with the simplified no-slip Mindlin-Deresiewicz tangential stiffness
/// `kt = 8 G* sqrt(R* delta)` and a Tsuji-type dashpot `c = alpha sqrt(m_eff K) delta^(1/4)`,
/// `K = 4/3 E* sqrt(R*)`, whose `alpha` is calibrated numerically ([`tsuji_alpha`]) so that the
/// rebound ratio equals the requested restitution at every impact speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Hertz {
    /// Effective modulus `E* = E / (2 (1 - nu^2))` for two bodies of the same material, Pa.
    pub e_star: f64,
    /// Effective shear modulus `G* = G / (2 (2 - nu))`, Pa.
    pub g_star: f64,
    /// Tsuji damping coefficient (dimensionless).
    pub alpha: f64,
}

impl Hertz {
    /// The law for two bodies of one material (walls are taken of the same material).
    pub fn from_material(youngs_modulus: f64, poisson_ratio: f64, restitution: f64) -> Self {
        let nu = poisson_ratio;
        let shear = youngs_modulus / (2.0 * (1.0 + nu));
        Self {
            e_star: youngs_modulus / (2.0 * (1.0 - nu * nu)),
            g_star: shear / (2.0 * (2.0 - nu)),
            alpha: tsuji_alpha(restitution),
        }
    }

    /// `K` in `F = K delta^(3/2)`, N/m^(3/2).
    pub fn k_hertz(&self, r_eff: f64) -> f64 {
        4.0 / 3.0 * self.e_star * r_eff.sqrt()
    }

    /// Largest overlap of an undamped impact at approach speed `v`:
    /// `(5 m v^2 / (4 K))^(2/5)`, m.
    pub fn max_overlap(&self, m_eff: f64, r_eff: f64, v: f64) -> f64 {
        (5.0 * m_eff * v * v / (4.0 * self.k_hertz(r_eff))).powf(0.4)
    }

    /// Peak force of an undamped impact at speed `v`, `K delta_max^(3/2)`, N.
    pub fn peak_force(&self, m_eff: f64, r_eff: f64, v: f64) -> f64 {
        self.k_hertz(r_eff) * self.max_overlap(m_eff, r_eff, v).powf(1.5)
    }

    /// Duration of an undamped impact at speed `v`: `2 I delta_max / v` with
    /// `I = int_0^1 (1 - u^(5/2))^(-1/2) du = 2/5 B(2/5, 1/2) = 1.471634`, s.
    pub fn contact_duration(&self, m_eff: f64, r_eff: f64, v: f64) -> f64 {
        2.0 * HERTZ_DURATION_INTEGRAL * self.max_overlap(m_eff, r_eff, v) / v
    }
}

/// `int_0^1 (1 - u^(5/2))^(-1/2) du = (2/5) Gamma(2/5) Gamma(1/2) / Gamma(9/10)`.
pub const HERTZ_DURATION_INTEGRAL: f64 = 1.471_634_3;

/// Rebound ratio of the scaled Hertz-Tsuji impact `x'' = -x^(3/2) - alpha x^(1/4) x'`,
/// `x(0) = 0, x'(0) = 1` (every impact maps onto it, so restitution depends on `alpha` alone).
pub fn hertz_restitution(alpha: f64) -> f64 {
    let h = 5e-4;
    let acc = |x: f64, v: f64| {
        let x = x.max(0.0);
        -x * x.sqrt() - alpha * x.sqrt().sqrt() * v
    };
    let (mut x, mut v) = (0.0_f64, 1.0_f64);
    // The undamped contact lasts 2 * 1.4716 scaled time units; damping shortens it.
    for _ in 0..200_000 {
        let (k1x, k1v) = (v, acc(x, v));
        let (k2x, k2v) = (v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
        let (k3x, k3v) = (v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
        let (k4x, k4v) = (v + h * k3v, acc(x + h * k3x, v + h * k3v));
        let xn = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        let vn = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if xn <= 0.0 && v < 0.0 {
            // Interpolate the exit speed at the zero crossing.
            let w = x / (x - xn);
            return -(v + w * (vn - v));
        }
        x = xn;
        v = vn;
    }
    0.0
}

/// The Tsuji coefficient `alpha` whose rebound ratio ([`hertz_restitution`]) is `e`, by
/// bisection; `e = 1` gives 0.
pub fn tsuji_alpha(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    while hertz_restitution(hi) > e && hi < 1e3 {
        hi *= 2.0;
    }
    for _ in 0..48 {
        let mid = 0.5 * (lo + hi);
        if hertz_restitution(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// What the normal law gives at one overlap.
#[derive(Debug, Clone, Copy)]
pub struct NormalResponse {
    /// Elastic normal force, N (repulsive positive).
    pub force: f64,
    /// Normal dashpot coefficient, N s/m.
    pub damping: f64,
    /// Tangential stiffness, N/m.
    pub kt: f64,
    /// Tangent normal stiffness `dF/d delta`, N/m (sets the rolling stiffness).
    pub kn: f64,
}

/// A normal law (with its tangential stiffness), evaluated per contact in the hot loop.
pub trait NormalLaw: Copy + Send + Sync {
    /// Forces and stiffnesses at `overlap` for a pair of effective mass and radius.
    fn respond(&self, overlap: f64, m_eff: f64, r_eff: f64) -> NormalResponse;
    /// Elastic energy stored in the normal spring, J.
    fn normal_energy(&self, overlap: f64, r_eff: f64) -> f64;
}

impl NormalLaw for Linear {
    #[inline(always)]
    fn respond(&self, overlap: f64, m_eff: f64, _r_eff: f64) -> NormalResponse {
        let damping = match self.damping {
            LinearDamping::Restitution { zeta } => 2.0 * zeta * (self.kn * m_eff).sqrt(),
            LinearDamping::MassProportional { gamma_n } => gamma_n * m_eff,
        };
        NormalResponse {
            force: self.kn * overlap,
            damping,
            kt: self.kt,
            kn: self.kn,
        }
    }

    #[inline]
    fn normal_energy(&self, overlap: f64, _r_eff: f64) -> f64 {
        0.5 * self.kn * overlap * overlap
    }
}

impl NormalLaw for Hertz {
    #[inline(always)]
    fn respond(&self, overlap: f64, m_eff: f64, r_eff: f64) -> NormalResponse {
        // a = sqrt(R delta) is the contact half-width; every term is a power of it.
        let a = (r_eff * overlap).sqrt();
        let stiff = 4.0 / 3.0 * self.e_star * a;
        NormalResponse {
            force: stiff * overlap,
            damping: self.alpha * (m_eff * stiff).sqrt(),
            kt: 8.0 * self.g_star * a,
            kn: 2.0 * self.e_star * a,
        }
    }

    #[inline]
    fn normal_energy(&self, overlap: f64, r_eff: f64) -> f64 {
        0.4 * self.k_hertz(r_eff) * overlap * overlap * overlap.sqrt()
    }
}

/// Rolling resistance of Ai et al. (2011) type C: stiffness `kr = 2.25 kn mu_r^2 R_r^2`,
/// plastic limit `mu_r R_r |F_n|`, dashpot `eta_r * 2 sqrt(I_r kr)` while elastic (off at full
/// mobilisation), `R_r = r_i r_j / (r_i + r_j)`, `I_r` the pair's rolling inertia about the
/// contact points. The spring-plus-dashpot moment is limited to the plastic limit as well.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rolling {
    /// Rolling friction coefficient `mu_r` (dimensionless).
    pub mu_r: f64,
    /// Damping ratio `eta_r` of the rolling dashpot.
    pub eta_r: f64,
}

/// The normal law of a scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum NormalModel {
    /// Linear spring-dashpot.
    Linear(Linear),
    /// Hertz with Mindlin tangential stiffness.
    Hertz(Hertz),
}

/// Everything a contact needs besides geometry and kinematics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactModel {
    /// Normal law (with tangential stiffness).
    pub normal: NormalModel,
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Tangential dashpot as a fraction of the normal one (`c_t = ratio * c_n`).
    pub tangential_damping: f64,
    /// Rolling resistance, `None` when off.
    pub rolling: Option<Rolling>,
}

impl ContactModel {
    /// Highest angular frequency of a contact of this pair (normal, and tangential with the
    /// rotational coupling `m_t = m_eff / 3` of two disks), at the overlap of an impact at `v`
    /// for Hertz; rad/s.
    pub fn max_frequency(&self, m_eff: f64, r_eff: f64, v: f64) -> f64 {
        let (kn, kt) = match self.normal {
            NormalModel::Linear(l) => (l.kn, l.kt),
            NormalModel::Hertz(h) => {
                let r = h.respond(h.max_overlap(m_eff, r_eff, v), m_eff, r_eff);
                (r.kn, r.kt)
            }
        };
        (kn / m_eff).max(3.0 * kt / m_eff).sqrt()
    }

    /// Contact duration of a pair at impact speed `v`, s (closed form of the normal law).
    pub fn contact_duration(&self, m_eff: f64, r_eff: f64, v: f64) -> f64 {
        match self.normal {
            NormalModel::Linear(l) => {
                let zeta = match l.damping {
                    LinearDamping::Restitution { zeta } => zeta,
                    LinearDamping::MassProportional { gamma_n } => {
                        (gamma_n / (2.0 * (l.kn / m_eff).sqrt())).min(0.999)
                    }
                };
                linear_contact_duration(l.kn, m_eff, zeta)
            }
            NormalModel::Hertz(h) => h.contact_duration(m_eff, r_eff, v),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damping_ratio_inverts_restitution() {
        for e in [0.05, 0.3, 0.5, 0.9, 0.999] {
            // Closed form inverse: round-off only.
            assert!((linear_restitution(damping_ratio(e)) - e).abs() < 1e-12);
        }
    }

    #[test]
    fn undamped_hertz_is_elastic_and_calibration_inverts() {
        // RK4 with h = 5e-4 on a 3-unit contact: error far below 1e-6.
        assert!((hertz_restitution(0.0) - 1.0).abs() < 1e-6);
        for e in [0.2, 0.5, 0.8, 0.95] {
            let a = tsuji_alpha(e);
            assert!((hertz_restitution(a) - e).abs() < 1e-9, "e {e} alpha {a}");
        }
    }
}
