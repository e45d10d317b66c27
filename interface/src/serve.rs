//! The participant side of the protocol: turn one command into calls of a [`Participant`] and
//! fill the reply.
//!
//! Both transports call [`Server::handle`]: the in-process one with plain buffers, the iceoryx2 one
//! with the received sample and the loaned reply sample. The solver code therefore runs the very
//! same instructions in both modes.

use std::time::Instant;

use crate::contract::{Declaration, Field, FieldSet, Participant, StepOutcome};
use crate::wire::{
    ADOPT_VERTICES, Header, Kind, PROTOCOL_VERSION, as_pairs, as_pairs_mut, field_range,
};

/// The most interface vertices a participant accepts: a count from the wire is not trusted to
/// size its buffers (2^20 vertices are 16 MB a field, far past any scene).
pub const MAX_VERTICES: u64 = 1 << 20;

/// Serves the commands for one participant.
pub struct Server<P: Participant> {
    participant: P,
    declaration: Declaration,
    vertices: Option<usize>,
    terminated: bool,
    capabilities: u32,
    /// The states kept by `Mark`, per slot, for `Rollback`.
    marks: [Option<Vec<u8>>; crate::wire::MARK_SLOTS as usize],
}

impl<P: Participant> Server<P> {
    /// Serve `participant` over a transport that cannot route inputs (capabilities 0).
    pub fn new(participant: P) -> Self {
        Server::with_capabilities(participant, 0)
    }

    /// Serve `participant`, announcing the transport's `capabilities` (bits such as
    /// [`crate::wire::CAPABILITY_ROUTES`]) in the handshake reply.
    pub fn with_capabilities(participant: P, capabilities: u32) -> Self {
        let declaration = participant.declare();
        Server {
            participant,
            declaration,
            vertices: None,
            terminated: false,
            capabilities,
            marks: Default::default(),
        }
    }

    /// The capabilities announced in the handshake: the transport's, plus
    /// [`crate::wire::CAPABILITY_MARK`], which this server provides for every participant
    /// through [`Participant::save_state`] and [`Participant::restore_state`].
    pub fn capabilities(&self) -> u32 {
        self.capabilities | crate::wire::CAPABILITY_MARK
    }

    /// The participant being served.
    pub fn participant(&self) -> &P {
        &self.participant
    }

    /// Whether a `Terminate` command has been handled.
    pub fn terminated(&self) -> bool {
        self.terminated
    }

    /// The reply header for `cmd`, with the payload length set, before the payload is written.
    ///
    /// The caller allocates (or loans) `reply.reply_len()` values and passes them to
    /// [`Server::handle`].
    pub fn reply_header(&self, cmd: &Header) -> Header {
        let mut reply = Header::new(Kind::Ok);
        reply.seq = cmd.seq;
        reply.t = cmd.t;
        reply.dt = cmd.dt;
        // Only a command this participant can answer sizes the reply: a hostile or broken one
        // (a vertex count it was not initialized with, a field it never provides) gets an empty
        // `Error` reply from `handle`, never a buffer of the size it announces.
        let fits = self.vertices == Some(cmd.vertices as usize)
            && cmd.outputs & !self.declaration.provides.0 == 0;
        if matches!(cmd.kind(), Some(Kind::Advance | Kind::Sample)) && fits {
            reply.outputs = cmd.outputs;
            reply.vertices = cmd.vertices;
            reply.observables = self.declaration.observables.len() as u32;
        }
        reply
    }

    /// Handle `cmd` with payload `input`, writing into `reply` (from [`Server::reply_header`])
    /// and `output` (of length `reply.reply_len()`).
    pub fn handle(&mut self, cmd: &Header, input: &[f64], reply: &mut Header, output: &mut [f64]) {
        let start = Instant::now();
        let result = self.dispatch(cmd, input, reply, output);
        reply.compute_ns = start.elapsed().as_nanos() as u64;
        match result {
            Ok(None) => {}
            Ok(Some(reason)) => {
                reply.kind = Kind::Discard as u32;
                reply.set_text(&reason);
            }
            Err(message) => {
                reply.kind = Kind::Error as u32;
                // The coordinator names the participant; the message is the solver's own.
                reply.set_text(&message);
            }
        }
    }

    /// `Ok(None)`: done; `Ok(Some(reason))`: discarded; `Err(message)`: failed.
    fn dispatch(
        &mut self,
        cmd: &Header,
        input: &[f64],
        reply: &mut Header,
        output: &mut [f64],
    ) -> Result<Option<String>, String> {
        if cmd.protocol != PROTOCOL_VERSION {
            return Err(format!(
                "protocol mismatch: the coordinator speaks version {}, this participant version \
                 {PROTOCOL_VERSION}; rebuild both from the same source",
                cmd.protocol
            ));
        }
        if input.len() != cmd.command_len() {
            return Err(format!(
                "command payload holds {} values, its header announces {}",
                input.len(),
                cmd.command_len()
            ));
        }
        if output.len() != reply.reply_len() {
            return Err(format!(
                "reply buffer holds {} values, {} are needed",
                output.len(),
                reply.reply_len()
            ));
        }
        let kind = cmd
            .kind()
            .ok_or_else(|| format!("unknown command kind {}", cmd.kind))?;
        if cmd.route_count != 0 {
            // The transport completes routed commands before they get here
            // (`crate::route::complete`); one that did not cannot route.
            return Err(
                "the command routes inputs from the partner, which this transport \
                        cannot do"
                    .into(),
            );
        }
        let p = &mut self.participant;
        match kind {
            Kind::Handshake => {
                let d = &self.declaration;
                reply.vertices = d.vertices.map_or(ADOPT_VERTICES, |n| n as u32);
                reply.inputs = d.needs.0;
                reply.outputs = d.provides.0;
                reply.observables = d.observables.len() as u32;
                reply.arg = u64::from(PROTOCOL_VERSION);
                reply.capabilities = self.capabilities | crate::wire::CAPABILITY_MARK;
                reply.source_id = p.source_id();
                let mut text = p.name().to_string();
                for name in &d.observables {
                    text.push('\n');
                    text.push_str(name);
                }
                if text.len() > crate::wire::TEXT_CAPACITY {
                    return Err("observable names exceed the handshake's text capacity".into());
                }
                reply.set_text(&text);
                Ok(None)
            }
            Kind::Initialize => {
                if cmd.arg > MAX_VERTICES {
                    return Err(format!(
                        "asked to initialize with {} interface vertices, more than the {} a \
                         participant accepts",
                        cmd.arg, MAX_VERTICES
                    ));
                }
                let n = cmd.arg as usize;
                if let Some(own) = self.declaration.vertices
                    && own != n
                {
                    return Err(format!(
                        "asked to initialize with {n} interface vertices, but it defines {own}"
                    ));
                }
                p.initialize(n).map_err(|e| e.message)?;
                self.vertices = Some(n);
                Ok(None)
            }
            Kind::Advance | Kind::Sample => {
                let n = self.vertices.ok_or("stepped before it was initialized")?;
                if cmd.vertices as usize != n {
                    return Err(format!(
                        "message for {} interface vertices, initialized with {n}",
                        cmd.vertices
                    ));
                }
                let inputs = cmd.input_fields();
                check_subset(inputs, self.declaration.needs, "needs")?;
                check_subset(cmd.output_fields(), self.declaration.provides, "provides")?;
                for field in inputs.iter() {
                    let range = field_range(inputs, field, n).expect("field is in the set");
                    p.read(field, as_pairs(&input[range]))
                        .map_err(|e| e.message)?;
                }
                if kind == Kind::Advance {
                    match p.do_step(cmd.t, cmd.dt).map_err(|e| e.message)? {
                        StepOutcome::Ok => {}
                        StepOutcome::Discard(reason) => return Ok(Some(reason)),
                    }
                }
                let outputs = cmd.output_fields();
                let fields_len = outputs.len() * 2 * n;
                let (fields, observables) = output.split_at_mut(fields_len);
                for field in outputs.iter() {
                    let range = field_range(outputs, field, n).expect("field is in the set");
                    p.write(field, as_pairs_mut(&mut fields[range]))
                        .map_err(|e| e.message)?;
                }
                p.observe(observables);
                Ok(None)
            }
            Kind::Save => {
                let path = cmd.text();
                std::fs::write(&path, p.save_state())
                    .map_err(|e| format!("cannot write state to {path}: {e}"))?;
                Ok(None)
            }
            Kind::Restore => {
                let path = cmd.text();
                let bytes = std::fs::read(&path)
                    .map_err(|e| format!("cannot read state from {path}: {e}"))?;
                p.restore_state(&bytes).map_err(|e| e.message)?;
                Ok(None)
            }
            Kind::Mark | Kind::Rollback => {
                let slot = usize::try_from(cmd.arg)
                    .ok()
                    .filter(|&s| s < self.marks.len())
                    .ok_or_else(|| {
                        format!(
                            "mark slot {} does not exist (0 to {})",
                            cmd.arg,
                            self.marks.len() - 1
                        )
                    })?;
                if kind == Kind::Mark {
                    self.marks[slot] = Some(p.save_state());
                } else {
                    let state = self.marks[slot].as_ref().ok_or_else(|| {
                        format!("asked to roll back to slot {slot}, never marked")
                    })?;
                    p.restore_state(state).map_err(|e| e.message)?;
                }
                Ok(None)
            }
            Kind::Frame => {
                p.write_frame(cmd.arg).map_err(|e| e.message)?;
                Ok(None)
            }
            Kind::Terminate => {
                self.terminated = true;
                p.terminate().map_err(|e| e.message)?;
                Ok(None)
            }
            Kind::Connect => Err(
                "asked to connect to a partner, which only the shared-memory transport can".into(),
            ),
            Kind::Ok | Kind::Discard | Kind::Error => {
                Err(format!("received a reply kind ({kind:?}) as a command"))
            }
        }
    }
}

fn check_subset(asked: FieldSet, allowed: FieldSet, verb: &str) -> Result<(), String> {
    if let Some(f) = asked.iter().find(|f| !allowed.contains(*f)) {
        return Err(format!(
            "the coordinator used field `{f}`, which this participant never {verb}"
        ));
    }
    let unknown = asked.0 & !FieldSet::of(&Field::ALL).0;
    if unknown != 0 {
        return Err(format!(
            "the coordinator used field bits {unknown:#x}, which name no field"
        ));
    }
    Ok(())
}

/// Field helper for callers: the pairs of `field` inside a reply payload.
pub fn reply_field<'a>(reply: &Header, data: &'a [f64], field: Field) -> Option<&'a [[f64; 2]]> {
    field_range(reply.output_fields(), field, reply.vertices as usize).map(|r| as_pairs(&data[r]))
}

/// The observables inside a reply payload.
pub fn reply_observables<'a>(reply: &Header, data: &'a [f64]) -> &'a [f64] {
    let n = reply.output_fields().len() * 2 * reply.vertices as usize;
    &data[n.min(data.len())..]
}
