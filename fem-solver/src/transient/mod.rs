//! Time integration of `M a + C v + K d = f(t)` over the free DOFs.
//!
//! Every scheme advances a [`State`] by one step given the nodal loads at the start and at the
//! end of the step (linear in between). A step is atomic: it either succeeds or leaves the state
//! unchanged. The effective matrix is factorized once per step size and reused while the step
//! size stays the same (the symbolic analysis is the mesh's, done once).

pub mod central_difference;
pub mod generalized_alpha;
pub mod newmark;

use crate::assembly::{Cholesky, dot};
use crate::beam::Beam;
use crate::error::SolveError;
use serde::{Deserialize, Serialize};

/// A time integrator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Scheme {
    /// Newmark average acceleration (beta = 1/4, gamma = 1/2), written in its equivalent
    /// midpoint form with the step-averaged load: unconditionally stable, second order, and
    /// energy-conserving without damping (the work of the loads equals the energy change exactly).
    Newmark,
    /// Chung-Hulbert generalized-alpha: second order, with spectral radius `rho_inf` at infinite
    /// frequency (1 = no numerical damping, 0 = annihilate the unresolved modes in one step).
    GeneralizedAlpha {
        /// Spectral radius at infinite frequency, in [0, 1].
        rho_inf: f64,
    },
    /// Explicit central differences (explicit Newmark, gamma = 1/2): stable only for
    /// `dt <= 2 / omega_max`; larger steps are refused.
    CentralDifference,
}

impl Scheme {
    /// A short name for messages and output.
    pub fn name(&self) -> &'static str {
        match self {
            Scheme::Newmark => "newmark",
            Scheme::GeneralizedAlpha { .. } => "generalized-alpha",
            Scheme::CentralDifference => "central-difference",
        }
    }

    /// How much later than its middle the scheme takes a load held constant over the step, in
    /// steps: a coupling hands over the window-averaged force, which is the force at the
    /// window's middle, and generalized-alpha balances it at the `1 - alpha_f` point, half a
    /// step less `alpha_f` later (1/2 at `rho_inf` = 0). A mode carrying a mass `m` that pushes
    /// with `-m a` then sees it delayed, a damping ratio `(m / (m + M)) omega lag dt / 2`
    /// (docs/report.md, "How wrong these figures are"). Newmark's midpoint form and central
    /// differences deliver the held force's impulse over the step: none.
    pub fn force_lag(&self) -> f64 {
        match *self {
            Scheme::GeneralizedAlpha { rho_inf } => 0.5 - rho_inf / (rho_inf + 1.0),
            Scheme::Newmark | Scheme::CentralDifference => 0.0,
        }
    }
}

/// Displacements, velocities and accelerations at time `t` (global DOF vectors).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Time, s.
    pub t: f64,
    /// Displacements (u, w, theta per node), m and rad.
    pub d: Vec<f64>,
    /// Velocities, m/s and rad/s.
    pub v: Vec<f64>,
    /// Accelerations, m/s^2 and rad/s^2.
    pub a: Vec<f64>,
}

impl State {
    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.t.is_finite()
            && self
                .d
                .iter()
                .chain(&self.v)
                .chain(&self.a)
                .all(|x| x.is_finite())
    }
}

/// Energy bookkeeping of one step, J.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepWork {
    /// Work of the applied loads: the load the scheme actually applied, dotted with the
    /// displacement increment.
    pub load: f64,
    /// Energy dissipated by Rayleigh damping, `dd^T C (v0 + v1) / 2`.
    pub damping: f64,
}

/// The new state and the work of the step.
struct Advanced {
    state: State,
    work: StepWork,
}

/// A beam with its time integrator and current state.
#[derive(Debug, Clone)]
pub struct Integrator {
    beam: Beam,
    scheme: Scheme,
    state: State,
    /// The effective matrix's factorization and the step size (as bits) it was made for.
    effective: Option<(u64, Cholesky)>,
    /// Factorization of the free mass matrix (initial accelerations, explicit steps).
    mass: Option<Cholesky>,
    critical_step: Option<f64>,
}

impl Integrator {
    /// Start at time `t` from displacements `d` and velocities `v`, with nodal loads `f` at `t`
    /// (for the initial acceleration `M a = f - C v - K d`). Prescribed entries of `d` are set to
    /// their values and of `v` to 0.
    pub fn new(
        beam: Beam,
        scheme: Scheme,
        t: f64,
        mut d: Vec<f64>,
        mut v: Vec<f64>,
        f: &[f64],
    ) -> Result<Self, SolveError> {
        for &(i, x) in &beam.dofs().prescribed {
            d[i] = x;
            v[i] = 0.0;
        }
        let n = beam.dof_count();
        let mut this = Self {
            beam,
            scheme,
            state: State {
                t,
                d,
                v,
                a: vec![0.0; n],
            },
            effective: None,
            mass: None,
            critical_step: None,
        };
        this.mass_factor()?;
        let mass = this.mass.as_ref().expect("just factorized");
        this.state.a = equilibrium_acceleration(&this.beam, mass, f, &this.state.d, &this.state.v);
        Ok(this)
    }

    /// The beam.
    pub fn beam(&self) -> &Beam {
        &self.beam
    }

    /// The scheme.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Replace the state (a restart). Factorizations stay valid: they depend on dt only.
    pub fn set_state(&mut self, state: State) {
        assert_eq!(
            state.d.len(),
            self.beam.dof_count(),
            "state of another mesh"
        );
        self.state = state;
    }

    /// Set the current time (to land substeps exactly on a coupling step's end).
    pub fn set_time(&mut self, t: f64) {
        self.state.t = t;
    }

    /// Elastic energy of the current state, J.
    pub fn elastic_energy(&self) -> f64 {
        self.beam.elastic_energy(&self.state.d)
    }

    /// Kinetic energy of the current state, J.
    pub fn kinetic_energy(&self) -> f64 {
        self.beam.kinetic_energy(&self.state.v)
    }

    /// World positions of the nodes' centreline points, m.
    pub fn node_positions(&self) -> Vec<[f64; 2]> {
        let o = self.beam.config().origin;
        let d = &self.state.d;
        (0..self.beam.nodes())
            .map(|i| [o[0] + self.beam.node_x(i) + d[3 * i], o[1] + d[3 * i + 1]])
            .collect()
    }

    /// Rotations of the nodes, rad (counter-clockwise positive).
    pub fn node_rotations(&self) -> Vec<f64> {
        self.state.d.iter().skip(2).step_by(3).copied().collect()
    }

    /// Velocities `(du/dt, dw/dt)` of the nodes, m/s.
    pub fn node_velocities(&self) -> Vec<[f64; 2]> {
        let v = &self.state.v;
        (0..self.beam.nodes())
            .map(|i| [v[3 * i], v[3 * i + 1]])
            .collect()
    }

    /// World position of the top surface above centreline position `x`, m.
    pub fn surface_position(&self, x: f64) -> [f64; 2] {
        crate::surface::SurfacePoint::new(&self.beam, x).position(&self.beam, &self.state.d)
    }

    /// Velocity of the top surface above centreline position `x`, m/s.
    pub fn surface_velocity(&self, x: f64) -> [f64; 2] {
        crate::surface::SurfacePoint::new(&self.beam, x).displacement(&self.beam, &self.state.v)
    }

    /// The state as snapshot bytes ([`interface::snapshot`]).
    pub fn save_state(&self) -> Vec<u8> {
        interface::snapshot::encode(&self.state)
    }

    /// Return to a state from [`Integrator::save_state`] of the same mesh.
    pub fn restore_state(
        &mut self,
        bytes: &[u8],
    ) -> Result<(), interface::snapshot::SnapshotError> {
        let state: State = interface::snapshot::decode(bytes)?;
        if state.d.len() != self.beam.dof_count() {
            return Err(interface::snapshot::SnapshotError(format!(
                "snapshot of a beam with {} DOFs, this one has {}",
                state.d.len(),
                self.beam.dof_count()
            )));
        }
        self.state = state;
        Ok(())
    }

    /// The critical step of central differences, `2 / omega_max`, s (computed once). Exact for
    /// meshes up to [`crate::modal::DENSE_LIMIT`] free DOFs; beyond, from the patch bound
    /// ([`crate::modal::patch_bound`]): safe, and 1-22 % shorter than the true limit.
    pub fn critical_step(&mut self) -> f64 {
        *self
            .critical_step
            .get_or_insert_with(|| critical_step(&self.beam))
    }

    /// Advance by `dt` with nodal loads `f_start` at `t` and `f_end` at `t + dt`. On error the
    /// state is unchanged.
    pub fn step(
        &mut self,
        dt: f64,
        f_start: &[f64],
        f_end: &[f64],
    ) -> Result<StepWork, SolveError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(SolveError::InvalidStep { dt });
        }
        if self.scheme == Scheme::CentralDifference {
            let limit = self.critical_step();
            if dt > limit {
                return Err(SolveError::StepTooLarge { dt, limit });
            }
        }
        let advanced = self.step_unchecked(dt, f_start, f_end)?;
        if !advanced.state.is_finite() {
            return Err(SolveError::NonFinite {
                t: self.state.t + dt,
            });
        }
        self.state = advanced.state;
        Ok(advanced.work)
    }

    /// One step without the stability check (for tests showing that the limit is real).
    fn step_unchecked(
        &mut self,
        dt: f64,
        f_start: &[f64],
        f_end: &[f64],
    ) -> Result<Advanced, SolveError> {
        let (c_k, c_m, c_c) = match self.scheme {
            Scheme::Newmark => newmark::effective(dt),
            Scheme::GeneralizedAlpha { rho_inf } => {
                generalized_alpha::Parameters::new(rho_inf).effective(dt)
            }
            Scheme::CentralDifference => central_difference::effective(dt),
        };
        if self.scheme == Scheme::CentralDifference {
            self.mass_factor()?;
        }
        let key = dt.to_bits();
        if self.effective.as_ref().map(|(k, _)| *k) != Some(key) {
            let chol = self
                .beam
                .factorize(c_k, c_m, c_c)
                .map_err(|_| SolveError::Mechanism {
                    analysis: "transient",
                })?;
            self.effective = Some((key, chol));
        }
        let chol = &self.effective.as_ref().expect("just set").1;
        let s = &self.state;
        Ok(match self.scheme {
            Scheme::Newmark => newmark::step(&self.beam, chol, s, dt, f_start, f_end),
            Scheme::GeneralizedAlpha { rho_inf } => generalized_alpha::step(
                &self.beam,
                chol,
                &generalized_alpha::Parameters::new(rho_inf),
                s,
                dt,
                f_start,
                f_end,
            ),
            Scheme::CentralDifference => central_difference::step(
                &self.beam,
                chol,
                self.mass.as_ref().expect("factorized above"),
                s,
                dt,
                f_start,
                f_end,
            ),
        })
    }

    fn mass_factor(&mut self) -> Result<&Cholesky, SolveError> {
        if self.mass.is_none() {
            let m = self
                .beam
                .factorize(0.0, 1.0, 0.0)
                .map_err(|_| SolveError::Mechanism { analysis: "mass" })?;
            self.mass = Some(m);
        }
        Ok(self.mass.as_ref().expect("just set"))
    }
}

/// `a` with `M_ff a_f = (f - C v - K d)_f` and zero at prescribed DOFs.
pub(crate) fn equilibrium_acceleration(
    beam: &Beam,
    mass: &Cholesky,
    f: &[f64],
    d: &[f64],
    v: &[f64],
) -> Vec<f64> {
    let mut r = f.to_vec();
    beam.stiffness().mul_add(-1.0, d, &mut r);
    beam.damping().mul_add(-1.0, v, &mut r);
    let mut r = beam.dofs().gather(&r);
    mass.solve_in_place(&mut r);
    let mut a = vec![0.0; beam.dof_count()];
    beam.dofs().scatter(&r, &mut a);
    a
}

/// `2 / omega_max`, s.
pub fn critical_step(beam: &Beam) -> f64 {
    let (omega, _) = crate::modal::max_frequency(beam);
    if omega > 0.0 {
        2.0 / omega
    } else {
        f64::INFINITY
    }
}

/// Damping dissipation over a step: `dd^T C (v0 + v1) / 2`.
fn damping_work(beam: &Beam, dd: &[f64], v0: &[f64], v1: &[f64]) -> f64 {
    if beam.rayleigh() == (0.0, 0.0) {
        return 0.0;
    }
    let v_mid: Vec<f64> = v0.iter().zip(v1).map(|(a, b)| 0.5 * (a + b)).collect();
    dot(dd, &beam.damping().mul(&v_mid))
}

#[cfg(test)]
mod tests;
