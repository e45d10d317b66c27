//! The coupling schemes: one coupling step of the two participants, for any transport.
//!
//! The coordinator keeps the interface state between steps: the beam's surface positions and
//! velocities at the current time and the granular side's last window-averaged force. A step
//! forms the DEM's boundary window from the beam's motion, hands forces to the beam, and counts
//! the impulse it handed over, identically in both modes (the arithmetic here is the only thing
//! the coordinator adds to the data, and it is the same code for every transport).
//!
//! Values travel one of two ways ([`Routing`]). Through the coordinator: it receives each reply
//! and sends the values on in the partner's next command (four message hops per step on the
//! critical path of a serial scheme). Directly: each command names the partner's reply its
//! inputs come from ([`Route`]), the participants' transports receive each other's replies, and
//! the coordinator sends commands up to [`LOOKAHEAD`] steps ahead, before their inputs exist;
//! it still receives every reply and keeps the same accounts, but is off the critical path (two
//! hops per step, between the participants). Either way the
//! solvers see the same values: a routed window end is extrapolated by the same function
//! ([`extrapolate`]) the coordinator calls.

use interface::route::extrapolate;
use interface::wire::Route;
use interface::{CallError, Client, Field, FieldSet, Link};
use serde::{Deserialize, Serialize};

use crate::implicit::{ImplicitConfig, Iteration, Memory, STAGNATION, StepIterations};
use crate::scene::{CouplingScheme, Routing};

/// The interface state the coordinator carries from one coupling step to the next.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct InterfaceState {
    /// Beam surface sample positions at the current time, m.
    pub position: Vec<[f64; 2]>,
    /// Beam surface sample velocities at the current time, m/s.
    pub velocity: Vec<[f64; 2]>,
    /// The granular side's force on each sample over the last window, N.
    pub force: Vec<[f64; 2]>,
    /// Impulse handed to the beam so far (sum over samples and windows of force * dt), N s.
    pub impulse_to_beam: [f64; 2],
    /// Impulse the granular side reported exerting (the same sums over what it sent), N s.
    pub impulse_from_dem: [f64; 2],
}

impl InterfaceState {
    /// The state for `n` vertices at rest, before the first sample of the beam.
    pub fn new(n: usize) -> Self {
        InterfaceState {
            position: vec![[0.0; 2]; n],
            velocity: vec![[0.0; 2]; n],
            force: vec![[0.0; 2]; n],
            impulse_to_beam: [0.0; 2],
            impulse_from_dem: [0.0; 2],
        }
    }
}

/// Scratch buffers of a coupling step (kept to avoid allocating every step).
#[derive(Debug, Default)]
pub struct Scratch {
    window_start: Vec<[f64; 2]>,
    window_end: Vec<[f64; 2]>,
}

fn copy_field<L: Link>(
    client: &Client<L>,
    field: Field,
    dst: &mut [[f64; 2]],
) -> Result<(), CallError> {
    let src = client.field(field).ok_or_else(|| CallError::Protocol {
        who: client.label().to_string(),
        message: format!("reply lacks field `{field}`"),
    })?;
    dst.copy_from_slice(src);
    Ok(())
}

fn sum(v: &[[f64; 2]]) -> [f64; 2] {
    v.iter().fold([0.0; 2], |a, p| [a[0] + p[0], a[1] + p[1]])
}

/// Read the beam's current surface kinematics into `state` without stepping.
pub fn sample_beam<B: Link>(
    beam: &mut Client<B>,
    state: &mut InterfaceState,
) -> Result<(), CallError> {
    let kinematics = FieldSet::of(&[Field::Position, Field::Velocity]);
    beam.start(false, 0.0, 0.0, &[], kinematics)?;
    beam.finish()?;
    copy_field(beam, Field::Position, &mut state.position)?;
    copy_field(beam, Field::Velocity, &mut state.velocity)
}

/// The mark slot of the implicit scheme's iterations.
pub const ITERATION_SLOT: u64 = 0;
/// The mark slot of step rejection: the start of a coupling step.
pub const STEP_SLOT: u64 = 1;

/// Why the staggered code paths never see the implicit scheme.
const ITERATED: &str = "the implicit scheme iterates its steps in step_implicit";

/// How many coupling steps ahead of the one in progress commands go out with direct routing.
/// One would do (the coordinator collects a step's replies a quarter step late and then sends
/// the next); two leave room for a hiccup of the coordinator (writing a row, being preempted).
pub const LOOKAHEAD: u64 = 2;

/// How many steps past `n` the commands sent with step `n` reach under direct routing: up to
/// [`LOOKAHEAD`], never past a step after which `stops_after` says the coordinator acts. A run
/// that stops early finishes exactly these steps in every mode and routing, so all of them end
/// in the same state.
pub fn sent_ahead(n: u64, stops_after: impl Fn(u64) -> bool) -> u64 {
    (n..n + LOOKAHEAD)
        .find(|&k| stops_after(k))
        .map_or(LOOKAHEAD, |k| k - n)
}

/// The seq numbers of one participant's commands for its last coupling steps.
#[derive(Debug, Default, Clone, Copy)]
struct Sent {
    last: [Option<(u64, u64)>; LOOKAHEAD as usize + 2],
}

impl Sent {
    fn record(&mut self, step: u64, seq: u64) {
        self.last.rotate_right(1);
        self.last[0] = Some((step, seq));
    }

    /// The seq of the command for `step`, if it has been sent.
    fn seq(&self, step: u64) -> Option<u64> {
        self.last
            .iter()
            .flatten()
            .find(|(s, _)| *s == step)
            .map(|(_, q)| *q)
    }
}

/// Drives the coupling steps of one run: the scheme, how values travel, and (when they travel
/// directly) which commands have been sent ahead.
#[derive(Debug)]
pub struct Coupler {
    scheme: CouplingScheme,
    routing: Routing,
    /// The run's first step: its inputs come from the coordinator's state (the beam's initial
    /// sample or a checkpoint), not from a reply of this run.
    first: u64,
    dt: f64,
    beam: Sent,
    dem: Sent,
    scratch: Scratch,
    /// The implicit scheme's settings and the accelerator's memory across steps.
    implicit: Option<(ImplicitConfig, Memory)>,
    /// What iterating the last step took (implicit scheme).
    iterations: Option<StepIterations>,
}

impl Coupler {
    /// A coupler for steps of `dt` with `scheme` from step `first`. `routing` is
    /// [`Routing::Direct`] only for transports whose participants reach each other (connected
    /// with [`Client::connect`]). The implicit scheme gets its default settings here
    /// ([`Coupler::implicit`] chooses others) and routes through the coordinator.
    pub fn new(scheme: CouplingScheme, routing: Routing, first: u64, dt: f64) -> Coupler {
        if scheme == CouplingScheme::Implicit {
            return Coupler::implicit(ImplicitConfig::default(), Memory::default(), first, dt);
        }
        Coupler {
            scheme,
            routing,
            first,
            dt,
            beam: Sent::default(),
            dem: Sent::default(),
            scratch: Scratch::default(),
            implicit: None,
            iterations: None,
        }
    }

    /// A coupler of the implicit scheme (every value through the coordinator, which forms each
    /// guess), continuing from the accelerator's `memory` (of a checkpoint, or empty).
    pub fn implicit(config: ImplicitConfig, memory: Memory, first: u64, dt: f64) -> Coupler {
        Coupler {
            scheme: CouplingScheme::Implicit,
            routing: Routing::Coordinator,
            first,
            dt,
            beam: Sent::default(),
            dem: Sent::default(),
            scratch: Scratch::default(),
            implicit: Some((config, memory)),
            iterations: None,
        }
    }

    /// Return the accelerator's memory to `memory` (a rejected step's retry starts from what the
    /// steps before it left).
    pub fn set_memory(&mut self, memory: Memory) {
        if let Some((_, m)) = &mut self.implicit {
            *m = memory;
        }
    }

    /// Advance over coupling step `n` as `2^level` windows of `dt / 2^level` each (step
    /// rejection's retry; level 0 is the step itself), every value through the coordinator.
    /// `retry_left`: a step refused at this level is retried at a finer one, so an implicit
    /// iteration that cannot converge may give up early.
    pub fn step_windows<B: Link, D: Link>(
        &mut self,
        beam: &mut Client<B>,
        dem: &mut Client<D>,
        state: &mut InterfaceState,
        n: u64,
        level: u32,
        retry_left: bool,
    ) -> Result<(), CallError> {
        let windows = 1u64 << level;
        let dt = self.dt / windows as f64;
        let mut total: Option<StepIterations> = None;
        for i in 0..windows {
            let t = self.time(n) + i as f64 * dt;
            match &mut self.implicit {
                Some((config, memory)) => {
                    let it = step_implicit(
                        *config,
                        memory,
                        beam,
                        dem,
                        state,
                        &mut self.scratch,
                        (t, dt),
                        retry_left,
                    )?;
                    let sum = total.get_or_insert(StepIterations {
                        converged: true,
                        ..StepIterations::default()
                    });
                    sum.iterations += it.iterations;
                    sum.residual = sum.residual.max(it.residual);
                    sum.converged &= it.converged;
                    sum.gain = larger(sum.gain, it.gain);
                    sum.hopeless = larger(sum.hopeless, it.hopeless);
                }
                None => {
                    step_via_coordinator(self.scheme, beam, dem, state, &mut self.scratch, t, dt)?
                }
            }
        }
        self.iterations = total;
        Ok(())
    }

    /// What iterating the last step took (implicit scheme only).
    pub fn iterations(&self) -> Option<StepIterations> {
        self.iterations
    }

    /// The accelerator's memory across steps, for a checkpoint (empty for the other schemes).
    pub fn memory(&self) -> Memory {
        self.implicit
            .as_ref()
            .map(|(_, m)| m.clone())
            .unwrap_or_default()
    }

    /// The start time of step `n` (the coordinator's time loop uses the same product).
    pub fn time(&self, n: u64) -> f64 {
        n as f64 * self.dt
    }

    /// Advance both participants over coupling step `n`, updating `state`. With direct routing
    /// commands go out up to [`LOOKAHEAD`] steps ahead, but never past a step after which
    /// `stops_after` says the coordinator must act between steps (a frame, a checkpoint, the
    /// end).
    pub fn step<B: Link, D: Link>(
        &mut self,
        beam: &mut Client<B>,
        dem: &mut Client<D>,
        state: &mut InterfaceState,
        n: u64,
        stops_after: impl Fn(u64) -> bool,
    ) -> Result<(), CallError> {
        let (t, dt) = (self.time(n), self.dt);
        if let Some((config, memory)) = &mut self.implicit {
            let done = step_implicit(
                *config,
                memory,
                beam,
                dem,
                state,
                &mut self.scratch,
                (t, dt),
                false,
            )?;
            self.iterations = Some(done);
            return Ok(());
        }
        if self.routing == Routing::Coordinator {
            return step_via_coordinator(self.scheme, beam, dem, state, &mut self.scratch, t, dt);
        }
        // Every command can go out before its inputs exist (they are routed from the partner's
        // replies), so the participants find their next command waiting and never wait for
        // the coordinator; it only has to keep the queue filled.
        let until = n + sent_ahead(n, stops_after);
        for k in n..=until {
            match self.scheme {
                CouplingScheme::SerialBeamFirst => {
                    self.send_beam(beam, state, k)?;
                    self.send_dem(dem, state, k)?;
                }
                CouplingScheme::SerialDemFirst | CouplingScheme::Parallel => {
                    self.send_dem(dem, state, k)?;
                    self.send_beam(beam, state, k)?;
                }
                CouplingScheme::Implicit => unreachable!("{ITERATED}"),
            }
        }
        // When both hold the next step's command nobody waits on the coordinator during this
        // step, and it collects the replies late: then the participant taking a reply as its
        // input (the beam, on the coordinator's core) gets it without competition.
        let late = until > n;
        match self.scheme {
            CouplingScheme::SerialBeamFirst => {
                collect(beam, late)?;
                hand_over(state, dt);
                take_kinematics(beam, state)?;
                collect(dem, late)?;
                take_force(dem, state, dt)?;
            }
            CouplingScheme::SerialDemFirst => {
                collect(dem, late)?;
                take_force(dem, state, dt)?;
                collect(beam, late)?;
                hand_over(state, dt);
                take_kinematics(beam, state)?;
            }
            CouplingScheme::Implicit => unreachable!("{ITERATED}"),
            CouplingScheme::Parallel => {
                // The beam's reply first: its impulse is that of the force it was sent, the
                // DEM's reply of the step before.
                collect(beam, late)?;
                hand_over(state, dt);
                take_kinematics(beam, state)?;
                collect(dem, late)?;
                take_force(dem, state, dt)?;
            }
        }
        Ok(())
    }

    /// The seq of the partner's command for step `k` when the input comes from its reply (a
    /// step of this run), `None` when it comes from the coordinator's state (before the first
    /// step). A step of this run whose command was not sent is a bug in the order of sends,
    /// reported rather than papered over with the coordinator's (older) values.
    fn routed(&self, partner: &Sent, k: Option<u64>, who: &str) -> Result<Option<u64>, CallError> {
        match k.filter(|&k| k >= self.first) {
            None => Ok(None),
            Some(k) => partner.seq(k).map(Some).ok_or_else(|| CallError::Protocol {
                who: who.to_string(),
                message: format!("input routed from step {k}, whose command was not sent"),
            }),
        }
    }

    /// Send the beam its command for step `n` unless it went out ahead: the force of the DEM's
    /// reply to step `n` (DEM first) or `n - 1`, routed from that reply when it belongs to this
    /// run.
    fn send_beam<B: Link>(
        &mut self,
        beam: &mut Client<B>,
        state: &InterfaceState,
        n: u64,
    ) -> Result<(), CallError> {
        if self.beam.seq(n).is_some() {
            return Ok(());
        }
        let kinematics = FieldSet::of(&[Field::Position, Field::Velocity]);
        let source = if self.scheme == CouplingScheme::SerialDemFirst {
            Some(n)
        } else {
            n.checked_sub(1)
        };
        let t = self.time(n);
        match self.routed(&self.dem, source, beam.label())? {
            Some(seq) => beam.start_routed(
                true,
                t,
                self.dt,
                &[],
                &[Route::copy(Field::Force, Field::Force, seq)],
                kinematics,
            )?,
            None => beam.start(
                true,
                t,
                self.dt,
                &[(Field::Force, &state.force)],
                kinematics,
            )?,
        }
        self.beam.record(n, beam.last_seq());
        Ok(())
    }

    /// Send the DEM its command for step `n` unless it went out ahead: the window from the
    /// beam's position at the step's start (its reply to step `n - 1`) to its position at the
    /// end (its reply to step `n`, beam first) or the start extrapolated, each routed when the
    /// reply belongs to this run.
    fn send_dem<D: Link>(
        &mut self,
        dem: &mut Client<D>,
        state: &InterfaceState,
        n: u64,
    ) -> Result<(), CallError> {
        if self.dem.seq(n).is_some() {
            return Ok(());
        }
        let force = FieldSet::of(&[Field::Force]);
        let before = self.routed(&self.beam, n.checked_sub(1), dem.label())?;
        let mut routes = Vec::with_capacity(2);
        let mut carried: Vec<(Field, &[[f64; 2]])> = Vec::with_capacity(2);
        match before {
            Some(seq) => routes.push(Route::copy(Field::WindowStart, Field::Position, seq)),
            None => carried.push((Field::WindowStart, &state.position)),
        }
        if self.scheme == CouplingScheme::SerialBeamFirst {
            let seq = self.routed(&self.beam, Some(n), dem.label())?;
            routes.push(Route::copy(
                Field::WindowEnd,
                Field::Position,
                seq.expect("step n"),
            ));
        } else {
            match before {
                Some(seq) => routes.push(Route::extrapolated(Field::WindowEnd, seq)),
                None => {
                    extrapolate(
                        &state.position,
                        &state.velocity,
                        self.dt,
                        &mut self.scratch.window_end,
                    );
                    carried.push((Field::WindowEnd, &self.scratch.window_end));
                }
            }
        }
        dem.start_routed(true, self.time(n), self.dt, &carried, &routes, force)?;
        self.dem.record(n, dem.last_seq());
        Ok(())
    }
}

/// Collect a participant's reply to its command of the step, `late` when nobody waits on it.
fn collect<L: Link>(client: &mut Client<L>, late: bool) -> Result<(), CallError> {
    if late {
        client.finish_late()
    } else {
        client.finish()
    }
}

/// Advance both participants from `t` by `dt` with `scheme`, every value through the
/// coordinator, updating `state`.
fn step_via_coordinator<B: Link, D: Link>(
    scheme: CouplingScheme,
    beam: &mut Client<B>,
    dem: &mut Client<D>,
    state: &mut InterfaceState,
    scratch: &mut Scratch,
    t: f64,
    dt: f64,
) -> Result<(), CallError> {
    let kinematics = FieldSet::of(&[Field::Position, Field::Velocity]);
    let force = FieldSet::of(&[Field::Force]);
    match scheme {
        CouplingScheme::SerialDemFirst => {
            scratch.window_start.clone_from(&state.position);
            extrapolate(
                &state.position,
                &state.velocity,
                dt,
                &mut scratch.window_end,
            );
            dem.start(true, t, dt, &window(scratch), force)?;
            dem.finish()?;
            take_force(dem, state, dt)?;
            beam.start(true, t, dt, &[(Field::Force, &state.force)], kinematics)?;
            beam.finish()?;
            hand_over(state, dt);
            take_kinematics(beam, state)?;
        }
        CouplingScheme::SerialBeamFirst => {
            scratch.window_start.clone_from(&state.position);
            beam.start(true, t, dt, &[(Field::Force, &state.force)], kinematics)?;
            beam.finish()?;
            hand_over(state, dt);
            take_kinematics(beam, state)?;
            scratch.window_end.clone_from(&state.position);
            dem.start(true, t, dt, &window(scratch), force)?;
            dem.finish()?;
            take_force(dem, state, dt)?;
        }
        CouplingScheme::Implicit => unreachable!("{ITERATED}"),
        CouplingScheme::Parallel => {
            scratch.window_start.clone_from(&state.position);
            extrapolate(
                &state.position,
                &state.velocity,
                dt,
                &mut scratch.window_end,
            );
            // Both commands go out before either reply is awaited: the processes overlap.
            dem.start(true, t, dt, &window(scratch), force)?;
            beam.start(true, t, dt, &[(Field::Force, &state.force)], kinematics)?;
            hand_over(state, dt);
            let dem_done = dem.finish();
            let beam_done = beam.finish();
            dem_done?;
            beam_done?;
            take_force(dem, state, dt)?;
            take_kinematics(beam, state)?;
        }
    }
    Ok(())
}

/// One implicit coupling step from `t` by `dt`: mark both participants, then iterate (rolling
/// both back before every iteration but the first) the beam under the guessed force and the DEM
/// against the beam's motion over the window, until the DEM's force and the guess agree
/// ([`crate::implicit`]). The beam's impulse is that of the force it stepped with, the DEM's that
/// of the force it returned; their difference is the residual the tolerance leaves.
#[allow(clippy::too_many_arguments)]
fn step_implicit<B: Link, D: Link>(
    config: ImplicitConfig,
    memory: &mut Memory,
    beam: &mut Client<B>,
    dem: &mut Client<D>,
    state: &mut InterfaceState,
    scratch: &mut Scratch,
    (t, dt): (f64, f64),
    may_give_up: bool,
) -> Result<StepIterations, CallError> {
    let kinematics = FieldSet::of(&[Field::Position, Field::Velocity]);
    let force = FieldSet::of(&[Field::Force]);
    beam.mark(ITERATION_SLOT)?;
    dem.mark(ITERATION_SLOT)?;
    scratch.window_start.clone_from(&state.position);
    let mut guess: Vec<f64> = state.force.iter().flatten().copied().collect();
    let mut pairs = state.force.clone();
    let mut answer = Vec::with_capacity(guess.len());
    let mut iteration = Iteration::new(config, memory);
    let mut done = StepIterations::default();
    // The smallest residual of the step and the iteration it came at.
    let mut best = (f64::INFINITY, 0);
    loop {
        if done.iterations > 0 {
            beam.rollback(ITERATION_SLOT)?;
            dem.rollback(ITERATION_SLOT)?;
        }
        done.iterations += 1;
        for (p, g) in pairs.iter_mut().zip(guess.chunks_exact(2)) {
            *p = [g[0], g[1]];
        }
        beam.start(true, t, dt, &[(Field::Force, &pairs)], kinematics)?;
        beam.finish()?;
        scratch.window_end.resize(state.position.len(), [0.0; 2]);
        copy_field(beam, Field::Position, &mut scratch.window_end)?;
        dem.start(true, t, dt, &window(scratch), force)?;
        dem.finish()?;
        let returned = dem.field(Field::Force).ok_or_else(|| CallError::Protocol {
            who: dem.label().to_string(),
            message: format!("reply lacks field `{}`", Field::Force),
        })?;
        answer.clear();
        answer.extend(returned.iter().flatten());
        done.residual = iteration.residual(&guess, &answer);
        done.converged = done.residual <= config.tolerance;
        if done.residual < best.0 {
            best = (done.residual, done.iterations);
        }
        let stagnant =
            done.residual <= 10.0 * config.tolerance && done.iterations - best.1 >= STAGNATION;
        if done.converged || stagnant || done.iterations >= config.max_iterations {
            break;
        }
        iteration.next_guess(&mut guess, &answer);
        done.gain = iteration.gain();
        // Constant relaxation on a map of large gain cannot converge within the iterations
        // left: when a rejection will retry the step at shorter windows (a quarter of the gain
        // per halving), stop now instead of spending them. Without a retry left the step
        // spends them: it may still end within ten times the tolerance, which is accepted.
        done.hopeless = iteration.hopeless(done.residual, config.max_iterations - done.iterations);
        if may_give_up && done.hopeless.is_some() {
            break;
        }
    }
    iteration.finish(&answer);
    state.force.clone_from(&pairs);
    hand_over(state, dt);
    take_kinematics(beam, state)?;
    take_force(dem, state, dt)?;
    Ok(done)
}

/// The larger of two optional figures; either when the other is absent.
fn larger(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    }
}

fn window(scratch: &Scratch) -> [(Field, &[[f64; 2]]); 2] {
    [
        (Field::WindowStart, &scratch.window_start),
        (Field::WindowEnd, &scratch.window_end),
    ]
}

fn take_force<D: Link>(
    dem: &Client<D>,
    state: &mut InterfaceState,
    dt: f64,
) -> Result<(), CallError> {
    copy_field(dem, Field::Force, &mut state.force)?;
    let f = sum(&state.force);
    state.impulse_from_dem[0] += f[0] * dt;
    state.impulse_from_dem[1] += f[1] * dt;
    Ok(())
}

fn hand_over(state: &mut InterfaceState, dt: f64) {
    let f = sum(&state.force);
    state.impulse_to_beam[0] += f[0] * dt;
    state.impulse_to_beam[1] += f[1] * dt;
}

fn take_kinematics<B: Link>(beam: &Client<B>, state: &mut InterfaceState) -> Result<(), CallError> {
    copy_field(beam, Field::Position, &mut state.position)?;
    copy_field(beam, Field::Velocity, &mut state.velocity)
}
