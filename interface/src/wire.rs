//! The wire form of the contract: one fixed `#[repr(C)]` header plus a slice of `f64`.
//!
//! Every call of [`crate::Participant`] travels as a command (coordinator to participant) and comes
//! back as a reply. The header says what the payload holds; the payload is the interface fields in
//! [`Field`] order, one `[x, y]` pair per vertex, followed by the observables in a reply. The same
//! bytes are used in shared memory (zero-copy: written into and read from the loaned sample) and in
//! the in-process transport, so the two modes decode identical data.
//!
//! Both sides check the protocol version and the payload length against the header before they
//! touch the data: a mismatch is a clear error, not garbage.
//!
//! The layout is a public contract (`docs/protocol.md`, and `interface/include/gleb_wire.h` for
//! C, C++, Fortran and Python implementers): its size and every field offset are checked at
//! compile time below, and the iceoryx2 type name of the header is pinned ([`HEADER_TYPE_NAME`])
//! so that moving this module changes nothing on the wire. Changing the layout, the type name or
//! the meaning of a field is a protocol change: bump [`PROTOCOL_VERSION`] and the name's suffix.

use iceoryx2::prelude::ZeroCopySend;

use crate::contract::{Field, FieldSet};

/// Version of this wire protocol; both sides must agree (checked in the handshake).
pub const PROTOCOL_VERSION: u32 = 6;

/// The iceoryx2 type name of [`Header`] (the user header of every message service): a
/// participant in another language declares exactly this name, and the services of another
/// protocol version refuse it (`IncompatibleTypes`) before any message is exchanged.
pub const HEADER_TYPE_NAME: &str = "gleb.wire.Header.v6";

/// The iceoryx2 type name of the payload's element (a slice of `f64`).
pub const PAYLOAD_TYPE_NAME: &str = "f64";

/// Size of [`Header`] in bytes (alignment 8).
pub const HEADER_SIZE: usize = 2264;

/// Capability bit of a handshake reply ([`Header::capabilities`]): the participant's transport
/// accepts [`Kind::Connect`] and completes commands whose inputs are routed from the partner's
/// replies. Without it the coordinator sends every input itself.
pub const CAPABILITY_ROUTES: u32 = 1;

/// Capability bit of a handshake reply: the participant handles [`Kind::Mark`] and
/// [`Kind::Rollback`] (it keeps one full state in memory and returns to it on request), which
/// the implicit coupling scheme and step rejection need. Without it the coordinator refuses
/// those schemes for this participant before the first step.
pub const CAPABILITY_MARK: u32 = 2;

/// Slots a participant with [`CAPABILITY_MARK`] keeps marked states in: the coordinator's step
/// rejection marks the start of a coupling step in slot 1, the implicit scheme each iterated
/// (sub-)step in slot 0.
pub const MARK_SLOTS: u64 = 2;

/// Bytes of text a header can carry (reasons, file paths, observable names).
pub const TEXT_CAPACITY: usize = 2048;

/// Most inputs one command can take from its partner's replies ([`Header::routes`]).
pub const MAX_ROUTES: usize = 4;

/// Marker for "this participant adopts its partner's vertex count" in a handshake reply.
pub const ADOPT_VERTICES: u32 = u32::MAX;

/// What a message asks for or reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Kind {
    /// Command: report the declaration (reply text: name, then one observable per line).
    Handshake = 1,
    /// Command: initialize with `arg` interface vertices.
    Initialize = 2,
    /// Command: read the `inputs`, step from `t` by `dt`, write the `outputs` and observables.
    Advance = 3,
    /// Command: read the `inputs`, write the `outputs` and observables, without stepping.
    Sample = 4,
    /// Command: write the full state to the file named in the text.
    Save = 5,
    /// Command: restore the full state from the file named in the text.
    Restore = 6,
    /// Command: write ParaView frame number `arg`.
    Frame = 7,
    /// Command: finish and write figures; the participant process exits after replying.
    Terminate = 8,
    /// Command: subscribe to the replies of the partner named in the text, so later commands
    /// can route their inputs from them (coupled transport only).
    Connect = 9,
    /// Command: keep the full state in memory in slot `arg` (0 to [`MARK_SLOTS`] - 1; the
    /// participant's own copy, replacing any earlier mark in that slot), so that
    /// [`Kind::Rollback`] can return to it. Only sent to a participant announcing
    /// [`CAPABILITY_MARK`].
    Mark = 10,
    /// Command: return to the state marked in slot `arg`, bit for bit; the mark stays, so the
    /// same step can be retried any number of times.
    Rollback = 11,
    /// Reply: done.
    Ok = 100,
    /// Reply: the step was discarded (state unchanged); the text says why.
    Discard = 101,
    /// Reply: the participant failed; the text says why.
    Error = 102,
}

impl Kind {
    /// Decode a wire value.
    pub fn from_u32(v: u32) -> Option<Kind> {
        use Kind::*;
        Some(match v {
            1 => Handshake,
            2 => Initialize,
            3 => Advance,
            4 => Sample,
            5 => Save,
            6 => Restore,
            7 => Frame,
            8 => Terminate,
            9 => Connect,
            10 => Mark,
            11 => Rollback,
            100 => Ok,
            101 => Discard,
            102 => Error,
            _ => return None,
        })
    }
}

/// An input of a command that does not travel with it: the participant's transport takes it
/// from one of the partner's replies, which it receives directly (so the value crosses one
/// process boundary instead of two, and the coordinator is off the critical path).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
pub struct Route {
    /// The input field, as its bit in a [`FieldSet`] (`1 << field`, e.g. 16 for
    /// [`Field::Force`]); exactly one bit set.
    pub input: u32,
    /// The field of the partner's reply it is taken from, as its bit (exactly one bit set;
    /// [`Field::Position`]'s when `extrapolate` is 1).
    pub source: u32,
    /// 1: the input is the source position moved on by the command's `dt` at the partner's
    /// velocity in the same reply ([`crate::route::extrapolate`]); 0: a copy.
    pub extrapolate: u32,
    /// Keeps `seq` 8-byte aligned.
    pub reserved: u32,
    /// Sequence number of the partner's command whose reply holds the source.
    pub seq: u64,
}

/// The fixed part of every message.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("gleb.wire.Header.v6")]
#[repr(C)]
pub struct Header {
    /// [`PROTOCOL_VERSION`] of the sender.
    pub protocol: u32,
    /// A [`Kind`] as `u32`.
    pub kind: u32,
    /// Sequence number of the command; the reply repeats it.
    pub seq: u64,
    /// Start of the step, s.
    pub t: f64,
    /// Step size, s.
    pub dt: f64,
    /// Fields present in the payload of a command (or, in a handshake reply, the fields needed).
    pub inputs: u32,
    /// Fields requested by a command and present in its reply (in a handshake reply, provided).
    pub outputs: u32,
    /// Interface vertices per field in the payload.
    pub vertices: u32,
    /// Observables appended to a reply's payload.
    pub observables: u32,
    /// Frame index, vertex count for `Initialize`.
    pub arg: u64,
    /// Time the participant spent inside the call, ns (replies).
    pub compute_ns: u64,
    /// When the message was published, ns since the Unix epoch (0 in the in-process transport).
    /// Every process of the machine reads the same clock, so the receiver can tell how long the
    /// message took to reach it.
    pub sent_ns: u64,
    /// In a reply: how long the command took to reach the participant, ns (0 if unknown).
    pub command_latency_ns: u64,
    /// In a reply: how long the participant waited for inputs routed from its partner, ns.
    pub input_wait_ns: u64,
    /// In a reply: how long the participant was idle before it could compute this command,
    /// from its previous reply until the command and its routed inputs were in, ns (0 for its
    /// first command and in process).
    pub idle_ns: u64,
    /// In a handshake reply: the participant's source hash ([`crate::Participant::source_id`]).
    pub source_id: u64,
    /// Inputs of a command taken from the partner's replies (the first `route_count`).
    pub routes: [Route; MAX_ROUTES],
    /// Routes in use.
    pub route_count: u32,
    /// Bytes of `text` in use.
    pub text_len: u32,
    /// In a handshake reply: what the participant can do ([`CAPABILITY_ROUTES`]); 0 elsewhere.
    pub capabilities: u32,
    /// The run's secret, in every message of a coupled run (0 in process): the coordinator
    /// hands it to its participants at launch in the environment (`GLEB_RUN_SECRET`, not on
    /// the command line), and each side refuses a message without it, so a process outside
    /// the run cannot join or inject. Also keeps `text` 8-byte aligned.
    pub secret: u32,
    /// UTF-8 text: a reason, a path, or observable names.
    pub text: [u8; TEXT_CAPACITY],
}

impl Default for Header {
    fn default() -> Self {
        Header {
            protocol: PROTOCOL_VERSION,
            kind: 0,
            seq: 0,
            t: 0.0,
            dt: 0.0,
            inputs: 0,
            outputs: 0,
            vertices: 0,
            observables: 0,
            arg: 0,
            compute_ns: 0,
            sent_ns: 0,
            command_latency_ns: 0,
            input_wait_ns: 0,
            idle_ns: 0,
            source_id: 0,
            routes: [Route::default(); MAX_ROUTES],
            route_count: 0,
            text_len: 0,
            capabilities: 0,
            secret: 0,
            text: [0; TEXT_CAPACITY],
        }
    }
}

// The layout written in docs/protocol.md and include/gleb_wire.h, checked by the compiler.
const _: () = {
    use std::mem::{align_of, offset_of, size_of};
    assert!(size_of::<Route>() == 24 && align_of::<Route>() == 8);
    assert!(offset_of!(Route, input) == 0);
    assert!(offset_of!(Route, source) == 4);
    assert!(offset_of!(Route, extrapolate) == 8);
    assert!(offset_of!(Route, reserved) == 12);
    assert!(offset_of!(Route, seq) == 16);
    assert!(size_of::<Header>() == HEADER_SIZE && align_of::<Header>() == 8);
    assert!(offset_of!(Header, protocol) == 0);
    assert!(offset_of!(Header, kind) == 4);
    assert!(offset_of!(Header, seq) == 8);
    assert!(offset_of!(Header, t) == 16);
    assert!(offset_of!(Header, dt) == 24);
    assert!(offset_of!(Header, inputs) == 32);
    assert!(offset_of!(Header, outputs) == 36);
    assert!(offset_of!(Header, vertices) == 40);
    assert!(offset_of!(Header, observables) == 44);
    assert!(offset_of!(Header, arg) == 48);
    assert!(offset_of!(Header, compute_ns) == 56);
    assert!(offset_of!(Header, sent_ns) == 64);
    assert!(offset_of!(Header, command_latency_ns) == 72);
    assert!(offset_of!(Header, input_wait_ns) == 80);
    assert!(offset_of!(Header, idle_ns) == 88);
    assert!(offset_of!(Header, source_id) == 96);
    assert!(offset_of!(Header, routes) == 104);
    assert!(offset_of!(Header, route_count) == 200);
    assert!(offset_of!(Header, text_len) == 204);
    assert!(offset_of!(Header, capabilities) == 208);
    assert!(offset_of!(Header, secret) == 212);
    assert!(offset_of!(Header, text) == 216);
    assert!(TEXT_CAPACITY == 2048 && MAX_ROUTES == 4);
};

impl Header {
    /// A command or reply header of `kind`.
    pub fn new(kind: Kind) -> Self {
        Header {
            kind: kind as u32,
            ..Header::default()
        }
    }

    /// The message kind, if it is a known one.
    pub fn kind(&self) -> Option<Kind> {
        Kind::from_u32(self.kind)
    }

    /// Set the text, truncated to [`TEXT_CAPACITY`] at a character boundary.
    pub fn set_text(&mut self, s: &str) {
        let mut n = s.len().min(TEXT_CAPACITY);
        while !s.is_char_boundary(n) {
            n -= 1;
        }
        self.text[..n].copy_from_slice(&s.as_bytes()[..n]);
        self.text_len = n as u32;
    }

    /// The text (lossy if a sender wrote invalid UTF-8).
    pub fn text(&self) -> String {
        let n = (self.text_len as usize).min(TEXT_CAPACITY);
        String::from_utf8_lossy(&self.text[..n]).into_owned()
    }

    /// Fields carried in a command's payload.
    pub fn input_fields(&self) -> FieldSet {
        FieldSet(self.inputs)
    }

    /// The routes in use.
    pub fn routes(&self) -> &[Route] {
        &self.routes[..(self.route_count as usize).min(MAX_ROUTES)]
    }

    /// Fields requested by a command / carried in a reply.
    pub fn output_fields(&self) -> FieldSet {
        FieldSet(self.outputs)
    }

    /// Length in `f64` of a command's payload.
    pub fn command_len(&self) -> usize {
        match self.kind() {
            Some(Kind::Advance | Kind::Sample) => {
                FieldSet(self.inputs).len() * 2 * self.vertices as usize
            }
            _ => 0,
        }
    }

    /// Length in `f64` of a reply's payload.
    pub fn reply_len(&self) -> usize {
        FieldSet(self.outputs).len() * 2 * self.vertices as usize + self.observables as usize
    }
}

/// Now, in ns since the Unix epoch: the clock of [`Header::sent_ns`].
pub fn wall_clock_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// How long ago a message stamped `sent_ns` was published (0 for an unstamped one).
pub fn latency_ns(sent_ns: u64) -> u64 {
    if sent_ns == 0 {
        0
    } else {
        wall_clock_ns().saturating_sub(sent_ns)
    }
}

/// Where `field` lies in a payload holding `set` for `vertices` vertices, in `f64` units.
pub fn field_range(set: FieldSet, field: Field, vertices: usize) -> Option<std::ops::Range<usize>> {
    if !set.contains(field) {
        return None;
    }
    let before = set.iter().take_while(|f| *f != field).count();
    let start = before * 2 * vertices;
    Some(start..start + 2 * vertices)
}

/// View a flat `f64` slice as `[x, y]` pairs (its length must be even).
pub fn as_pairs(data: &[f64]) -> &[[f64; 2]] {
    let (pairs, rest) = data.as_chunks::<2>();
    debug_assert!(rest.is_empty());
    pairs
}

/// View a flat mutable `f64` slice as `[x, y]` pairs (its length must be even).
pub fn as_pairs_mut(data: &mut [f64]) -> &mut [[f64; 2]] {
    let (pairs, rest) = data.as_chunks_mut::<2>();
    debug_assert!(rest.is_empty());
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn field_ranges_follow_wire_order() {
        let set = FieldSet::of(&[Field::Force, Field::Position]);
        assert_eq!(field_range(set, Field::Position, 3), Some(0..6));
        assert_eq!(field_range(set, Field::Force, 3), Some(6..12));
        assert_eq!(field_range(set, Field::Velocity, 3), None);
    }

    #[test]
    fn text_is_truncated_at_a_char_boundary() {
        let mut h = Header::new(Kind::Error);
        let long = "é".repeat(TEXT_CAPACITY);
        h.set_text(&long);
        assert!(h.text_len as usize <= TEXT_CAPACITY);
        assert!(h.text().chars().all(|c| c == 'é'));
        h.set_text("short");
        assert_eq!(h.text(), "short");
    }

    #[test]
    fn kinds_round_trip() {
        for v in [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 100, 101, 102] {
            assert_eq!(Kind::from_u32(v).map(|k| k as u32), Some(v));
        }
        assert_eq!(Kind::from_u32(12), None);
    }
}
