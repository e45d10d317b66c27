//! Several MPI ranks: rank 0 serves the protocol through [`Leader`], which broadcasts every call
//! that touches LAMMPS before making it; the other ranks [`follow`] and make the same calls, so
//! LAMMPS's collective operations line up. Forces and energies are summed over the ranks once
//! per window inside the participant (`crate::mpi::sum`), so rank 0 hands over the whole
//! layer's.

use interface::snapshot;
use interface::{Declaration, Field, Participant, ParticipantError, StepOutcome};
use serde::{Deserialize, Serialize};

use crate::LammpsParticipant;

/// One call rank 0 makes, as broadcast to the others.
#[derive(Debug, Clone, Serialize, Deserialize)]
enum Op {
    Initialize(usize),
    Step {
        start: Vec<[f64; 2]>,
        end: Vec<[f64; 2]>,
        t: f64,
        dt: f64,
    },
    Observe,
    Restore(Vec<u8>),
    Frame(u64),
    Terminate,
    /// Rank 0 is done (after `Terminate` or a failure): the followers return.
    Exit,
}

fn send(op: &Op) {
    let mut bytes = snapshot::encode(op);
    crate::mpi::broadcast(&mut bytes);
}

/// Tell the followers that rank 0 is done.
pub fn release() {
    send(&Op::Exit);
}

/// Rank 0's participant: the calls that touch LAMMPS are broadcast first.
pub struct Leader {
    inner: LammpsParticipant,
    start: Option<Vec<[f64; 2]>>,
    end: Option<Vec<[f64; 2]>>,
}

impl Leader {
    /// Lead with `inner`.
    pub fn new(inner: LammpsParticipant) -> Self {
        Self {
            inner,
            start: None,
            end: None,
        }
    }
}

impl Participant for Leader {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn source_id(&self) -> u64 {
        self.inner.source_id()
    }
    fn declare(&self) -> Declaration {
        self.inner.declare()
    }
    fn initialize(&mut self, vertices: usize) -> Result<(), ParticipantError> {
        send(&Op::Initialize(vertices));
        self.inner.initialize(vertices)
    }
    fn read(&mut self, field: Field, data: &[[f64; 2]]) -> Result<(), ParticipantError> {
        self.inner.read(field, data)?;
        match field {
            Field::WindowStart => self.start = Some(data.to_vec()),
            Field::WindowEnd => self.end = Some(data.to_vec()),
            _ => {}
        }
        Ok(())
    }
    fn do_step(&mut self, t: f64, dt: f64) -> Result<StepOutcome, ParticipantError> {
        if let (Some(start), Some(end)) = (&self.start, &self.end) {
            send(&Op::Step {
                start: start.clone(),
                end: end.clone(),
                t,
                dt,
            });
        }
        self.inner.do_step(t, dt)
    }
    fn write(&self, field: Field, out: &mut [[f64; 2]]) -> Result<(), ParticipantError> {
        self.inner.write(field, out)
    }
    fn observe(&self, out: &mut [f64]) {
        send(&Op::Observe);
        self.inner.observe(out)
    }
    fn save_state(&self) -> Vec<u8> {
        self.inner.save_state()
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ParticipantError> {
        // Only a snapshot this participant accepts is replayed on every rank.
        self.inner.check_snapshot(bytes)?;
        send(&Op::Restore(bytes.to_vec()));
        self.inner.restore_state(bytes)
    }
    fn write_frame(&mut self, index: u64) -> Result<(), ParticipantError> {
        send(&Op::Frame(index));
        self.inner.write_frame(index)
    }
    fn terminate(&mut self) -> Result<(), ParticipantError> {
        send(&Op::Terminate);
        self.inner.terminate()
    }
}

/// A rank other than 0: make rank 0's calls until it is done. Returns the exit status.
pub fn follow(mut p: LammpsParticipant) -> u8 {
    loop {
        let mut bytes = Vec::new();
        crate::mpi::broadcast(&mut bytes);
        let op: Op = match snapshot::decode(&bytes) {
            Ok(op) => op,
            Err(e) => {
                eprintln!("lammps-dem follower: {e}");
                return 1;
            }
        };
        // A failure here is rank 0's too (the same call on the same data); it reports it.
        match op {
            Op::Initialize(n) => drop(p.initialize(n)),
            Op::Step { start, end, t, dt } => {
                let _ = p.read(Field::WindowStart, &start);
                let _ = p.read(Field::WindowEnd, &end);
                drop(p.do_step(t, dt));
            }
            Op::Observe => {
                let mut out = vec![0.0; p.declare().observables.len()];
                p.observe(&mut out);
            }
            Op::Restore(b) => drop(p.restore_state(&b)),
            Op::Frame(k) => drop(p.write_frame(k)),
            Op::Terminate => drop(p.terminate()),
            Op::Exit => return 0,
        }
    }
}
