//! The energy ledger.
//!
//! Every mechanism that takes energy out of the disks' motion books it here as it happens:
//! dashpots (`c v^2 dt`, with the half-step velocity the force was computed with), sliding (the
//! trapezoidal work of the tangential spring force over the part of the step's increment that
//! slipped, `kt (s_old + s_new) / 2 * (s_trial - s_new)`, the integrator's own quadrature) and
//! rolling plasticity (likewise for the rolling spring). With the kinetic energy, the energy stored in
//! the springs, the work of gravity and the work of the moving boundary, the balance
//! `kinetic + stored + dissipated - gravity_work - boundary_work = const` closes to O(dt^2) for
//! the linear law. (For Hertz the tangential and rolling stiffnesses depend on the overlap; the
//! energy a stiffness change at fixed spring stretch adds or removes is not booked.)

use serde::{Deserialize, Serialize};

/// Energy taken out of the motion, by mechanism, J.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Dissipation {
    /// Normal, tangential and rolling dashpots.
    pub damping: f64,
    /// Coulomb sliding (tangential spring resets).
    pub sliding: f64,
    /// Rolling plasticity (rolling spring resets).
    pub rolling: f64,
}

impl Dissipation {
    /// Sum over the mechanisms, J.
    pub fn total(&self) -> f64 {
        self.damping + self.sliding + self.rolling
    }

    /// Add another ledger.
    pub fn add(&mut self, o: &Dissipation) {
        self.damping += o.damping;
        self.sliding += o.sliding;
        self.rolling += o.rolling;
    }
}

/// Energy stored in the contact springs, J.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Stored {
    /// Normal springs.
    pub normal: f64,
    /// Tangential springs.
    pub tangential: f64,
    /// Rolling springs.
    pub rolling: f64,
}

impl Stored {
    /// Sum, J.
    pub fn total(&self) -> f64 {
        self.normal + self.tangential + self.rolling
    }
}

/// A snapshot of every energy term, J.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyReport {
    /// Translational plus rotational kinetic energy.
    pub kinetic: f64,
    /// Translational part of `kinetic`.
    pub kinetic_translational: f64,
    /// Rotational part of `kinetic`.
    pub kinetic_rotational: f64,
    /// Energy in the contact springs (normal + tangential + rolling).
    pub stored: f64,
    /// Breakdown of `stored`.
    pub stored_parts: Stored,
    /// Energy dissipated so far (damping + sliding + rolling).
    pub dissipated: f64,
    /// Breakdown of `dissipated`.
    pub dissipated_parts: Dissipation,
    /// Work done by gravity on the disks so far.
    pub gravity_work: f64,
    /// Work done by the moving deformable boundary on the disks so far.
    pub boundary_work: f64,
    /// `kinetic + stored + dissipated - gravity_work - boundary_work` minus its initial value:
    /// zero up to the integrator's O(dt^2) error.
    pub balance_error: f64,
}
