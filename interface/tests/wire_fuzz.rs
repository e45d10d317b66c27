//! Fuzz of what a participant and the coordinator decode from a rogue partner: random and hostile
//! headers (unknown kinds, lengths past the payload, huge counts, unknown field bits, NaN times,
//! other protocol versions, too many routes, text lengths past the capacity) and payloads, fed
//! to the participant's dispatcher (`Server`), to the completion of routed commands from the
//! partner's replies (`route::complete`), and to the coordinator's reply checks (`Client` over a
//! link that answers with rogue replies). Each must give a clear error or a valid answer: never
//! a panic, a read past a payload, a buffer sized by a hostile count, or a hang.
//!
//! Quick run: 3 x 4000 cases in `cargo test -p interface --test wire_fuzz`. Long run:
//! `GLEB_WIRE_FUZZ_CASES=1000000 cargo test --release -p interface --test wire_fuzz -- --nocapture`
//! (cases per target; a seed other than the default with `GLEB_WIRE_FUZZ_SEED`).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use interface::dummy::{DummyBeam, DummyLayer};
use interface::route::{PartnerReplies, complete};
use interface::serve::Server;
use interface::wire::{Header, Kind, MAX_ROUTES, PROTOCOL_VERSION, Route};
use interface::{CallError, Client, Field, FieldSet, Link, LinkError, Participant};

/// SplitMix64: a reproducible stream of cases without a dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn pick<T: Copy>(&mut self, v: &[T]) -> T {
        v[self.below(v.len() as u64) as usize]
    }
    /// A `u32` a rogue would send: small, boundary, or anything.
    fn u32(&mut self, sane: u32) -> u32 {
        match self.below(6) {
            0 => sane,
            1 => sane.wrapping_add(1),
            2 => self.pick(&[0, 1, 2, 3, 31, 32, 255, u32::MAX, u32::MAX - 1, 1 << 31]),
            3 => self.below(64) as u32,
            _ => self.next() as u32,
        }
    }
    fn f64(&mut self) -> f64 {
        match self.below(5) {
            0 => self.pick(&[
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                -0.0,
                0.0,
                1e308,
                -1e308,
                1e-320,
                f64::MIN_POSITIVE,
            ]),
            1 => f64::from_bits(self.next()),
            _ => (self.next() as f64 / u64::MAX as f64 - 0.5) * 1e-3,
        }
    }
}

const KINDS: [u32; 16] = [
    0,
    1,
    2,
    3,
    4,
    5,
    6,
    7,
    8,
    9,
    10,
    99,
    100,
    101,
    102,
    u32::MAX,
];

/// A header as a rogue sends it: each field sane (`like`'s) or hostile.
fn rogue_header(rng: &mut Rng, like: &Header) -> Header {
    let mut h = *like;
    if rng.below(4) == 0 {
        h.protocol = rng.u32(PROTOCOL_VERSION);
    }
    if rng.below(3) == 0 {
        h.kind = rng.pick(&KINDS);
    }
    if rng.below(3) == 0 {
        h.inputs = rng.u32(like.inputs);
    }
    if rng.below(3) == 0 {
        h.outputs = rng.u32(like.outputs);
    }
    if rng.below(3) == 0 {
        h.vertices = rng.u32(like.vertices);
    }
    if rng.below(4) == 0 {
        h.observables = rng.u32(like.observables);
    }
    if rng.below(4) == 0 {
        h.arg = match rng.below(3) {
            0 => u64::MAX,
            1 => rng.below(16),
            _ => rng.next(),
        };
    }
    if rng.below(4) == 0 {
        h.t = rng.f64();
    }
    if rng.below(3) == 0 {
        h.dt = rng.f64();
    }
    if rng.below(5) == 0 {
        h.seq = rng.next();
    }
    if rng.below(4) == 0 {
        h.route_count = rng.u32(0);
        for r in &mut h.routes {
            *r = Route {
                input: rng.u32(16),
                source: rng.u32(16),
                extrapolate: rng.u32(0),
                reserved: rng.u32(0),
                seq: rng.below(8),
            };
        }
    }
    if rng.below(4) == 0 {
        h.text_len = rng.u32(8);
        for b in h.text.iter_mut().take(64) {
            *b = rng.next() as u8;
        }
    }
    h
}

/// A payload of the length the header announces, or of a wrong one.
fn rogue_payload(rng: &mut Rng, announced: usize) -> Vec<f64> {
    let len = match rng.below(6) {
        0 => 0,
        1 => announced.saturating_sub(1),
        2 => announced.saturating_add(1 + rng.below(4) as usize),
        _ => announced,
    }
    .min(1 << 16);
    (0..len).map(|_| rng.f64()).collect()
}

fn cases() -> u64 {
    std::env::var("GLEB_WIRE_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(4000)
}

fn seed() -> u64 {
    std::env::var("GLEB_WIRE_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(5)
}

/// A sane command of a random kind for a participant with `n` vertices that needs `needs` and
/// provides `provides`.
fn sane_command(rng: &mut Rng, n: u32, needs: FieldSet, provides: FieldSet) -> Header {
    let kind = rng.pick(&[
        Kind::Handshake,
        Kind::Initialize,
        Kind::Advance,
        Kind::Sample,
        Kind::Frame,
        Kind::Advance,
    ]);
    let mut h = Header::new(kind);
    h.vertices = n;
    h.inputs = needs.0;
    h.outputs = provides.0;
    h.arg = u64::from(n);
    h.dt = 1e-5;
    h
}

/// Feed rogue commands to the dispatcher of `participant`; returns (ok, refused) counts.
fn fuzz_server<P: Participant>(participant: P, rng: &mut Rng, cases: u64) -> (u64, u64) {
    let d = participant.declare();
    let n = d.vertices.unwrap_or(4) as u32;
    let mut server = Server::new(participant);
    let (mut ok, mut refused) = (0, 0);
    let scratch = std::env::temp_dir().join(format!("gleb-wire-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    for case in 0..cases {
        // Every so often start over from an initialized participant, so both the set-up
        // commands and the stepping ones meet hostile input in every state.
        if case % 64 == 0 {
            let mut init = Header::new(Kind::Initialize);
            init.arg = u64::from(n);
            let mut r = server.reply_header(&init);
            server.handle(&init, &[], &mut r, &mut []);
        }
        let sane = sane_command(rng, n, d.needs, d.provides);
        let mut cmd = rogue_header(rng, &sane);
        if cmd.kind == Kind::Save as u32 {
            // A save writes where the coordinator says (it is trusted to name a path in the
            // run's folder): here, in the fuzz's own folder, not wherever a random text points.
            cmd.set_text(&scratch.join("state").display().to_string());
        }
        let input = rogue_payload(rng, cmd.command_len());
        let start = Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let mut reply = server.reply_header(&cmd);
            // The transport sizes the reply as the server says; that must never be a size the
            // rogue chose.
            let len = reply.reply_len();
            let bound = 5 * 2 * n as usize + d.observables.len();
            assert!(len <= bound, "reply of {len} values for {cmd:?}");
            let mut output = vec![0.0; len];
            server.handle(&cmd, &input, &mut reply, &mut output);
            reply
        }));
        let reply =
            outcome.unwrap_or_else(|_| panic!("case {case}: the dispatcher panicked on {cmd:?}"));
        assert!(
            start.elapsed() < Duration::from_secs(1),
            "case {case}: slow"
        );
        assert_eq!(reply.seq, cmd.seq, "case {case}");
        match reply.kind() {
            Some(Kind::Ok) => ok += 1,
            Some(Kind::Error | Kind::Discard) => {
                assert!(
                    !reply.text().is_empty(),
                    "case {case}: a refusal without a reason"
                );
                refused += 1;
            }
            other => panic!("case {case}: reply kind {other:?}"),
        }
    }
    (ok, refused)
}

#[test]
fn the_dispatcher_answers_every_rogue_command_with_a_reply_or_a_reason() {
    let cases = cases();
    let mut rng = Rng(seed());
    let (a, b) = fuzz_server(DummyBeam::new(1.0, 1e4, 1.0, 5), &mut rng, cases / 2);
    let (c, e) = fuzz_server(
        DummyLayer::new(0.5, 1e5, -9.81, 4, 0.0),
        &mut rng,
        cases / 2,
    );
    eprintln!(
        "wire fuzz, dispatcher: {} cases, {} answered, {} refused with a reason, 0 panics",
        cases / 2 * 2,
        a + c,
        b + e
    );
    assert!(b + e > 0 && a + c > 0, "the fuzz reached only one outcome");
}

/// A reply of the partner as a rogue sends it (positions and velocities for `n` vertices).
fn rogue_partner_reply(rng: &mut Rng, seq: u64, n: u32) -> (Header, Vec<f64>) {
    let mut like = Header::new(Kind::Ok);
    like.seq = seq;
    like.outputs = FieldSet::of(&[Field::Position, Field::Velocity, Field::Force]).0;
    like.vertices = n;
    let h = rogue_header(rng, &like);
    let payload = rogue_payload(rng, h.reply_len());
    (h, payload)
}

#[test]
fn routed_commands_complete_or_name_what_is_missing_from_rogue_partner_replies() {
    let cases = cases();
    let mut rng = Rng(seed() ^ 0xabcd);
    let (mut ok, mut refused) = (0u64, 0u64);
    let mut full = Header::default();
    let (mut full_payload, mut scratch) = (Vec::new(), Vec::new());
    for case in 0..cases {
        let n = 1 + rng.below(6) as u32;
        let mut partner = PartnerReplies::default();
        for seq in 0..rng.below(8) {
            let (h, p) = rogue_partner_reply(&mut rng, seq, n);
            partner.push(&h, &p);
        }
        let mut like = Header::new(Kind::Advance);
        like.vertices = n;
        like.dt = 1e-5;
        like.route_count = 1 + rng.below(MAX_ROUTES as u64) as u32;
        like.routes[0] = Route {
            input: Field::WindowStart.bit(),
            source: Field::Position.bit(),
            extrapolate: 0,
            reserved: 0,
            seq: rng.below(8),
        };
        like.routes[1] = Route {
            input: Field::WindowEnd.bit(),
            source: Field::Position.bit(),
            extrapolate: 1,
            reserved: 0,
            seq: rng.below(8),
        };
        let cmd = rogue_header(&mut rng, &like);
        let payload = rogue_payload(&mut rng, cmd.command_len());
        let start = Instant::now();
        let done = catch_unwind(AssertUnwindSafe(|| {
            complete(
                &cmd,
                &payload,
                &partner,
                &mut full,
                &mut full_payload,
                &mut scratch,
            )
        }))
        .unwrap_or_else(|_| panic!("case {case}: completing {cmd:?} panicked"));
        assert!(
            start.elapsed() < Duration::from_secs(1),
            "case {case}: slow"
        );
        match done {
            Ok(()) => {
                ok += 1;
                assert_eq!(full.route_count, 0);
                assert_eq!(full_payload.len(), full.command_len(), "case {case}");
            }
            Err(why) => {
                assert!(!why.is_empty());
                refused += 1;
            }
        }
    }
    eprintln!(
        "wire fuzz, routed inputs: {cases} cases, {ok} completed, {refused} refused with a \
         reason, 0 panics"
    );
    assert!(ok > 0 && refused > 0, "the fuzz reached only one outcome");
}

/// A participant that answers every command with a rogue reply: mostly the reply a sane
/// participant would send, each field of it possibly hostile.
struct RogueLink {
    rng: Rng,
    sane: LocalLinkish,
    reply: (Header, Vec<f64>),
}

/// The sane answers, from a real dummy behind the dispatcher.
struct LocalLinkish(Server<DummyBeam>);

impl Link for RogueLink {
    fn send(&mut self, header: &Header, data: &[f64]) -> Result<(), LinkError> {
        let mut reply = self.sane.0.reply_header(header);
        let mut out = vec![0.0; reply.reply_len()];
        self.sane.0.handle(header, data, &mut reply, &mut out);
        if self.rng.below(3) == 0 {
            let h = rogue_header(&mut self.rng, &reply);
            let len = if self.rng.below(2) == 0 {
                h.reply_len()
            } else {
                out.len()
            };
            out = rogue_payload(&mut self.rng, len);
            reply = h;
        }
        if self.rng.below(50) == 0 {
            return Err(LinkError::Transport("rogue hung up".into()));
        }
        self.reply = (reply, out);
        Ok(())
    }

    fn receive(&mut self, header: &mut Header, data: &mut Vec<f64>) -> Result<(), LinkError> {
        *header = self.reply.0;
        data.clear();
        data.extend_from_slice(&self.reply.1);
        Ok(())
    }
}

#[test]
fn the_coordinator_refuses_rogue_replies_with_a_reason() {
    let cases = cases();
    let mut rng = Rng(seed() ^ 0x1234);
    let (mut ok, mut refused) = (0u64, 0u64);
    let mut case = 0;
    while case < cases {
        let link = RogueLink {
            rng: Rng(rng.next()),
            sane: LocalLinkish(Server::new(DummyBeam::new(1.0, 1e4, 1.0, 3))),
            reply: (Header::default(), Vec::new()),
        };
        let mut client = Client::new("beam", link);
        let forces = [[0.0, -1.0]; 3];
        let outputs = FieldSet::of(&[Field::Position, Field::Velocity]);
        // A session: handshake, initialize, steps; a refusal ends it, as it ends a run.
        let session = catch_unwind(AssertUnwindSafe(|| {
            let mut results: Vec<Result<(), CallError>> = Vec::new();
            results.push(client.handshake().map(|_| ()));
            if results[0].is_ok() {
                results.push(client.initialize(3));
            }
            for k in 0..20 {
                if results.iter().any(Result::is_err) {
                    break;
                }
                let step = client
                    .start(
                        true,
                        k as f64 * 1e-5,
                        1e-5,
                        &[(Field::Force, &forces[..])],
                        outputs,
                    )
                    .and_then(|()| client.finish());
                if step.is_ok() {
                    // What the coordinator reads of an accepted reply is in bounds.
                    let p = client.field(Field::Position).map_or(0, <[_]>::len);
                    let v = client.field(Field::Velocity).map_or(0, <[_]>::len);
                    assert!(p == 3 && v == 3, "an accepted reply without its fields");
                    let _ = client.observables().iter().sum::<f64>();
                }
                results.push(step);
            }
            results
        }))
        .unwrap_or_else(|_| panic!("session at case {case}: the client panicked"));
        for r in session {
            case += 1;
            match r {
                Ok(()) => ok += 1,
                Err(e) => {
                    // Named: the label, or the participant's name from its handshake.
                    assert!(!e.who().trim().is_empty(), "{e}");
                    assert!(e.to_string().contains(&format!("`{}`", e.who())), "{e}");
                    refused += 1;
                }
            }
        }
    }
    eprintln!(
        "wire fuzz, replies: {case} calls, {ok} accepted, {refused} refused with a reason, 0 \
         panics"
    );
    assert!(ok > 0 && refused > 0, "the fuzz reached only one outcome");
}
