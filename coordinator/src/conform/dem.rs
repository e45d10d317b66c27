//! The granular-side conformance suite (`coordinator conform --dem EXE`): what a coupling relies
//! on from any DEM participant, checked through the wire protocol alone with the suite playing
//! the beam (a scripted boundary), so it runs the same in process, behind iceoryx2 and on an
//! outside executable.
//!
//! Protocol checks as the beam suite's, and replies in order to commands sent ahead (the
//! lookahead). Physics checks, each with a closed-form bound
//! (docs/coordinator.md, Conformance): the force on a boundary at rest under a resting layer
//! balances the layer's weight within what its momentum allows; a boundary pulled away from the
//! layer gets exactly zero force until the layer could have fallen onto it; the impulse handed
//! over while the layer falls, lands and settles again is the momentum it lost (the force is
//! window-averaged, not sampled); a boundary pushed into the layer gets a force opposing the
//! push; the work of the returned forces on the prescribed motion is the declared
//! `boundary_work`.

use std::fmt;
use std::path::Path;

use interface::wire::{Header, Kind, PROTOCOL_VERSION, Route};
use interface::{CallError, Client, Field, FieldSet, Link};

use super::{Partner, Report, observable, raw};

/// How a granular participant is driven and what it must meet.
#[derive(Debug, Clone)]
pub struct DemCase {
    /// Window (coupling step) length, s.
    pub dt: f64,
    /// The boundary at rest: the beam's surface samples, left to right, m.
    pub boundary: Vec<[f64; 2]>,
    /// The layer's mass, kg, if known: the weight and momentum checks need it.
    pub mass: Option<f64>,
    /// Gravitational acceleration on the layer, m/s^2.
    pub gravity: [f64; 2],
    /// DEM steps per window the participant declares (scene `dem.substeps`), for the report.
    pub substeps: Option<usize>,
    /// Windows at rest before the weight is measured (the layer settles onto the boundary).
    pub settle_steps: usize,
    /// Windows at rest over which the weight is measured.
    pub rest_steps: usize,
    /// How far the boundary is pulled away from the layer, m.
    pub gap: f64,
    /// Windows at rest after the pull: the layer falls, lands and settles.
    pub landing_steps: usize,
    /// How far the boundary is pushed into the layer, m.
    pub push: f64,
    /// Windows of the push (and of each hold and of the return).
    pub push_steps: usize,
    /// Largest `|sum F . dx + delta boundary_work|` over the moving windows, relative to
    /// `sum |F . dx|`.
    pub work_tolerance: f64,
}

impl DemCase {
    /// The defaults of `coordinator conform --dem`: 200 windows to settle and 300 to weigh, a
    /// 2 mm pull and 700 windows to land, a 10 um push over 20 windows, the work to 1e-6.
    pub fn new(dt: f64, boundary: Vec<[f64; 2]>) -> DemCase {
        DemCase {
            dt,
            boundary,
            mass: None,
            gravity: [0.0, -9.81],
            substeps: None,
            settle_steps: 200,
            rest_steps: 300,
            gap: 2e-3,
            landing_steps: 700,
            push: 1e-5,
            push_steps: 20,
            work_tolerance: 1e-6,
        }
    }

    fn g(&self) -> f64 {
        self.gravity[0].hypot(self.gravity[1])
    }

    /// The unit vector against gravity (up; `+y` without gravity).
    fn up(&self) -> [f64; 2] {
        let g = self.g();
        if g > 0.0 {
            [-self.gravity[0] / g, -self.gravity[1] / g]
        } else {
            [0.0, 1.0]
        }
    }
}

fn window_fields() -> FieldSet {
    FieldSet::of(&[Field::Force])
}

/// One window's reply.
struct Window {
    /// Force on each vertex, N.
    force: Vec<[f64; 2]>,
    observables: Vec<f64>,
}

/// The participant's declaration as the checks use it.
struct Layout {
    names: Vec<String>,
    /// Indices of the `wallK_fx`, `wallK_fy` observable pairs.
    walls: Vec<(usize, usize)>,
}

impl Layout {
    fn new(names: Vec<String>) -> Layout {
        let walls = (0..)
            .map_while(|k| {
                let x = names.iter().position(|n| *n == format!("wall{k}_fx"))?;
                let y = names.iter().position(|n| *n == format!("wall{k}_fy"))?;
                Some((x, y))
            })
            .collect();
        Layout { names, walls }
    }

    fn get(&self, w: &Window, name: &str) -> f64 {
        observable(&self.names, &w.observables, name).unwrap_or(f64::NAN)
    }

    /// What holds the layer up in a window: the force on the boundary plus that on its walls.
    fn support(&self, w: &Window) -> [f64; 2] {
        let mut s = w
            .force
            .iter()
            .fold([0.0; 2], |a, f| [a[0] + f[0], a[1] + f[1]]);
        for &(x, y) in &self.walls {
            s[0] += w.observables[x];
            s[1] += w.observables[y];
        }
        s
    }
}

fn bits(w: &Window) -> impl Iterator<Item = u64> + '_ {
    w.force
        .iter()
        .flatten()
        .chain(&w.observables)
        .map(|v| v.to_bits())
}

/// One window from `t`: the boundary moves linearly from `a` to `b`.
fn window<L: Link>(
    c: &mut Client<L>,
    t: f64,
    dt: f64,
    a: &[[f64; 2]],
    b: &[[f64; 2]],
) -> Result<Window, CallError> {
    c.start(
        true,
        t,
        dt,
        &[(Field::WindowStart, a), (Field::WindowEnd, b)],
        window_fields(),
    )?;
    c.finish()?;
    Ok(Window {
        force: c.field(Field::Force).unwrap_or_default().to_vec(),
        observables: c.observables().to_vec(),
    })
}

/// The boundary at rest shifted by `d` along `u`.
fn shifted(rest: &[[f64; 2]], u: [f64; 2], d: f64) -> Vec<[f64; 2]> {
    rest.iter()
        .map(|p| [p[0] + d * u[0], p[1] + d * u[1]])
        .collect()
}

/// A window's boundary at its start and end, and the reply.
type Moved = (Vec<[f64; 2]>, Vec<[f64; 2]>, Window);

/// Windows along a path of boundary offsets `d[0] -> d[1] -> ...` along `u`, from `t0`.
fn path<L: Link>(
    c: &mut Client<L>,
    case: &DemCase,
    t0: f64,
    u: [f64; 2],
    offsets: &[f64],
) -> Result<Vec<Moved>, CallError> {
    let mut out = Vec::new();
    for (k, d) in offsets.windows(2).enumerate() {
        let a = shifted(&case.boundary, u, d[0]);
        let b = shifted(&case.boundary, u, d[1]);
        let w = window(c, t0 + k as f64 * case.dt, case.dt, &a, &b)?;
        out.push((a, b, w));
    }
    Ok(out)
}

fn norm(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

/// The largest momentum a layer of mass `m` with kinetic energy `k` can carry:
/// `|sum m_i v_i|^2 <= M sum m_i |v_i|^2 = 2 M K` (Cauchy-Schwarz; rotation only adds to `K`).
fn momentum_bound(m: f64, k: f64) -> f64 {
    (2.0 * m * k.max(0.0)).sqrt()
}

/// Run the suite on a fresh granular participant behind `c`; `scratch` is a folder for state
/// files; `partner` (coupled transport only) plays the beam's replies for the routing check.
pub fn dem_side<L: Link>(
    c: &mut Client<L>,
    scratch: &Path,
    case: &DemCase,
    partner: Option<&mut dyn Partner>,
) -> Report {
    let mut r = Report::default();
    let _ = suite(c, scratch, case, partner, &mut r);
    r
}

/// `Err(())`: stopped early (the reason is the last check recorded).
fn suite<L: Link>(
    c: &mut Client<L>,
    scratch: &Path,
    case: &DemCase,
    partner: Option<&mut dyn Partner>,
    r: &mut Report,
) -> Result<(), ()> {
    let stop = |r: &mut Report, name: &'static str, e: &dyn fmt::Display| {
        r.record(name, false, format!("{e}"));
        Err(())
    };
    let n = case.boundary.len();
    let dt = case.dt;
    let hs = match c.handshake() {
        Ok(hs) => hs,
        Err(e) => return stop(r, "protocol.handshake", &e),
    };
    let d = &hs.declaration;
    let layout = Layout::new(d.observables.clone());
    let missing: Vec<&str> = ["kinetic_energy", "boundary_work"]
        .into_iter()
        .filter(|m| !layout.names.iter().any(|n| n == m))
        .collect();
    let ok = d.provides.contains(Field::Force)
        && d.needs.contains(Field::WindowStart)
        && d.needs.contains(Field::WindowEnd)
        && d.vertices.is_none_or(|v| v == n)
        && missing.is_empty();
    let detail = format!(
        "`{}`: {} vertices, provides {:?}, needs {:?}, observables {:?}{}{}",
        hs.name,
        d.vertices
            .map_or_else(|| "adopts the partner's".to_string(), |v| v.to_string()),
        d.provides.iter().map(Field::name).collect::<Vec<_>>(),
        d.needs.iter().map(Field::name).collect::<Vec<_>>(),
        layout.names,
        if missing.is_empty() {
            String::new()
        } else {
            format!("; missing {missing:?}")
        },
        if ok {
            String::new()
        } else {
            format!(
                "; a granular side provides force, needs window-start and window-end, and \
                 adopts the beam's vertices or defines the scene's beam's {n}"
            )
        }
    );
    if !r.record("protocol.handshake", ok, detail) {
        return Err(());
    }

    let mut old = Header::new(Kind::Sample);
    old.protocol = PROTOCOL_VERSION - 1;
    old.seq = c.last_seq();
    match raw(c, old) {
        Ok((k, text)) => r.record(
            "protocol.version-mismatch-refused",
            k == Kind::Error as u32,
            format!(
                "a command of version {} got reply kind {k}: {text}",
                PROTOCOL_VERSION - 1
            ),
        ),
        Err(e) => return stop(r, "protocol.version-mismatch-refused", &e),
    };
    let mut unknown = Header::new(Kind::Sample);
    unknown.kind = 77;
    unknown.seq = c.last_seq();
    match raw(c, unknown) {
        Ok((k, text)) => r.record(
            "protocol.unknown-kind-refused",
            k == Kind::Error as u32,
            format!("a command of kind 77 got reply kind {k}: {text}"),
        ),
        Err(e) => return stop(r, "protocol.unknown-kind-refused", &e),
    };
    match d.vertices {
        None => r.skip(
            "protocol.vertex-count-enforced",
            "it adopts the partner's vertices".into(),
        ),
        Some(v) => {
            let wrong = c.initialize(v + 1);
            r.record(
                "protocol.vertex-count-enforced",
                matches!(wrong, Err(CallError::Failed { .. })),
                format!(
                    "Initialize with {} vertices instead of {v}: {wrong:?}",
                    v + 1
                ),
            );
        }
    }
    if let Err(e) = c.initialize(n) {
        return stop(r, "protocol.initialize", &e);
    }
    let rest = &case.boundary;

    // Save, step; restore, step again: the same bits (windows at rest, which also settle).
    let state = scratch.join("dem-conformance.state");
    let restored = c.save(&state).and_then(|()| {
        let mut a = Vec::new();
        let mut b = Vec::new();
        for k in 0..20 {
            a.extend(bits(&window(c, k as f64 * dt, dt, rest, rest)?));
        }
        c.restore(&state)?;
        for k in 0..20 {
            b.extend(bits(&window(c, k as f64 * dt, dt, rest, rest)?));
        }
        Ok((a, b))
    });
    match restored {
        Ok((a, b)) => {
            let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
            r.record(
                "protocol.save-restore-bit-identical",
                a == b && !a.is_empty(),
                format!(
                    "20 windows after save and after restore: {differ} of {} values differ",
                    a.len()
                ),
            )
        }
        Err(e) => return stop(r, "protocol.save-restore-bit-identical", &e),
    };
    super::mark_rollback(c, r, hs.marks(), "windows", |c| {
        let mut v = Vec::new();
        for k in 20..30 {
            v.extend(bits(&window(c, k as f64 * dt, dt, rest, rest)?));
        }
        Ok(v)
    })?;
    let mut t = 20.0 * dt;

    // Settle, then weigh.
    let mut settled = None;
    for _ in 0..case.settle_steps {
        match window(c, t, dt, rest, rest) {
            Ok(w) => settled = Some(w),
            Err(e) => return stop(r, "physics.rest-force-balances-weight", &e),
        }
        t += dt;
    }
    let k_start = settled.map_or(f64::NAN, |w| layout.get(&w, "kinetic_energy"));
    let mut sum = [0.0; 2];
    let mut last = None;
    for _ in 0..case.rest_steps {
        match window(c, t, dt, rest, rest) {
            Ok(w) => {
                let s = layout.support(&w);
                sum = [sum[0] + s[0], sum[1] + s[1]];
                last = Some(w);
            }
            Err(e) => return stop(r, "physics.rest-force-balances-weight", &e),
        }
        t += dt;
    }
    let rest_time = case.rest_steps as f64 * dt;
    let mean_rest = [
        sum[0] / case.rest_steps as f64,
        sum[1] / case.rest_steps as f64,
    ];
    let k_end = last
        .as_ref()
        .map_or(f64::NAN, |w| layout.get(w, "kinetic_energy"));
    let bw_rest = last
        .as_ref()
        .map_or(f64::NAN, |w| layout.get(w, "boundary_work"));
    let walls = if layout.walls.is_empty() {
        String::new()
    } else {
        format!(" (boundary and its {} walls)", layout.walls.len())
    };
    // The uncertainty of the mean rest force as the weight: the momentum at both ends.
    let rest_bound = case
        .mass
        .map(|m| (momentum_bound(m, k_start) + momentum_bound(m, k_end)) / rest_time);
    match (case.mass, rest_bound) {
        (Some(m), Some(bound)) => {
            let weight = [m * case.gravity[0], m * case.gravity[1]];
            let off = norm([mean_rest[0] - weight[0], mean_rest[1] - weight[1]]);
            let allowed = bound + 1e-9 * norm(weight);
            let judged = bound <= 0.05 * norm(weight);
            r.record(
                "physics.rest-force-balances-weight",
                off <= allowed && judged,
                format!(
                    "mean support{walls} over {} windows at rest ({:.4e}, {:.4e}) N, the \
                     weight ({:.4e}, {:.4e}) N: off by {off:.3e} N ({:.4} %), allowed {allowed:.3e} N \
                     (the momentum it may hold, sqrt(2 M K) at both ends over the time{})",
                    case.rest_steps,
                    mean_rest[0],
                    mean_rest[1],
                    weight[0],
                    weight[1],
                    100.0 * off / norm(weight),
                    if judged {
                        String::new()
                    } else {
                        format!(
                            "; more than 5 % of the weight: the layer is not at rest after {} \
                             windows (kinetic energy {k_end:.3e} J)",
                            case.settle_steps
                        )
                    }
                ),
            );
        }
        _ => r.skip(
            "physics.rest-force-balances-weight",
            "the layer's mass is not known (a registered solver says; else --layer-mass)".into(),
        ),
    }
    let settled_state = scratch.join("dem-conformance-rest.state");
    if let Err(e) = c.save(&settled_state) {
        return stop(r, "protocol.save", &e);
    }
    let t_rest = t;
    let up = case.up();

    // Pull the boundary away, hold it: no contact, no force, until the layer could fall the
    // gap; then it lands and settles, and the impulse handed over is the momentum it lost.
    let mut offsets = vec![0.0, -case.gap];
    offsets.extend(std::iter::repeat_n(-case.gap, case.landing_steps));
    let landing = match path(c, case, t_rest, up, &offsets) {
        Ok(w) => w,
        Err(e) => return stop(r, "physics.no-contact-zero-force", &e),
    };
    // A grain at rest falls gap/4 in half the free-fall time sqrt(2 gap / g).
    let fall = if case.g() > 0.0 {
        (2.0 * case.gap / case.g()).sqrt()
    } else {
        f64::INFINITY
    };
    let free = ((0.5 * fall / dt).floor() as usize)
        .saturating_sub(1)
        .min(50)
        .min(case.landing_steps);
    let nonzero = landing[1..=free]
        .iter()
        .enumerate()
        .find(|(_, (_, _, w))| w.force.iter().flatten().any(|f| *f != 0.0));
    r.record(
        "physics.no-contact-zero-force",
        free > 0 && nonzero.is_none(),
        match nonzero {
            Some((k, (_, _, w))) => format!(
                "the boundary pulled {:.1e} m away from the layer and held: window {} after the \
                 pull has a force of {:.3e} N (the layer cannot reach it before {:.3e} s)",
                case.gap,
                k + 1,
                w.force.iter().map(|f| norm(*f)).fold(0.0, f64::max),
                fall
            ),
            None if free == 0 => format!(
                "the layer could fall the gap of {:.1e} m within a window ({:.3e} s): nothing to \
                 judge; raise --gap",
                case.gap, fall
            ),
            None => format!(
                "the boundary pulled {:.1e} m away from the layer and held: the {free} windows \
                 after the pull (until half the fall time {:.3e} s) have force 0 exactly",
                case.gap, fall
            ),
        },
    );
    match case.mass {
        Some(m) => {
            let impulse = landing.iter().fold([0.0; 2], |a, (_, _, w)| {
                let s = layout.support(w);
                [a[0] + s[0] * dt, a[1] + s[1] * dt]
            });
            let time = landing.len() as f64 * dt;
            let expected = [mean_rest[0] * time, mean_rest[1] * time];
            let off = norm([impulse[0] - expected[0], impulse[1] - expected[1]]);
            let k_landed = landing
                .last()
                .map_or(f64::NAN, |(_, _, w)| layout.get(w, "kinetic_energy"));
            let allowed = momentum_bound(m, k_landed)
                + momentum_bound(m, k_end)
                + rest_bound.unwrap_or(0.0) * time
                + 1e-9 * norm(expected);
            let arrival = m * (2.0 * case.g() * case.gap).sqrt();
            r.record(
                "physics.force-window-averaged",
                off <= allowed,
                format!(
                    "pulled {:.1e} m away, the layer falls, lands (momentum {arrival:.3e} N s) \
                     and settles over {} windows{}: the impulse handed over is off the rest \
                     force times the time by {off:.3e} N s, allowed {allowed:.3e} N s (the \
                     momentum at both ends and the rest force's own bound)",
                    case.gap,
                    landing.len(),
                    case.substeps
                        .map_or(String::new(), |s| format!(" of {s} declared substeps")),
                ),
            );
        }
        None => r.skip(
            "physics.force-window-averaged",
            "the layer's mass is not known (a registered solver says; else --layer-mass)".into(),
        ),
    }

    // Push the boundary into the layer, hold, return, hold; against the same windows with the
    // boundary left at rest, from the same state, so the layer's own motion drops out.
    let m = case.push_steps;
    let still = c
        .restore(&settled_state)
        .and_then(|()| path(c, case, t_rest, up, &vec![0.0; m + 1]))
        .and_then(|w| c.restore(&settled_state).map(|()| w));
    let still = match still {
        Ok(w) => w,
        Err(e) => return stop(r, "physics.pushed-boundary-opposed", &e),
    };
    let mut offsets = vec![0.0];
    offsets.extend((1..=m).map(|k| case.push * k as f64 / m as f64));
    offsets.extend(std::iter::repeat_n(case.push, m));
    offsets.extend((1..=m).rev().map(|k| case.push * (k - 1) as f64 / m as f64));
    offsets.extend(std::iter::repeat_n(0.0, m));
    let push = match path(c, case, t_rest, up, &offsets) {
        Ok(w) => w,
        Err(e) => return stop(r, "physics.pushed-boundary-opposed", &e),
    };
    let change = push[..m]
        .iter()
        .zip(&still)
        .map(|((_, _, p), (_, _, q))| {
            let (a, b) = (layout.support(p), layout.support(q));
            ((a[0] - b[0]) * up[0] + (a[1] - b[1]) * up[1]) / m as f64
        })
        .sum::<f64>();
    let speed = case.push / (m as f64 * dt);
    r.record(
        "physics.pushed-boundary-opposed",
        change < 0.0,
        format!(
            "pushed {:.1e} m into the layer over {m} windows ({speed:.3e} m/s): the support \
             force differs from that of the same windows at rest by {change:.4e} N along the \
             push, on average (must be < 0: the layer resists, it does not pull){}",
            case.push,
            case.mass.map_or(String::new(), |m| format!(
                "; for scale, bringing the whole layer to the boundary's speed over the push \
                 takes M v / T = {:.3e} N",
                m * speed / (case.push_steps as f64 * dt)
            ))
        ),
    );
    let bw = |w: &Window| layout.get(w, "boundary_work");
    let before = bw_rest;
    let after = push.last().map_or(f64::NAN, |(_, _, w)| bw(w));
    let (mut work, mut scale) = (0.0, 0.0);
    for (a, b, w) in &push {
        let dw: f64 = w
            .force
            .iter()
            .zip(a.iter().zip(b))
            .map(|(f, (a, b))| f[0] * (b[0] - a[0]) + f[1] * (b[1] - a[1]))
            .sum();
        work += dw;
        scale += dw.abs();
    }
    let off = (work + (after - before)).abs();
    r.record(
        "physics.work-matches-boundary-work",
        off <= case.work_tolerance * scale && scale > 0.0,
        format!(
            "over the push, hold, return and hold ({} windows) the returned forces did \
             {work:.6e} J on the boundary, the declared boundary_work changed by {:.6e} J: \
             off by {off:.3e} J, {:.3e} of the work's magnitude {scale:.3e} J (allowed {:.0e})",
            push.len(),
            after - before,
            off / scale,
            case.work_tolerance
        ),
    );

    // Routed and unrouted inputs give the same bits.
    let partner_present = partner.is_some();
    if let Err(e) = c.restore(&settled_state) {
        return stop(r, "protocol.routed-equals-unrouted", &e);
    }
    match partner {
        None => r.skip(
            "protocol.routed-equals-unrouted",
            "needs the coupled transport (run over iceoryx2)".into(),
        ),
        Some(_) if !hs.routes() => r.skip(
            "protocol.routed-equals-unrouted",
            "the handshake has no routes capability: the coordinator routes through itself".into(),
        ),
        Some(p) => match routed_equals_unrouted(c, p, &settled_state, t_rest, case) {
            Ok((a, b)) => {
                let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
                r.record(
                    "protocol.routed-equals-unrouted",
                    a == b,
                    format!(
                        "10 windows of a moving boundary, carried and routed from the stand-in \
                         beam's replies (window-end extrapolated): {differ} of {} values differ",
                        a.len()
                    ),
                );
            }
            Err(e) => return stop(r, "protocol.routed-equals-unrouted", &e),
        },
    }

    // Commands sent ahead of the replies, as the coordinator's lookahead sends them.
    if partner_present {
        match lookahead(c, case, &settled_state, t_rest) {
            Ok((a, b)) => {
                let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
                r.record(
                    "protocol.lookahead-in-order",
                    a == b,
                    format!(
                        "3 windows sent before the first reply was collected, against the same \
                         windows one at a time: replies in order, {differ} of {} values differ",
                        a.len()
                    ),
                );
            }
            Err(e) => return stop(r, "protocol.lookahead-in-order", &e),
        }
    } else {
        r.skip(
            "protocol.lookahead-in-order",
            "needs the coupled transport (in process a command is answered when it is sent)".into(),
        );
    }

    // An impossible step is refused and changes nothing.
    let before = c
        .save(&state)
        .and_then(|()| window(c, t_rest, dt, rest, rest))
        .and_then(|w| c.restore(&state).map(|()| bits(&w).collect::<Vec<_>>()));
    let before = match before {
        Ok(b) => b,
        Err(e) => return stop(r, "protocol.bad-step-refused", &e),
    };
    let mut accepted = Vec::new();
    for bad in [0.0, -dt, f64::NAN] {
        match window(c, t_rest, bad, rest, rest) {
            Err(CallError::Discarded { .. } | CallError::Failed { .. }) => {}
            other => accepted.push(format!(
                "dt = {bad}: {}",
                match other {
                    Ok(w) => format!("Ok, force {:?}", w.force.first()),
                    Err(e) => e.to_string(),
                }
            )),
        }
    }
    r.record(
        "protocol.bad-step-refused",
        accepted.is_empty(),
        if accepted.is_empty() {
            "windows of 0, -dt and NaN were discarded or failed".into()
        } else {
            format!("accepted: {}", accepted.join("; "))
        },
    );
    match window(c, t_rest, dt, rest, rest) {
        Ok(w) => {
            let after: Vec<u64> = bits(&w).collect();
            let differ = after.iter().zip(&before).filter(|(x, y)| x != y).count();
            r.record(
                "protocol.refused-step-leaves-state",
                after == before,
                format!(
                    "the window after the refused ones gives the bits it gave before them \
                     ({differ} of {} values differ)",
                    before.len()
                ),
            )
        }
        Err(e) => return stop(r, "protocol.refused-step-leaves-state", &e),
    };

    let garbage = std::fs::write(&state, b"not a state").map(|()| c.restore(&state));
    r.record(
        "protocol.foreign-snapshot-refused",
        matches!(garbage, Ok(Err(CallError::Failed { .. }))),
        format!("restoring a file holding `not a state`: {garbage:?}"),
    );
    match c.terminate() {
        Ok(()) => r.record("protocol.terminate", true, "replied Ok".into()),
        Err(e) => return stop(r, "protocol.terminate", &e),
    };
    Ok(())
}

/// From `state`, 10 windows of a boundary rising at a constant speed with its ends carried, and
/// again (restored) with window-start copied and window-end extrapolated from the stand-in
/// beam's replies: the bits of both. Ends restored.
fn routed_equals_unrouted<L: Link>(
    c: &mut Client<L>,
    partner: &mut dyn Partner,
    state: &Path,
    t0: f64,
    case: &DemCase,
) -> Result<(Vec<u64>, Vec<u64>), String> {
    let e = |e: CallError| e.to_string();
    let dt = case.dt;
    let up = case.up();
    let speed = case.push / (case.push_steps as f64 * dt);
    let velocity = vec![[speed * up[0], speed * up[1]]; case.boundary.len()];
    let position = |k: usize| shifted(&case.boundary, up, speed * dt * k as f64);
    let mut carried = Vec::new();
    let mut end = Vec::new();
    for k in 0..10 {
        let p = position(k);
        interface::route::extrapolate(&p, &velocity, dt, &mut end);
        carried.extend(bits(
            &window(c, t0 + k as f64 * dt, dt, &p, &end).map_err(e)?,
        ));
    }
    c.restore(state).map_err(e)?;
    c.connect(partner.name()).map_err(e)?;
    let mut routed = Vec::new();
    for k in 0..10u64 {
        let p = position(k as usize);
        let data: Vec<f64> = p.iter().chain(&velocity).flatten().copied().collect();
        let mut h = Header::new(Kind::Ok);
        h.seq = 1000 + k;
        h.t = t0 + k as f64 * dt;
        h.dt = dt;
        h.outputs = FieldSet::of(&[Field::Position, Field::Velocity]).0;
        h.vertices = p.len() as u32;
        partner.reply(&h, &data)?;
        c.start_routed(
            true,
            t0 + k as f64 * dt,
            dt,
            &[],
            &[
                Route::copy(Field::WindowStart, Field::Position, 1000 + k),
                Route::extrapolated(Field::WindowEnd, 1000 + k),
            ],
            window_fields(),
        )
        .map_err(e)?;
        c.finish().map_err(e)?;
        routed.extend(bits(&Window {
            force: c.field(Field::Force).unwrap_or_default().to_vec(),
            observables: c.observables().to_vec(),
        }));
    }
    c.restore(state).map_err(e)?;
    Ok((carried, routed))
}

/// From `state`, 3 windows of a rising boundary one at a time, and again (restored) all three
/// sent before the first reply is collected: the bits of both. Ends restored.
fn lookahead<L: Link>(
    c: &mut Client<L>,
    case: &DemCase,
    state: &Path,
    t0: f64,
) -> Result<(Vec<u64>, Vec<u64>), String> {
    let e = |e: CallError| e.to_string();
    let step = case.push / case.push_steps as f64;
    let up = case.up();
    let at = |k: usize| shifted(&case.boundary, up, step * k as f64);
    let t = |k: usize| t0 + k as f64 * case.dt;
    let mut one = Vec::new();
    for k in 0..3 {
        one.extend(bits(
            &window(c, t(k), case.dt, &at(k), &at(k + 1)).map_err(e)?,
        ));
    }
    c.restore(state).map_err(e)?;
    for k in 0..3 {
        let (a, b) = (at(k), at(k + 1));
        c.start(
            true,
            t(k),
            case.dt,
            &[(Field::WindowStart, &a), (Field::WindowEnd, &b)],
            window_fields(),
        )
        .map_err(e)?;
    }
    let mut ahead = Vec::new();
    for _ in 0..3 {
        c.finish().map_err(e)?;
        ahead.extend(bits(&Window {
            force: c.field(Field::Force).unwrap_or_default().to_vec(),
            observables: c.observables().to_vec(),
        }));
    }
    c.restore(state).map_err(e)?;
    Ok((one, ahead))
}

/// Run the DEM suite on `solver` (a built-in name or an executable) as a process over iceoryx2,
/// started as a coupled run starts it with the resolved `scene` (written to `dir`), with a
/// stand-in beam whose replies the suite writes (for the routing check). Adds the process's exit
/// after `Terminate` as `protocol.clean-exit`.
pub fn dem_process(
    solver: &str,
    scene: &crate::Scene,
    dir: &Path,
    case: &DemCase,
) -> Result<Report, String> {
    super::over_iceoryx2(
        solver,
        scene,
        dir,
        crate::registry::Role::Dem,
        |c, partner| dem_side(c, dir, case, Some(partner)),
    )
}

/// The case for `scene`'s DEM: the boundary is the surface of the scene's beam at rest (built
/// in this process by its registered solver and sampled), the mass and substeps what the
/// registered DEM says (`mass` overrides; an outside DEM's mass is only known so), gravity the
/// scene's.
pub fn case_for(scene: &crate::Scene, mass: Option<f64>) -> Result<DemCase, String> {
    use crate::registry::{self, Role};
    let beam = registry::build(Role::Beam, scene, None).map_err(|e| {
        format!(
            "the DEM suite places its boundary where the scene's beam surface is, built by a \
             registered beam solver: {e}"
        )
    })?;
    let mut b = Client::new("beam", interface::LocalLink::new(beam));
    let boundary = b
        .handshake()
        .and_then(|hs| b.initialize(hs.declaration.vertices.unwrap_or(0)))
        .and_then(|()| {
            b.start(false, 0.0, 0.0, &[], FieldSet::of(&[Field::Position]))?;
            b.finish()
        })
        .map(|()| b.field(Field::Position).unwrap_or_default().to_vec())
        .map_err(|e| format!("sampling the scene's beam for the boundary: {e}"))?;
    let mut case = DemCase::new(scene.coupling.dt, boundary);
    let facts = registry::facts(Role::Dem, scene);
    case.substeps = facts.substeps.or_else(|| {
        let v = scene.table.get("dem")?.get("substeps")?;
        interface::scene::count("dem.substeps", v).ok()
    });
    case.gravity = match scene.table.get("gravity").and_then(toml::Value::as_array) {
        Some(g) => match g
            .iter()
            .map(toml::Value::as_float)
            .collect::<Option<Vec<_>>>()
        {
            Some(g) if g.len() == 2 => [g[0], g[1]],
            _ => return Err("field `gravity`: must be two numbers [gx, gy]".into()),
        },
        None => [0.0, -facts.gravity.unwrap_or(0.0)],
    };
    case.mass = match mass {
        Some(m) => Some(m),
        None => match registry::entry(Role::Dem, scene) {
            Some(e) => (e.describe)(scene).map_err(|e| e.to_string())?.mass,
            None => None,
        },
    };
    Ok(case)
}
