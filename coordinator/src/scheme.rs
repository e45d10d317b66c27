//! The coupling schemes: one coupling step of the two participants, for any transport.
//!
//! The coordinator keeps the interface state between steps: the beam's surface positions and
//! velocities at the current time and the granular side's last window-averaged force. A step
//! forms the DEM's boundary window from the beam's motion, hands forces to the beam, and counts
//! the impulse it handed over, identically in both modes (the arithmetic here is the only thing
//! the coordinator adds to the data, and it is the same code for every transport).

use interface::{CallError, Client, Field, FieldSet, Link};
use serde::{Deserialize, Serialize};

use crate::scene::Scheme;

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

fn extrapolate(state: &InterfaceState, dt: f64, out: &mut Vec<[f64; 2]>) {
    out.clear();
    out.extend(
        state
            .position
            .iter()
            .zip(&state.velocity)
            .map(|(p, v)| [p[0] + dt * v[0], p[1] + dt * v[1]]),
    );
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

/// Advance both participants from `t` by `dt` with `scheme`, updating `state`.
pub fn step<B: Link, D: Link>(
    scheme: Scheme,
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
        Scheme::SerialDemFirst => {
            scratch.window_start.clone_from(&state.position);
            extrapolate(state, dt, &mut scratch.window_end);
            dem.start(true, t, dt, &window(scratch), force)?;
            dem.finish()?;
            take_force(dem, state, dt)?;
            beam.start(true, t, dt, &[(Field::Force, &state.force)], kinematics)?;
            beam.finish()?;
            hand_over(state, dt);
            take_kinematics(beam, state)?;
        }
        Scheme::SerialBeamFirst => {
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
        Scheme::Parallel => {
            scratch.window_start.clone_from(&state.position);
            extrapolate(state, dt, &mut scratch.window_end);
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
