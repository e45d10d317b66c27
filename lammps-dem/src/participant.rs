//! [`LammpsParticipant`]: the granular role of [`interface::Participant`] on LAMMPS.
//!
//! The beam's surface is a chain of frozen boundary particles (atom type 2), one per interface
//! vertex, of radius `R = BOUNDARY_RADIUS_FACTOR x` the smallest vertex spacing, centred `R`
//! below its vertex along the surface normal, so its top passes through the vertex. Within a
//! window the vertices move linearly from the window's start to its end, as in dem-solver: a
//! `fix external` callback (`gleb_boundary`, after the pair forces, before `fix freeze` zeroes
//! them) reads each boundary particle's force at every substep and places the chain for the
//! next one. The force handed over is the trapezoidal sum of the substeps' forces over the
//! window (the first from the step before), exactly the impulse velocity Verlet gave the disks,
//! divided by the window: momentum is handed over exactly.
//!
//! Wall forces come from force probes: a `fix external` before the first wall and one after
//! each (`gleb_w`, `gleb_wK`) sum the disks' forces; wall K's force on the disks is the
//! difference across it.
//!
//! State: LAMMPS cannot hand back its contact history (it lives in `fix NEIGH_HISTORY`), so a
//! snapshot is the list of windows taken since the start, and a restore builds the layer again
//! and replays them. LAMMPS on a given number of ranks is deterministic, so the restored state
//! is the same to the bit; the price is a restore that costs the run so far (none when nothing
//! was taken since the snapshot).
//!
//! Windows of another length (step rejection) and windows that do not start where the last one
//! ended (a jump: the DEM-first and parallel schemes) are run with a setup (`pre yes`): after a
//! `timestep` for the first, since LAMMPS's integrator reads the step at its init; a change of
//! step keeps the last step's forces on the disks, a jump takes those evaluated at its start,
//! as dem-solver does.

// The fix external callback dereferences the state it was registered with.
#![allow(unsafe_code)]

use std::ffi::{c_int, c_void};
use std::path::PathBuf;

use interface::snapshot;
use interface::{Declaration, Field, FieldSet, Participant, ParticipantError, StepOutcome};
use serde::{Deserialize, Serialize};

use crate::lammps::{self, Lammps, Rows, Tag};
use crate::translate::{BOUNDARY_RADIUS_FACTOR, BOUNDARY_TYPE, DISK_TYPE, Plan};

fn perr(e: impl std::fmt::Display) -> ParticipantError {
    ParticipantError::new(e.to_string())
}

/// One window as the coordinator gave it: what a replay needs. `start` is `None` for a window
/// that starts where the last one ended (all but the first and those after a jump), which
/// halves the log a mark encodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct WindowRecord {
    start: Option<Vec<[f64; 2]>>,
    end: Vec<[f64; 2]>,
    dt: f64,
}

/// The same positions to the bit (`==` would take -0.0 for 0.0, which a replay need not).
fn same_bits(a: &[[f64; 2]], b: &[[f64; 2]]) -> bool {
    a.len() == b.len()
        && a.iter()
            .flatten()
            .zip(b.iter().flatten())
            .all(|(x, y)| x.to_bits() == y.to_bits())
}

impl WindowRecord {
    /// The same window to the bit.
    fn same_bits(&self, other: &WindowRecord) -> bool {
        let starts = match (&self.start, &other.start) {
            (None, None) => true,
            (Some(a), Some(b)) => same_bits(a, b),
            _ => false,
        };
        starts && same_bits(&self.end, &other.end) && self.dt.to_bits() == other.dt.to_bits()
    }
}

/// What a snapshot holds.
#[derive(Debug, Clone, Deserialize)]
pub(crate) struct Snapshot {
    tag: String,
    fingerprint: u64,
    windows: Vec<WindowRecord>,
    pending: Pending,
}

/// A [`Snapshot`] borrowed from the participant, so a mark encodes the log without copying it
/// first (the same bytes: serde writes a slice as it writes a `Vec`).
#[derive(Serialize)]
struct SnapshotOf<'a> {
    tag: &'a str,
    fingerprint: u64,
    windows: &'a [WindowRecord],
    pending: &'a Pending,
}

/// 2: a window's start only where it is not the last one's end.
const TAG: &str = "lammps-dem window log 2";

/// The window's start and end positions as read, before the step.
type Pending = (Option<Vec<[f64; 2]>>, Option<Vec<[f64; 2]>>);

/// What the callbacks read and write: the window's boundary motion and the force accounts.
struct Shared {
    handle: *mut c_void,
    disks: usize,
    vertices: usize,
    walls: usize,
    radius: f64,
    /// Window start and end of the vertices.
    start: Vec<[f64; 2]>,
    end: Vec<[f64; 2]>,
    /// Step number before the window's first step, and its substeps.
    step0: i64,
    substeps: usize,
    /// Sum of this rank's disks' forces at each probe (before the walls, after each wall).
    probe: Vec<[f64; 2]>,
    /// Force on each boundary particle and on each wall at the last force evaluation, N (this
    /// rank's share: its own atoms'; summed over the ranks once per window).
    last_boundary: Vec<[f64; 2]>,
    last_wall: Vec<[f64; 2]>,
    /// Trapezoidal sums over the window (in units of substeps: divide by `substeps`).
    sum_boundary: Vec<[f64; 2]>,
    sum_wall: Vec<[f64; 2]>,
    /// This window's setup (a change of step) keeps the last step's forces and torques on the
    /// disks, `kept[id - 1]` (fx, fy, fz, tx, ty, tz), instead of those it evaluated.
    keep: bool,
    kept: Vec<[f64; 6]>,
    /// Callbacks so far (a check that LAMMPS calls back at all).
    calls: u64,
}

/// One probe of [`Shared`]: the stage it sums (0 before the walls, K + 1 after wall K), or the
/// boundary callback.
struct Probe {
    shared: *mut Shared,
    stage: Option<usize>,
}

/// Centre, velocity of the centre and spin of the boundary particles at fraction `s` of the
/// window (the vertices at `start + s (end - start)`).
fn chain(sh: &Shared, s: f64) -> Vec<[f64; 2]> {
    let n = sh.vertices;
    let p: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            let (a, b) = (sh.start[k], sh.end[k]);
            [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]
        })
        .collect();
    (0..n)
        .map(|k| {
            let (l, r) = (p[k.saturating_sub(1)], p[(k + 1).min(n - 1)]);
            let (tx, ty) = (r[0] - l[0], r[1] - l[1]);
            let len = tx.hypot(ty);
            // The normal on the disks' side: left of the left-to-right tangent.
            let (nx, ny) = (-ty / len, tx / len);
            [p[k][0] - sh.radius * nx, p[k][1] - sh.radius * ny]
        })
        .collect()
}

fn angles(v: &[[f64; 2]]) -> Vec<f64> {
    let n = v.len();
    (0..n)
        .map(|k| {
            let (l, r) = (v[k.saturating_sub(1)], v[(k + 1).min(n - 1)]);
            (r[1] - l[1]).atan2(r[0] - l[0])
        })
        .collect()
}

/// The local index of each boundary particle owned by this process (`None`: another rank's).
fn boundary_locals(sh: &Shared, ids: *mut Tag, nlocal: usize) -> Vec<Option<usize>> {
    let mut out = vec![None; sh.vertices];
    for i in 0..nlocal {
        let id = lammps::id_at(ids, i) as usize;
        if id > sh.disks {
            out[id - sh.disks - 1] = Some(i);
        }
    }
    out
}

/// Place this process's boundary particles at fraction `s` of the window.
fn place(sh: &Shared, lmp_x: Rows, locals: &[Option<usize>], s: f64) {
    for (c, i) in chain(sh, s).into_iter().zip(locals) {
        if let Some(i) = *i {
            lmp_x.set(i, 0, c[0]);
            lmp_x.set(i, 1, c[1]);
        }
    }
}

extern "C" fn callback(
    ptr: *mut c_void,
    step: i64,
    nlocal: c_int,
    ids: *mut Tag,
    x: *mut *mut f64,
    fext: *mut *mut f64,
) {
    // SAFETY: `ptr` is the `Probe` registered with this fix, alive as long as the instance;
    // LAMMPS calls back on this thread, inside `lammps_command`, while no Rust reference to
    // `Shared` is held.
    let probe = unsafe { &*(ptr as *const Probe) };
    // SAFETY: `shared` is the engine's boxed state, alive as long as the instance, and only
    // this callback touches it while LAMMPS runs.
    let sh = unsafe { &mut *probe.shared };
    sh.calls += 1;
    let nlocal = nlocal as usize;
    let handle = sh.handle;
    let f = Rows(lammps_extract_f(handle));
    let fext = Rows(fext);
    let locals = boundary_locals(sh, ids, nlocal);
    // The external force this fix adds to its group (the boundary particles; LAMMPS does not
    // initialise it): none.
    for i in locals.iter().flatten() {
        for c in 0..3 {
            fext.set(*i, c, 0.0);
        }
    }
    let type_of = lammps_types(handle);
    if let Some(stage) = probe.stage {
        let mut s = [0.0; 2];
        for i in 0..nlocal {
            if lammps::id_at(type_of, i) == DISK_TYPE {
                s[0] += f.get(i, 0);
                s[1] += f.get(i, 1);
            }
        }
        sh.probe[stage] = s;
        return;
    }
    // The boundary: forces at this evaluation, step `j` of the window. Step 0 is a setup (the
    // first `run 0`, or a run after a change of step or a jump of the boundary, which
    // evaluates the forces again): the forces the first half kick uses, the trapezoid's first
    // term.
    let j = (step - sh.step0) as usize;
    if j == 0 && sh.keep {
        // A change of step without a jump: the disks start the window with the forces of the
        // last step, as a continued run would (the freeze and enforce2d after this fix leave
        // them as they were), and the trapezoid's first term stays the last step's.
        let torque = Rows(lammps_extract_torque(handle));
        for i in 0..nlocal {
            let id = lammps::id_at(ids, i) as usize;
            if (1..=sh.disks).contains(&id) {
                let k = sh.kept[id - 1];
                for c in 0..3 {
                    f.set(i, c, k[c]);
                    torque.set(i, c, k[3 + c]);
                }
            }
        }
        place(sh, Rows(x), &locals, 1.0 / sh.substeps as f64);
        return;
    }
    let last = j == sh.substeps;
    let account = |sum: &mut [f64; 2], latest: &mut [f64; 2], f: [f64; 2]| {
        if j == 0 {
            *sum = [0.5 * f[0], 0.5 * f[1]];
        } else {
            let weight = if last { 0.5 } else { 1.0 };
            sum[0] += weight * f[0];
            sum[1] += weight * f[1];
        }
        if j == 0 || last {
            *latest = f;
        }
    };
    let mut forces = vec![0.0; 2 * sh.vertices];
    for (k, i) in locals.iter().enumerate() {
        if let Some(i) = *i {
            forces[2 * k] = f.get(i, 0);
            forces[2 * k + 1] = f.get(i, 1);
        }
    }
    for k in 0..sh.vertices {
        let fk = [forces[2 * k], forces[2 * k + 1]];
        account(&mut sh.sum_boundary[k], &mut sh.last_boundary[k], fk);
    }
    for w in 0..sh.walls {
        // What the disks exert on the wall: minus the wall's force on them.
        let fw = [
            -(sh.probe[w + 1][0] - sh.probe[w][0]),
            -(sh.probe[w + 1][1] - sh.probe[w][1]),
        ];
        account(&mut sh.sum_wall[w], &mut sh.last_wall[w], fw);
    }
    if j < sh.substeps {
        place(sh, Rows(x), &locals, (j + 1) as f64 / sh.substeps as f64);
    }
}

fn lammps_extract_f(handle: *mut c_void) -> *mut *mut f64 {
    Lammps::borrowed(handle).vec3("f").0
}

fn lammps_extract_torque(handle: *mut c_void) -> *mut *mut f64 {
    Lammps::borrowed(handle).vec3("torque").0
}

fn lammps_types(handle: *mut c_void) -> *mut Tag {
    Lammps::borrowed(handle).ints("type")
}

/// One LAMMPS instance at a time in a process: they share `MPI_COMM_WORLD`, which the MPI
/// library was not initialised to use from several threads (tests run in threads).
static ONE_INSTANCE: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// A running LAMMPS instance with its callback state.
struct Engine {
    lmp: Lammps,
    shared: Box<Shared>,
    _probes: Vec<Probe>,
    substep: f64,
    initial: Vec<[f64; 2]>,
    /// Held while the instance lives (dropped after it: fields drop in order).
    _alone: std::sync::MutexGuard<'static, ()>,
}

/// The granular layer on LAMMPS as a coupling participant.
pub struct LammpsParticipant {
    plan: Plan,
    out_dir: Option<PathBuf>,
    vertices: Option<usize>,
    pending: Pending,
    windows: Vec<WindowRecord>,
    engine: Option<Engine>,
    // The ledger, from the windows.
    forces: Vec<[f64; 2]>,
    wall_forces: Vec<[f64; 2]>,
    boundary_work: f64,
    time: f64,
    /// Windows replayed by restores so far (what rollbacks have cost, in windows).
    replayed: u64,
}

impl LammpsParticipant {
    /// The participant for `plan`; frames and `dem.json` (and LAMMPS's log and input) go to
    /// `out_dir` if given. LAMMPS starts at the first step, when the boundary is known.
    pub fn new(plan: Plan, out_dir: Option<PathBuf>) -> Self {
        let walls = plan.walls.len();
        Self {
            plan,
            out_dir,
            vertices: None,
            pending: (None, None),
            windows: Vec::new(),
            engine: None,
            forces: Vec::new(),
            wall_forces: vec![[0.0; 2]; walls],
            boundary_work: 0.0,
            time: 0.0,
            replayed: 0,
        }
    }

    /// The plan it runs.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// The largest substep accepted ([`Plan::max_substep`]).
    pub fn max_substep(&self) -> f64 {
        self.plan.max_substep()
    }

    fn fingerprint(&self) -> u64 {
        let mut bytes = Vec::new();
        for d in &self.plan.disks {
            for v in [d.x, d.y, d.radius, d.density, d.vx, d.vy, d.omega] {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
        bytes.extend_from_slice(format!("{:?}", self.plan.law).as_bytes());
        snapshot::checksum(&bytes)
    }

    fn start(&mut self, first: &[[f64; 2]], substep: f64) -> Result<Engine, ParticipantError> {
        let plan = &self.plan;
        let nv = first.len();
        let spacing = first
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .fold(f64::INFINITY, f64::min);
        if spacing.is_nan() || spacing <= 0.0 {
            return Err(perr("two interface vertices coincide"));
        }
        let radius = BOUNDARY_RADIUS_FACTOR * spacing;
        let mut shared = Box::new(Shared {
            handle: std::ptr::null_mut(),
            disks: plan.disks.len(),
            vertices: nv,
            walls: plan.walls.len(),
            radius,
            start: first.to_vec(),
            end: first.to_vec(),
            step0: 0,
            substeps: plan.substeps,
            probe: vec![[0.0; 2]; plan.walls.len() + 1],
            last_boundary: vec![[0.0; 2]; nv],
            last_wall: vec![[0.0; 2]; plan.walls.len()],
            sum_boundary: vec![[0.0; 2]; nv],
            sum_wall: vec![[0.0; 2]; plan.walls.len()],
            keep: false,
            kept: Vec::new(),
            calls: 0,
        });
        let centres = chain(&shared, 0.0);
        // The box: everything with a margin of the layer's size (shrink-wrapped with this as
        // its minimum, so no atom is lost).
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        fn grow(lo: &mut [f64; 2], hi: &mut [f64; 2], p: [f64; 2], r: f64) {
            for a in 0..2 {
                lo[a] = lo[a].min(p[a] - r);
                hi[a] = hi[a].max(p[a] + r);
            }
        }
        for d in &plan.disks {
            grow(&mut lo, &mut hi, [d.x, d.y], d.radius);
        }
        for c in &centres {
            grow(&mut lo, &mut hi, *c, radius);
        }
        for w in &plan.walls {
            let p = if w.axis == 'x' {
                [w.at, lo[1]]
            } else {
                [lo[0], w.at]
            };
            grow(&mut lo, &mut hi, p, 0.0);
        }
        let margin = 0.25 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let lo = [lo[0] - margin, lo[1] - margin];
        let hi = [hi[0] + margin, hi[1] + margin];
        let log = match &self.out_dir {
            Some(d) => {
                std::fs::create_dir_all(d).map_err(|e| perr(format!("{}: {e}", d.display())))?;
                d.join("lammps.log").display().to_string()
            }
            None => "none".into(),
        };
        let alone = ONE_INSTANCE.lock().unwrap_or_else(|e| e.into_inner());
        let lmp = Lammps::open(&["-screen", "none", "-log", &log, "-nocite"]).map_err(perr)?;
        shared.handle = lmp.raw();
        let mut script = plan.box_commands(lo, hi);
        lmp.commands(&script);
        // The atoms: disks 1..=n, then the boundary particles.
        let n = plan.disks.len() + nv;
        let ids: Vec<Tag> = (1..=n as Tag).collect();
        let mut types = vec![DISK_TYPE; plan.disks.len()];
        types.resize(n, BOUNDARY_TYPE);
        let mut x = Vec::with_capacity(3 * n);
        let mut v = Vec::with_capacity(3 * n);
        for d in &plan.disks {
            x.extend([d.x, d.y, 0.0]);
            v.extend([d.vx, d.vy, 0.0]);
        }
        for c in &centres {
            x.extend([c[0], c[1], 0.0]);
            v.extend([0.0; 3]);
        }
        // Every rank passes every atom; each keeps those in its part of the box.
        lmp.create_atoms(&ids, &types, &x, &v);
        if lmp.natoms() as usize != n {
            return Err(perr(format!(
                "LAMMPS created {} of {n} atoms (box [{lo:?}, {hi:?}])",
                lmp.natoms()
            )));
        }
        let (r, m, om) = (lmp.scalar("radius"), lmp.scalar("rmass"), lmp.vec3("omega"));
        let lids = lmp.ids();
        for i in 0..lmp.nlocal() {
            let id = lammps::id_at(lids, i) as usize;
            if id <= plan.disks.len() {
                let d = &plan.disks[id - 1];
                lammps::set_at(r, i, d.radius);
                lammps::set_at(m, i, plan.mass(d));
                om.set(i, 2, d.omega);
            } else {
                lammps::set_at(r, i, radius);
                lammps::set_at(m, i, 1.0);
            }
        }
        let model = plan.model_commands(substep);
        lmp.commands(&model);
        script += &format!(
            "# {n} atoms: {} disks, {nv} boundary particles of radius {radius:e} m\n",
            plan.disks.len()
        );
        script += &model;
        let mut probes = Vec::new();
        let sp: *mut Shared = &mut *shared;
        let mut fixes: Vec<(String, Option<usize>)> = Vec::new();
        if !plan.walls.is_empty() {
            fixes.push(("gleb_w".into(), Some(0)));
            for k in 0..plan.walls.len() {
                fixes.push((format!("gleb_w{k}"), Some(k + 1)));
            }
        }
        fixes.push(("gleb_boundary".into(), None));
        for (_, stage) in &fixes {
            probes.push(Probe {
                shared: sp,
                stage: *stage,
            });
        }
        // Registered once the vector no longer grows, so the addresses stay.
        for ((id, _), p) in fixes.iter().zip(probes.iter_mut()) {
            lmp.set_callback(id, callback, (p as *mut Probe).cast());
        }
        // The setup: forces at the start (the first half kick's), nothing moves.
        lmp.command("run 0 post no");
        script += "run 0 post no\n";
        if let Some(d) = &self.out_dir {
            let p = d.join("lammps.in");
            std::fs::write(&p, &script).map_err(|e| perr(format!("{}: {e}", p.display())))?;
        }
        if shared.calls == 0 {
            return Err(perr("LAMMPS did not call the boundary back at the setup"));
        }
        let initial = plan.disks.iter().map(|d| [d.x, d.y]).collect();
        Ok(Engine {
            lmp,
            shared,
            _probes: probes,
            substep,
            initial,
            _alone: alone,
        })
    }

    /// Take one window: the boundary from `start` to `end` over `dt`.
    fn advance(
        &mut self,
        start: &[[f64; 2]],
        end: &[[f64; 2]],
        dt: f64,
    ) -> Result<(), ParticipantError> {
        let n = self.plan.substeps;
        let sub = dt / n as f64;
        if self.engine.is_none() {
            let e = self.start(start, sub)?;
            self.engine = Some(e);
        }
        let eng = self.engine.as_mut().expect("started above");
        // A window of another length (step rejection): LAMMPS 2022's fix nve/sphere and fix
        // wall/gran read the step at their init, which a continued run (`pre no`) skips, so
        // the run after `timestep` is set up again (`pre yes`: the fixes re-initialised, the
        // forces evaluated again at the window's start; pair granular and wall/gran do not
        // advance the contact history at a setup). The setup's forces would see the disks'
        // full-step velocity where the last step's dashpots saw the half-step one, so they
        // are replaced by the last step's (`Shared::keep`), as dem-solver keeps its own.
        let new_step = eng.substep != sub;
        if new_step {
            eng.lmp.command(&format!("timestep {sub:e}"));
            eng.substep = sub;
        }
        // A window that does not start where the last one ended (a scheme that predicts the
        // beam's motion, DEM first or parallel, then corrects it): the chain jumps to the new
        // start, and the forces are evaluated again there, as dem-solver does after a jump;
        // where a setup would change the walls (`Plan::walls_survive_a_setup`) the run goes on
        // with the forces of the last step instead. Serial beam-first and implicit windows
        // follow on from each other and take neither path: one continuous run.
        let jump = eng.shared.end != start && self.plan.walls_survive_a_setup();
        let restart = new_step || jump;
        let keep = new_step && !jump;
        if keep {
            // The last step's forces and torques, by id: the setup may move atoms between
            // ranks, so each rank hands its own and every rank gets all.
            let (f, t, ids) = (eng.lmp.vec3("f"), eng.lmp.vec3("torque"), eng.lmp.ids());
            let disks = self.plan.disks.len();
            let mut kept = vec![[0.0; 6]; disks];
            for i in 0..eng.lmp.nlocal() {
                let id = lammps::id_at(ids, i) as usize;
                if (1..=disks).contains(&id) {
                    for c in 0..3 {
                        kept[id - 1][c] = f.get(i, c);
                        kept[id - 1][3 + c] = t.get(i, c);
                    }
                }
            }
            crate::mpi::sum(kept.as_flattened_mut());
            eng.shared.kept = kept;
        }
        eng.shared.keep = keep;
        {
            let sh = &mut *eng.shared;
            sh.start = start.to_vec();
            sh.end = end.to_vec();
            sh.step0 = eng.lmp.timestep();
            sh.substeps = n;
            for k in 0..sh.vertices {
                sh.sum_boundary[k] = [0.5 * sh.last_boundary[k][0], 0.5 * sh.last_boundary[k][1]];
            }
            for w in 0..sh.walls {
                sh.sum_wall[w] = [0.5 * sh.last_wall[w][0], 0.5 * sh.last_wall[w][1]];
            }
            // The chain's velocity and spin over the window; its place for the first substep.
            let c0 = chain(sh, 0.0);
            let c1 = chain(sh, 1.0);
            let (a0, a1) = (angles(start), angles(end));
            let (x, v, om) = (eng.lmp.vec3("x"), eng.lmp.vec3("v"), eng.lmp.vec3("omega"));
            let locals = boundary_locals(sh, eng.lmp.ids(), eng.lmp.nlocal());
            for (k, i) in locals.iter().enumerate() {
                if let Some(i) = *i {
                    v.set(i, 0, (c1[k][0] - c0[k][0]) / dt);
                    v.set(i, 1, (c1[k][1] - c0[k][1]) / dt);
                    om.set(i, 2, (a1[k] - a0[k]) / dt);
                }
            }
            // After a change of step or a jump the setup's callback places the chain for the
            // first substep (after a jump, with the forces evaluated at the window's start);
            // otherwise it is placed here.
            place(sh, x, &locals, if restart { 0.0 } else { 1.0 / n as f64 });
        }
        let pre = if restart { "yes" } else { "no" };
        eng.lmp.command(&format!("run {n} pre {pre} post no"));
        let sh = &*eng.shared;
        let inv = 1.0 / n as f64;
        // Each rank summed its own atoms' share over the window (the trapezoidal sums are
        // linear): one reduction per window gives the whole layer's.
        let mut sums: Vec<f64> = sh
            .sum_boundary
            .iter()
            .chain(&sh.sum_wall)
            .flatten()
            .copied()
            .collect();
        crate::mpi::sum(&mut sums);
        let (b, w) = sums.split_at(2 * sh.vertices);
        self.forces = b.chunks(2).map(|f| [f[0] * inv, f[1] * inv]).collect();
        self.wall_forces = w.chunks(2).map(|f| [f[0] * inv, f[1] * inv]).collect();
        for (k, f) in self.forces.iter().enumerate() {
            self.boundary_work -=
                f[0] * (end[k][0] - start[k][0]) + f[1] * (end[k][1] - start[k][1]);
        }
        self.time += dt;
        Ok(())
    }

    /// Kinetic energy (translation and rotation, `I = m r^2 / 2`), gravity's work since the
    /// start, J.
    fn energies(&self) -> (f64, f64) {
        let Some(eng) = &self.engine else {
            let k = self
                .plan
                .disks
                .iter()
                .map(|d| {
                    let m = self.plan.mass(d);
                    0.5 * m * (d.vx * d.vx + d.vy * d.vy)
                        + 0.25 * m * d.radius * d.radius * d.omega * d.omega
                })
                .sum();
            return (k, 0.0);
        };
        let l = &eng.lmp;
        let (x, v, om, m, r, ids) = (
            l.vec3("x"),
            l.vec3("v"),
            l.vec3("omega"),
            l.scalar("rmass"),
            l.scalar("radius"),
            l.ids(),
        );
        let g = self.plan.gravity;
        let (mut ke, mut wg) = (0.0, 0.0);
        for i in 0..l.nlocal() {
            let id = lammps::id_at(ids, i) as usize;
            if id > self.plan.disks.len() {
                continue;
            }
            let (mi, ri) = (lammps::at(m, i), lammps::at(r, i));
            let (vx, vy, w) = (v.get(i, 0), v.get(i, 1), om.get(i, 2));
            ke += 0.5 * mi * (vx * vx + vy * vy) + 0.25 * mi * ri * ri * w * w;
            let x0 = eng.initial[id - 1];
            wg += mi * (g[0] * (x.get(i, 0) - x0[0]) + g[1] * (x.get(i, 1) - x0[1]));
        }
        let mut both = [ke, wg];
        crate::mpi::sum(&mut both);
        (both[0], both[1])
    }

    /// The disks' state in scene order: x, y, vx, vy, omega (gathered from every rank: all
    /// call it together).
    pub fn disks(&self) -> Vec<[f64; 5]> {
        let Some(eng) = &self.engine else {
            return self
                .plan
                .disks
                .iter()
                .map(|d| [d.x, d.y, d.vx, d.vy, d.omega])
                .collect();
        };
        let l = &eng.lmp;
        let (x, v, om, ids) = (l.vec3("x"), l.vec3("v"), l.vec3("omega"), l.ids());
        let mut out = vec![[0.0; 5]; self.plan.disks.len()];
        for i in 0..l.nlocal() {
            let id = lammps::id_at(ids, i) as usize;
            if id <= self.plan.disks.len() {
                out[id - 1] = [
                    x.get(i, 0),
                    x.get(i, 1),
                    v.get(i, 0),
                    v.get(i, 1),
                    om.get(i, 2),
                ];
            }
        }
        crate::mpi::sum(out.as_flattened_mut());
        out
    }

    /// Windows replayed by restores so far: a restore to the state the instance already holds
    /// replays none.
    pub fn windows_replayed(&self) -> u64 {
        self.replayed
    }

    /// The window-averaged force on each wall, N.
    pub fn wall_forces(&self) -> &[[f64; 2]] {
        &self.wall_forces
    }

    /// The snapshot in `bytes`, if it is one of this scene's.
    pub(crate) fn check_snapshot(&self, bytes: &[u8]) -> Result<Snapshot, ParticipantError> {
        let s: Snapshot = snapshot::decode(bytes).map_err(perr)?;
        if s.tag != TAG || s.fingerprint != self.fingerprint() {
            return Err(perr(
                "the snapshot is not of this lammps-dem scene (another layer or contact law)",
            ));
        }
        Ok(s)
    }

    /// The energy in the normal springs and the largest overlap at the present state (the
    /// disks gathered from every rank: all call it together).
    fn springs(&self) -> crate::springs::Springs {
        let disks: Vec<[f64; 3]> = self
            .disks()
            .iter()
            .zip(&self.plan.disks)
            .map(|(s, d)| [s[0], s[1], d.radius])
            .collect();
        // The boundary particles sit where the last window ended (none before the first).
        let (boundary, radius) = match &self.engine {
            Some(eng) => (chain(&eng.shared, 1.0), eng.shared.radius),
            None => (Vec::new(), 0.0),
        };
        crate::springs::normal_springs(
            &disks,
            &boundary,
            radius,
            &self.plan.walls,
            self.plan.law.kn,
        )
    }

    /// dem-solver's names (`dem_solver::participant::OBSERVABLES`) for what lammps-dem has: no
    /// `dissipated_energy` and no `contacts`.
    fn observable_names(&self) -> Vec<String> {
        let mut v: Vec<String> = [
            "kinetic_energy",
            "stored_energy",
            "gravity_work",
            "boundary_work",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for k in 0..self.plan.walls.len() {
            v.push(format!("wall{k}_fx"));
            v.push(format!("wall{k}_fy"));
        }
        v.push("max_overlap_ratio".into());
        v
    }
}

impl Participant for LammpsParticipant {
    fn name(&self) -> &str {
        "dem"
    }

    fn source_id(&self) -> u64 {
        crate::SOURCE_ID
    }

    fn declare(&self) -> Declaration {
        Declaration {
            vertices: None,
            provides: FieldSet::of(&[Field::Force]),
            needs: FieldSet::of(&[Field::WindowStart, Field::WindowEnd]),
            observables: self.observable_names(),
        }
    }

    fn initialize(&mut self, vertices: usize) -> Result<(), ParticipantError> {
        if vertices < 2 {
            return Err(perr(format!(
                "the deformable boundary needs at least 2 vertices, the partner offers {vertices}"
            )));
        }
        self.vertices = Some(vertices);
        self.forces = vec![[0.0; 2]; vertices];
        Ok(())
    }

    fn read(&mut self, field: Field, data: &[[f64; 2]]) -> Result<(), ParticipantError> {
        let n = self
            .vertices
            .ok_or_else(|| perr("read before initialize"))?;
        if data.len() != n {
            return Err(perr(format!(
                "{field}: {} vertices, expected {n}",
                data.len()
            )));
        }
        if data.iter().flatten().any(|v| !v.is_finite()) {
            return Err(perr(format!("{field}: non-finite vertex position")));
        }
        match field {
            Field::WindowStart => self.pending.0 = Some(data.to_vec()),
            Field::WindowEnd => self.pending.1 = Some(data.to_vec()),
            other => return Err(perr(format!("lammps-dem does not read {other}"))),
        }
        Ok(())
    }

    fn do_step(&mut self, _t: f64, dt: f64) -> Result<StepOutcome, ParticipantError> {
        let (Some(start), Some(end)) = (self.pending.0.clone(), self.pending.1.clone()) else {
            return Err(perr(
                "do_step before the window's start and end positions were read",
            ));
        };
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(perr(format!(
                "step must be positive and finite, got {dt} s"
            )));
        }
        let sub = dt / self.plan.substeps as f64;
        if let Some(eng) = &self.engine
            && eng.substep != sub
            && !self.plan.walls_survive_a_setup()
        {
            return Ok(StepOutcome::Discard(format!(
                "lammps-dem cannot change its step ({:e} s per substep, asked for {sub:e} s) \
                 in a scene with walls and dem.contact.restitution: LAMMPS 2022's fix \
                 wall/gran turns the Tsuji coefficient again at the setup a new step needs, \
                 and the walls would damp as another restitution; give \
                 dem.contact.normal_damping_rate instead, or run without step rejection",
                eng.substep
            )));
        }
        let max = self.max_substep();
        if sub > max {
            return Ok(StepOutcome::Discard(format!(
                "LAMMPS substep {sub:e} s (= {dt:e} s / {} substeps) is above the stability \
                 limit {max:e} s; use at least {} substeps or a shorter step",
                self.plan.substeps,
                (dt / max).ceil()
            )));
        }
        self.advance(&start, &end, dt)?;
        let follows = self
            .windows
            .last()
            .is_some_and(|w| same_bits(&w.end, &start));
        self.windows.push(WindowRecord {
            start: (!follows).then_some(start),
            end,
            dt,
        });
        if self.disks().iter().flatten().any(|v| !v.is_finite()) {
            return Err(perr(format!(
                "the LAMMPS state became non-finite at t = {:e} s; use more substeps",
                self.time
            )));
        }
        Ok(StepOutcome::Ok)
    }

    fn write(&self, field: Field, out: &mut [[f64; 2]]) -> Result<(), ParticipantError> {
        if field != Field::Force {
            return Err(perr(format!("lammps-dem does not provide {field}")));
        }
        if self.forces.len() != out.len() {
            return Err(perr(format!(
                "force: {} vertices asked, {} known",
                out.len(),
                self.forces.len()
            )));
        }
        out.copy_from_slice(&self.forces);
        Ok(())
    }

    fn observe(&self, out: &mut [f64]) {
        let (ke, wg) = self.energies();
        let springs = self.springs();
        let mut v = vec![ke, springs.stored, wg, self.boundary_work];
        for f in &self.wall_forces {
            v.extend(f);
        }
        v.push(springs.max_overlap_ratio);
        for (o, x) in out.iter_mut().zip(v) {
            *o = x;
        }
    }

    fn save_state(&self) -> Vec<u8> {
        snapshot::encode(&SnapshotOf {
            tag: TAG,
            fingerprint: self.fingerprint(),
            windows: &self.windows,
            pending: &self.pending,
        })
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ParticipantError> {
        let s = self.check_snapshot(bytes)?;
        // Nothing taken since the snapshot (a step the partner discarded before this side took
        // it, as the beam does first in serial beam-first, or this side's own discard): the
        // instance holds the state a replay would build again, to the bit, so only the pending
        // window is set.
        if s.windows.len() == self.windows.len()
            && s.windows
                .iter()
                .zip(&self.windows)
                .all(|(a, b)| a.same_bits(b))
        {
            self.pending = s.pending;
            return Ok(());
        }
        // Replay: a fresh instance and the same windows give the same bits.
        self.replayed += s.windows.len() as u64;
        self.engine = None;
        self.windows.clear();
        self.forces = vec![[0.0; 2]; self.vertices.unwrap_or(0)];
        self.wall_forces = vec![[0.0; 2]; self.plan.walls.len()];
        self.boundary_work = 0.0;
        self.time = 0.0;
        let mut last_end: Option<&[[f64; 2]]> = None;
        for w in &s.windows {
            let start = w
                .start
                .as_deref()
                .or(last_end)
                .ok_or_else(|| perr("the window log's first window has no start"))?;
            self.advance(start, &w.end, w.dt)?;
            last_end = Some(&w.end);
        }
        self.windows = s.windows;
        self.pending = s.pending;
        Ok(())
    }

    fn write_frame(&mut self, index: u64) -> Result<(), ParticipantError> {
        // Gathered on every rank, before anything returns.
        let disks = self.disks();
        let Some(dir) = &self.out_dir else {
            return Ok(());
        };
        let frames = dir.join("frames");
        std::fs::create_dir_all(&frames).map_err(|e| perr(format!("{}: {e}", frames.display())))?;
        let p = frames.join(format!("lammps_particles_{index:06}.csv"));
        let mut text = String::from("id,x,y,vx,vy,omega,radius\n");
        for (k, (s, d)) in disks.iter().zip(&self.plan.disks).enumerate() {
            text += &format!(
                "{k},{},{},{},{},{},{}\n",
                s[0], s[1], s[2], s[3], s[4], d.radius
            );
        }
        std::fs::write(&p, text).map_err(|e| perr(format!("{}: {e}", p.display())))
    }

    fn terminate(&mut self) -> Result<(), ParticipantError> {
        // Summed on every rank, before anything returns.
        let (ke, wg) = self.energies();
        let springs = self.springs();
        let Some(dir) = self.out_dir.clone() else {
            self.engine = None;
            return Ok(());
        };
        std::fs::create_dir_all(&dir).map_err(|e| perr(format!("{}: {e}", dir.display())))?;
        let figures = serde_json::json!({
            "engine": "LAMMPS (GRANULAR, pair granular hooke)",
            "particles": self.plan.disks.len(),
            "total_mass": self.plan.total_mass(),
            "max_substep": self.max_substep(),
            "time": self.time,
            "windows": self.windows.len(),
            "windows_replayed": self.replayed,
            "boundary_radius_factor": BOUNDARY_RADIUS_FACTOR,
            "energy": {
                "kinetic": ke,
                "stored_normal": springs.stored,
                "gravity_work": wg,
                "boundary_work": self.boundary_work,
            },
            "max_overlap_ratio": springs.max_overlap_ratio,
            "walls": self.wall_forces.iter().map(|f| serde_json::json!({"fx": f[0], "fy": f[1]})).collect::<Vec<_>>(),
        });
        self.engine = None;
        let p = dir.join("dem.json");
        let text = serde_json::to_string_pretty(&figures).map_err(perr)?;
        std::fs::write(&p, text).map_err(|e| perr(format!("{}: {e}", p.display())))
    }
}
