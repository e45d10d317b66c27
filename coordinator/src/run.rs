//! The time loop the coordinator owns: coupled (participants in processes over iceoryx2) or
//! monolithic (the same participants called in this process). Everything but the transport is
//! shared, so the two modes produce the same bits.
//!
//! One file on purpose: the loop, its set-up (launch, handshake, restart), its stops (frames,
//! checkpoints, the guard) and the summary it ends with read in the order they happen, and
//! every branch of one mode is next to the other's.

use std::fmt;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use interface::ipc::Wait;
use interface::{CallError, Client, Declaration, Field, Link, LocalLink, SceneError};
use serde_json::json;

use crate::checkpoint::{self, Checkpoint, Identity};

use crate::guard::{self, Guard, Violation};
use crate::implicit::{IterationTally, StepIterations};
use crate::launch::{Death, Fleet, INTERRUPTED};
use crate::output::{FrameIndex, TimeSeries, participant_figures};
use crate::placement::{self, Plan, ThreadPin};
use crate::registry::{self, Role};
use crate::rejection::Rejections;
use crate::scene::{CouplingScheme, Placement, Routing, Scene};
use crate::scheme::{self, Coupler, InterfaceState};

/// Where the participants run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Each participant in its own process, exchanging over iceoryx2 shared memory.
    Coupled,
    /// Both participants in this process, called directly.
    Monolithic,
}

impl Mode {
    /// The mode's name in summaries.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Coupled => "coupled",
            Mode::Monolithic => "monolithic",
        }
    }
}

/// How to run a scene.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Coupled or monolithic.
    pub mode: Mode,
    /// The output folder (created if missing).
    pub out: PathBuf,
    /// Show a progress bar (only honoured on a terminal).
    pub progress: bool,
    /// Resume from the checkpoint folder of an earlier run.
    pub restart: Option<PathBuf>,
}

/// Why a run stopped early.
#[derive(Debug)]
pub enum RunError {
    /// The scene cannot be used.
    Scene(SceneError),
    /// The output folder could not be written.
    Output(String),
    /// Refused before anything started, as a bad scene is (exit status 2): a checkpoint that
    /// is truncated, corrupted or of another run, an output folder that cannot be written.
    Input(String),
    /// A participant failed, died, discarded a step or misbehaved.
    Participant {
        /// What happened.
        error: CallError,
        /// Simulated time at the start of the step in progress, s.
        t: f64,
        /// Index of the coupling step in progress.
        step: u64,
        /// Steps in the run.
        steps: u64,
    },
    /// The participants' interfaces do not fit together.
    Mismatch(String),
    /// The stability guard stopped a run that became unphysical (exit status 3); the output
    /// up to that step, `summary.json` with its `stability` and the report are written.
    Unstable(Box<Violation>),
    /// A built-in participant's executable was built from other sources than this coordinator.
    Stale(String),
    /// A participant process ended without being told to (in any phase: set-up, handshake,
    /// loop, output, termination); reported for the participant that died, whichever link
    /// noticed it.
    Died {
        /// Who died and how.
        death: Death,
        /// Simulated time at the start of the step in progress, s.
        t: f64,
        /// Index of the coupling step in progress (0 in set-up).
        step: u64,
        /// Steps in the run.
        steps: u64,
        /// Whether the participants were still being started and connected (building their
        /// models).
        setting_up: bool,
    },
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::Scene(e) => write!(f, "{e}"),
            RunError::Output(m) => write!(f, "output: {m}"),
            RunError::Input(m) => write!(f, "{m}"),
            RunError::Participant {
                error,
                t,
                step,
                steps,
            } => write!(
                f,
                "{error}, at simulated time t = {t:.6e} s (coupling step {step} of {steps})"
            ),
            RunError::Mismatch(m) => write!(f, "interface mismatch: {m}"),
            RunError::Unstable(v) => write!(f, "{v}"),
            RunError::Stale(m) => write!(f, "stale participant: {m}"),
            RunError::Died {
                death,
                t,
                step,
                steps,
                setting_up,
            } => {
                write!(f, "{death}")?;
                if *setting_up {
                    write!(
                        f,
                        " while the run was setting up, at t = 0 s (before step 1 of {steps})"
                    )
                } else {
                    write!(
                        f,
                        " at simulated time t = {t:.6e} s (coupling step {step} of {steps})"
                    )
                }
            }
        }
    }
}

impl std::error::Error for RunError {}

fn io(what: &str) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |e| RunError::Output(format!("{what}: {e}"))
}

/// What a finished run reports (also written as `summary.json`).
#[derive(Debug, Clone)]
pub struct RunReport {
    /// The summary as JSON.
    pub summary: serde_json::Value,
    /// The output folder.
    pub out: PathBuf,
}

/// Run `scene` as `opts` says.
pub fn run(scene: &Scene, opts: &RunOptions) -> Result<RunReport, RunError> {
    // The whole scene, every participant's tables, before anything is written or started: a
    // bad scene is refused here in both modes (exit status 2), not by a participant process.
    for role in [Role::Beam, Role::Dem] {
        registry::validate(role, scene).map_err(RunError::Scene)?;
    }
    let size = crate::estimate::check_size(scene).map_err(RunError::Scene)?;
    if opts.progress {
        eprintln!("{size}");
        // The set-up (a packing settling for minutes) says how far it is, as the loop does.
        dem_solver::packing::PROGRESS.store(true, std::sync::atomic::Ordering::Relaxed);
    }
    // A checkpoint to restart from is verified (every file, against this scene) before any
    // participant starts.
    let restart = opts
        .restart
        .as_deref()
        .map(|dir| Checkpoint::open(dir, scene))
        .transpose()
        .map_err(RunError::Input)?;
    writable(&opts.out).map_err(RunError::Input)?;
    let scene_file = scene
        .write_to(&opts.out)
        .map_err(io("cannot write scene.toml"))?;
    match opts.mode {
        Mode::Monolithic => {
            let beam =
                registry::build(Role::Beam, scene, Some(&opts.out)).map_err(RunError::Scene)?;
            let dem =
                registry::build(Role::Dem, scene, Some(&opts.out)).map_err(RunError::Scene)?;
            let beam = Client::new(Role::Beam.name(), LocalLink::new(beam));
            let dem = Client::new(Role::Dem.name(), LocalLink::new(dem));
            drive(
                scene,
                opts,
                restart.as_ref(),
                beam,
                dem,
                None,
                Routing::Coordinator,
            )
        }
        Mode::Coupled => {
            // Declared first so it is dropped last: the links close before the domain's files
            // are removed and any surviving child is killed.
            let mut fleet = Fleet::new();
            fleet.progress = opts.progress;
            let spin = Duration::from_secs_f64(scene.coupling.spin_us * 1e-6);
            let plan = plan_for(scene);
            let poll = Wait::Poll { spin };
            let coordinator_wait = plan.as_ref().map_or(poll, |p| p.coordinator_wait(spin));
            let wait = |role| {
                plan.as_ref()
                    .map_or(poll, |p| p.participant_wait(role, spin))
            };
            let launch_error = |role: Role, error| RunError::Participant {
                error: CallError::Link {
                    who: role.name().into(),
                    error,
                },
                t: 0.0,
                step: 0,
                steps: scene.steps(),
            };
            let beam_link = fleet
                .launch(
                    Role::Beam,
                    scene.solver(Role::Beam),
                    &scene_file,
                    &opts.out,
                    coordinator_wait,
                    wait(Role::Beam),
                )
                .map_err(|e| blame(&fleet, launch_error(Role::Beam, e), true))?;
            let dem_link = fleet
                .launch(
                    Role::Dem,
                    scene.solver(Role::Dem),
                    &scene_file,
                    &opts.out,
                    coordinator_wait,
                    wait(Role::Dem),
                )
                .map_err(|e| blame(&fleet, launch_error(Role::Dem, e), true))?;
            let beam = Client::new(Role::Beam.name(), beam_link);
            let dem = Client::new(Role::Dem.name(), dem_link);
            let pin = plan.as_ref().and_then(|p| place(p, &fleet));
            let placed = plan.as_ref().filter(|_| pin.is_some());
            let report = drive(
                scene,
                opts,
                restart.as_ref(),
                beam,
                dem,
                placed,
                scene.coupling.routing,
            )
            .map_err(|e| blame(&fleet, e, false))?;
            drop(pin);
            fleet.wait_all(Duration::from_secs(5));
            Ok(report)
        }
    }
}

/// The error a coupled run reports: if a participant process has ended without being told to,
/// its death (whichever link noticed, and whatever the partner said about it), at the step
/// `e` happened in (`setting_up`: while the participants were started and connected);
/// otherwise `e`.
fn blame(fleet: &Fleet, e: RunError, setting_up: bool) -> RunError {
    let Some(death) = fleet.check() else {
        return e;
    };
    let (t, step, steps) = match &e {
        RunError::Participant { t, step, steps, .. } => (*t, *step, *steps),
        _ => (0.0, 0, 0),
    };
    RunError::Died {
        death,
        t,
        step,
        steps,
        setting_up,
    }
}

/// The CPU plan of a coupled run of `scene` on this machine, unless the scene turns it off.
fn plan_for(scene: &Scene) -> Option<Plan> {
    if scene.coupling.placement == Placement::Off {
        return None;
    }
    placement::plan(
        &placement::available(),
        scene.coupling.scheme,
        scene.coupling.routing,
    )
}

/// Pin the running participants and this thread as `plan` says. Returns the guard that keeps
/// this thread pinned. A placement that fails is only an inefficiency: it is reported and the
/// run goes on unplaced.
fn place(plan: &Plan, fleet: &Fleet) -> Option<ThreadPin> {
    let pinned = || -> std::io::Result<ThreadPin> {
        for (role, pid) in fleet.pids() {
            placement::pin_process(pid, plan.cpus(role))?;
        }
        ThreadPin::new(&plan.coordinator)
    };
    match pinned() {
        Ok(pin) => Some(pin),
        Err(e) => {
            eprintln!("warning: cannot place the processes on CPUs ({e}); running unplaced");
            None
        }
    }
}

/// Refuse a built-in participant whose executable was built from other sources than the solver
/// code this coordinator links: it would run old code (an executable that a partial build did
/// not refresh) and nothing else would tell.
fn check_sources(solver: &str, hs: &interface::client::Handshake) -> Result<(), RunError> {
    let Some(entry) = registry::find(solver) else {
        return Ok(());
    };
    let expected = entry.source_id;
    if hs.source_id == Some(expected) {
        return Ok(());
    }
    let found = hs
        .source_id
        .map_or_else(|| "none".to_string(), |id| format!("{id:016x}"));
    let path = crate::launch::find_executable(match entry.launch {
        registry::Launch::Own(exe) => exe,
        registry::Launch::Coordinator => "coordinator",
    })
    .map_or_else(|_| solver.to_string(), |p| p.display().to_string());
    Err(RunError::Stale(format!(
        "the `{solver}` participant ({path}) was built from other sources than this coordinator \
         (source hash {found}, expected {expected:016x}); rebuild both: cargo build --workspace \
         (with --release for release binaries)"
    )))
}

fn check_declarations(beam: &Declaration, dem: &Declaration) -> Result<usize, RunError> {
    use Field::*;
    let need = |d: &Declaration, who: &str, provides: &[Field], needs: &[Field]| {
        for f in provides {
            if !d.provides.contains(*f) {
                return Err(RunError::Mismatch(format!(
                    "the {who} side must provide `{f}`"
                )));
            }
        }
        for f in needs {
            if !d.needs.contains(*f) {
                return Err(RunError::Mismatch(format!(
                    "the {who} side must need `{f}`"
                )));
            }
        }
        Ok(())
    };
    need(beam, "beam", &[Position, Velocity], &[Force])?;
    need(dem, "granular", &[Force], &[WindowStart, WindowEnd])?;
    match (beam.vertices, dem.vertices) {
        (Some(b), Some(d)) if b != d => Err(RunError::Mismatch(format!(
            "the beam defines {b} interface vertices, the granular side {d}"
        ))),
        (Some(b), _) => Ok(b),
        (None, Some(d)) => Ok(d),
        (None, None) => Err(RunError::Mismatch(
            "neither side defines the interface vertices".into(),
        )),
    }
}

/// The routing a run uses: `wanted`, unless it is direct and a participant's handshake says
/// it cannot take routed inputs; then every value goes through the coordinator (the same bits,
/// tested) and the second value says why, for the summary.
fn negotiate_routing(
    wanted: Routing,
    scene: &Scene,
    beam: &interface::client::Handshake,
    dem: &interface::client::Handshake,
) -> (Routing, Option<String>) {
    if wanted != Routing::Direct {
        return (wanted, None);
    }
    let reason = if scene.coupling.scheme == CouplingScheme::Implicit {
        Some("the implicit scheme forms every guess of the interface force itself")
    } else if scene.coupling.adaptive().is_some() {
        Some("step rejection retries a step only when no command of a later one is out")
    } else {
        None
    };
    if let Some(reason) = reason {
        return (
            Routing::Coordinator,
            Some(format!(
                "direct routing asked for, but {reason}: every value went through the coordinator"
            )),
        );
    }
    let unable: Vec<String> = [(Role::Beam, beam), (Role::Dem, dem)]
        .into_iter()
        .filter(|(_, hs)| !hs.routes())
        .map(|(role, hs)| format!("{} ({})", role.name(), hs.name))
        .collect();
    if unable.is_empty() {
        (Routing::Direct, None)
    } else {
        let who = unable.join(" and ");
        (
            Routing::Coordinator,
            Some(format!(
                "direct routing asked for, but {who} cannot take routed inputs (no routes \
                 capability in its handshake): every value went through the coordinator"
            )),
        )
    }
}

/// Every how many steps an event with `interval` seconds happens (0: never).
fn every(interval: f64, dt: f64) -> Option<u64> {
    (interval > 0.0).then(|| ((interval / dt).round() as u64).max(1))
}

/// Create the output folder `out` if needed and make sure a file can be written and removed in
/// it, so a run that could not write its results is refused before it starts.
fn writable(out: &Path) -> Result<(), String> {
    let refuse = |e: std::io::Error| {
        format!(
            "output folder {}: cannot be written ({e}); choose another with --out",
            out.display()
        )
    };
    std::fs::create_dir_all(out).map_err(refuse)?;
    let probe = out.join(format!(".write-probe-{}", std::process::id()));
    std::fs::write(&probe, b"gleb").map_err(refuse)?;
    std::fs::remove_file(&probe).map_err(refuse)
}

#[allow(clippy::too_many_arguments)]
fn drive<B: Link, D: Link>(
    scene: &Scene,
    opts: &RunOptions,
    restart: Option<&Checkpoint>,
    mut beam: Client<B>,
    mut dem: Client<D>,
    plan: Option<&Plan>,
    routing: Routing,
) -> Result<RunReport, RunError> {
    let wall = Instant::now();
    let steps = scene.steps();
    let dt = scene.coupling.dt;
    let fail = |error: CallError, step: u64| RunError::Participant {
        error,
        t: step as f64 * dt,
        step,
        steps,
    };

    let beam_hs = beam.handshake().map_err(|e| fail(e, 0))?;
    let dem_hs = dem.handshake().map_err(|e| fail(e, 0))?;
    check_sources(scene.solver(Role::Beam), &beam_hs)?;
    check_sources(scene.solver(Role::Dem), &dem_hs)?;
    let n = check_declarations(&beam_hs.declaration, &dem_hs.declaration)?;
    beam.initialize(n).map_err(|e| fail(e, 0))?;
    dem.initialize(n).map_err(|e| fail(e, 0))?;
    let rolls_back = [
        (scene.coupling.scheme == CouplingScheme::Implicit).then_some(
            "coupling.scheme = \"implicit\" rolls both participants back between iterations",
        ),
        scene
            .coupling
            .adaptive()
            .map(|_| "coupling.adaptive = true rolls both participants back to retry a step"),
    ];
    for why in rolls_back.into_iter().flatten() {
        for (role, hs) in [(Role::Beam, &beam_hs), (Role::Dem, &dem_hs)] {
            if !hs.marks() {
                return Err(RunError::Mismatch(format!(
                    "{why}, but the {} side ({}) does not announce the mark capability in its \
                     handshake (docs/protocol.md, Mark and Rollback)",
                    role.name(),
                    hs.name
                )));
            }
        }
    }
    let (routing, routing_fallback) = negotiate_routing(routing, scene, &beam_hs, &dem_hs);
    if routing == Routing::Direct {
        beam.connect(Role::Dem.name()).map_err(|e| fail(e, 0))?;
        dem.connect(Role::Beam.name()).map_err(|e| fail(e, 0))?;
    }

    let mut state = InterfaceState::new(n);
    let mut first_step = 0;
    let mut frame = 0;
    let mut memory = crate::implicit::Memory::default();
    let identity = Identity::new(scene, &beam_hs.name, &dem_hs.name, n);
    if let Some(ckpt) = restart {
        ckpt.check_solvers(&identity).map_err(RunError::Input)?;
        let saved = &ckpt.state;
        beam.restore(&ckpt.beam_file())
            .map_err(|e| fail(e, saved.step))?;
        dem.restore(&ckpt.dem_file())
            .map_err(|e| fail(e, saved.step))?;
        state = saved.interface.clone();
        first_step = saved.step;
        frame = saved.frame;
        memory = saved.implicit.clone();
    } else {
        scheme::sample_beam(&mut beam, &mut state).map_err(|e| fail(e, 0))?;
    }

    let mut columns = vec!["step".to_string(), "t".to_string()];
    for (role, hs) in [(Role::Beam, &beam_hs), (Role::Dem, &dem_hs)] {
        columns.extend(
            hs.declaration
                .observables
                .iter()
                .map(|o| format!("{}.{o}", role.name())),
        );
    }
    columns.extend(
        [
            "impulse_to_beam_x",
            "impulse_to_beam_y",
            "impulse_from_dem_x",
            "impulse_from_dem_y",
        ]
        .map(String::from),
    );
    // What the solvers say of the scene, once (the beam's includes a modal analysis): for the
    // guard, the summary, and the push-up of the studies from the beam's load table.
    let beam_facts = registry::facts(Role::Beam, scene);
    let dem_facts = registry::facts(Role::Dem, scene);
    let point_loads = beam_facts.point_loads.as_ref();
    if point_loads.is_some() {
        columns.push("beam.load".into());
    }
    let implicit = scene.coupling.implicit();
    if implicit.is_some() {
        columns.extend(["coupling.iterations", "coupling.residual"].map(String::from));
    }
    let adaptive = scene.coupling.adaptive();
    if adaptive.is_some() {
        columns.push("coupling.windows".into());
    }
    let mut series = TimeSeries::create(&opts.out.join("timeseries.csv"), &columns)
        .map_err(io("cannot create timeseries.csv"))?;
    let mut row = Vec::with_capacity(columns.len());
    let mut write_row = |step: u64,
                         beam_obs: &[f64],
                         dem_obs: &[f64],
                         s: &InterfaceState,
                         it: Option<StepIterations>,
                         windows: Option<u64>| {
        row.clear();
        row.push(step as f64);
        row.push(step as f64 * dt);
        row.extend_from_slice(beam_obs);
        row.extend_from_slice(dem_obs);
        row.extend_from_slice(&s.impulse_to_beam);
        row.extend_from_slice(&s.impulse_from_dem);
        if let Some(loads) = point_loads {
            row.push(registry::applied_point_load(loads, step as f64 * dt));
        }
        if implicit.is_some() {
            // The first row (before any step) took no iterations.
            let it = it.unwrap_or_default();
            row.extend([f64::from(it.iterations), it.residual]);
        }
        if adaptive.is_some() {
            row.push(windows.unwrap_or(1) as f64);
        }
        series.row(&row).map_err(io("cannot write timeseries.csv"))
    };

    let row_every = every(scene.output.interval, dt).unwrap_or(1);
    let frame_every = every(scene.output.frame_interval, dt);
    let checkpoint_every = every(scene.output.checkpoint_interval, dt);
    let mut frames = FrameIndex::default();
    let mut take_frame = |beam: &mut Client<B>, dem: &mut Client<D>, step: u64, frame: &mut u64| {
        beam.frame(*frame).map_err(|e| fail(e, step))?;
        dem.frame(*frame).map_err(|e| fail(e, step))?;
        frames.add(&opts.out, *frame, step as f64 * dt);
        FrameIndex::note(&opts.out, *frame, step as f64 * dt)
            .map_err(io("cannot write frames/index.csv"))?;
        *frame += 1;
        Ok::<(), RunError>(())
    };
    if frame_every.is_some() && opts.restart.is_none() {
        take_frame(&mut beam, &mut dem, 0, &mut frame)?;
    }

    let mut guard = Guard::new(
        scene.guard,
        guard_context(scene, &beam_facts, &dem_facts),
        &beam_hs.declaration.observables,
        &dem_hs.declaration.observables,
    );
    let mut unstable = None;
    let bar = progress_bar(opts.progress, steps, first_step, scene.duration);
    let mut coupler = match implicit {
        Some(config) => Coupler::implicit(config, memory, first_step, dt),
        None => Coupler::new(scene.coupling.scheme, routing, first_step, dt),
    };
    let mut tally = implicit.map(IterationTally::new);
    let mut rejections = Rejections::new(dt);
    let mut level = 0;
    let mut last_beam_obs = Vec::new();
    let mut last_dem_obs = Vec::new();
    for step in first_step..steps {
        if INTERRUPTED.load(Ordering::SeqCst) {
            return Err(fail(
                CallError::Link {
                    who: "coordinator".into(),
                    error: interface::LinkError::Interrupted,
                },
                step,
            ));
        }
        let done = step + 1;
        // After these steps the coordinator acts between steps (commands sent ahead would
        // overtake the frame or the checkpoint).
        let stops_after = |k: u64| {
            let due = |every: Option<u64>| every.is_some_and(|e| (k + 1).is_multiple_of(e));
            k + 1 >= steps || due(frame_every) || due(checkpoint_every)
        };
        // With step rejection, an attempt that a participant discards or the guard refuses is
        // rolled back (both participants, the interface state, the guard's and the
        // accelerator's memory) and retried as twice as many windows, up to the limit.
        let before = adaptive.map(|_| {
            (
                state.clone(),
                guard.clone(),
                tally.clone(),
                coupler.memory(),
            )
        });
        let (iterations, checked) = loop {
            if adaptive.is_some() {
                beam.mark(scheme::STEP_SLOT).map_err(|e| fail(e, step))?;
                dem.mark(scheme::STEP_SLOT).map_err(|e| fail(e, step))?;
            }
            let stepped = match adaptive {
                Some(a) => coupler.step_windows(
                    &mut beam,
                    &mut dem,
                    &mut state,
                    step,
                    level,
                    level < a.max_halvings,
                ),
                None => coupler.step(&mut beam, &mut dem, &mut state, step, stops_after),
            };
            let refused = match stepped {
                Ok(()) => None,
                Err(e @ CallError::Discarded { .. }) => Some(Err(e)),
                Err(e) => return Err(fail(e, step)),
            };
            let iterations = coupler.iterations();
            let checked = match refused {
                Some(discard) => discard.map(|()| Ok(())),
                None => {
                    last_beam_obs.clear();
                    last_beam_obs.extend_from_slice(beam.observables());
                    last_dem_obs.clear();
                    last_dem_obs.extend_from_slice(dem.observables());
                    let t_done = done as f64 * dt;
                    Ok(match (implicit, iterations, &mut tally) {
                        (Some(config), Some(it), Some(tally)) => {
                            tally.add(it);
                            guard.check_iterations(done, t_done, &config, it)
                        }
                        _ => Ok(()),
                    }
                    .and_then(|()| {
                        guard.check(done, t_done, &last_beam_obs, &last_dem_obs, &state)
                    }))
                }
            };
            let failed = !matches!(checked, Ok(Ok(())));
            match (adaptive, &before) {
                (Some(a), Some((s0, g0, t0, m0))) if failed && level < a.max_halvings => {
                    beam.rollback(scheme::STEP_SLOT)
                        .map_err(|e| fail(e, step))?;
                    dem.rollback(scheme::STEP_SLOT).map_err(|e| fail(e, step))?;
                    state.clone_from(s0);
                    guard = g0.clone();
                    tally.clone_from(t0);
                    coupler.set_memory(m0.clone());
                    rejections.reject(step, &checked, level);
                    level += 1;
                }
                (Some(a), _) if failed => break (iterations, exhausted(checked, a, dt)),
                _ => break (iterations, checked),
            }
        };
        let checked = checked.map_err(|e| fail(e, step))?;
        let windows = adaptive.map(|_| 1u64 << level);
        if adaptive.is_some() && checked.is_ok() {
            level = rejections.accept(level);
        }
        if let Err(v) = checked {
            // The step that violated is the last row. The commands already sent ahead are
            // finished (in every mode the same steps: the participants end in one state) and
            // not recorded.
            write_row(
                done,
                &last_beam_obs,
                &last_dem_obs,
                &state,
                iterations,
                windows,
            )?;
            let at_violation = state.clone();
            let drained = (done..=step + scheme::sent_ahead(step, stops_after)).try_for_each(|k| {
                coupler
                    .step(&mut beam, &mut dem, &mut state, k, |_| true)
                    .map_err(|e| fail(e, k))
            });
            state = at_violation;
            if let Err(e) = drained {
                let diagnosis = format!(
                    "{} (finishing the steps already commanded then failed: {e})",
                    v.diagnosis
                );
                return Err(RunError::Unstable(Box::new(Violation { diagnosis, ..v })));
            }
            unstable = Some((done, v));
            break;
        }
        if done % row_every == 0 || done == steps {
            write_row(
                done,
                &last_beam_obs,
                &last_dem_obs,
                &state,
                iterations,
                windows,
            )?;
        }
        if let Some(k) = frame_every
            && (done % k == 0 || done == steps)
        {
            take_frame(&mut beam, &mut dem, done, &mut frame)?;
        }
        if let Some(k) = checkpoint_every
            && (done % k == 0 || done == steps)
        {
            checkpoint::write(
                &opts.out,
                &identity,
                done,
                &state,
                frame,
                &coupler.memory(),
                &mut beam,
                &mut dem,
            )
            .map_err(RunError::Output)?;
        }
        if let Some(bar) = &bar
            && done % 64 == 0
        {
            bar.set_position(done);
            bar.set_message(format!("t = {:.4e} s", done as f64 * dt));
        }
    }
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    beam.terminate().map_err(|e| fail(e, steps))?;
    dem.terminate().map_err(|e| fail(e, steps))?;
    if frame_every.is_some() {
        frames
            .write(&opts.out)
            .map_err(io("cannot write frames.pvd"))?;
    }

    let wall_time = wall.elapsed();
    let observables = |hs: &interface::client::Handshake, values: &[f64]| {
        hs.declaration
            .observables
            .iter()
            .zip(values)
            .map(|(k, v)| (k.clone(), json!(v)))
            .collect::<serde_json::Map<_, _>>()
    };
    let timing = |c: &interface::ClientTimes, name: &str| {
        json!({
            "solver": name,
            "compute_time_s": c.compute.as_secs_f64(),
            "wait_time_s": c.idle.as_secs_f64(),
            "input_wait_s": c.input_wait.as_secs_f64(),
            "command_latency_s": c.command_latency.as_secs_f64(),
            "reply_latency_s": c.reply_latency.as_secs_f64(),
            "exchanges": c.exchanges,
        })
    };
    let beam_final = observables(&beam_hs, &last_beam_obs);
    let dem_final = observables(&dem_hs, &last_dem_obs);
    let summary = json!({
        "mode": opts.mode.name(),
        "scheme": scene.coupling.scheme.name(),
        "scene": scene.source,
        "duration_s": scene.duration,
        "coupling_dt_s": dt,
        "dem_substeps": dem_facts.substeps,
        "steps": steps,
        "first_step": first_step,
        "interface_vertices": n,
        "wall_time_s": wall_time.as_secs_f64(),
        "exchanges": beam.times().exchanges + dem.times().exchanges,
        "placement": plan,
        "routing": (opts.mode == Mode::Coupled).then(|| routing.name()),
        "routing_fallback": routing_fallback,
        "participants": {
            "beam": timing(&beam.times(), &beam_hs.name),
            "dem": timing(&dem.times(), &dem_hs.name),
        },
        "impulse_to_beam_ns": state.impulse_to_beam,
        "impulse_from_dem_ns": state.impulse_from_dem,
        "energy": energy_summary(&beam_final, &dem_final),
        "stability": guard.summary(),
        "implicit": tally.as_ref().map(IterationTally::summary),
        "adaptive": adaptive.map(|a| rejections.summary(a)),
        "steps_done": unstable.as_ref().map_or(steps, |(done, _)| *done),
        "final": { "beam": beam_final, "dem": dem_final },
        "figures": {
            "beam": participant_figures(&opts.out, &beam_hs.name),
            "dem": participant_figures(&opts.out, &dem_hs.name),
            // The study's, filled in by the post processing (`crate::post::finish`).
            "scene": null,
        },
    });
    let text = serde_json::to_string_pretty(&summary).expect("JSON values serialize");
    std::fs::write(opts.out.join("summary.json"), text).map_err(io("cannot write summary.json"))?;
    if let Some((_, v)) = unstable {
        return Err(RunError::Unstable(Box::new(v)));
    }
    if let Some(w) = guard.warning() {
        eprintln!("warning: {w}");
    }
    if let Some(w) = tally.as_ref().and_then(IterationTally::warning) {
        eprintln!("warning: {w}");
    }
    Ok(RunReport {
        summary,
        out: opts.out.clone(),
    })
}

/// A step that still fails at the finest windows step rejection allows: the discard or the
/// violation, saying how far it was retried.
fn exhausted(
    checked: Result<Result<(), Violation>, CallError>,
    a: crate::rejection::AdaptiveConfig,
    dt: f64,
) -> Result<Result<(), Violation>, CallError> {
    let retried = format!(
        "retried down to {} windows of {:.3e} s (coupling.max_halvings = {})",
        1u64 << a.max_halvings,
        dt / f64::from(1u32 << a.max_halvings),
        a.max_halvings
    );
    match checked {
        Err(CallError::Discarded { who, reason }) => Err(CallError::Discarded {
            who,
            reason: format!("{reason} ({retried})"),
        }),
        Ok(Err(v)) => Ok(Err(Violation {
            diagnosis: format!("{} (the step was {retried})", v.diagnosis),
            ..v
        })),
        other => other,
    }
}

/// What the guard knows of the run for its diagnoses: the scheme and steps, and what the
/// chosen solvers say of the beam (mass, first frequency, integrator) and of the layer (height,
/// substeps, gravity).
fn guard_context(scene: &Scene, beam: &registry::Facts, dem: &registry::Facts) -> guard::Context {
    guard::Context {
        beam_undamped: beam.undamped,
        layer_height: dem.layer_height,
        scheme: scene.coupling.scheme,
        dt: scene.coupling.dt,
        dem_substeps: dem.substeps,
        beam_mass: beam.mass,
        beam_frequency_hz: beam.first_frequency_hz,
        gravity: registry::gravity(scene).or(dem.gravity),
        contact_gain: dem
            .contact_stiffness_per_length
            .zip(beam.mass.zip(beam.length))
            .map(|(k, (m, l))| k * scene.coupling.dt.powi(2) / (m / l)),
    }
}

/// The energy terms of both sides at the end, and how well the interface conserved energy:
/// the work the boundary did on the disks plus the work the disks did on the beam should vanish.
fn energy_summary(
    beam: &serde_json::Map<String, serde_json::Value>,
    dem: &serde_json::Map<String, serde_json::Value>,
) -> serde_json::Value {
    let get = |m: &serde_json::Map<String, serde_json::Value>, k: &str| {
        m.get(k).and_then(serde_json::Value::as_f64)
    };
    match (get(dem, "boundary_work"), get(beam, "interface_work")) {
        (Some(b), Some(i)) => json!({
            "dem_boundary_work_j": b,
            "beam_interface_work_j": i,
            "interface_energy_error_j": b + i,
        }),
        _ => json!(null),
    }
}

fn progress_bar(
    wanted: bool,
    steps: u64,
    first: u64,
    duration: f64,
) -> Option<indicatif::ProgressBar> {
    if !wanted || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(steps);
    let style = indicatif::ProgressStyle::with_template(&format!(
        "{{bar:40}} {{pos}}/{{len}} steps  {{msg}} of {duration:.4e} s  elapsed {{elapsed}}  left ~{{eta}}"
    ))
    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_position(first);
    Some(bar)
}
