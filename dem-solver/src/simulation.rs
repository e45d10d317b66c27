//! The simulation state and its time loop.
//!
//! [`Simulation`] owns the disks, the contact model, the rigid walls, the deformable boundary,
//! the broad phase with all contact history, the energy ledger and the window bookkeeping of
//! the boundary forces. Everything in it is serialisable, so a snapshot restarts bit-identically.

use crate::body::{DiskInit, DiskSet};
use crate::boundary::SegmentSet;
use crate::broad_phase::BroadPhase;
use crate::contact::{BoundaryContact, CompletedContact};
use crate::contact_law::{ContactModel, Hertz, Linear, NormalLaw, NormalModel};
use crate::energy::{Dissipation, EnergyReport, Stored};
use crate::integrator::{self, StepLimits};
use crate::narrow_phase::{self, Coefficients, PairContact, Reactions};
use crate::pairs::{self, PairScratch};
use crate::parallel::Parallel;
use serde::{Deserialize, Serialize};

/// The boundary's prescribed motion over the current window: linear in time from `start` to
/// `end` over `length` seconds.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Window {
    start: Vec<[f64; 2]>,
    end: Vec<[f64; 2]>,
    length: f64,
    /// Time since the window began, s.
    elapsed: f64,
}

/// Forces the disks exert on something (walls or vertices), instantaneous and accumulated over
/// the current averaging window as a trapezoidal impulse (the same sum the integrator applies to
/// the disks, so the impulse handed over equals their momentum change).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct ForceLedger {
    now: Vec<[f64; 2]>,
    prev: Vec<[f64; 2]>,
    impulse: Vec<[f64; 2]>,
}

impl ForceLedger {
    fn resize(&mut self, n: usize) {
        for v in [&mut self.now, &mut self.prev, &mut self.impulse] {
            v.clear();
            v.resize(n, [0.0; 2]);
        }
    }

    fn accumulate(&mut self, dt: f64) {
        for (imp, (a, b)) in self.impulse.iter_mut().zip(self.prev.iter().zip(&self.now)) {
            imp[0] += 0.5 * dt * (a[0] + b[0]);
            imp[1] += 0.5 * dt * (a[1] + b[1]);
        }
    }
}

/// A 2D DEM simulation.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Simulation {
    /// The disks (in cell order; see [`DiskSet::id`]).
    pub disks: DiskSet,
    /// The contact model.
    pub model: ContactModel,
    /// Gravity, m/s^2.
    pub gravity: [f64; 2],
    /// Out-of-plane depth of every disk, m.
    pub depth: f64,
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Neighbour list and boundary candidates with the pair histories.
    pub broad: BroadPhase,
    /// Rigid walls.
    pub walls: SegmentSet,
    /// The deformable boundary (empty until its first window is set).
    pub boundary: SegmentSet,
    /// Contacts with the walls and the boundary, with their histories.
    pub boundary_contacts: Vec<BoundaryContact>,
    #[serde(skip)]
    contacts_next: Vec<BoundaryContact>,
    /// Energy dissipated so far, J.
    pub dissipation: Dissipation,
    /// Work done by the moving boundary on the disks so far, J.
    pub boundary_work: f64,
    /// `sum m g . x` at the start, J.
    gravity_ref: f64,
    /// The energy balance's value at the start, J.
    balance_ref: f64,
    /// Contacts that have ended (cleared by whoever reports them).
    pub completed: Vec<CompletedContact>,
    /// Whether `disks.force` hold the forces of the current state.
    forces_valid: bool,
    window: Window,
    wall_forces: ForceLedger,
    vertex_forces: ForceLedger,
    /// Length of the current averaging window so far, s.
    pub averaged_over: f64,
    /// Worker threads: how the work is shared, never what it computes (not part of a
    /// snapshot; one thread after a restore until [`Simulation::set_threads`]).
    #[serde(skip)]
    parallel: Parallel,
    #[serde(skip)]
    pair_scratch: PairScratch,
}

/// Heap bytes of a [`Simulation`] by part (see [`Simulation::memory`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Memory {
    /// The disks' arrays.
    pub disks: usize,
    /// The pair list with its histories and the transpose of its crossings.
    pub pairs: usize,
    /// The pair sweep's scratch: span partials, and with several threads a force per crossing
    /// (listed pair that leaves its span) and per disk.
    pub sweep_scratch: usize,
    /// Reference positions, boundary candidates and contacts, the list build's scratch.
    pub other: usize,
}

impl Memory {
    /// All parts.
    pub fn total(&self) -> usize {
        self.disks + self.pairs + self.sweep_scratch + self.other
    }
}

impl Simulation {
    /// A simulation of `disks` (cylinders of `depth`, m) under `gravity` (m/s^2) with rigid
    /// `walls` (segment end points, m) and a broad-phase `skin` (m).
    pub fn new(
        disks: &[DiskInit],
        depth: f64,
        gravity: [f64; 2],
        model: ContactModel,
        walls: &[([f64; 2], [f64; 2])],
        skin: f64,
    ) -> Self {
        let disks = DiskSet::new(disks, depth);
        let walls = SegmentSet::walls(walls, 1e-9 * skin.max(1e-300));
        let mut wall_forces = ForceLedger::default();
        wall_forces.resize(walls.owner.len());
        let gravity_ref = disks.gravity_potential(gravity);
        Self {
            disks,
            model,
            gravity,
            depth,
            time: 0.0,
            steps: 0,
            broad: BroadPhase::new(
                skin,
                model.rolling.is_some() || model.tangential_damping > 0.0,
            ),
            walls,
            boundary: SegmentSet::default(),
            boundary_contacts: Vec::new(),
            contacts_next: Vec::new(),
            dissipation: Dissipation::default(),
            boundary_work: 0.0,
            gravity_ref,
            balance_ref: 0.0,
            completed: Vec::new(),
            forces_valid: false,
            window: Window::default(),
            wall_forces,
            vertex_forces: ForceLedger::default(),
            averaged_over: 0.0,
            parallel: Parallel::default(),
            pair_scratch: PairScratch::default(),
        }
    }

    /// Compute with `threads` threads (at least 1; 1 needs no pool). The results are the same
    /// to the bit for every count.
    pub fn set_threads(&mut self, threads: usize) -> Result<(), String> {
        if threads != self.parallel.threads() {
            let grain = self.parallel.grain();
            self.parallel = Parallel::new(threads)?;
            self.parallel.set_grain(grain);
        }
        Ok(())
    }

    /// Number of threads the simulation computes with.
    pub fn threads(&self) -> usize {
        self.parallel.threads()
    }

    /// Split the work only when every thread gets at least `disks_per_thread` disks (default
    /// [`crate::parallel::DEFAULT_GRAIN`]); fewer disks run on one thread, with the same bits.
    pub fn set_grain(&mut self, disks_per_thread: usize) {
        self.parallel.set_grain(disks_per_thread);
    }

    /// The fewest disks per thread worth a split.
    pub fn grain(&self) -> usize {
        self.parallel.grain()
    }

    /// Threads the work of a step is actually split over for the current disks (at most
    /// [`Simulation::threads`]; fewer when the layer is small for the grain).
    pub fn threads_used(&self) -> usize {
        pairs::threads_for(&self.parallel, self.disks.len()).max(1)
    }

    /// Give rigid wall `wall` (scene order) its own Coulomb coefficient against the disks,
    /// instead of the contact model's.
    pub fn set_wall_friction(&mut self, wall: usize, mu: f64) {
        let owners = self.walls.owner.iter().max().map_or(0, |m| *m as usize + 1);
        self.walls.friction.resize(owners.max(wall + 1), None);
        self.walls.friction[wall] = Some(mu);
    }

    /// The flattened friction and damping coefficients.
    pub fn coefficients(&self) -> Coefficients {
        let (mu_r, eta_r) = self.model.rolling.map_or((0.0, 0.0), |r| (r.mu_r, r.eta_r));
        Coefficients {
            mu: self.model.friction,
            ct_ratio: self.model.tangential_damping,
            mu_r,
            eta_r,
        }
    }

    /// Prescribe the deformable boundary's motion for the coming window: vertices move linearly
    /// from `start` to `end` over `length` s. The first call creates the boundary as the
    /// polyline through `start`; later calls must keep the vertex count. Resets the averaging
    /// window.
    pub fn set_boundary_window(
        &mut self,
        start: &[[f64; 2]],
        end: &[[f64; 2]],
        length: f64,
    ) -> Result<(), String> {
        if start.len() != end.len() || start.len() < 2 {
            return Err(format!(
                "the boundary needs at least 2 vertices and as many end as start positions, got \
                 {} and {}",
                start.len(),
                end.len()
            ));
        }
        if !(length > 0.0 && length.is_finite()) {
            return Err(format!("window length must be positive, got {length} s"));
        }
        if start.iter().chain(end).flatten().any(|v| !v.is_finite()) {
            return Err("boundary vertex positions must be finite".into());
        }
        if self.boundary.is_empty() {
            self.boundary = SegmentSet::polyline(start);
            self.vertex_forces.resize(start.len());
            self.broad.stale = true;
            self.forces_valid = false;
        } else if self.boundary.vertices.len() != start.len() {
            return Err(format!(
                "the boundary has {} vertices, the window gives {}",
                self.boundary.vertices.len(),
                start.len()
            ));
        }
        if self.boundary.vertices.as_slice() != start {
            // The partner moved the boundary between windows (e.g. after a restore): jump.
            self.boundary.vertices.copy_from_slice(start);
            self.broad.stale = true;
            self.forces_valid = false;
        }
        for (k, v) in self.boundary.velocities.iter_mut().enumerate() {
            *v = [
                (end[k][0] - start[k][0]) / length,
                (end[k][1] - start[k][1]) / length,
            ];
        }
        self.window = Window {
            start: start.to_vec(),
            end: end.to_vec(),
            length,
            elapsed: 0.0,
        };
        self.begin_averaging();
        Ok(())
    }

    /// Start a new averaging window for the wall and vertex forces.
    pub fn begin_averaging(&mut self) {
        for l in [&mut self.wall_forces, &mut self.vertex_forces] {
            l.impulse.iter_mut().for_each(|v| *v = [0.0; 2]);
        }
        self.averaged_over = 0.0;
    }

    /// Advance `n` steps of `dt` s. Between two steps the second half kick of one and the first
    /// of the next are one pass (same forces); the state at the end is that of `n` calls of
    /// [`Simulation::step`] up to round-off.
    ///
    /// When the work splits among threads, the steps run on one of the pool's workers, so each
    /// pass of a step splits among workers that are awake, instead of being handed from the
    /// caller to the pool and back (two wake-ups per pass). A layer kept on one thread runs on
    /// the caller, on the CPU its placement chose.
    pub fn advance(&mut self, n: usize, dt: f64) {
        let pool = (self.threads_used() > 1).then(|| self.parallel.clone());
        let mut steps = || {
            for k in 0..n {
                self.step_with(dt, k > 0, k + 1 < n);
            }
        };
        match pool {
            Some(par) => par.run(steps),
            None => steps(),
        }
    }

    /// One velocity Verlet step of `dt` s.
    pub fn step(&mut self, dt: f64) {
        self.step_with(dt, false, false);
    }

    /// A step; `carried`: the previous step deferred its second half kick; `defer`: defer this
    /// step's.
    fn step_with(&mut self, dt: f64, carried: bool, defer: bool) {
        if !self.forces_valid {
            self.prepare();
        }
        let d2 = integrator::kick_drift(
            &mut self.disks,
            &self.broad.ref_x,
            &self.broad.ref_y,
            dt,
            self.gravity,
            carried,
            &self.parallel,
        );
        self.time += dt;
        self.steps += 1;
        self.averaged_over += dt;
        self.window.elapsed += dt;
        self.move_boundary();
        if self.broad.due(d2, &self.boundary) {
            self.rebuild();
        }
        std::mem::swap(&mut self.wall_forces.prev, &mut self.wall_forces.now);
        std::mem::swap(&mut self.vertex_forces.prev, &mut self.vertex_forces.now);
        self.compute_forces(dt);
        if !defer {
            integrator::kick(&mut self.disks, dt, &self.parallel);
        }
        self.wall_forces.accumulate(dt);
        self.vertex_forces.accumulate(dt);
        let mut power = 0.0;
        for (w, (a, b)) in self
            .boundary
            .velocities
            .iter()
            .zip(self.vertex_forces.prev.iter().zip(&self.vertex_forces.now))
        {
            power -= 0.5 * ((a[0] + b[0]) * w[0] + (a[1] + b[1]) * w[1]);
        }
        self.boundary_work += power * dt;
    }

    /// Forces at the current state, before the first step (or after a jump of the boundary).
    fn prepare(&mut self) {
        if self.broad.stale || self.broad.ref_x.len() != self.disks.len() {
            self.rebuild();
        }
        let first = self.steps == 0 && self.balance_ref == 0.0;
        integrator::reset_forces(&mut self.disks, self.gravity);
        self.compute_forces(0.0);
        self.wall_forces.prev.clone_from(&self.wall_forces.now);
        self.vertex_forces.prev.clone_from(&self.vertex_forces.now);
        self.forces_valid = true;
        if first {
            self.balance_ref = self.balance_value();
        }
    }

    fn rebuild(&mut self) {
        self.broad.rebuild(
            &mut self.disks,
            [&self.walls, &self.boundary],
            &mut self.boundary_contacts,
        );
    }

    fn move_boundary(&mut self) {
        if self.window.length <= 0.0 {
            return;
        }
        let mut f = self.window.elapsed / self.window.length;
        if (f - 1.0).abs() < 1e-9 {
            f = 1.0;
        }
        let Window { start, end, .. } = &self.window;
        for (k, v) in self.boundary.vertices.iter_mut().enumerate() {
            *v = [
                start[k][0] + f * (end[k][0] - start[k][0]),
                start[k][1] + f * (end[k][1] - start[k][1]),
            ];
        }
    }

    /// Forces at the current state; `disks.force` must hold the weights (reset by the
    /// drift or by [`integrator::reset_forces`]).
    fn compute_forces(&mut self, dt: f64) {
        for l in [&mut self.wall_forces, &mut self.vertex_forces] {
            l.now.iter_mut().for_each(|v| *v = [0.0; 2]);
        }
        let roll = self.model.rolling.is_some();
        match self.model.normal {
            NormalModel::Linear(l) if roll => self.forces_with::<Linear, true>(&l, dt),
            NormalModel::Linear(l) => self.forces_with::<Linear, false>(&l, dt),
            NormalModel::Hertz(h) if roll => self.forces_with::<Hertz, true>(&h, dt),
            NormalModel::Hertz(h) => self.forces_with::<Hertz, false>(&h, dt),
        }
    }

    fn forces_with<L: NormalLaw, const ROLL: bool>(&mut self, law: &L, dt: f64) {
        let c = self.coefficients();
        let mut d = Dissipation::default();
        let (disks, broad, done) = (&mut self.disks, &mut self.broad, &mut self.completed);
        let (par, scratch, time) = (&self.parallel, &mut self.pair_scratch, self.time);
        if ROLL || c.ct_ratio > 0.0 {
            pairs::pair_forces::<L, ROLL, true>(
                law, &c, disks, broad, par, scratch, dt, time, &mut d, done,
            );
        } else {
            pairs::pair_forces::<L, ROLL, false>(
                law, &c, disks, broad, par, scratch, dt, time, &mut d, done,
            );
        }
        let mut out = Reactions {
            walls: &mut self.wall_forces.now,
            vertices: &mut self.vertex_forces.now,
        };
        narrow_phase::boundary_forces::<L, ROLL>(
            law,
            &c,
            &mut self.disks,
            [&self.walls, &self.boundary],
            &self.broad,
            &self.boundary_contacts,
            &mut self.contacts_next,
            &mut out,
            dt,
            self.time,
            &mut d,
            &mut self.completed,
        );
        std::mem::swap(&mut self.boundary_contacts, &mut self.contacts_next);
        self.dissipation.add(&d);
    }

    /// Energy stored in all contact springs, J.
    pub fn stored_energy(&self) -> Stored {
        let c = self.coefficients();
        fn with<L: NormalLaw>(s: &Simulation, law: &L, c: &Coefficients) -> Stored {
            let mut a = narrow_phase::visit_pairs(law, c, &s.disks, &s.broad, |_| {});
            let b = narrow_phase::boundary_stored(law, c, &s.disks, &s.boundary_contacts);
            a.normal += b.normal;
            a.tangential += b.tangential;
            a.rolling += b.rolling;
            a
        }
        match self.model.normal {
            NormalModel::Linear(l) => with(self, &l, &c),
            NormalModel::Hertz(h) => with(self, &h, &c),
        }
    }

    /// The largest overlap of any contact at the current state, as a fraction of the smaller
    /// radius (of the disk's radius for a wall or the boundary); 0 without contacts. What a
    /// soft-contact model can be trusted with: about 1 % is accurate, tens of percent are not
    /// grains any more.
    pub fn max_overlap_ratio(&self) -> f64 {
        let mut worst: f64 = 0.0;
        self.visit_pairs(|c| {
            let r = self.disks.packed[c.i]
                .radius
                .min(self.disks.packed[c.j].radius);
            worst = worst.max(c.overlap / r);
        });
        for b in &self.boundary_contacts {
            let d = &self.disks.packed[b.disk as usize];
            let dist = (d.x - b.point[0]).hypot(d.y - b.point[1]);
            worst = worst.max((d.radius - dist).max(0.0) / d.radius);
        }
        worst
    }

    /// Visit every disk-disk contact (forces recomputed from the current state).
    pub fn visit_pairs(&self, f: impl FnMut(&PairContact)) {
        let c = self.coefficients();
        match self.model.normal {
            NormalModel::Linear(l) => {
                narrow_phase::visit_pairs(&l, &c, &self.disks, &self.broad, f);
            }
            NormalModel::Hertz(h) => {
                narrow_phase::visit_pairs(&h, &c, &self.disks, &self.broad, f);
            }
        }
    }

    fn balance_value(&self) -> f64 {
        let (t, r) = self.disks.kinetic_energy();
        t + r + self.stored_energy().total() + self.dissipation.total()
            - self.gravity_work()
            - self.boundary_work
    }

    /// Work done by gravity since the start, J.
    pub fn gravity_work(&self) -> f64 {
        self.disks.gravity_potential(self.gravity) - self.gravity_ref
    }

    /// Every energy term at the current state.
    pub fn energy(&self) -> EnergyReport {
        let (t, r) = self.disks.kinetic_energy();
        let stored = self.stored_energy();
        let mut e = EnergyReport {
            kinetic: t + r,
            kinetic_translational: t,
            kinetic_rotational: r,
            stored: stored.total(),
            stored_parts: stored,
            dissipated: self.dissipation.total(),
            dissipated_parts: self.dissipation,
            gravity_work: self.gravity_work(),
            boundary_work: self.boundary_work,
            balance_error: 0.0,
        };
        e.balance_error = if self.forces_valid {
            e.kinetic + e.stored + e.dissipated
                - e.gravity_work
                - e.boundary_work
                - self.balance_ref
        } else {
            0.0
        };
        e
    }

    /// Number of contacts (disk-disk and disk-boundary) at the current state.
    pub fn contact_count(&self) -> usize {
        self.broad.pairs.state.iter().filter(|t| t.active()).count() + self.boundary_contacts.len()
    }

    /// Force the disks exert on each rigid wall at the current state, N.
    pub fn wall_forces(&self) -> &[[f64; 2]] {
        &self.wall_forces.now
    }

    /// Force the disks exerted on each rigid wall averaged over the current window, N.
    pub fn wall_forces_averaged(&self) -> Vec<[f64; 2]> {
        average(&self.wall_forces.impulse, self.averaged_over)
    }

    /// Force the disks exert on each boundary vertex at the current state, N.
    pub fn vertex_forces(&self) -> &[[f64; 2]] {
        &self.vertex_forces.now
    }

    /// Force the disks exerted on each boundary vertex averaged over the current window
    /// (impulse / window length), N.
    pub fn vertex_forces_averaged(&self) -> Vec<[f64; 2]> {
        average(&self.vertex_forces.impulse, self.averaged_over)
    }

    /// Impulse the disks exerted on each boundary vertex over the current window, N s.
    pub fn vertex_impulses(&self) -> &[[f64; 2]] {
        &self.vertex_forces.impulse
    }

    /// Stability figures for the current disks; the Hertz figures use
    /// [`Simulation::impact_speed`].
    pub fn step_limits(&self) -> StepLimits {
        integrator::step_limits(&self.model, &self.disks, self.impact_speed())
    }

    /// A bound on impact speeds for the Hertz estimates: the fastest disk or boundary vertex, or
    /// a fall across the height of the disk cloud under gravity, whichever is largest, m/s.
    pub fn impact_speed(&self) -> f64 {
        let d = &self.disks;
        let mut v2 = 0.0_f64;
        let (mut y0, mut y1) = (f64::MAX, f64::MIN);
        for k in 0..d.len() {
            v2 = v2.max(d.packed[k].vx * d.packed[k].vx + d.packed[k].vy * d.packed[k].vy);
            y0 = y0.min(d.packed[k].y - d.packed[k].radius);
            y1 = y1.max(d.packed[k].y + d.packed[k].radius);
        }
        for w in &self.boundary.velocities {
            v2 = v2.max(w[0] * w[0] + w[1] * w[1]);
        }
        let g = self.gravity[0].hypot(self.gravity[1]);
        let fall = if y1 > y0 { 2.0 * g * (y1 - y0) } else { 0.0 };
        (v2.sqrt() + fall.sqrt()).max(1e-3)
    }

    /// Heap bytes held by the state (disks, pair list with histories, candidates, contacts),
    /// by the capacity of every array: the memory the solver needs, without the allocator's
    /// overhead.
    pub fn memory_bytes(&self) -> usize {
        self.memory().total()
    }

    /// [`Simulation::memory_bytes`] by part.
    pub fn memory(&self) -> Memory {
        fn v<T>(x: &Vec<T>) -> usize {
            x.capacity() * std::mem::size_of::<T>()
        }
        let d = &self.disks;
        let b = &self.broad;
        let p = &b.pairs;
        Memory {
            disks: v(&d.packed) + v(&d.force) + v(&d.theta) + v(&d.density) + v(&d.mass) + v(&d.id),
            pairs: v(&p.start)
                + v(&p.j)
                + v(&p.state)
                + v(&p.extra)
                + v(&p.below_start)
                + v(&p.cross_start)
                + v(&p.below),
            sweep_scratch: self.pair_scratch.bytes(),
            other: v(&b.ref_x)
                + v(&b.ref_y)
                + v(&b.groups)
                + v(&b.segments)
                + b.scratch_bytes()
                + v(&self.boundary_contacts)
                + v(&self.contacts_next)
                + v(&self.completed),
        }
    }

    /// Index of each disk's slot, by scene index.
    pub fn slots(&self) -> Vec<usize> {
        self.disks.slots_by_id()
    }
}

fn average(impulse: &[[f64; 2]], t: f64) -> Vec<[f64; 2]> {
    let s = if t > 0.0 { 1.0 / t } else { 0.0 };
    impulse.iter().map(|p| [p[0] * s, p[1] * s]).collect()
}
