//! The beam-side conformance suite: what the coordinator relies on from any beam participant,
//! checked through the wire protocol alone (`docs/protocol.md`), so it runs the same on an
//! in-process solver, on a solver process behind iceoryx2, and on an outside executable
//! (`coordinator conform --beam EXE`). One file on purpose: it is one suite, its checks in the
//! order they run.
//!
//! Protocol checks: the declaration, the vertex count enforced, commands of another protocol
//! version or of an unknown kind refused, a bit-identical continuation after save/restore,
//! impossible steps refused without damage, foreign snapshots refused, a clean exit. Physics
//! checks (each failure says by how much): a fresh beam at rest stays at rest unloaded; it moves
//! with a load, not against it; its reported velocities agree with the change of its reported
//! positions over a step; the work of the interface forces matches the change of its reported
//! energy; routed and unrouted inputs give the same bits.
//!
//! The granular side's suite is [`dem`]; the report types and the raw command are shared.

pub mod dem;

use std::fmt;
use std::path::Path;

use interface::wire::{Header, Kind, PROTOCOL_VERSION, Route};
use interface::{CallError, Client, Field, FieldSet, Link};

/// How a beam is driven and what it must meet.
#[derive(Debug, Clone)]
pub struct BeamCase {
    /// Step size, s.
    pub dt: f64,
    /// Steps of the loaded run.
    pub steps: usize,
    /// Downward force on each surface sample, N (a positive number).
    pub force_per_sample: f64,
    /// Largest `|(y1 - y0) / dt - (v0 + v1) / 2|` over the loaded steps and samples, relative
    /// to the largest reported speed: the trapezoidal rule (Newmark's average acceleration)
    /// meets it to round-off, an exact modal integration to `(w dt)^2 / 12` of its stiffest
    /// excited mode.
    pub velocity_tolerance: f64,
    /// Largest energy lost at the interface, `(W - (K + E + D)) / W` with `W` the reported
    /// `interface_work`, `K + E` the reported kinetic and elastic energy and `D` the reported
    /// `damping_dissipation` (0 if not reported); energy created (a negative loss) is allowed
    /// only to round-off, 1e-9 of `W`.
    pub energy_tolerance: f64,
}

impl BeamCase {
    /// The defaults of `coordinator conform`: steps of `dt`, 300 of them, 0.2 N per sample,
    /// velocities within 5 % and energy within 1 %.
    pub fn new(dt: f64) -> BeamCase {
        BeamCase {
            dt,
            steps: 300,
            force_per_sample: 0.2,
            velocity_tolerance: 0.05,
            energy_tolerance: 0.01,
        }
    }
}

/// The outcome of one check.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// Its name, e.g. `physics.moves-with-load`.
    pub name: &'static str,
    /// Passed, failed or skipped.
    pub status: Status,
    /// What was measured against what (or why it failed or was skipped).
    pub detail: String,
}

/// Whether a check passed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// It holds.
    Pass,
    /// It does not.
    Fail,
    /// It does not apply (e.g. routing for a beam without the routes capability).
    Skip,
}

/// Every check of one run of the suite, in order.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// The checks.
    pub checks: Vec<Check>,
}

impl Report {
    /// Whether no check failed.
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.status != Status::Fail)
    }

    /// The failed checks.
    pub fn failures(&self) -> Vec<&Check> {
        self.checks
            .iter()
            .filter(|c| c.status == Status::Fail)
            .collect()
    }

    /// The check called `name`, if it ran.
    pub fn get(&self, name: &str) -> Option<&Check> {
        self.checks.iter().find(|c| c.name == name)
    }

    fn record(&mut self, name: &'static str, ok: bool, detail: String) -> bool {
        self.checks.push(Check {
            name,
            status: if ok { Status::Pass } else { Status::Fail },
            detail,
        });
        ok
    }

    fn skip(&mut self, name: &'static str, detail: String) {
        self.checks.push(Check {
            name,
            status: Status::Skip,
            detail,
        });
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for c in &self.checks {
            let s = match c.status {
                Status::Pass => "pass",
                Status::Fail => "FAIL",
                Status::Skip => "skip",
            };
            writeln!(f, "{s}  {:<32} {}", c.name, c.detail)?;
        }
        let failed = self.failures().len();
        let skipped = self
            .checks
            .iter()
            .filter(|c| c.status == Status::Skip)
            .count();
        write!(
            f,
            "{} passed, {failed} failed, {skipped} skipped",
            self.checks.len() - failed - skipped
        )
    }
}

/// A partner whose replies the suite writes, so routed inputs can be checked (coupled
/// transport only; see [`interface::ipc::FakePartner`]).
pub trait Partner {
    /// Publish the partner's reply `header` with `data`.
    fn reply(&mut self, header: &Header, data: &[f64]) -> Result<(), String>;
    /// The partner's role name, sent in `Connect`.
    fn name(&self) -> &str;
}

fn kinematics() -> FieldSet {
    FieldSet::of(&[Field::Position, Field::Velocity])
}

/// Surface positions and velocities after a step.
type Kinematics = (Vec<[f64; 2]>, Vec<[f64; 2]>);

/// The bits and values of the replies of a stepped run.
/// Mark both slots, `run`; then roll back to each slot twice, running again each time: the same
/// bits every time (what the implicit scheme and step rejection rely on). Ends back at the mark,
/// so the next checks start where they would have; skipped, with what it means, for a
/// participant without the mark capability. `what` names `run`'s ten units in the detail.
pub(crate) fn mark_rollback<L: Link>(
    c: &mut Client<L>,
    r: &mut Report,
    marks: bool,
    what: &str,
    mut run: impl FnMut(&mut Client<L>) -> Result<Vec<u64>, CallError>,
) -> Result<(), ()> {
    const CHECK: &str = "protocol.mark-rollback-bit-identical";
    if !marks {
        r.skip(
            CHECK,
            "no mark capability in the handshake: the implicit scheme and step rejection will \
             refuse this participant"
                .into(),
        );
        return Ok(());
    }
    let rolled = c.mark(0).and_then(|()| c.mark(1)).and_then(|()| {
        let first = run(c)?;
        let mut differ = 0;
        for slot in [0, 1, 0, 1] {
            c.rollback(slot)?;
            let again = run(c)?;
            differ += first.iter().zip(&again).filter(|(x, y)| x != y).count()
                + first.len().abs_diff(again.len());
        }
        c.rollback(0)?;
        Ok((differ, first.len()))
    });
    match rolled {
        Ok((differ, n)) => {
            r.record(
                CHECK,
                differ == 0 && n > 0,
                format!(
                    "10 {what} after a mark and after each of four rollbacks (slots 0, 1, 0, 1): \
                     {differ} of {} values differ",
                    4 * n
                ),
            );
            Ok(())
        }
        Err(e) => {
            r.record(CHECK, false, format!("{e}"));
            Err(())
        }
    }
}

struct Run {
    bits: Vec<u64>,
    /// Per step: positions and velocities after it.
    states: Vec<Kinematics>,
    last_observables: Vec<f64>,
}

fn collect<L: Link>(c: &Client<L>, run: &mut Run) {
    let x = c.field(Field::Position).unwrap_or_default().to_vec();
    let v = c.field(Field::Velocity).unwrap_or_default().to_vec();
    run.bits.extend(
        x.iter()
            .chain(&v)
            .flat_map(|p| [p[0].to_bits(), p[1].to_bits()]),
    );
    run.bits.extend(c.observables().iter().map(|v| v.to_bits()));
    run.last_observables = c.observables().to_vec();
    run.states.push((x, v));
}

/// Step `steps` times from `t0` under `force`.
fn drive<L: Link>(
    c: &mut Client<L>,
    t0: f64,
    dt: f64,
    steps: usize,
    force: &[[f64; 2]],
) -> Result<Run, CallError> {
    let mut run = Run {
        bits: Vec::new(),
        states: Vec::new(),
        last_observables: Vec::new(),
    };
    for k in 0..steps {
        c.start(
            true,
            t0 + k as f64 * dt,
            dt,
            &[(Field::Force, force)],
            kinematics(),
        )?;
        c.finish()?;
        collect(c, &mut run);
    }
    Ok(run)
}

/// Send a raw command header (no payload) and return the reply's kind and text.
fn raw<L: Link>(c: &mut Client<L>, header: Header) -> Result<(u32, String), String> {
    let link = c.link_mut();
    link.send(&header, &[]).map_err(|e| e.to_string())?;
    let mut reply = Header::default();
    let mut data = Vec::new();
    link.receive(&mut reply, &mut data)
        .map_err(|e| e.to_string())?;
    Ok((reply.kind, reply.text()))
}

fn observable(names: &[String], values: &[f64], name: &str) -> Option<f64> {
    names
        .iter()
        .position(|n| n == name)
        .and_then(|i| values.get(i).copied())
}

/// Run the suite on a fresh beam participant behind `c`; `scratch` is a folder for state files;
/// `partner` (coupled transport only) lets it check routed inputs. The suite goes on after a
/// failed check where it can, and stops where the rest would mean nothing.
pub fn beam_side<L: Link>(
    c: &mut Client<L>,
    scratch: &Path,
    case: &BeamCase,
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
    case: &BeamCase,
    partner: Option<&mut dyn Partner>,
    r: &mut Report,
) -> Result<(), ()> {
    let stop = |r: &mut Report, name: &'static str, e: &dyn fmt::Display| {
        r.record(name, false, format!("{e}"));
        Err(())
    };
    let hs = match c.handshake() {
        Ok(hs) => hs,
        Err(e) => return stop(r, "protocol.handshake", &e),
    };
    let d = &hs.declaration;
    let names = d.observables.clone();
    let missing: Vec<&str> = ["kinetic_energy", "elastic_energy", "interface_work"]
        .into_iter()
        .filter(|n| !names.iter().any(|m| m == n))
        .collect();
    let n = d.vertices.unwrap_or(0);
    let ok = n >= 2
        && d.provides.contains(Field::Position)
        && d.provides.contains(Field::Velocity)
        && d.needs.contains(Field::Force)
        && missing.is_empty();
    let detail = format!(
        "`{}`: {} vertices, provides {:?}, needs {:?}, observables {names:?}{}{}",
        hs.name,
        d.vertices
            .map_or_else(|| "adopts the partner's".to_string(), |v| v.to_string()),
        d.provides.iter().map(Field::name).collect::<Vec<_>>(),
        d.needs.iter().map(Field::name).collect::<Vec<_>>(),
        if missing.is_empty() {
            String::new()
        } else {
            format!("; missing {missing:?}")
        },
        if ok {
            ""
        } else {
            "; a beam defines at least 2 vertices, provides position and velocity, needs force"
        }
    );
    if !r.record("protocol.handshake", ok, detail) {
        return Err(());
    }

    // Another protocol version and an unknown kind are refused with an error reply.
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

    let wrong = c.initialize(n + 1);
    r.record(
        "protocol.vertex-count-enforced",
        matches!(wrong, Err(CallError::Failed { .. })),
        format!(
            "Initialize with {} vertices instead of {n}: {wrong:?}",
            n + 1
        ),
    );
    if let Err(e) = c.initialize(n) {
        return stop(r, "protocol.initialize", &e);
    }

    // Ordered samples, at rest at the start.
    if let Err(e) = c
        .start(false, 0.0, 0.0, &[], kinematics())
        .and_then(|()| c.finish())
    {
        return stop(r, "protocol.sample", &e);
    }
    let x0: Vec<[f64; 2]> = c.field(Field::Position).unwrap_or_default().to_vec();
    let v0: Vec<[f64; 2]> = c.field(Field::Velocity).unwrap_or_default().to_vec();
    let bad = x0.windows(2).position(|w| w[1][0] <= w[0][0]);
    r.record(
        "protocol.samples-left-to-right",
        bad.is_none() && x0.len() == n,
        match bad {
            Some(i) => format!(
                "x[{}] = {} is not right of x[{i}] = {}",
                i + 1,
                x0[i + 1][0],
                x0[i][0]
            ),
            None => format!(
                "{} samples from x = {} to {}",
                x0.len(),
                x0[0][0],
                x0[n - 1][0]
            ),
        },
    );

    // At rest and unloaded, it stays at rest.
    let zero = vec![[0.0; 2]; n];
    let rest = match drive(c, 0.0, case.dt, 10, &zero) {
        Ok(run) => run,
        Err(e) => return stop(r, "physics.at-rest-stays-at-rest", &e),
    };
    let (x_rest, v_rest) = rest.states.last().expect("10 steps").clone();
    let moved = x_rest
        .iter()
        .zip(&x0)
        .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
        .fold(0.0, f64::max);
    let speed = v0
        .iter()
        .chain(&v_rest)
        .map(|v| v[0].abs().max(v[1].abs()))
        .fold(0.0, f64::max);
    let scale = x0
        .iter()
        .map(|p| p[0].abs().max(p[1].abs()))
        .fold(0.0, f64::max);
    r.record(
        "physics.at-rest-stays-at-rest",
        moved <= 1e-12 * (1.0 + scale) && speed <= 1e-12,
        format!(
            "10 unloaded steps from rest: largest displacement {moved:.3e} m (allowed \
             {:.1e}), largest speed {speed:.3e} m/s (allowed 1e-12)",
            1e-12 * (1.0 + scale)
        ),
    );

    // A uniform downward load.
    let load = vec![[0.0, -case.force_per_sample]; n];
    let t1 = 10.0 * case.dt;
    let loaded = match drive(c, t1, case.dt, case.steps, &load) {
        Ok(run) => run,
        Err(e) => return stop(r, "physics.moves-with-load", &e),
    };
    let mid = n / 2;
    let (x1, _) = loaded.states.last().expect("steps > 0");
    // Downward on average over the run (the beam oscillates about its loaded equilibrium).
    let mean_dy = loaded
        .states
        .iter()
        .map(|(x, _)| x[mid][1] - x_rest[mid][1])
        .sum::<f64>()
        / loaded.states.len() as f64;
    r.record(
        "physics.moves-with-load",
        mean_dy < 0.0,
        format!(
            "under {} N down per sample the middle sample moved {mean_dy:.3e} m on average over \
             {} steps (must be < 0; last {:.3e} m)",
            case.force_per_sample,
            case.steps,
            x1[mid][1] - x_rest[mid][1]
        ),
    );

    // Reported velocities against the change of the reported positions.
    let mut worst = 0.0f64;
    let mut worst_at = (0, 0);
    let mut vmax = 0.0f64;
    let mut prev = (&x_rest, &v_rest);
    for (k, (x, v)) in loaded.states.iter().enumerate() {
        for i in 0..n {
            for j in 0..2 {
                let from_x = (x[i][j] - prev.0[i][j]) / case.dt;
                let mean_v = 0.5 * (v[i][j] + prev.1[i][j]);
                let e = (from_x - mean_v).abs();
                if e > worst {
                    worst = e;
                    worst_at = (k, i);
                }
                vmax = vmax.max(v[i][j].abs());
            }
        }
        prev = (x, v);
    }
    let rel = if vmax > 0.0 {
        worst / vmax
    } else {
        f64::INFINITY
    };
    r.record(
        "physics.velocity-matches-positions",
        rel <= case.velocity_tolerance,
        format!(
            "largest |dx/dt - (v0 + v1)/2| = {worst:.3e} m/s (step {}, sample {}), {:.3} % of \
             the largest speed {vmax:.3e} m/s (allowed {} %)",
            worst_at.0,
            worst_at.1,
            100.0 * rel,
            100.0 * case.velocity_tolerance
        ),
    );

    // Work of the interface forces against the change of the stored energy.
    let obs = &loaded.last_observables;
    let get = |name| observable(&names, obs, name);
    let (kinetic, elastic, work) = (
        get("kinetic_energy").unwrap_or(f64::NAN),
        get("elastic_energy").unwrap_or(f64::NAN),
        get("interface_work").unwrap_or(f64::NAN),
    );
    let dissipated = get("damping_dissipation").unwrap_or(0.0);
    let external = get("external_work").unwrap_or(0.0);
    // The loads: what the samples moved, times the constant load.
    let own_work: f64 = loaded.states.last().map_or(0.0, |(x, _)| {
        x.iter()
            .zip(&x_rest)
            .zip(&load)
            .map(|((a, b), f)| f[0] * (a[0] - b[0]) + f[1] * (a[1] - b[1]))
            .sum()
    });
    let stored = kinetic + elastic + dissipated - external;
    let loss = (work - stored) / work;
    let ok = work > 0.0
        && loss >= -1e-9
        && loss <= case.energy_tolerance
        && ((work - own_work).abs() <= 1e-6 * work.abs());
    r.record(
        "physics.work-matches-energy",
        ok,
        format!(
            "interface_work {work:.6e} J (the load times the reported displacements: \
             {own_work:.6e} J), kinetic + elastic + damping - external work {stored:.6e} J: {:.4} % lost (negative: created; allowed \
             0 to {} %, created at most 1e-7 %)",
            100.0 * loss,
            100.0 * case.energy_tolerance
        ),
    );

    // Save, continue; restore, continue again: the same bits.
    let state = scratch.join("beam-conformance.state");
    let t2 = t1 + case.steps as f64 * case.dt;
    let restored = c.save(&state).and_then(|()| {
        let first = drive(c, t2, case.dt, 20, &load)?;
        c.restore(&state)?;
        let second = drive(c, t2, case.dt, 20, &load)?;
        Ok((first.bits, second.bits))
    });
    match restored {
        Ok((a, b)) => {
            let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
            r.record(
                "protocol.save-restore-bit-identical",
                a == b,
                format!(
                    "20 steps after save and after restore: {differ} of {} values differ",
                    a.len()
                ),
            )
        }
        Err(e) => return stop(r, "protocol.save-restore-bit-identical", &e),
    };

    let tm = t2 + 20.0 * case.dt;
    mark_rollback(c, r, hs.marks(), "steps", |c| {
        Ok(drive(c, tm, case.dt, 10, &load)?.bits)
    })?;

    // Routed and unrouted inputs give the same bits.
    let t3 = t2 + 20.0 * case.dt;
    match partner {
        None => r.skip(
            "protocol.routed-equals-unrouted",
            "needs the coupled transport (run over iceoryx2)".into(),
        ),
        Some(_) if !hs.routes() => r.skip(
            "protocol.routed-equals-unrouted",
            "the handshake has no routes capability: the coordinator routes through itself".into(),
        ),
        Some(p) => {
            let routed = routed_equals_unrouted(c, p, &state, t3, case.dt, &load);
            match routed {
                Ok((a, b)) => {
                    let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
                    r.record(
                        "protocol.routed-equals-unrouted",
                        a == b,
                        format!("10 steps, force routed from the partner's replies and carried: {differ} of {} values differ", a.len()),
                    );
                }
                Err(e) => return stop(r, "protocol.routed-equals-unrouted", &e),
            }
        }
    }

    // An impossible step is refused and changes nothing.
    let before = c
        .save(&state)
        .and_then(|()| drive(c, t3, case.dt, 1, &load))
        .and_then(|run| c.restore(&state).map(|()| run.bits));
    let before = match before {
        Ok(b) => b,
        Err(e) => return stop(r, "protocol.bad-step-refused", &e),
    };
    let mut accepted = Vec::new();
    for bad in [0.0, -case.dt, f64::NAN] {
        match c
            .start(true, t3, bad, &[(Field::Force, &load)], kinematics())
            .and_then(|()| c.finish())
        {
            Err(CallError::Discarded { .. } | CallError::Failed { .. }) => {}
            other => accepted.push(format!("dt = {bad}: {other:?}")),
        }
    }
    r.record(
        "protocol.bad-step-refused",
        accepted.is_empty(),
        if accepted.is_empty() {
            "steps of 0, -dt and NaN were discarded or failed".into()
        } else {
            format!("accepted: {}", accepted.join("; "))
        },
    );
    match drive(c, t3, case.dt, 1, &load) {
        Ok(after) => r.record(
            "protocol.refused-step-leaves-state",
            after.bits == before,
            "the step after the refused ones gives the bits it gave before them".into(),
        ),
        Err(e) => return stop(r, "protocol.refused-step-leaves-state", &e),
    };

    // A snapshot of something else is refused.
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

/// From the current state (saved to `state`), 10 steps with the force carried, and again
/// (restored) with the force routed from the partner's replies: the bits of both. Ends restored.
fn routed_equals_unrouted<L: Link>(
    c: &mut Client<L>,
    partner: &mut dyn Partner,
    state: &Path,
    t0: f64,
    dt: f64,
    load: &[[f64; 2]],
) -> Result<(Vec<u64>, Vec<u64>), String> {
    let e = |e: CallError| e.to_string();
    c.save(state).map_err(e)?;
    let carried = drive(c, t0, dt, 10, load).map_err(e)?;
    c.restore(state).map_err(e)?;
    c.connect(partner.name()).map_err(e)?;
    let mut routed = Run {
        bits: Vec::new(),
        states: Vec::new(),
        last_observables: Vec::new(),
    };
    let data: Vec<f64> = load.iter().flatten().copied().collect();
    for k in 0..10u64 {
        let mut h = Header::new(Kind::Ok);
        h.seq = 1000 + k;
        h.t = t0 + k as f64 * dt;
        h.dt = dt;
        h.outputs = FieldSet::of(&[Field::Force]).0;
        h.vertices = load.len() as u32;
        partner.reply(&h, &data)?;
        c.start_routed(
            true,
            t0 + k as f64 * dt,
            dt,
            &[],
            &[Route::copy(Field::Force, Field::Force, 1000 + k)],
            kinematics(),
        )
        .map_err(e)?;
        c.finish().map_err(e)?;
        collect(c, &mut routed);
    }
    // Back to the state before, so the suite goes on from where it was.
    c.restore(state).map_err(e)?;
    Ok((carried.bits, routed.bits))
}

/// The scene `coordinator conform` gives a beam unless told otherwise: the 0.5 m clamped
/// aluminium strip of the CalculiX reference data, 20 elements, steps of 0.1 ms.
pub const DEFAULT_BEAM_SCENE: &str = concat!(
    "duration = 0.01\n",
    fem_solver::reference_strip!(),
    "elements = 20\nsamples_per_element = 2\n[coupling]\ndt = 1e-4\n"
);

/// The partner a suite over iceoryx2 plays: the stand-in participant of `role`, whose replies
/// the suite writes (for the routing checks).
struct StandIn(interface::ipc::FakePartner, crate::registry::Role);

impl Partner for StandIn {
    fn reply(&mut self, header: &Header, data: &[f64]) -> Result<(), String> {
        self.0.reply(header, data).map_err(|e| e.to_string())
    }
    fn name(&self) -> &str {
        self.1.name()
    }
}

/// Run the beam suite on `solver` (a built-in name or an executable) as a process over
/// iceoryx2, started as a coupled run starts it with the resolved `scene` (written to `dir`),
/// with a stand-in DEM whose replies the suite writes (for the routing check). Adds the
/// process's exit after `Terminate` as `protocol.clean-exit`.
pub fn beam_process(
    solver: &str,
    scene: &crate::Scene,
    dir: &Path,
    case: &BeamCase,
) -> Result<Report, String> {
    over_iceoryx2(
        solver,
        scene,
        dir,
        crate::registry::Role::Beam,
        |c, partner| beam_side(c, dir, case, Some(partner)),
    )
}

/// Start `solver` as the `role` participant of a coupled run of `scene` (written to `dir`),
/// with the services of its partner's role open and played by a stand-in, run `suite` on it,
/// and add the process's exit after `Terminate` as `protocol.clean-exit`. The harness of both
/// suites' process runs.
pub(crate) fn over_iceoryx2(
    solver: &str,
    scene: &crate::Scene,
    dir: &Path,
    role: crate::registry::Role,
    suite: impl FnOnce(&mut Client<interface::ipc::IpcLink>, &mut dyn Partner) -> Report,
) -> Result<Report, String> {
    use crate::launch::Fleet;
    use crate::registry::Role;
    use interface::ipc::{FakePartner, IpcLink, Wait};
    use std::time::Duration;

    let other = match role {
        Role::Beam => Role::Dem,
        Role::Dem => Role::Beam,
    };
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let file = scene
        .write_to(dir)
        .map_err(|e| format!("cannot write the scene into {}: {e}", dir.display()))?;
    let wait = Wait::Poll {
        spin: Duration::from_micros(30),
    };
    let mut fleet = Fleet::new();
    // The partner's services, so the participant can subscribe to its replies; no partner
    // process runs.
    let _partner_services = IpcLink::create(&fleet.domain, other.name(), wait, Box::new(|| Ok(())))
        .map_err(|e| e.to_string())?;
    let mut partner = StandIn(
        FakePartner::open(&fleet.domain, other.name()).map_err(|e| e.to_string())?,
        other,
    );
    let link = fleet
        .launch(role, solver, &file, dir, wait, wait)
        .map_err(|e| {
            format!(
                "cannot start `{solver}` as the {} participant: {e}",
                role.name()
            )
        })?;
    let mut c = Client::new(role.name(), link);
    let mut report = suite(&mut c, &mut partner);
    drop(c);
    let terminated = report
        .get("protocol.terminate")
        .is_some_and(|t| t.status == Status::Pass);
    let ended = fleet.wait_all(Duration::from_secs(5));
    if terminated {
        let status = ended.iter().find(|(r, _)| *r == role).map(|(_, s)| *s);
        report.record(
            "protocol.clean-exit",
            status.is_some_and(|s| s.success()),
            match status {
                Some(s) => format!("after Terminate the process {}", crate::launch::describe(s)),
                None => "after Terminate the process did not end within 5 s".into(),
            },
        );
    }
    Ok(report)
}
