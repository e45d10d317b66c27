//! Inputs routed from the partner: a command may name, instead of carrying a field, the
//! partner's reply it comes from ([`Route`]). The participant's transport keeps the partner's
//! recent replies ([`PartnerReplies`]) and completes the command before the solver sees it
//! ([`complete`]), so the solver receives exactly the values the coordinator would have sent.
//!
//! The arithmetic applied on the way ([`extrapolate`]) is this one function, called by the
//! coordinator when it sends a value itself and by the transport when it routes one: both modes
//! produce the same bits.

use std::collections::VecDeque;

use crate::contract::{Field, FieldSet};
use crate::wire::{Header, Kind, MAX_ROUTES, Route, as_pairs, field_range};

/// How many of the partner's replies are kept. A route names one of the partner's last two
/// stepping replies; the partner may have answered a frame and a save command since.
const KEPT: usize = 6;

/// `out = position + dt * velocity`, per vertex: the beam surface's motion over a coupling step
/// extrapolated from its last state (the DEM-first and parallel schemes).
pub fn extrapolate(position: &[[f64; 2]], velocity: &[[f64; 2]], dt: f64, out: &mut Vec<[f64; 2]>) {
    out.clear();
    out.extend(
        position
            .iter()
            .zip(velocity)
            .map(|(p, v)| [p[0] + dt * v[0], p[1] + dt * v[1]]),
    );
}

impl Route {
    /// The input `input` copied from field `source` of the partner's reply to command `seq`.
    pub fn copy(input: Field, source: Field, seq: u64) -> Route {
        Route {
            input: input.bit(),
            source: source.bit(),
            extrapolate: 0,
            reserved: 0,
            seq,
        }
    }

    /// The input `input` extrapolated over the command's `dt` from the position and velocity in
    /// the partner's reply to command `seq`.
    pub fn extrapolated(input: Field, seq: u64) -> Route {
        Route {
            input: input.bit(),
            source: Field::Position.bit(),
            extrapolate: 1,
            reserved: 0,
            seq,
        }
    }

    /// The routed input field, if the value names one.
    pub fn input_field(&self) -> Option<Field> {
        Field::from_bit(self.input)
    }
}

/// Add `routes` to a command header (at most [`MAX_ROUTES`]).
pub fn set_routes(header: &mut Header, routes: &[Route]) -> Result<(), String> {
    if routes.len() > MAX_ROUTES {
        return Err(format!(
            "{} routed inputs, a command carries at most {MAX_ROUTES}",
            routes.len()
        ));
    }
    header.routes[..routes.len()].copy_from_slice(routes);
    header.route_count = routes.len() as u32;
    Ok(())
}

/// One reply of the partner, as kept.
#[derive(Debug, Clone)]
struct Kept {
    header: Header,
    payload: Vec<f64>,
}

/// The partner's recent replies, newest last.
#[derive(Debug, Default)]
pub struct PartnerReplies {
    kept: VecDeque<Kept>,
    newest_seq: u64,
}

/// Whether the reply a route needs is at hand.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Lookup {
    /// It is kept.
    Ready,
    /// It has not arrived yet: receive more of the partner's replies.
    Pending,
    /// It can no longer be had (never kept, or a reply that failed); the text says why.
    Gone(String),
}

impl PartnerReplies {
    /// Keep a reply of the partner (replies arrive in command order).
    pub fn push(&mut self, header: &Header, payload: &[f64]) {
        self.newest_seq = self.newest_seq.max(header.seq);
        let mut kept = if self.kept.len() == KEPT {
            self.kept.pop_front().expect("full")
        } else {
            Kept {
                header: Header::default(),
                payload: Vec::new(),
            }
        };
        kept.header = *header;
        kept.payload.clear();
        kept.payload.extend_from_slice(payload);
        self.kept.push_back(kept);
    }

    fn find(&self, seq: u64) -> Option<&Kept> {
        self.kept.iter().rev().find(|k| k.header.seq == seq)
    }

    /// Whether the reply to command `seq` is at hand.
    pub fn lookup(&self, seq: u64) -> Lookup {
        match self.find(seq) {
            Some(k) if k.header.kind() == Some(Kind::Ok) => Lookup::Ready,
            Some(k) => Lookup::Gone(format!(
                "the partner's reply to command {seq} is a failure ({})",
                k.header.text()
            )),
            None if seq <= self.newest_seq => {
                Lookup::Gone(format!("the partner's reply to command {seq} was not kept"))
            }
            None => Lookup::Pending,
        }
    }

    /// The field `field` of the kept reply to `seq`.
    fn field(&self, seq: u64, field: Field) -> Result<&[[f64; 2]], String> {
        let k = self
            .find(seq)
            .ok_or_else(|| format!("the partner's reply to command {seq} is not at hand"))?;
        let n = k.header.vertices as usize;
        let range = field_range(k.header.output_fields(), field, n).ok_or_else(|| {
            format!("the partner's reply to command {seq} does not carry `{field}`")
        })?;
        k.payload
            .get(range)
            .map(as_pairs)
            .ok_or_else(|| format!("the partner's reply to command {seq} is short"))
    }
}

/// Complete the routed command `cmd` (payload `payload`) from `partner`: `full` becomes the
/// command as if the coordinator had sent every input itself (no routes, all inputs in the
/// payload `full_payload`, in field order). Every route's reply must be [`Lookup::Ready`].
pub fn complete(
    cmd: &Header,
    payload: &[f64],
    partner: &PartnerReplies,
    full: &mut Header,
    full_payload: &mut Vec<f64>,
    scratch: &mut Vec<[f64; 2]>,
) -> Result<(), String> {
    if !matches!(cmd.kind(), Some(Kind::Advance | Kind::Sample)) {
        return Err(format!(
            "a command of kind {} routes inputs; only Advance and Sample take inputs",
            cmd.kind
        ));
    }
    let n = cmd.vertices as usize;
    let carried = cmd.input_fields();
    let mut all = carried;
    for r in cmd.routes() {
        let f = r
            .input_field()
            .ok_or_else(|| format!("route to unknown field {}", r.input))?;
        if all.contains(f) {
            return Err(format!("input `{f}` is both carried and routed"));
        }
        all = FieldSet(all.0 | f.bit());
    }
    if payload.len() != carried.len() * 2 * n {
        return Err(format!(
            "command payload holds {} values, its header announces {}",
            payload.len(),
            carried.len() * 2 * n
        ));
    }
    // Every routed value must be at hand with the command's vertex count before anything is
    // allocated: the count comes from the header and is not trusted to size a buffer.
    for r in cmd.routes() {
        let fields = if r.extrapolate == 1 {
            vec![Field::Position, Field::Velocity]
        } else {
            vec![
                Field::from_bit(r.source)
                    .ok_or_else(|| format!("route from unknown field {}", r.source))?,
            ]
        };
        for f in fields {
            let got = partner.field(r.seq, f)?.len();
            if got != n {
                return Err(format!(
                    "the partner's reply to command {} has {got} vertices, the command {n}",
                    r.seq
                ));
            }
        }
    }
    *full = *cmd;
    full.inputs = all.0;
    full.route_count = 0;
    full_payload.clear();
    full_payload.resize(all.len() * 2 * n, 0.0);
    for f in carried.iter() {
        let src = field_range(carried, f, n).expect("carried field");
        let dst = field_range(all, f, n).expect("merged field");
        full_payload[dst].copy_from_slice(&payload[src]);
    }
    for r in cmd.routes() {
        let f = r.input_field().expect("checked above");
        let values: &[[f64; 2]] = if r.extrapolate == 1 {
            let p = partner.field(r.seq, Field::Position)?;
            let v = partner.field(r.seq, Field::Velocity)?;
            extrapolate(p, v, cmd.dt, scratch);
            scratch
        } else {
            let source = Field::from_bit(r.source)
                .ok_or_else(|| format!("route from unknown field {}", r.source))?;
            partner.field(r.seq, source)?
        };
        if values.len() != n {
            return Err(format!(
                "the partner's reply to command {} has {} vertices, the command {n}",
                r.seq,
                values.len()
            ));
        }
        let dst = field_range(all, f, n).expect("merged field");
        for (d, s) in full_payload[dst].chunks_exact_mut(2).zip(values) {
            d.copy_from_slice(s);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reply(seq: u64, fields: &[Field], values: &[[f64; 2]]) -> (Header, Vec<f64>) {
        let mut h = Header::new(Kind::Ok);
        h.seq = seq;
        h.outputs = FieldSet::of(fields).0;
        h.vertices = (values.len() / fields.len()) as u32;
        (h, values.iter().flatten().copied().collect())
    }

    #[test]
    fn a_routed_command_completes_to_the_command_the_coordinator_would_send() {
        // Partner reply 7: positions then velocities of two vertices.
        let (h, p) = reply(
            7,
            &[Field::Position, Field::Velocity],
            &[[0.0, 1.0], [2.0, 3.0], [10.0, 20.0], [30.0, 40.0]],
        );
        let mut partner = PartnerReplies::default();
        assert_eq!(partner.lookup(7), Lookup::Pending);
        partner.push(&h, &p);
        assert_eq!(partner.lookup(7), Lookup::Ready);

        // WindowStart carried, WindowEnd extrapolated from reply 7 over dt = 0.5.
        let mut cmd = Header::new(Kind::Advance);
        cmd.dt = 0.5;
        cmd.vertices = 2;
        cmd.inputs = FieldSet::of(&[Field::WindowStart]).0;
        set_routes(&mut cmd, &[Route::extrapolated(Field::WindowEnd, 7)]).unwrap();
        let carried = [-1.0, -2.0, -3.0, -4.0];
        let (mut full, mut data, mut scratch) = (Header::default(), Vec::new(), Vec::new());
        complete(&cmd, &carried, &partner, &mut full, &mut data, &mut scratch).unwrap();

        let mut expected = Vec::new();
        extrapolate(
            &[[0.0, 1.0], [2.0, 3.0]],
            &[[10.0, 20.0], [30.0, 40.0]],
            0.5,
            &mut expected,
        );
        let set = full.input_fields();
        assert_eq!(set, FieldSet::of(&[Field::WindowStart, Field::WindowEnd]));
        assert_eq!(full.route_count, 0);
        let start = field_range(set, Field::WindowStart, 2).unwrap();
        let end = field_range(set, Field::WindowEnd, 2).unwrap();
        assert_eq!(&data[start], &carried);
        assert_eq!(as_pairs(&data[end]), &expected[..]);
        assert_eq!(expected, vec![[5.0, 11.0], [17.0, 23.0]]);
    }

    #[test]
    fn a_missing_or_failed_partner_reply_is_named() {
        let mut partner = PartnerReplies::default();
        let (mut h, p) = reply(3, &[Field::Force], &[[1.0, 1.0]]);
        h.kind = Kind::Error as u32;
        h.set_text("overlap too large");
        partner.push(&h, &p);
        match partner.lookup(3) {
            Lookup::Gone(why) => assert!(why.contains("overlap too large"), "{why}"),
            other => panic!("expected Gone, got {other:?}"),
        }
        assert!(
            matches!(partner.lookup(2), Lookup::Gone(_)),
            "older than kept"
        );
        assert_eq!(partner.lookup(4), Lookup::Pending);

        // A route to a field the reply lacks fails with the field's name.
        let (h, p) = reply(4, &[Field::Force], &[[1.0, 1.0]]);
        partner.push(&h, &p);
        let mut cmd = Header::new(Kind::Advance);
        cmd.vertices = 1;
        set_routes(
            &mut cmd,
            &[Route::copy(Field::WindowEnd, Field::Position, 4)],
        )
        .unwrap();
        let (mut full, mut data, mut scratch) = (Header::default(), Vec::new(), Vec::new());
        let err = complete(&cmd, &[], &partner, &mut full, &mut data, &mut scratch).unwrap_err();
        assert!(err.contains("position"), "{err}");
    }

    #[test]
    fn only_the_last_replies_are_kept() {
        let mut partner = PartnerReplies::default();
        for seq in 1..=10 {
            let (h, p) = reply(seq, &[Field::Force], &[[seq as f64, 0.0]]);
            partner.push(&h, &p);
        }
        assert_eq!(partner.lookup(10), Lookup::Ready);
        assert_eq!(partner.lookup(10 - KEPT as u64 + 1), Lookup::Ready);
        assert!(matches!(partner.lookup(10 - KEPT as u64), Lookup::Gone(_)));
    }
}
