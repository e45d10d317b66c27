//! Solver dummies: two tiny participants that speak the full contract, so the coupling loop and
//! the transports can be tested without the real solvers (as preCICE tests with fake partners).
//!
//! Together they form a two-mass oscillator with a closed form: a [`DummyLayer`] (mass `m`,
//! contact spring `kc` to the boundary, gravity) resting on a [`DummyBeam`] (a rigid plate of
//! mass `M` on a spring `K`). Its undamped frequencies are the roots of
//! `(K + kc - M w^2)(kc - m w^2) = kc^2`.

use crate::contract::{Declaration, Field, FieldSet, Participant, ParticipantError, StepOutcome};
use crate::snapshot;

/// A failure planted in a dummy, so tests can watch a run stop on a participant's error or
/// discard (the real solvers fail only on bad physics, which is slow to provoke on cue).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// Simulated time, s: the step whose window reaches past it fails, and every later one.
    pub at: f64,
    /// What the failing step reports.
    pub outcome: FaultOutcome,
    /// Only steps longer than this fail, s (a solver that cannot take a long step, as FMI's
    /// discard is meant for); `None`: every step.
    pub longer_than: Option<f64>,
}

/// What a planted [`Fault`] makes a step report (`"error"` or `"discard"` in a scene).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FaultOutcome {
    /// An error: the participant cannot go on.
    Error,
    /// A discard: the step is refused and the state left as it was.
    Discard,
}

impl Fault {
    /// What the step from `t` of size `dt` reports, if the fault strikes it.
    fn strike(&self, t: f64, dt: f64) -> Option<Result<StepOutcome, ParticipantError>> {
        if t + dt <= self.at || self.longer_than.is_some_and(|limit| dt <= limit) {
            return None;
        }
        let why = match self.longer_than {
            None => format!("planted fault at t = {:e} s", self.at),
            Some(l) => format!(
                "planted fault at t = {:e} s for steps longer than {l:e} s",
                self.at
            ),
        };
        Some(match self.outcome {
            FaultOutcome::Error => Err(ParticipantError::new(why)),
            FaultOutcome::Discard => Ok(StepOutcome::Discard(why)),
        })
    }
}

/// A call in which a [`DummyBeam`] stalls, so tests can kill a process in that phase of a run
/// (`"initialize"`, `"frame"`, `"save"` or `"terminate"` in a scene).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StallPhase {
    /// `Initialize`, right after the handshake.
    Initialize,
    /// `Frame`: writing an output frame.
    Frame,
    /// `Save`: writing a checkpoint.
    Save,
    /// `Terminate`: finishing.
    Terminate,
}

/// A stall planted in a [`DummyBeam`]: the first call of `during` sleeps `seconds` (after
/// saying so on stderr) before doing its work.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stall {
    /// The call that stalls.
    pub during: StallPhase,
    /// How long, s.
    pub seconds: f64,
}

/// A rigid plate of mass `mass` on a spring `stiffness`, seen through `vertices` surface
/// samples spread over `[0, width]` at height `y`. Integrated with the average-acceleration
/// (trapezoidal) rule, which conserves energy for a constant force over the step.
#[derive(Debug, Clone)]
pub struct DummyBeam {
    /// Plate mass, kg.
    pub mass: f64,
    /// Support spring, N/m.
    pub stiffness: f64,
    /// Plate width, m.
    pub width: f64,
    /// Number of surface samples.
    pub vertices: usize,
    /// `Some(rho_inf)`: integrate with generalized-alpha (Chung and Hulbert 1993) at that
    /// spectral radius at infinite step, the built-in beam's scheme, so the numerical damping a
    /// scheme's stability depends on can be set; `None`: the trapezoidal rule (no damping).
    pub rho_inf: Option<f64>,
    /// A failure to report on cue, if any.
    pub fault: Option<Fault>,
    /// A stall in one call, if any (taken once).
    pub stall: Option<Stall>,
    state: BeamState,
    force: Vec<[f64; 2]>,
}

#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
struct BeamState {
    y: f64,
    v: f64,
    /// The acceleration generalized-alpha carries from step to step (`None` until the first).
    a: Option<f64>,
    interface_work: f64,
}

impl DummyBeam {
    /// A plate at rest at `y = 0`.
    pub fn new(mass: f64, stiffness: f64, width: f64, vertices: usize) -> Self {
        DummyBeam {
            mass,
            stiffness,
            width,
            vertices,
            rho_inf: None,
            fault: None,
            stall: None,
            state: BeamState {
                y: 0.0,
                v: 0.0,
                a: None,
                interface_work: 0.0,
            },
            force: vec![[0.0; 2]; vertices],
        }
    }

    /// Start the plate displaced by `y`, at rest (a perturbation away from equilibrium).
    pub fn start_at(&mut self, y: f64) {
        self.state.y = y;
    }

    /// Current plate displacement, m.
    pub fn displacement(&self) -> f64 {
        self.state.y
    }

    fn stall_in(&mut self, phase: StallPhase) {
        if let Some(s) = self.stall.filter(|s| s.during == phase) {
            self.stall = None;
            stall(phase, s.seconds);
        }
    }
}

/// One generalized-alpha step (Chung and Hulbert 1993) of `m y'' + k y = f`, `f` constant over
/// the step, from `[y, v]` and the carried acceleration (`None` at the start: the one the
/// equation gives). Returns the displacement, velocity and acceleration at the step's end.
fn generalized_alpha(
    m: f64,
    k: f64,
    f: f64,
    rho_inf: f64,
    dt: f64,
    [y0, v0]: [f64; 2],
    a0: Option<f64>,
) -> (f64, f64, f64) {
    let alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
    let alpha_f = rho_inf / (rho_inf + 1.0);
    let gamma = 0.5 - alpha_m + alpha_f;
    let beta = 0.25 * (1.0 - alpha_m + alpha_f).powi(2);
    let a0 = a0.unwrap_or((f - k * y0) / m);
    // m a(n+1-alpha_m) + k y(n+1-alpha_f) = f, with the Newmark updates for y1 and v1.
    let predictor = y0 + dt * v0 + dt * dt * (0.5 - beta) * a0;
    let a1 = (f - m * alpha_m * a0 - k * ((1.0 - alpha_f) * predictor + alpha_f * y0))
        / (m * (1.0 - alpha_m) + k * (1.0 - alpha_f) * beta * dt * dt);
    let y1 = predictor + dt * dt * beta * a1;
    let v1 = v0 + dt * ((1.0 - gamma) * a0 + gamma * a1);
    (y1, v1, a1)
}

fn stall(phase: StallPhase, seconds: f64) {
    eprintln!("dummy-beam: stalling in {phase:?} for {seconds} s");
    std::thread::sleep(std::time::Duration::from_secs_f64(
        seconds.clamp(0.0, 3600.0),
    ));
}

impl Participant for DummyBeam {
    fn source_id(&self) -> u64 {
        crate::SOURCE_ID
    }

    fn name(&self) -> &str {
        "dummy-beam"
    }

    fn declare(&self) -> Declaration {
        Declaration {
            vertices: Some(self.vertices),
            provides: FieldSet::of(&[Field::Position, Field::Velocity]),
            needs: FieldSet::of(&[Field::Force]),
            observables: vec![
                "kinetic_energy".into(),
                "elastic_energy".into(),
                "interface_work".into(),
                "w_mid".into(),
            ],
        }
    }

    fn initialize(&mut self, vertices: usize) -> Result<(), ParticipantError> {
        self.stall_in(StallPhase::Initialize);
        if vertices != self.vertices {
            return Err(ParticipantError::new("vertex count mismatch"));
        }
        Ok(())
    }

    fn read(&mut self, field: Field, data: &[[f64; 2]]) -> Result<(), ParticipantError> {
        match field {
            Field::Force => {
                self.force.copy_from_slice(data);
                Ok(())
            }
            other => Err(ParticipantError::new(format!("cannot read {other}"))),
        }
    }

    fn do_step(&mut self, t: f64, dt: f64) -> Result<StepOutcome, ParticipantError> {
        if dt.is_nan() || dt <= 0.0 {
            return Ok(StepOutcome::Discard(format!("step {dt} is not positive")));
        }
        if let Some(struck) = self.fault.and_then(|f| f.strike(t, dt)) {
            return struck;
        }
        let f: f64 = self.force.iter().map(|p| p[1]).sum();
        let (m, k) = (self.mass, self.stiffness);
        let rho_inf = self.rho_inf;
        let s = &mut self.state;
        let (y1, v1) = match rho_inf {
            None => {
                // Trapezoidal rule for m y'' + k y = f with f constant over the step.
                let a0 = (f - k * s.y) / m;
                let y1 = (s.y + dt * s.v + dt * dt / 4.0 * (a0 + f / m))
                    / (1.0 + k * dt * dt / (4.0 * m));
                let a1 = (f - k * y1) / m;
                (y1, s.v + dt / 2.0 * (a0 + a1))
            }
            Some(rho) => {
                let (y1, v1, a1) = generalized_alpha(m, k, f, rho, dt, [s.y, s.v], s.a);
                s.a = Some(a1);
                (y1, v1)
            }
        };
        s.interface_work += f * (y1 - s.y);
        s.y = y1;
        s.v = v1;
        if !s.y.is_finite() {
            return Err(ParticipantError::new("non-finite displacement"));
        }
        Ok(StepOutcome::Ok)
    }

    fn write(&self, field: Field, out: &mut [[f64; 2]]) -> Result<(), ParticipantError> {
        let n = self.vertices.max(2) - 1;
        for (i, p) in out.iter_mut().enumerate() {
            *p = match field {
                Field::Position => [self.width * i as f64 / n as f64, self.state.y],
                Field::Velocity => [0.0, self.state.v],
                other => return Err(ParticipantError::new(format!("cannot write {other}"))),
            };
        }
        Ok(())
    }

    fn observe(&self, out: &mut [f64]) {
        let s = &self.state;
        out.copy_from_slice(&[
            0.5 * self.mass * s.v * s.v,
            0.5 * self.stiffness * s.y * s.y,
            s.interface_work,
            s.y,
        ]);
    }

    fn save_state(&self) -> Vec<u8> {
        if let Some(s) = self.stall.filter(|s| s.during == StallPhase::Save) {
            // `save_state` borrows immutably: a save stalls every time it is asked.
            stall(StallPhase::Save, s.seconds);
        }
        snapshot::encode(&(self.state, &self.force))
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ParticipantError> {
        let (state, force): (BeamState, Vec<[f64; 2]>) =
            snapshot::decode(bytes).map_err(|e| ParticipantError::new(e.to_string()))?;
        if force.len() != self.vertices {
            return Err(ParticipantError::new("snapshot of another vertex count"));
        }
        self.state = state;
        self.force = force;
        Ok(())
    }

    fn write_frame(&mut self, _index: u64) -> Result<(), ParticipantError> {
        self.stall_in(StallPhase::Frame);
        Ok(())
    }

    fn terminate(&mut self) -> Result<(), ParticipantError> {
        self.stall_in(StallPhase::Terminate);
        Ok(())
    }
}

/// A lumped mass `mass` under gravity `g` resting on the boundary through a linear contact
/// spring `stiffness` (compression only) acting on the mean height of the boundary vertices.
/// Integrated with velocity Verlet over `substeps` substeps per window; its force on the
/// boundary is averaged over the window and shared equally among the vertices.
#[derive(Debug, Clone)]
pub struct DummyLayer {
    /// Mass, kg.
    pub mass: f64,
    /// Contact spring, N/m.
    pub stiffness: f64,
    /// Gravity (negative is down), m/s^2.
    pub gravity: f64,
    /// Substeps per window.
    pub substeps: usize,
    /// Whether the contact spring also pulls (a layer glued to the plate): the system is then
    /// linear at any amplitude, as the linear stability analysis of the schemes assumes.
    pub bonded: bool,
    /// Contact dashpot, N s/m (0: an elastic contact), acting on the approach speed while the
    /// contact is closed, as a DEM's normal dashpot.
    pub damping: f64,
    /// A failure to report on cue, if any.
    pub fault: Option<Fault>,
    state: LayerState,
    start: Vec<[f64; 2]>,
    end: Vec<[f64; 2]>,
    vertices: usize,
}

#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
struct LayerState {
    /// Height of the mass above the boundary's rest height, m.
    y: f64,
    v: f64,
    /// Window-averaged force on the boundary (total), N.
    force: f64,
    boundary_work: f64,
    gravity_work: f64,
    /// Energy the contact dashpot took out, J.
    dissipated: f64,
}

impl DummyLayer {
    /// A mass at height `y0` (relative to the boundary at rest), at rest.
    pub fn new(mass: f64, stiffness: f64, gravity: f64, substeps: usize, y0: f64) -> Self {
        DummyLayer {
            mass,
            stiffness,
            gravity,
            substeps,
            bonded: false,
            damping: 0.0,
            fault: None,
            state: LayerState {
                y: y0,
                v: 0.0,
                force: 0.0,
                boundary_work: 0.0,
                gravity_work: 0.0,
                dissipated: 0.0,
            },
            start: Vec::new(),
            end: Vec::new(),
            vertices: 0,
        }
    }

    /// The contact's push on the mass at height `y` and speed `v` against a boundary at `boundary`
    /// moving at `vb`: spring and dashpot while closed (always, when bonded).
    fn contact_force(&self, y: f64, v: f64, boundary: f64, vb: f64) -> f64 {
        let overlap = boundary - y;
        if overlap > 0.0 || self.bonded {
            self.stiffness * overlap + self.damping * (vb - v)
        } else {
            0.0
        }
    }
}

fn mean_height(p: &[[f64; 2]]) -> f64 {
    p.iter().map(|q| q[1]).sum::<f64>() / p.len().max(1) as f64
}

impl Participant for DummyLayer {
    fn source_id(&self) -> u64 {
        crate::SOURCE_ID
    }

    fn name(&self) -> &str {
        "dummy-layer"
    }

    fn declare(&self) -> Declaration {
        Declaration {
            vertices: None,
            provides: FieldSet::of(&[Field::Force]),
            needs: FieldSet::of(&[Field::WindowStart, Field::WindowEnd]),
            observables: [
                "kinetic_energy",
                "stored_energy",
                "gravity_work",
                "boundary_work",
                "height",
            ]
            .into_iter()
            // Declared only with a dashpot, so the undamped dummy's columns stay as they were.
            .chain((self.damping > 0.0).then_some("dissipated_energy"))
            .map(String::from)
            .collect(),
        }
    }

    fn initialize(&mut self, vertices: usize) -> Result<(), ParticipantError> {
        self.vertices = vertices;
        self.start = vec![[0.0; 2]; vertices];
        self.end = vec![[0.0; 2]; vertices];
        Ok(())
    }

    fn read(&mut self, field: Field, data: &[[f64; 2]]) -> Result<(), ParticipantError> {
        match field {
            Field::WindowStart => self.start.copy_from_slice(data),
            Field::WindowEnd => self.end.copy_from_slice(data),
            other => return Err(ParticipantError::new(format!("cannot read {other}"))),
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, dt: f64) -> Result<StepOutcome, ParticipantError> {
        // A window of no length has no boundary velocity (0 / 0): refuse it, as the plate does.
        if dt.is_nan() || dt <= 0.0 {
            return Ok(StepOutcome::Discard(format!("step {dt} is not positive")));
        }
        if let Some(struck) = self.fault.and_then(|f| f.strike(t, dt)) {
            return struck;
        }
        let n = self.substeps.max(1);
        let h = dt / n as f64;
        let (b0, b1) = (mean_height(&self.start), mean_height(&self.end));
        let vb = (b1 - b0) / dt;
        let mut s = self.state;
        let mut impulse = 0.0;
        let mut f = self.contact_force(s.y, s.v, b0, vb);
        for k in 0..n {
            let a = f / self.mass + self.gravity;
            let v_half = s.v + 0.5 * h * a;
            let y1 = s.y + h * v_half;
            let b_end = b0 + vb * h * (k + 1) as f64;
            // The dashpot at the end of the substep sees the half-step speed (explicit).
            let f1 = self.contact_force(y1, v_half, b_end, vb);
            if self.damping > 0.0 && (b_end - y1 > 0.0 || self.bonded) {
                s.dissipated += self.damping * (vb - v_half).powi(2) * h;
            }
            // The boundary force over the substep, trapezoidal like the kick it gives the mass.
            let f_avg = 0.5 * (f + f1);
            impulse += f_avg * h;
            s.boundary_work += f_avg * vb * h;
            s.gravity_work += self.mass * self.gravity * (y1 - s.y);
            s.v = v_half + 0.5 * h * (f1 / self.mass + self.gravity);
            s.y = y1;
            f = f1;
        }
        if !s.y.is_finite() {
            return Err(ParticipantError::new("non-finite height"));
        }
        // Equal and opposite: the mass pushes the boundary down.
        s.force = -impulse / dt;
        self.state = s;
        Ok(StepOutcome::Ok)
    }

    fn write(&self, field: Field, out: &mut [[f64; 2]]) -> Result<(), ParticipantError> {
        if field != Field::Force {
            return Err(ParticipantError::new(format!("cannot write {field}")));
        }
        let share = self.state.force / out.len().max(1) as f64;
        out.fill([0.0, share]);
        Ok(())
    }

    fn observe(&self, out: &mut [f64]) {
        let s = &self.state;
        let overlap = mean_height(&self.end) - s.y;
        let overlap = if self.bonded {
            overlap
        } else {
            overlap.max(0.0)
        };
        let values = [
            0.5 * self.mass * s.v * s.v,
            0.5 * self.stiffness * overlap * overlap,
            s.gravity_work,
            s.boundary_work,
            s.y,
            s.dissipated,
        ];
        out.copy_from_slice(&values[..out.len()]);
    }

    fn save_state(&self) -> Vec<u8> {
        snapshot::encode(&(self.state, &self.start, &self.end))
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ParticipantError> {
        type Saved = (LayerState, Vec<[f64; 2]>, Vec<[f64; 2]>);
        let (state, start, end): Saved =
            snapshot::decode(bytes).map_err(|e| ParticipantError::new(e.to_string()))?;
        self.state = state;
        self.start = start;
        self.end = end;
        Ok(())
    }

    fn write_frame(&mut self, _index: u64) -> Result<(), ParticipantError> {
        Ok(())
    }

    fn terminate(&mut self) -> Result<(), ParticipantError> {
        Ok(())
    }
}
