//! The beam as a coupling participant ([`interface::Participant`]).
//!
//! The interface vertices are samples of the top surface; positions and velocities go out
//! through the surface interpolation, forces come in through its transpose, so the coupling
//! neither creates nor destroys energy at the interface. The force read before a step is held
//! constant over it (the granular side's window average), and the scene's `[[beam.loads]]` still
//! act with their time functions.
//!
//! Energy bookkeeping: `interface_work` sums `F . dx_surface` over the samples and steps, i.e.
//! the work the granular side did on the beam; `external_work` the work of the scene loads;
//! `damping_dissipation` the Rayleigh damping work. With Newmark the balance
//! `kinetic + elastic + damping_dissipation = interface_work + external_work + initial energy`
//! closes to round-off; generalized-alpha adds its numerical dissipation and central differences
//! their small bounded oscillation of the energy.

use std::path::PathBuf;

use interface::scene::{FieldError, in_range};
use interface::{
    Declaration, Field, FieldSet, Participant, ParticipantError, StepOutcome, snapshot,
};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::assembly::dot;
use crate::beam::Beam;
use crate::config::{BeamConfig, DEFAULT_RHO_INF};
use crate::error::SolveError;
use crate::loads::SceneLoads;
use crate::output;
use crate::surface::{self, SurfacePoint};
use crate::transient::{Integrator, Scheme, State};

/// The time integrator of the coupled beam (the same schemes as a transient analysis). With
/// central differences each coupling step is split into equal substeps within the stability
/// limit.
pub type TimeScheme = Scheme;

/// Fraction of the critical step that central-difference substeps may use: exactly at the
/// limit the highest mode is only marginally stable.
pub const EXPLICIT_SAFETY: f64 = 0.95;

impl Scheme {
    /// The scheme named like a coupled scene's `beam.scheme` (`newmark` by default), with
    /// `beam.rho_inf` for generalized-alpha (default 0.8). Errors name `beam.scheme` or
    /// `beam.rho_inf`.
    pub fn from_names(scheme: Option<&str>, rho_inf: Option<f64>) -> Result<Scheme, FieldError> {
        let s = match scheme.unwrap_or("newmark") {
            "newmark" => Scheme::Newmark,
            "generalized-alpha" => {
                let rho = rho_inf.unwrap_or(DEFAULT_RHO_INF);
                in_range("beam.rho_inf", rho, 0.0, 1.0)?;
                Scheme::GeneralizedAlpha { rho_inf: rho }
            }
            "central-difference" => Scheme::CentralDifference,
            other => {
                return Err(FieldError::new(
                    "beam.scheme",
                    format!(
                        "unknown scheme `{other}`; use newmark, generalized-alpha or \
                         central-difference"
                    ),
                ));
            }
        };
        if rho_inf.is_some() && !matches!(s, Scheme::GeneralizedAlpha { .. }) {
            return Err(FieldError::new(
                "beam.rho_inf",
                "only applies to scheme = \"generalized-alpha\"",
            ));
        }
        Ok(s)
    }
}

/// How the beam is coupled.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamCoupling {
    /// Interface samples per element (at element coordinates k / s, k = 0..s-1), plus the right
    /// end: `elements * samples_per_element + 1` vertices.
    pub samples_per_element: usize,
    /// Time integrator.
    pub scheme: TimeScheme,
    /// Positions (m from the left end) whose deflection is observed as `w_at_<x>`; midspan is
    /// always observed as `w_mid` (a coupled scene's `beam.probes`).
    pub probes: Vec<f64>,
}

impl BeamCoupling {
    /// `samples_per_element` samples, the given scheme, midspan probe only.
    pub fn new(samples_per_element: usize, scheme: TimeScheme) -> Self {
        Self {
            samples_per_element,
            scheme,
            probes: Vec::new(),
        }
    }
}

/// Everything that changes during a run: enough for a bit-identical restart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Snapshot {
    state: State,
    force: Vec<[f64; 2]>,
    interface_work: f64,
    external_work: f64,
    damping_dissipation: f64,
    max_abs_w: f64,
    steps: u64,
}

/// The elastic beam as a coupling participant.
#[derive(Debug)]
pub struct BeamParticipant {
    integrator: Integrator,
    loads: SceneLoads,
    samples: Vec<SurfacePoint>,
    coupling: BeamCoupling,
    /// (observable name, position) of each probe, midspan first.
    probes: Vec<(String, f64)>,
    out_dir: Option<PathBuf>,
    force: Vec<[f64; 2]>,
    interface_work: f64,
    external_work: f64,
    damping_dissipation: f64,
    initial_energy: f64,
    max_abs_w: f64,
    steps: u64,
}

/// Observable names before the probes, in order.
const ENERGY_OBSERVABLES: [&str; 5] = [
    "kinetic_energy",
    "elastic_energy",
    "interface_work",
    "external_work",
    "damping_dissipation",
];

impl BeamParticipant {
    /// Build from the scene's `[beam]` table and the coupling settings; at rest, undeformed
    /// (prescribed displacements applied). Errors carry full dotted paths: `beam.thickness`,
    /// `beam.samples_per_element`.
    pub fn new(
        config: &BeamConfig,
        coupling: &BeamCoupling,
        out_dir: Option<PathBuf>,
    ) -> Result<Self, FieldError> {
        let beam = Beam::new(config).map_err(|e| e.within("beam"))?;
        if coupling.samples_per_element == 0 {
            return Err(FieldError::new(
                "beam.samples_per_element",
                "must be at least 1",
            ));
        }
        if let Scheme::GeneralizedAlpha { rho_inf } = coupling.scheme {
            in_range("beam.rho_inf", rho_inf, 0.0, 1.0)?;
        }
        let mut probes = vec![("w_mid".to_string(), 0.5 * config.length)];
        for (i, &x) in coupling.probes.iter().enumerate() {
            in_range(&format!("beam.probes[{i}]"), x, 0.0, config.length)?;
            probes.push((format!("w_at_{x}"), x));
        }
        let loads = SceneLoads::new(&beam);
        let samples = surface::samples(&beam, coupling.samples_per_element);
        let n = beam.dof_count();
        let d0 = beam.dofs().prescribed_vector();
        let f0 = loads.at(0.0);
        let integrator = Integrator::new(beam, coupling.scheme, 0.0, d0, vec![0.0; n], &f0)
            .map_err(|e| FieldError::new("beam", e.to_string()))?;
        let initial_energy = integrator.elastic_energy();
        Ok(Self {
            force: vec![[0.0; 2]; samples.len()],
            integrator,
            loads,
            samples,
            coupling: coupling.clone(),
            probes,
            out_dir,
            interface_work: 0.0,
            external_work: 0.0,
            damping_dissipation: 0.0,
            initial_energy,
            max_abs_w: 0.0,
            steps: 0,
        })
    }

    /// The beam.
    pub fn beam(&self) -> &Beam {
        self.integrator.beam()
    }

    /// The integrator and its state (node positions, rotations, velocities, surface queries).
    pub fn integrator(&self) -> &Integrator {
        &self.integrator
    }

    /// Number of interface vertices.
    pub fn vertex_count(&self) -> usize {
        self.samples.len()
    }

    /// Total mass of the beam including the added mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.beam().total_mass()
    }

    /// The lowest `count` natural frequencies of the beam alone, Hz.
    pub fn natural_frequencies_hz(&self, count: usize) -> Result<Vec<f64>, SolveError> {
        self.beam().natural_frequencies_hz(count)
    }

    /// The critical step of central differences, s (the limit of the explicit substeps).
    pub fn critical_time_step(&self) -> f64 {
        self.beam().critical_step()
    }

    /// `kinetic + elastic + damping_dissipation - interface_work - external_work - initial`,
    /// J: zero to round-off with Newmark.
    pub fn energy_balance_residual(&self) -> f64 {
        self.integrator.kinetic_energy()
            + self.integrator.elastic_energy()
            + self.damping_dissipation
            - self.interface_work
            - self.external_work
            - self.initial_energy
    }

    /// Nodal loads of the current interface force: the transpose of the surface interpolation.
    fn interface_load(&self) -> Vec<f64> {
        let mut f = vec![0.0; self.beam().dof_count()];
        for (p, force) in self.samples.iter().zip(&self.force) {
            p.add_force(self.beam(), *force, &mut f);
        }
        f
    }

    /// Advance by `dt` from `t`; on error the participant is as before.
    fn advance(&mut self, t: f64, dt: f64) -> Result<(), SolveError> {
        let f_if = self.interface_load();
        let substeps = match self.coupling.scheme {
            Scheme::CentralDifference => {
                let limit = EXPLICIT_SAFETY * self.integrator.critical_step();
                (dt / limit).ceil().max(1.0) as usize
            }
            _ => 1,
        };
        let h = dt / substeps as f64;
        let saved = self.integrator.state().clone();
        let d_start = saved.d.clone();
        let (mut total, mut damping) = (0.0, 0.0);
        let mut f_start = self.loads.at(t);
        for k in 0..substeps {
            let t1 = if k + 1 == substeps {
                t + dt
            } else {
                t + (k + 1) as f64 * h
            };
            let f_end = self.loads.at(t1);
            let with_interface =
                |f: &[f64]| -> Vec<f64> { f.iter().zip(&f_if).map(|(a, b)| a + b).collect() };
            let result =
                self.integrator
                    .step(h, &with_interface(&f_start), &with_interface(&f_end));
            match result {
                Ok(w) => {
                    total += w.load;
                    damping += w.damping;
                }
                Err(e) => {
                    self.integrator.set_state(saved);
                    return Err(e);
                }
            }
            f_start = f_end;
        }
        self.integrator.set_time(t + dt);
        // The interface force is constant over the step, so its work is F . (d1 - d0) whatever
        // the scheme's weighting; by linearity this is the sum of F_i . dx_i over the samples.
        let dd: Vec<f64> = self
            .integrator
            .state()
            .d
            .iter()
            .zip(&d_start)
            .map(|(a, b)| a - b)
            .collect();
        let w_if = dot(&f_if, &dd);
        self.interface_work += w_if;
        self.external_work += total - w_if;
        self.damping_dissipation += damping;
        self.steps += 1;
        let d = &self.integrator.state().d;
        let w_max = d
            .iter()
            .skip(1)
            .step_by(3)
            .fold(0.0_f64, |m, w| m.max(w.abs()));
        self.max_abs_w = self.max_abs_w.max(w_max);
        Ok(())
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            state: self.integrator.state().clone(),
            force: self.force.clone(),
            interface_work: self.interface_work,
            external_work: self.external_work,
            damping_dissipation: self.damping_dissipation,
            max_abs_w: self.max_abs_w,
            steps: self.steps,
        }
    }
}

fn error(e: impl std::fmt::Display) -> ParticipantError {
    ParticipantError::new(format!("fem: {e}"))
}

impl Participant for BeamParticipant {
    fn source_id(&self) -> u64 {
        crate::SOURCE_ID
    }

    fn name(&self) -> &str {
        "fem"
    }

    fn declare(&self) -> Declaration {
        let mut observables: Vec<String> =
            ENERGY_OBSERVABLES.iter().map(|s| s.to_string()).collect();
        observables.extend(self.probes.iter().map(|(name, _)| name.clone()));
        Declaration {
            vertices: Some(self.samples.len()),
            provides: FieldSet::of(&[Field::Position, Field::Velocity]),
            needs: FieldSet::of(&[Field::Force]),
            observables,
        }
    }

    fn initialize(&mut self, vertices: usize) -> Result<(), ParticipantError> {
        if vertices != self.samples.len() {
            return Err(error(format!(
                "the beam has {} interface vertices ({} elements x {} samples + 1), asked for {vertices}",
                self.samples.len(),
                self.beam().elements(),
                self.coupling.samples_per_element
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
        if data.len() != self.samples.len() {
            return Err(error(format!(
                "force on {} vertices, the beam has {}",
                data.len(),
                self.samples.len()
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
        self.force.copy_from_slice(data);
        Ok(())
    }

    fn do_step(&mut self, t: f64, dt: f64) -> Result<StepOutcome, ParticipantError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Ok(StepOutcome::Discard(format!(
                "fem: step {dt} s is not positive and finite"
            )));
        }
        let now = self.integrator.state().t;
        if (t - now).abs() > 1e-6 * dt {
            return Err(error(format!(
                "asked to step from t = {t} s, but the beam is at {now} s"
            )));
        }
        match self.advance(t, dt) {
            Ok(()) => Ok(StepOutcome::Ok),
            Err(e @ SolveError::StepTooLarge { .. }) => {
                Ok(StepOutcome::Discard(format!("fem: {e}")))
            }
            Err(e) => Err(error(e)),
        }
    }

    fn write(&self, field: Field, out: &mut [[f64; 2]]) -> Result<(), ParticipantError> {
        if out.len() != self.samples.len() {
            return Err(error(format!(
                "{} vertices requested, the beam has {}",
                out.len(),
                self.samples.len()
            )));
        }
        let beam = self.beam();
        let s = self.integrator.state();
        match field {
            Field::Position => {
                for (o, p) in out.iter_mut().zip(&self.samples) {
                    *o = p.position(beam, &s.d);
                }
            }
            Field::Velocity => {
                for (o, p) in out.iter_mut().zip(&self.samples) {
                    *o = p.displacement(beam, &s.v);
                }
            }
            other => {
                return Err(error(format!(
                    "cannot write {other}; the beam provides position and velocity"
                )));
            }
        }
        Ok(())
    }

    fn observe(&self, out: &mut [f64]) {
        let s = self.integrator.state();
        let mut values = vec![
            self.integrator.kinetic_energy(),
            self.integrator.elastic_energy(),
            self.interface_work,
            self.external_work,
            self.damping_dissipation,
        ];
        values.extend(
            self.probes
                .iter()
                .map(|(_, x)| self.beam().centreline(*x, &s.d)[1]),
        );
        for (o, v) in out.iter_mut().zip(values) {
            *o = v;
        }
    }

    fn save_state(&self) -> Vec<u8> {
        snapshot::encode(&self.snapshot())
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ParticipantError> {
        let s: Snapshot = snapshot::decode(bytes).map_err(error)?;
        if s.state.d.len() != self.beam().dof_count() || s.force.len() != self.samples.len() {
            return Err(error(
                "the snapshot is of a beam with another mesh or sampling",
            ));
        }
        self.integrator.set_state(s.state);
        self.force = s.force;
        self.interface_work = s.interface_work;
        self.external_work = s.external_work;
        self.damping_dissipation = s.damping_dissipation;
        self.max_abs_w = s.max_abs_w;
        self.steps = s.steps;
        Ok(())
    }

    fn write_frame(&mut self, index: u64) -> Result<(), ParticipantError> {
        let Some(dir) = &self.out_dir else {
            return Ok(());
        };
        let path = dir.join("frames").join(format!("fem_beam_{index:06}.vtp"));
        let s = self.integrator.state();
        output::write_centreline_vtp(&path, self.beam(), &s.d, &s.v)
            .map_err(|e| error(format!("cannot write {}: {e}", path.display())))?;
        // The top surface as plain CSV (`x,y`) for the coordinator's force-chain pictures.
        let mut surface = vec![[0.0; 2]; self.samples.len()];
        self.write(Field::Position, &mut surface)?;
        let mut text = String::from("x,y\n");
        for p in &surface {
            text.push_str(&format!("{},{}\n", p[0], p[1]));
        }
        let path = dir.join("frames").join(format!("beam_{index:06}.csv"));
        std::fs::write(&path, text)
            .map_err(|e| error(format!("cannot write {}: {e}", path.display())))
    }

    fn terminate(&mut self) -> Result<(), ParticipantError> {
        let Some(dir) = &self.out_dir else {
            return Ok(());
        };
        let beam = self.beam();
        // A mesh the modal analysis refuses (too fine for double precision) still ran: say why
        // the figure is missing instead of failing the run at its end.
        let (frequencies, frequencies_error) = match beam.natural_frequencies_hz(5) {
            Ok(f) => (Some(f), None),
            Err(e) => (None, Some(e.to_string())),
        };
        let figures = json!({
            "solver": "fem-solver",
            "scheme": self.coupling.scheme.name(),
            "elements": beam.elements(),
            "interface_vertices": self.samples.len(),
            "total_mass_kg": beam.total_mass(),
            "bending_stiffness_N_m2": beam.section().ei,
            "natural_frequencies_of_the_bare_beam_hz": frequencies,
            "natural_frequencies_error": frequencies_error,
            "critical_explicit_step_s": beam.critical_step(),
            "steps": self.steps,
            "t_end_s": self.integrator.state().t,
            "max_abs_w_m": self.max_abs_w,
            "kinetic_energy_J": self.integrator.kinetic_energy(),
            "elastic_energy_J": self.integrator.elastic_energy(),
            "interface_work_J": self.interface_work,
            "external_work_J": self.external_work,
            "damping_dissipation_J": self.damping_dissipation,
            "energy_balance_residual_J": self.energy_balance_residual(),
        });
        std::fs::create_dir_all(dir)
            .map_err(|e| error(format!("cannot create {}: {e}", dir.display())))?;
        let path = dir.join("fem.json");
        let text = serde_json::to_string_pretty(&figures).map_err(error)?;
        std::fs::write(&path, text + "\n")
            .map_err(|e| error(format!("cannot write {}: {e}", path.display())))
    }
}
