//! The modal beam as a coupling participant ([`interface::Participant`]).
//!
//! The interface vertices are stations on the top surface, as fem-solver's: `elements *
//! samples_per_element + 1` equally spaced points from the left end to the right end, at
//! `y = h/2` above the centreline. A station at `x` is at `(x0 + x - (h/2) w'(x), y0 + h/2 +
//! w(x))` (bending only: no axial motion), and forces come in through the transpose of that
//! map, `f_n = sum_i Fy_i phi_n(x_i) - (h/2) Fx_i phi_n'(x_i)`, so the work of the interface
//! forces is `sum_n f_n dq_n` exactly. The force read before a step is held over it; scene
//! loads vary linearly between the step's ends; each mode steps exactly (or, opt-in, by
//! generalized-alpha).
//!
//! Energy: `kinetic = sum v_n^2 / 2`, `elastic = sum omega_n^2 q_n^2 / 2` (the truncated
//! continuum's own energies). `interface_work` sums `f_if . dq`; `external_work` the scene
//! loads' `int f v dt` (exact for a load linear over the step); `damping_dissipation`, per
//! damped mode, the remainder of its exact energy identity `dE = int f v - int c v^2`. With
//! generalized-alpha both use the step's trapezoid, exact at `rho_inf = 1`.

use std::path::PathBuf;

use interface::{
    Declaration, Field, FieldSet, Participant, ParticipantError, StepOutcome, snapshot,
};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::config::{Integration, ModalBeamConfig};
use crate::loads::ModalLoads;
use crate::modes::{Mode, Strip};
use crate::propagator::{GeneralizedAlpha, StepCoefficients};

/// Observable names before the probes, in order (as fem-solver's).
const ENERGY_OBSERVABLES: [&str; 5] = [
    "kinetic_energy",
    "elastic_energy",
    "interface_work",
    "external_work",
    "damping_dissipation",
];

/// Everything that changes during a run: enough for a bit-identical restart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct State {
    t: f64,
    q: Vec<f64>,
    v: Vec<f64>,
    /// Modal accelerations: generalized-alpha's own, else those of the equation at `t`.
    a: Vec<f64>,
    force: Vec<[f64; 2]>,
    interface_work: f64,
    external_work: f64,
    damping_dissipation: f64,
    max_abs_w: f64,
    steps: u64,
}

/// The modal strip as a coupling participant. Build it with [`crate::from_scene_table`] or
/// [`ModalBeam::new`].
#[derive(Debug, Clone)]
pub struct ModalBeam {
    config: ModalBeamConfig,
    modes: Vec<Mode>,
    /// Damping coefficient `c_n = alpha + beta omega^2 + 2 zeta omega` per mode, 1/s.
    damping: Vec<f64>,
    /// Station positions from the left end, m.
    stations: Vec<f64>,
    /// `phi_n(x_i)` and `phi_n'(x_i)`, station-major: `[i * modes + n]`.
    phi: Vec<f64>,
    slope: Vec<f64>,
    /// (observable name, row of `phi_n(x)`), midspan first.
    probes: Vec<(String, Vec<f64>)>,
    loads: ModalLoads,
    out_dir: Option<PathBuf>,
    /// The exact step for the last step size (keyed on its bits): a function of `dt` only.
    cache: Option<(u64, Vec<StepCoefficients>)>,
    state: State,
}

fn error(e: impl std::fmt::Display) -> ParticipantError {
    ParticipantError::new(format!("modal-beam: {e}"))
}

impl ModalBeam {
    /// Build from a validated `[beam]` configuration: at rest, undeformed. `out_dir` receives
    /// frames and `modal-beam.json`.
    pub fn new(config: &ModalBeamConfig, out_dir: Option<PathBuf>) -> ModalBeam {
        let strip = Strip {
            length: config.length,
            ei: config.bending_stiffness(),
            mu: config.mass_per_length(),
            ends: config.ends,
        };
        let modes = strip.modes(config.modes);
        let rayleigh = config.damping.unwrap_or_default();
        let damping = modes
            .iter()
            .map(|m| {
                let zeta = if m.is_rigid() {
                    0.0
                } else {
                    config.damping_ratio
                };
                rayleigh.alpha + rayleigh.beta * m.omega * m.omega + 2.0 * zeta * m.omega
            })
            .collect();
        let n_st = config.elements * config.samples_per_element + 1;
        let stations: Vec<f64> = (0..n_st)
            .map(|i| {
                if i + 1 == n_st {
                    config.length
                } else {
                    config.length * i as f64 / (n_st - 1) as f64
                }
            })
            .collect();
        let row =
            |x: f64, order: usize| -> Vec<f64> { modes.iter().map(|m| m.eval(x, order)).collect() };
        let phi = stations.iter().flat_map(|&x| row(x, 0)).collect();
        let slope = stations.iter().flat_map(|&x| row(x, 1)).collect();
        let mut probes = vec![("w_mid".to_string(), row(0.5 * config.length, 0))];
        probes.extend(
            config
                .probes
                .iter()
                .map(|&x| (format!("w_at_{x}"), row(x, 0))),
        );
        let loads = ModalLoads::new(&config.loads, &modes, config.length);
        let m = modes.len();
        // At rest, undeformed: the acceleration is the scene loads' at t = 0.
        let mut a = vec![0.0; m];
        loads.add_at(0.0, &mut a);
        ModalBeam {
            config: config.clone(),
            damping,
            stations,
            phi,
            slope,
            probes,
            loads,
            out_dir,
            cache: None,
            state: State {
                t: 0.0,
                q: vec![0.0; m],
                v: vec![0.0; m],
                a,
                force: vec![[0.0; 2]; n_st],
                interface_work: 0.0,
                external_work: 0.0,
                damping_dissipation: 0.0,
                max_abs_w: 0.0,
                steps: 0,
            },
            modes,
        }
    }

    /// The modes, rigid-body modes first.
    pub fn modes(&self) -> &[Mode] {
        &self.modes
    }

    /// The configuration it was built from.
    pub fn config(&self) -> &ModalBeamConfig {
        &self.config
    }

    /// Number of interface vertices.
    pub fn vertex_count(&self) -> usize {
        self.stations.len()
    }

    /// Total mass including the added mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.config.mass_per_length() * self.config.length
    }

    /// The natural frequencies of the first `count` modes of the bare strip (rigid-body modes
    /// at 0), Hz, from the characteristic roots; `count` may exceed the scene's `modes`.
    pub fn natural_frequencies_hz(&self, count: usize) -> Vec<f64> {
        let strip = Strip {
            length: self.config.length,
            ei: self.config.bending_stiffness(),
            mu: self.config.mass_per_length(),
            ends: self.config.ends,
        };
        strip
            .modes(count)
            .iter()
            .map(|m| m.omega / std::f64::consts::TAU)
            .collect()
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.state.t
    }

    /// Modal coordinates and their rates (kg^{1/2} m, kg^{1/2} m/s).
    pub fn modal_state(&self) -> (&[f64], &[f64]) {
        (&self.state.q, &self.state.v)
    }

    /// Set the modal coordinates and rates (e.g. a released deflection); the energy sums are
    /// kept, so the balance then holds against the energy at this state.
    pub fn set_modal_state(&mut self, q: &[f64], v: &[f64]) -> Result<(), ParticipantError> {
        if q.len() != self.modes.len() || v.len() != self.modes.len() {
            return Err(error(format!(
                "{} and {} modal values for {} modes",
                q.len(),
                v.len(),
                self.modes.len()
            )));
        }
        self.state.q.copy_from_slice(q);
        self.state.v.copy_from_slice(v);
        let mut f = self.interface_forces();
        self.loads.add_at(self.state.t, &mut f);
        for (n, m) in self.modes.iter().enumerate() {
            self.state.a[n] = f[n] - m.omega * m.omega * q[n] - self.damping[n] * v[n];
        }
        Ok(())
    }

    /// Centreline deflection at `x` (m from the left end), m.
    pub fn deflection(&self, x: f64) -> f64 {
        self.modes
            .iter()
            .zip(&self.state.q)
            .map(|(m, q)| m.eval(x, 0) * q)
            .sum()
    }

    /// Kinetic energy, J.
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.state.v.iter().map(|v| v * v).sum::<f64>()
    }

    /// Elastic (bending) energy, J.
    pub fn elastic_energy(&self) -> f64 {
        0.5 * self
            .modes
            .iter()
            .zip(&self.state.q)
            .map(|(m, q)| (m.omega * q).powi(2))
            .sum::<f64>()
    }

    /// `kinetic + elastic + damping_dissipation - interface_work - external_work`, J: zero to
    /// round-off from a start at rest and undeformed with the exact step (and with
    /// generalized-alpha at `rho_inf = 1`); negative by the scheme's dissipation below that.
    pub fn energy_balance_residual(&self) -> f64 {
        self.kinetic_energy() + self.elastic_energy() + self.state.damping_dissipation
            - self.state.interface_work
            - self.state.external_work
    }

    /// The static deflection at `x` under a transverse point force `p` (N, +y up) at `a`, by
    /// the modal series of the scene's modes, m; `None` when a rigid-body mode makes it
    /// undefined.
    pub fn static_deflection(&self, x: f64, a: f64, p: f64) -> Option<f64> {
        if self.modes.iter().any(Mode::is_rigid) {
            return None;
        }
        Some(
            self.modes
                .iter()
                .map(|m| m.eval(x, 0) * m.eval(a, 0) * p / (m.omega * m.omega))
                .sum(),
        )
    }

    /// Modal forces of the held interface force.
    fn interface_forces(&self) -> Vec<f64> {
        let m = self.modes.len();
        let half_h = 0.5 * self.config.thickness;
        let mut f = vec![0.0; m];
        for (i, force) in self.state.force.iter().enumerate() {
            let (phi, slope) = (
                &self.phi[i * m..(i + 1) * m],
                &self.slope[i * m..(i + 1) * m],
            );
            for n in 0..m {
                f[n] += force[1] * phi[n] - half_h * force[0] * slope[n];
            }
        }
        f
    }

    /// Compute the exact step coefficients for `dt` unless they are cached.
    fn prepare(&mut self, dt: f64) -> Result<(), ParticipantError> {
        if self
            .cache
            .as_ref()
            .is_some_and(|(bits, _)| *bits == dt.to_bits())
        {
            return Ok(());
        }
        let c = self
            .modes
            .iter()
            .zip(&self.damping)
            .enumerate()
            .map(|(n, (m, &c))| {
                StepCoefficients::new(m.omega, c, dt).map_err(|o| {
                    error(format!(
                        "mode {} (omega dt = {:.3e}) is damped too heavily for a step of {dt} s \
                         (c dt = {:.3e} > 1 with omega dt < 0.3): lower beam.damping",
                        n + 1,
                        o.omega_h,
                        o.c_h
                    ))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        self.cache = Some((dt.to_bits(), c));
        Ok(())
    }

    /// Advance from `t` (the coordinator's time, within round-off of the beam's) to `t + dt`,
    /// each mode by the configured integration; the scene loads are evaluated at the
    /// coordinator's instants.
    fn advance(&mut self, t: f64, dt: f64) -> Result<(), ParticipantError> {
        let f_if = self.interface_forces();
        let m = self.modes.len();
        let (mut g0, mut g1) = (vec![0.0; m], vec![0.0; m]);
        self.loads.add_at(t, &mut g0);
        self.loads.add_at(t + dt, &mut g1);
        let generalized_alpha = match self.config.integration {
            Integration::Exact => {
                self.prepare(dt)?;
                None
            }
            Integration::GeneralizedAlpha { rho_inf } => Some(GeneralizedAlpha::new(rho_inf)),
        };
        let s = &mut self.state;
        let (mut w_if, mut w_ext, mut dissipated) = (0.0, 0.0, 0.0);
        for n in 0..m {
            let (q0, v0) = (s.q[n], s.v[n]);
            let (f0, f1) = (f_if[n] + g0[n], f_if[n] + g1[n]);
            let (omega, c) = (self.modes[n].omega, self.damping[n]);
            let (q1, v1) = match &generalized_alpha {
                None => {
                    let coefficients = &self.cache.as_ref().expect("prepared above").1[n];
                    let (q1, v1, integral_q) = coefficients.apply(q0, v0, f0, f1);
                    let dq = q1 - q0;
                    // int g v dt for g linear over the step: g0 dq + (g1 - g0)/dt (dt q1 - int q).
                    let rate = (g1[n] - g0[n]) / dt;
                    let w_ext_n = g0[n] * dq
                        + if rate != 0.0 {
                            rate * (dt * q1 - integral_q)
                        } else {
                            0.0
                        };
                    w_ext += w_ext_n;
                    if c != 0.0 {
                        let de =
                            0.5 * (v1 * v1 - v0 * v0) + 0.5 * omega * omega * (q1 * q1 - q0 * q0);
                        dissipated += f_if[n] * dq + w_ext_n - de;
                    }
                    s.a[n] = f1 - omega * omega * q1 - c * v1;
                    (q1, v1)
                }
                Some(ga) => {
                    let (q1, v1, a1) = ga.step(omega, c, dt, q0, v0, s.a[n], f0, f1);
                    // The trapezoid of the loads and of the damping force: exact for rho_inf = 1
                    // (where dq = dt (v0 + v1)/2); below, the scheme's own dissipation is what
                    // remains in the balance.
                    w_ext += 0.5 * (g0[n] + g1[n]) * (q1 - q0);
                    dissipated += c * (0.5 * (v0 + v1)).powi(2) * dt;
                    s.a[n] = a1;
                    (q1, v1)
                }
            };
            w_if += f_if[n] * (q1 - q0);
            s.q[n] = q1;
            s.v[n] = v1;
        }
        if let Some(n) = (0..m).find(|&n| !(s.q[n].is_finite() && s.v[n].is_finite())) {
            return Err(error(format!("mode {} became non-finite", n + 1)));
        }
        s.interface_work += w_if;
        s.external_work += w_ext;
        s.damping_dissipation += dissipated;
        s.t = t + dt;
        s.steps += 1;
        let w_max = (0..self.stations.len())
            .map(|i| {
                self.phi[i * m..(i + 1) * m]
                    .iter()
                    .zip(&self.state.q)
                    .map(|(p, q)| p * q)
                    .sum::<f64>()
                    .abs()
            })
            .fold(0.0_f64, f64::max);
        self.state.max_abs_w = self.state.max_abs_w.max(w_max);
        Ok(())
    }

    /// Surface positions (`rates = false`) or velocities (`true`) of the stations.
    fn surface(&self, rates: bool, out: &mut [[f64; 2]]) {
        let m = self.modes.len();
        let coords = if rates { &self.state.v } else { &self.state.q };
        let half_h = 0.5 * self.config.thickness;
        let [x0, y0] = self.config.origin;
        for (i, o) in out.iter_mut().enumerate() {
            let dot = |rows: &[f64]| -> f64 {
                rows[i * m..(i + 1) * m]
                    .iter()
                    .zip(coords)
                    .map(|(a, b)| a * b)
                    .sum()
            };
            let (w, theta) = (dot(&self.phi), dot(&self.slope));
            *o = if rates {
                [-half_h * theta, w]
            } else {
                [x0 + self.stations[i] - half_h * theta, y0 + half_h + w]
            };
        }
    }
}

impl Participant for ModalBeam {
    fn name(&self) -> &str {
        "modal-beam"
    }

    fn source_id(&self) -> u64 {
        crate::SOURCE_ID
    }

    fn declare(&self) -> Declaration {
        let mut observables: Vec<String> =
            ENERGY_OBSERVABLES.iter().map(|s| s.to_string()).collect();
        observables.extend(self.probes.iter().map(|(name, _)| name.clone()));
        Declaration {
            vertices: Some(self.stations.len()),
            provides: FieldSet::of(&[Field::Position, Field::Velocity]),
            needs: FieldSet::of(&[Field::Force]),
            observables,
        }
    }

    fn initialize(&mut self, vertices: usize) -> Result<(), ParticipantError> {
        if vertices != self.stations.len() {
            return Err(error(format!(
                "the beam has {} interface vertices ({} elements x {} samples + 1), asked for {vertices}",
                self.stations.len(),
                self.config.elements,
                self.config.samples_per_element
            )));
        }
        Ok(())
    }

    fn read(&mut self, field: Field, data: &[[f64; 2]]) -> Result<(), ParticipantError> {
        if field != Field::Force {
            return Err(error(format!(
                "cannot read {field}; the beam reads force only"
            )));
        }
        if data.len() != self.stations.len() {
            return Err(error(format!(
                "force on {} vertices, the beam has {}",
                data.len(),
                self.stations.len()
            )));
        }
        if let Some(i) = data
            .iter()
            .position(|f| !(f[0].is_finite() && f[1].is_finite()))
        {
            return Err(error(format!(
                "non-finite force {:?} on vertex {i}",
                data[i]
            )));
        }
        self.state.force.copy_from_slice(data);
        Ok(())
    }

    fn do_step(&mut self, t: f64, dt: f64) -> Result<StepOutcome, ParticipantError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Ok(StepOutcome::Discard(format!(
                "modal-beam: step {dt} s is not positive and finite"
            )));
        }
        if (t - self.state.t).abs() > 1e-6 * dt {
            return Err(error(format!(
                "asked to step from t = {t} s, but the beam is at {} s",
                self.state.t
            )));
        }
        let saved = self.state.clone();
        match self.advance(t, dt) {
            Ok(()) => Ok(StepOutcome::Ok),
            Err(e) => {
                self.state = saved;
                Err(e)
            }
        }
    }

    fn write(&self, field: Field, out: &mut [[f64; 2]]) -> Result<(), ParticipantError> {
        if out.len() != self.stations.len() {
            return Err(error(format!(
                "{} vertices requested, the beam has {}",
                out.len(),
                self.stations.len()
            )));
        }
        match field {
            Field::Position => self.surface(false, out),
            Field::Velocity => self.surface(true, out),
            other => {
                return Err(error(format!(
                    "cannot write {other}; the beam provides position and velocity"
                )));
            }
        }
        Ok(())
    }

    fn observe(&self, out: &mut [f64]) {
        let s = &self.state;
        let mut values = vec![
            self.kinetic_energy(),
            self.elastic_energy(),
            s.interface_work,
            s.external_work,
            s.damping_dissipation,
        ];
        values.extend(
            self.probes
                .iter()
                .map(|(_, row)| row.iter().zip(&s.q).map(|(p, q)| p * q).sum::<f64>()),
        );
        for (o, v) in out.iter_mut().zip(values) {
            *o = v;
        }
    }

    fn save_state(&self) -> Vec<u8> {
        snapshot::encode(&self.state)
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ParticipantError> {
        let s: State = snapshot::decode(bytes).map_err(error)?;
        if s.q.len() != self.modes.len()
            || s.v.len() != self.modes.len()
            || s.force.len() != self.stations.len()
        {
            return Err(error(format!(
                "the snapshot is of a beam with {} modes and {} vertices, this one has {} and {}",
                s.q.len(),
                s.force.len(),
                self.modes.len(),
                self.stations.len()
            )));
        }
        self.state = s;
        Ok(())
    }

    fn write_frame(&mut self, index: u64) -> Result<(), ParticipantError> {
        let Some(dir) = &self.out_dir else {
            return Ok(());
        };
        // The top surface as plain CSV (`x,y`), the file the coordinator's pictures read.
        let mut surface = vec![[0.0; 2]; self.stations.len()];
        self.surface(false, &mut surface);
        let mut text = String::from("x,y\n");
        for p in &surface {
            text.push_str(&format!("{},{}\n", p[0], p[1]));
        }
        let frames = dir.join("frames");
        std::fs::create_dir_all(&frames)
            .map_err(|e| error(format!("cannot create {}: {e}", frames.display())))?;
        let path = frames.join(format!("beam_{index:06}.csv"));
        std::fs::write(&path, text)
            .map_err(|e| error(format!("cannot write {}: {e}", path.display())))
    }

    fn terminate(&mut self) -> Result<(), ParticipantError> {
        let Some(dir) = &self.out_dir else {
            return Ok(());
        };
        let ignored: serde_json::Map<String, serde_json::Value> = self
            .config
            .ignored_keys()
            .into_iter()
            .map(|(k, why)| (format!("beam.{k}"), json!(why)))
            .collect();
        let figures = json!({
            "solver": "modal-beam",
            "modes": self.modes.len(),
            "integration": match self.config.integration {
                Integration::Exact => json!({ "kind": "exact" }),
                Integration::GeneralizedAlpha { rho_inf } => {
                    json!({ "kind": "generalized-alpha", "rho_inf": rho_inf })
                }
            },
            "ends": [self.config.ends[0].name(), self.config.ends[1].name()],
            "interface_vertices": self.stations.len(),
            "total_mass_kg": self.total_mass(),
            "bending_stiffness_N_m2": self.config.bending_stiffness(),
            "natural_frequencies_of_the_bare_beam_hz": self.natural_frequencies_hz(5),
            "ignored_keys": ignored,
            "steps": self.state.steps,
            "t_end_s": self.state.t,
            "max_abs_w_m": self.state.max_abs_w,
            "kinetic_energy_J": self.kinetic_energy(),
            "elastic_energy_J": self.elastic_energy(),
            "interface_work_J": self.state.interface_work,
            "external_work_J": self.state.external_work,
            "damping_dissipation_J": self.state.damping_dissipation,
            "energy_balance_residual_J": self.energy_balance_residual(),
        });
        std::fs::create_dir_all(dir)
            .map_err(|e| error(format!("cannot create {}: {e}", dir.display())))?;
        let path = dir.join("modal-beam.json");
        let text = serde_json::to_string_pretty(&figures).map_err(error)?;
        std::fs::write(&path, text + "\n")
            .map_err(|e| error(format!("cannot write {}: {e}", path.display())))
    }
}
