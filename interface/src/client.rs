//! The coordinator side of the protocol: a typed handle on one participant over any [`Link`].

use std::fmt;
use std::time::{Duration, Instant};

use crate::Participant;
use crate::contract::{Declaration, Field, FieldSet};
use crate::serve::{Server, reply_field, reply_observables};
use crate::wire::{ADOPT_VERTICES, Header, Kind, PROTOCOL_VERSION, Route, field_range, latency_ns};

/// Why a link to a participant failed.
#[derive(Debug, Clone, PartialEq)]
pub enum LinkError {
    /// The participant's process ended (exited or was killed).
    Died {
        /// How it ended, e.g. `killed by signal 9`.
        status: String,
    },
    /// The participant did not answer in time.
    Timeout {
        /// What was awaited.
        waiting_for: String,
        /// How long.
        after: Duration,
    },
    /// The run was interrupted (Ctrl-C).
    Interrupted,
    /// The coordinator's process is gone (seen from a participant).
    CoordinatorGone,
    /// The transport itself failed.
    Transport(String),
}

impl fmt::Display for LinkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LinkError::Died { status } => write!(f, "its process died ({status})"),
            LinkError::Timeout { waiting_for, after } => {
                write!(f, "no answer to {waiting_for} within {after:?}")
            }
            LinkError::Interrupted => {
                f.write_str("run interrupted (Ctrl-C); all participants stopped")
            }
            LinkError::CoordinatorGone => f.write_str("the coordinator process is gone; stopping"),
            LinkError::Transport(m) => write!(f, "transport failure: {m}"),
        }
    }
}

/// One direction-pair channel to a participant: send a command, then receive its reply.
pub trait Link {
    /// Send a command with its payload.
    fn send(&mut self, header: &Header, data: &[f64]) -> Result<(), LinkError>;
    /// Wait for the reply to the last command and copy it into `header` and `data`.
    fn receive(&mut self, header: &mut Header, data: &mut Vec<f64>) -> Result<(), LinkError>;
    /// As `receive`, for a reply nobody waits on the caller for (each participant already
    /// holds its next command): the wait may end a while after the reply came, so the caller
    /// does not compete for a core with the participant taking the same reply as its input.
    fn receive_late(&mut self, header: &mut Header, data: &mut Vec<f64>) -> Result<(), LinkError> {
        self.receive(header, data)
    }
}

/// The in-process transport of the monolithic mode: the command is handled at once by a
/// [`Server`] owning the participant, exactly as the participant process would handle it.
pub struct LocalLink<P: Participant> {
    server: Server<P>,
    reply: Header,
    reply_data: Vec<f64>,
}

impl<P: Participant> LocalLink<P> {
    /// A link owning `participant`.
    pub fn new(participant: P) -> Self {
        LocalLink {
            server: Server::new(participant),
            reply: Header::default(),
            reply_data: Vec::new(),
        }
    }

    /// The participant behind the link.
    pub fn participant(&self) -> &P {
        self.server.participant()
    }
}

impl<P: Participant> Link for LocalLink<P> {
    fn send(&mut self, header: &Header, data: &[f64]) -> Result<(), LinkError> {
        self.reply = self.server.reply_header(header);
        self.reply_data.clear();
        self.reply_data.resize(self.reply.reply_len(), 0.0);
        self.server
            .handle(header, data, &mut self.reply, &mut self.reply_data);
        Ok(())
    }

    fn receive(&mut self, header: &mut Header, data: &mut Vec<f64>) -> Result<(), LinkError> {
        *header = self.reply;
        std::mem::swap(data, &mut self.reply_data);
        Ok(())
    }
}

/// A call to a participant that did not succeed.
#[derive(Debug, Clone, PartialEq)]
pub enum CallError {
    /// The link failed (the participant died, timed out, or the run was interrupted).
    Link {
        /// The participant.
        who: String,
        /// What happened.
        error: LinkError,
    },
    /// The participant reported an error.
    Failed {
        /// The participant.
        who: String,
        /// Its message.
        message: String,
    },
    /// The participant discarded a step; its state is unchanged.
    Discarded {
        /// The participant.
        who: String,
        /// Its reason.
        reason: String,
    },
    /// The reply does not fit the command (version, sequence or size mismatch).
    Protocol {
        /// The participant.
        who: String,
        /// What does not fit.
        message: String,
    },
}

impl CallError {
    /// The participant the error is about.
    pub fn who(&self) -> &str {
        match self {
            CallError::Link { who, .. }
            | CallError::Failed { who, .. }
            | CallError::Discarded { who, .. }
            | CallError::Protocol { who, .. } => who,
        }
    }
}

impl fmt::Display for CallError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CallError::Link { who, error } => write!(f, "participant `{who}`: {error}"),
            CallError::Failed { who, message } => {
                write!(f, "participant `{who}` failed: {message}")
            }
            CallError::Discarded { who, reason } => {
                write!(f, "participant `{who}` discarded the step: {reason}")
            }
            CallError::Protocol { who, message } => {
                write!(f, "participant `{who}`: protocol error: {message}")
            }
        }
    }
}

impl std::error::Error for CallError {}

/// What a participant told in the handshake.
#[derive(Debug, Clone, PartialEq)]
pub struct Handshake {
    /// Its name.
    pub name: String,
    /// Its declaration.
    pub declaration: Declaration,
    /// The hash of the sources it was built from, if it says.
    pub source_id: Option<u64>,
    /// What its transport can do ([`crate::wire::CAPABILITY_ROUTES`]).
    pub capabilities: u32,
}

impl Handshake {
    /// Whether it takes inputs routed from its partner's replies.
    pub fn routes(&self) -> bool {
        self.capabilities & crate::wire::CAPABILITY_ROUTES != 0
    }

    /// Whether the participant keeps a marked state and rolls back to it
    /// ([`crate::wire::CAPABILITY_MARK`]).
    pub fn marks(&self) -> bool {
        self.capabilities & crate::wire::CAPABILITY_MARK != 0
    }
}

/// A typed handle on one participant.
pub struct Client<L: Link> {
    label: String,
    link: L,
    seq: u64,
    vertices: usize,
    command_data: Vec<f64>,
    reply: Header,
    reply_data: Vec<f64>,
    /// Commands sent and not yet answered, oldest first (a coupler may send the next command
    /// before the reply to the last one is in).
    pending: std::collections::VecDeque<Pending>,
    times: ClientTimes,
    /// The observables the handshake declared (every `Ok` step reply carries that many).
    observables_declared: Option<u32>,
}

/// A command waiting for its reply.
#[derive(Debug, Clone, Copy)]
struct Pending {
    seq: u64,
    kind: Option<Kind>,
    /// What the command asked for: an `Ok` reply must carry exactly this.
    outputs: u32,
    vertices: u32,
    sent_at: Instant,
}

/// Where the time of the calls to one participant went, summed over the calls.
///
/// `compute` and `idle` are the participant's own account of its time; `round_trip` is the
/// coordinator's (it includes, with direct routing, the time a reply waited to be collected);
/// the two latencies say how long the messages took to arrive.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ClientTimes {
    /// Time the participant reported computing.
    pub compute: Duration,
    /// Time between sending a command and holding its reply, seen by the coordinator.
    pub round_trip: Duration,
    /// Time the commands took to reach the participant (zero in process).
    pub command_latency: Duration,
    /// Time the replies took to reach the coordinator (zero in process).
    pub reply_latency: Duration,
    /// Time the participant waited for inputs routed from its partner (part of the round trip
    /// that is the partner's work, not the coupling's cost).
    pub input_wait: Duration,
    /// Time the participant was idle between commands, waiting for the next command or for its
    /// routed inputs (it measures this itself: with commands sent ahead and replies collected
    /// late, the round trip says little about it).
    pub idle: Duration,
    /// Number of commands sent.
    pub exchanges: u64,
}

impl<L: Link> Client<L> {
    /// A handle on the participant behind `link`, called `label` in messages until the
    /// handshake tells its own name.
    pub fn new(label: impl Into<String>, link: L) -> Self {
        Client {
            label: label.into(),
            link,
            seq: 0,
            vertices: 0,
            command_data: Vec::new(),
            reply: Header::default(),
            reply_data: Vec::new(),
            pending: std::collections::VecDeque::new(),
            times: ClientTimes::default(),
            observables_declared: None,
        }
    }

    /// Where the time of the calls so far went.
    pub fn times(&self) -> ClientTimes {
        self.times
    }

    /// The participant's name.
    pub fn label(&self) -> &str {
        &self.label
    }

    /// The link (to reach transport-specific state such as the child process).
    pub fn link_mut(&mut self) -> &mut L {
        &mut self.link
    }

    fn link_error(&self, error: LinkError) -> CallError {
        CallError::Link {
            who: self.label.clone(),
            error,
        }
    }

    fn protocol_error(&self, message: String) -> CallError {
        CallError::Protocol {
            who: self.label.clone(),
            message,
        }
    }

    fn send_command(&mut self, mut header: Header) -> Result<(), CallError> {
        self.seq += 1;
        header.seq = self.seq;
        header.protocol = PROTOCOL_VERSION;
        self.pending.push_back(Pending {
            seq: self.seq,
            kind: header.kind(),
            outputs: header.outputs,
            vertices: header.vertices,
            sent_at: Instant::now(),
        });
        self.times.exchanges += 1;
        self.link
            .send(&header, &self.command_data)
            .map_err(|e| self.link_error(e))
    }

    fn finish_command(&mut self, late: bool) -> Result<(), CallError> {
        let Some(sent) = self.pending.pop_front() else {
            return Err(self.protocol_error("waited for a reply without a command".into()));
        };
        let mut reply = std::mem::take(&mut self.reply);
        let mut data = std::mem::take(&mut self.reply_data);
        let received = if late {
            self.link.receive_late(&mut reply, &mut data)
        } else {
            self.link.receive(&mut reply, &mut data)
        };
        self.reply = reply;
        self.reply_data = data;
        received.map_err(|e| self.link_error(e))?;
        let t = &mut self.times;
        t.reply_latency += Duration::from_nanos(latency_ns(self.reply.sent_ns));
        t.command_latency += Duration::from_nanos(self.reply.command_latency_ns);
        t.input_wait += Duration::from_nanos(self.reply.input_wait_ns);
        t.idle += Duration::from_nanos(self.reply.idle_ns);
        t.round_trip += sent.sent_at.elapsed();
        t.compute += Duration::from_nanos(self.reply.compute_ns);
        if self.reply.protocol != PROTOCOL_VERSION {
            return Err(self.protocol_error(format!(
                "it speaks protocol version {}, the coordinator {PROTOCOL_VERSION}",
                self.reply.protocol
            )));
        }
        if self.reply.seq != sent.seq {
            return Err(self.protocol_error(format!(
                "reply to command {} while waiting for {}",
                self.reply.seq, sent.seq
            )));
        }
        // Only stepping and sampling replies carry a payload; a handshake reply reuses the
        // header's field counts for the declaration.
        let carries_payload = matches!(sent.kind, Some(Kind::Advance | Kind::Sample));
        let expected = if carries_payload {
            self.reply.reply_len()
        } else {
            0
        };
        if self.reply_data.len() != expected {
            return Err(self.protocol_error(format!(
                "reply payload of {} values, its header announces {}",
                self.reply_data.len(),
                expected
            )));
        }
        let declared = self.observables_declared;
        match self.reply.kind() {
            Some(Kind::Ok)
                if carries_payload
                    && (self.reply.outputs != sent.outputs
                        || self.reply.vertices != sent.vertices
                        || declared.is_some_and(|d| d != self.reply.observables)) =>
            {
                Err(self.protocol_error(format!(
                    "reply carries fields {:#x} for {} vertices and {} observables, the command \
                     asked for fields {:#x} for {} vertices and the handshake declared {}",
                    self.reply.outputs,
                    self.reply.vertices,
                    self.reply.observables,
                    sent.outputs,
                    sent.vertices,
                    declared.map_or_else(|| "none".into(), |d| d.to_string())
                )))
            }
            Some(Kind::Ok) => Ok(()),
            Some(Kind::Discard) => Err(CallError::Discarded {
                who: self.label.clone(),
                reason: self.reply.text(),
            }),
            Some(Kind::Error) => Err(CallError::Failed {
                who: self.label.clone(),
                message: self.reply.text(),
            }),
            _ => Err(self.protocol_error(format!("unexpected reply kind {}", self.reply.kind))),
        }
    }

    fn call(&mut self, header: Header) -> Result<(), CallError> {
        self.command_data.clear();
        self.send_command(header)?;
        self.finish_command(false)
    }

    /// Ask for the participant's declaration; checks the protocol version.
    pub fn handshake(&mut self) -> Result<Handshake, CallError> {
        self.call(Header::new(Kind::Handshake))?;
        let r = &self.reply;
        if r.arg != u64::from(PROTOCOL_VERSION) {
            return Err(self.protocol_error(format!(
                "participant speaks protocol version {}, the coordinator {PROTOCOL_VERSION}",
                r.arg
            )));
        }
        let text = r.text();
        let mut lines = text.split('\n');
        let name = lines.next().unwrap_or_default().to_string();
        // The name is how every later message names the participant.
        if name.trim().is_empty() || name.chars().any(char::is_control) {
            return Err(self.protocol_error(format!(
                "handshake names no participant (first line of its text: {name:?})"
            )));
        }
        let observables: Vec<String> = lines.map(str::to_string).collect();
        if observables.len() != r.observables as usize {
            return Err(self.protocol_error(format!(
                "handshake names {} observables but announces {}",
                observables.len(),
                r.observables
            )));
        }
        let declaration = Declaration {
            vertices: (r.vertices != ADOPT_VERTICES).then_some(r.vertices as usize),
            provides: FieldSet(r.outputs),
            needs: FieldSet(r.inputs),
            observables,
        };
        self.label = name.clone();
        self.observables_declared = Some(r.observables);
        Ok(Handshake {
            name,
            declaration,
            source_id: (r.source_id != 0).then_some(r.source_id),
            capabilities: r.capabilities,
        })
    }

    /// Initialize with `vertices` interface vertices.
    pub fn initialize(&mut self, vertices: usize) -> Result<(), CallError> {
        let mut h = Header::new(Kind::Initialize);
        h.arg = vertices as u64;
        self.vertices = vertices;
        self.call(h)
    }

    /// Send the fields in `inputs`, and ask for a step of `dt` from `t` (if `step`) and for the
    /// `outputs`. Collect the reply with [`Client::finish`]; in between, the participant computes
    /// while the caller may drive another one.
    pub fn start(
        &mut self,
        step: bool,
        t: f64,
        dt: f64,
        inputs: &[(Field, &[[f64; 2]])],
        outputs: FieldSet,
    ) -> Result<(), CallError> {
        self.start_routed(step, t, dt, inputs, &[], outputs)
    }

    /// [`Client::start`] with further inputs that the participant's transport takes from the
    /// partner's replies as `routes` say (after [`Client::connect`]).
    pub fn start_routed(
        &mut self,
        step: bool,
        t: f64,
        dt: f64,
        inputs: &[(Field, &[[f64; 2]])],
        routes: &[Route],
        outputs: FieldSet,
    ) -> Result<(), CallError> {
        let set = FieldSet::of(&inputs.iter().map(|(f, _)| *f).collect::<Vec<_>>());
        let n = self.vertices;
        self.command_data.clear();
        self.command_data.resize(set.len() * 2 * n, 0.0);
        for (field, values) in inputs {
            if values.len() != n {
                return Err(self.protocol_error(format!(
                    "field `{field}` has {} values for {n} interface vertices",
                    values.len()
                )));
            }
            let range = field_range(set, *field, n).expect("field is in the set");
            for (dst, src) in self.command_data[range]
                .chunks_exact_mut(2)
                .zip(values.iter())
            {
                dst.copy_from_slice(src);
            }
        }
        let mut h = Header::new(if step { Kind::Advance } else { Kind::Sample });
        h.t = t;
        h.dt = dt;
        h.inputs = set.0;
        h.outputs = outputs.0;
        h.vertices = n as u32;
        crate::route::set_routes(&mut h, routes).map_err(|m| self.protocol_error(m))?;
        self.send_command(h)
    }

    /// Have the participant's transport subscribe to the replies of the participant `partner`,
    /// so later commands can route inputs from them.
    pub fn connect(&mut self, partner: &str) -> Result<(), CallError> {
        let mut h = Header::new(Kind::Connect);
        h.set_text(partner);
        self.call(h)
    }

    /// The sequence number of the last command sent (what a partner's [`Route`] names).
    pub fn last_seq(&self) -> u64 {
        self.seq
    }

    /// Wait for the reply to the oldest unanswered [`Client::start`] (replies come in the
    /// order of the commands).
    pub fn finish(&mut self) -> Result<(), CallError> {
        self.finish_command(false)
    }

    /// As [`Client::finish`], when nothing waits on the caller meanwhile (see
    /// [`Link::receive_late`]).
    pub fn finish_late(&mut self) -> Result<(), CallError> {
        self.finish_command(true)
    }

    /// A field of the last reply.
    pub fn field(&self, field: Field) -> Option<&[[f64; 2]]> {
        reply_field(&self.reply, &self.reply_data, field)
    }

    /// The observables of the last reply.
    pub fn observables(&self) -> &[f64] {
        reply_observables(&self.reply, &self.reply_data)
    }

    /// Save the full state to `path` (written by the participant).
    pub fn save(&mut self, path: &std::path::Path) -> Result<(), CallError> {
        let h = self.path_command(Kind::Save, path)?;
        self.call(h)
    }

    /// A command naming `path`, which must fit the header's text whole (a truncated path would
    /// name another file).
    fn path_command(&self, kind: Kind, path: &std::path::Path) -> Result<Header, CallError> {
        let text = path.display().to_string();
        if text.len() > crate::wire::TEXT_CAPACITY {
            return Err(self.protocol_error(format!(
                "the path {text} is longer than the {} bytes a command can carry",
                crate::wire::TEXT_CAPACITY
            )));
        }
        let mut h = Header::new(kind);
        h.set_text(&text);
        Ok(h)
    }

    /// Restore the full state from `path`.
    pub fn restore(&mut self, path: &std::path::Path) -> Result<(), CallError> {
        let h = self.path_command(Kind::Restore, path)?;
        self.call(h)
    }

    /// Have the participant keep its full state in memory in `slot` (see [`Kind::Mark`]).
    pub fn mark(&mut self, slot: u64) -> Result<(), CallError> {
        let mut h = Header::new(Kind::Mark);
        h.arg = slot;
        self.call(h)
    }

    /// Return the participant to the state it marked in `slot` (see [`Kind::Rollback`]).
    pub fn rollback(&mut self, slot: u64) -> Result<(), CallError> {
        let mut h = Header::new(Kind::Rollback);
        h.arg = slot;
        self.call(h)
    }

    /// Write ParaView frame `index`.
    pub fn frame(&mut self, index: u64) -> Result<(), CallError> {
        let mut h = Header::new(Kind::Frame);
        h.arg = index;
        self.call(h)
    }

    /// Finish the participant.
    pub fn terminate(&mut self) -> Result<(), CallError> {
        self.call(Header::new(Kind::Terminate))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dummy::DummyBeam;

    #[test]
    fn a_path_too_long_for_a_command_is_refused_not_truncated() {
        let mut c = Client::new("beam", LocalLink::new(DummyBeam::new(1.0, 1.0, 1.0, 2)));
        let long = std::path::PathBuf::from("/tmp").join("d".repeat(crate::wire::TEXT_CAPACITY));
        match c.save(&long) {
            Err(CallError::Protocol { message, .. }) => assert!(message.contains("longer than")),
            other => panic!("expected a protocol error, got {other:?}"),
        }
        assert_eq!(c.times().exchanges, 0, "nothing was sent");
    }
}
