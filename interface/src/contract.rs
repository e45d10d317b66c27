//! The participant contract: what a solver implements so the coordinator can drive it.
//!
//! Modelled on FMI co-simulation: the coordinator owns the time loop and calls into each
//! participant; a participant never knows who its partner is. The same implementation serves the
//! monolithic mode (plain calls) and the coupled mode (the calls arrive over iceoryx2 and are
//! dispatched by [`crate::serve`]), so the two modes run the very same solver code.
//!
//! # Call order
//! 1. [`Participant::declare`] (any time, pure);
//! 2. [`Participant::initialize`] once, with the agreed number of interface vertices;
//! 3. per coupling step, in this order: [`Participant::read`] for each needed field,
//!    [`Participant::do_step`], then [`Participant::write`] / [`Participant::observe`];
//!    [`Participant::save_state`] / [`Participant::restore_state`] and
//!    [`Participant::write_frame`] between steps;
//! 4. [`Participant::terminate`] once.

use std::fmt;

/// A quantity exchanged at the interface: one 2-vector (x, y) per interface vertex, SI units.
///
/// The interface vertices are sample points on the beam's top surface, ordered from the left end
/// to the right end; the granular side sees them as the vertices of its deformable boundary
/// polyline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u32)]
pub enum Field {
    /// World position of each surface sample at the participant's current time, m.
    Position = 0,
    /// Velocity of each surface sample at the participant's current time, m/s.
    Velocity = 1,
    /// Boundary vertex positions at the start of the coming window, m.
    WindowStart = 2,
    /// Boundary vertex positions at the end of the coming window, m. Within the window the
    /// boundary moves linearly from [`Field::WindowStart`] to here.
    WindowEnd = 3,
    /// Force exerted by the granular side on each surface sample, averaged over the last window
    /// (impulse divided by window length), N. Positive y is up.
    Force = 4,
}

impl Field {
    /// Every field, in wire order.
    pub const ALL: [Field; 5] = [
        Field::Position,
        Field::Velocity,
        Field::WindowStart,
        Field::WindowEnd,
        Field::Force,
    ];

    /// The field's bit in a [`FieldSet`].
    pub const fn bit(self) -> u32 {
        1 << (self as u32)
    }

    /// The field whose [`Field::bit`] is `bit`, if any.
    pub fn from_bit(bit: u32) -> Option<Field> {
        Field::ALL.into_iter().find(|f| f.bit() == bit)
    }

    /// A short name for messages.
    pub const fn name(self) -> &'static str {
        match self {
            Field::Position => "position",
            Field::Velocity => "velocity",
            Field::WindowStart => "window-start",
            Field::WindowEnd => "window-end",
            Field::Force => "force",
        }
    }
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A set of fields, as a bit mask (the wire form).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct FieldSet(pub u32);

impl FieldSet {
    /// The empty set.
    pub const EMPTY: FieldSet = FieldSet(0);

    /// The set holding exactly `fields`.
    pub fn of(fields: &[Field]) -> FieldSet {
        FieldSet(fields.iter().fold(0, |m, f| m | f.bit()))
    }

    /// Whether `field` is in the set.
    pub const fn contains(self, field: Field) -> bool {
        self.0 & field.bit() != 0
    }

    /// The fields in the set, in wire order.
    pub fn iter(self) -> impl Iterator<Item = Field> {
        Field::ALL.into_iter().filter(move |f| self.contains(*f))
    }

    /// Number of fields in the set.
    pub const fn len(self) -> usize {
        self.0.count_ones() as usize
    }

    /// Whether the set is empty.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }
}

/// What a participant offers and expects at the interface.
#[derive(Debug, Clone, PartialEq)]
pub struct Declaration {
    /// Number of interface vertices this participant defines, or `None` if it adopts its
    /// partner's (the granular side takes the beam's samples).
    pub vertices: Option<usize>,
    /// Fields it can [`Participant::write`].
    pub provides: FieldSet,
    /// Fields it must [`Participant::read`] before each step.
    pub needs: FieldSet,
    /// Names of the scalar time series [`Participant::observe`] fills, in order (e.g.
    /// `"kinetic_energy"`, `"w_0.1"`). Units belong in the name's documentation.
    pub observables: Vec<String>,
}

/// The result of [`Participant::do_step`].
#[derive(Debug, Clone, PartialEq)]
pub enum StepOutcome {
    /// The step was taken; the participant is now at `t + dt`.
    Ok,
    /// The step was rejected and the state is unchanged (e.g. a step above a stability limit or
    /// an overlap too deep); a smaller step may succeed.
    Discard(String),
}

/// A failure of a participant; the run stops with this message.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticipantError {
    /// What went wrong and, where possible, what to do about it.
    pub message: String,
}

impl ParticipantError {
    /// An error with the given message.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
        }
    }
}

impl fmt::Display for ParticipantError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ParticipantError {}

/// A solver that the coordinator drives. See the module docs for the call order.
pub trait Participant {
    /// A short name for messages and file names: `"dem"` or `"fem"`.
    fn name(&self) -> &str;

    /// A hash of the sources this participant was built from (0: it does not say). The
    /// workspace's solvers return their crate's `SOURCE_ID`.
    fn source_id(&self) -> u64 {
        0
    }

    /// The interface this participant offers and expects.
    fn declare(&self) -> Declaration;

    /// Prepare to run with `vertices` interface vertices (the count agreed between the partners).
    fn initialize(&mut self, vertices: usize) -> Result<(), ParticipantError>;

    /// Take the values of a needed field for the coming step; `data.len()` is the vertex count.
    fn read(&mut self, field: Field, data: &[[f64; 2]]) -> Result<(), ParticipantError>;

    /// Advance from `t` to `t + dt`. On [`StepOutcome::Discard`] the state must be as before.
    fn do_step(&mut self, t: f64, dt: f64) -> Result<StepOutcome, ParticipantError>;

    /// Fill `out` (one entry per vertex) with a provided field at the current time.
    fn write(&self, field: Field, out: &mut [[f64; 2]]) -> Result<(), ParticipantError>;

    /// Fill `out` with the current values of the declared observables, in declaration order.
    fn observe(&self, out: &mut [f64]);

    /// The full state (including contact history or Newmark vectors), enough to restart
    /// bit-identically with [`Participant::restore_state`].
    fn save_state(&self) -> Vec<u8>;

    /// Return to a state produced by [`Participant::save_state`] of an identically set-up
    /// participant.
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ParticipantError>;

    /// Write frame number `index` for ParaView into the participant's output folder (if it has
    /// one; otherwise do nothing).
    fn write_frame(&mut self, index: u64) -> Result<(), ParticipantError>;

    /// Finish: flush output and write the participant's figures of merit as `<name>.json` in its
    /// output folder (if it has one).
    fn terminate(&mut self) -> Result<(), ParticipantError>;
}

/// A boxed participant is a participant, so drivers can hold any solver behind one type.
impl<P: Participant + ?Sized> Participant for Box<P> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn source_id(&self) -> u64 {
        (**self).source_id()
    }
    fn declare(&self) -> Declaration {
        (**self).declare()
    }
    fn initialize(&mut self, vertices: usize) -> Result<(), ParticipantError> {
        (**self).initialize(vertices)
    }
    fn read(&mut self, field: Field, data: &[[f64; 2]]) -> Result<(), ParticipantError> {
        (**self).read(field, data)
    }
    fn do_step(&mut self, t: f64, dt: f64) -> Result<StepOutcome, ParticipantError> {
        (**self).do_step(t, dt)
    }
    fn write(&self, field: Field, out: &mut [[f64; 2]]) -> Result<(), ParticipantError> {
        (**self).write(field, out)
    }
    fn observe(&self, out: &mut [f64]) {
        (**self).observe(out)
    }
    fn save_state(&self) -> Vec<u8> {
        (**self).save_state()
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ParticipantError> {
        (**self).restore_state(bytes)
    }
    fn write_frame(&mut self, index: u64) -> Result<(), ParticipantError> {
        (**self).write_frame(index)
    }
    fn terminate(&mut self) -> Result<(), ParticipantError> {
        (**self).terminate()
    }
}
