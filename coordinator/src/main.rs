//! `coordinator`: run, check and list gleb scenes.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::Duration;

use clap::{Parser, Subcommand, ValueEnum};
use coordinator::post::{self, compare};
use coordinator::registry::{self, Launch};
use coordinator::{Mode, RunOptions, Scene, builtin, launch};
use interface::ipc::{self, Domain};

#[derive(Parser)]
#[command(
    name = "coordinator",
    version,
    about = "Co-simulation of a granular layer on an elastic beam"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Settle every packing afresh instead of reusing a settled layer from the packing cache
    /// ($GLEB_PACKING_CACHE, else ~/.cache/gleb/packings; docs/dem-solver.md).
    #[arg(long, global = true)]
    no_cache: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum ModeArg {
    /// Each solver in its own process, exchanging over iceoryx2 shared memory.
    Coupled,
    /// Both solvers in this process (for verifying the coupling).
    Monolithic,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
enum RunModeArg {
    /// Each solver in its own process, exchanging over iceoryx2 shared memory.
    Coupled,
    /// Both solvers in this process (for verifying the coupling).
    Monolithic,
    /// Coupled into OUT/coupled, then monolithic into OUT/monolithic, then compared bit for bit
    /// (exit status 1 if they differ).
    Both,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene (a TOML file or a built-in name).
    Run {
        /// Scene file or built-in scene name (see `coordinator scenes`).
        scene: String,
        /// Where the participants run.
        #[arg(long, value_enum, default_value = "coupled")]
        mode: RunModeArg,
        /// Output folder (default: out/<scene name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a scene value, e.g. --set coupling.dt=1e-5 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Resume from a checkpoint folder written by an earlier run.
        #[arg(long)]
        restart: Option<PathBuf>,
        /// Do not show a progress bar.
        #[arg(long)]
        quiet: bool,
        /// Run a layer larger than the documented cap (never one that exceeds the memory).
        #[arg(long)]
        allow_large: bool,
    },
    /// List the built-in scenes (or print one's full TOML).
    Scenes {
        /// Print this scene's TOML (base and own keys merged) instead of listing.
        #[arg(long)]
        print: Option<String>,
    },
    /// List the registered solvers (what `[beam] solver` and `[dem] solver` accept by name).
    Solvers,
    /// Print a scene file of the first layout (the DEM's tables at the top, the beam's knobs in
    /// [coupling]) in the present one: every key moved to its owner's table. Comments are lost.
    Migrate {
        /// The scene file.
        file: PathBuf,
    },
    /// Write `DIR/report.md` (with plots in `DIR/plots/`) from a run's output folder.
    Report {
        /// The output folder of a run.
        dir: PathBuf,
        /// First work the study's figures out again from the run's time series and frames (as
        /// at the end of a run) into its summary.json: a run analysed by an older coordinator
        /// gets this one's analysis.
        #[arg(long)]
        refigure: bool,
    },
    /// Run a scene over every combination of parameter values, two runs at a time.
    Sweep {
        /// Scene file or built-in scene name.
        scene: String,
        /// A parameter and its values, e.g. --param packing.layers=4,8,12 (repeatable).
        #[arg(long = "param", value_name = "KEY=V1,V2,...", required = true)]
        params: Vec<String>,
        /// Override a scene value in every run (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output folder of the sweep (one subfolder per run, plus sweep.csv and sweep.md).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs at once.
        #[arg(long, default_value_t = 2)]
        jobs: usize,
        /// Where each run's participants run.
        #[arg(long, value_enum, default_value = "coupled")]
        mode: ModeArg,
        /// Stop a case still running after this many seconds (it is reported as timed out;
        /// the other cases go on).
        #[arg(long, value_name = "SECONDS")]
        case_timeout: Option<f64>,
    },
    /// Each scene with each coupling scheme (default: the hard-case suite with the three
    /// staggered schemes and the implicit one with each acceleration): verdict, first violation,
    /// worst energy errors, iterations, rejections and wall time (stability.md).
    Stability {
        /// Scene files or built-in scene names (default: every built-in hard-* scene).
        scenes: Vec<String>,
        /// A scheme, or implicit:ACCELERATION (repeatable; default: serial-dem-first,
        /// serial-beam-first, parallel, implicit, implicit:aitken, implicit:constant).
        #[arg(long = "scheme", value_name = "SCHEME")]
        schemes: Vec<String>,
        /// Override a scene value in every run (repeatable), e.g. coupling.adaptive=true.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output folder.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs at once.
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Where each run's participants run.
        #[arg(long, value_enum, default_value = "monolithic")]
        mode: ModeArg,
        /// Stop a run still going after this many seconds (reported as timed out).
        #[arg(long, value_name = "SECONDS")]
        case_timeout: Option<f64>,
    },
    /// A work-precision study: each knob refined against a reference run, errors against wall
    /// time, the Pareto front and the cheapest settings within the tolerance (accuracy.md).
    Accuracy {
        /// Scene file or built-in scene name.
        scene: String,
        /// Relative error allowed on the study's figures.
        #[arg(long, default_value_t = 0.01)]
        tolerance: f64,
        /// A knob and its values, coarse to fine, e.g. --param coupling.dt=6e-4,3e-4,1.5e-4
        /// (repeatable; default: the coupling step and the DEM substeps).
        #[arg(long = "param", value_name = "KEY=V1,V2,...")]
        params: Vec<String>,
        /// A figure of the study whose error decides (repeatable; default: the study's own,
        /// e.g. first_frequency_hz of a free vibration), or w_mid_history, or
        /// interface_energy_error (its value: the share of the moved work the interface lost).
        #[arg(long = "figure", value_name = "NAME")]
        figures: Vec<String>,
        /// Override a scene value in every case (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output folder (one subfolder per case; a second run reuses finished cases).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Cases at once.
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Where each case's participants run.
        #[arg(long, value_enum, default_value = "monolithic")]
        mode: ModeArg,
        /// Stop a case still running after this many seconds (recorded as failed).
        #[arg(long, value_name = "SECONDS")]
        case_timeout: Option<f64>,
    },
    /// Compare two runs' output folders: scenes, time series and summary figures (exit status 0
    /// when within the tolerance, identical when none is given; 1 otherwise; 2 if unreadable).
    Compare {
        /// The reference run's output folder.
        a: PathBuf,
        /// The output folder compared with it (overlay plots go to B/compare/).
        b: PathBuf,
        /// Relative tolerance: the tube around A is this fraction of A's time span wide in time
        /// and of each column's range in value; a summary figure may differ by this fraction.
        #[arg(long, value_name = "REL")]
        tolerance: Option<f64>,
        /// Absolute tolerance, added to the tube's value half-width and to each figure's.
        #[arg(long, value_name = "ABS")]
        abs_tolerance: Option<f64>,
        /// Compare only these time-series columns (repeatable, or comma-separated).
        #[arg(long, value_name = "NAME", num_args = 1.., value_delimiter = ',')]
        series: Vec<String>,
        /// Print the comparison as JSON.
        #[arg(long)]
        json: bool,
        /// Do not draw the overlay plots.
        #[arg(long)]
        no_plots: bool,
    },
    /// Validate a scene and print what follows from it.
    Check {
        /// Scene file or built-in scene name.
        scene: String,
        /// Override a scene value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Accept a layer larger than the documented cap (never one that exceeds the memory).
        #[arg(long)]
        allow_large: bool,
    },
    /// Check a beam or a granular participant against the protocol and the physics a coupling
    /// relies on (docs/protocol.md): exit status 0 if every check passes, 1 if one fails, 2 if
    /// it cannot be run.
    #[command(group = clap::ArgGroup::new("side").required(true).args(["beam", "dem"]))]
    Conform {
        /// The beam: an executable speaking the participant protocol, or a built-in name
        /// (fem-solver, modal-beam, dummy-beam).
        #[arg(long)]
        beam: Option<String>,
        /// The granular side: an executable speaking the participant protocol, or a built-in
        /// name (dem-solver, dummy-layer).
        #[arg(long)]
        dem: Option<String>,
        /// The scene it is started with (a file or built-in name; default for a beam: a 0.5 m
        /// clamped aluminium strip, steps of 0.1 ms; for a DEM: dem-solver's conformance scene,
        /// a walled layer of about 75 disks on a 5 cm strip). Its coupling.dt is the step; a
        /// DEM's boundary is its [beam]'s surface at rest.
        #[arg(long)]
        scene: Option<String>,
        /// Override a scene value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Folder for the scene and state files (default: a fresh temporary folder).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Steps of the loaded run.
        #[arg(long, default_value_t = 300)]
        steps: usize,
        /// Downward force on each surface sample, N.
        #[arg(long, default_value_t = 0.2)]
        force: f64,
        /// Allowed mismatch of the reported velocities and the change of positions, relative
        /// to the largest speed.
        #[arg(long, default_value_t = 0.05)]
        velocity_tolerance: f64,
        /// Allowed share of the interface work not found in the reported energy.
        #[arg(long, default_value_t = 0.01)]
        energy_tolerance: f64,
        /// The granular layer's mass, kg, for the weight and momentum checks of an outside
        /// DEM (a registered one says itself).
        #[arg(long)]
        layer_mass: Option<f64>,
        /// How far the DEM suite pulls the boundary away from the layer, m.
        #[arg(long, default_value_t = 2e-3)]
        gap: f64,
        /// How far the DEM suite pushes the boundary into the layer, m.
        #[arg(long, default_value_t = 1e-5)]
        push: f64,
    },
    /// Serve a built-in dummy participant (started by the coordinator itself).
    #[command(hide = true)]
    Participant {
        #[arg(long)]
        kind: String,
        #[arg(long)]
        scene: PathBuf,
        #[arg(long)]
        domain: String,
        #[arg(long)]
        name: String,
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long, default_value_t = 30.0)]
        spin_us: f64,
        /// `poll` or `spin` (see `interface::ipc::Wait`).
        #[arg(long, default_value = "poll")]
        wait: String,
    },
}

fn stem(scene: &str) -> String {
    std::path::Path::new(scene)
        .file_stem()
        .map_or_else(|| scene.to_string(), |s| s.to_string_lossy().into_owned())
}

/// `--param KEY=V1,V2,...` arguments, each split into its key and values.
fn parameters(specs: &[String]) -> Result<Vec<(String, Vec<String>)>, ExitCode> {
    specs
        .iter()
        .map(|p| post::sweep::parse_param(p).map_err(bad_input))
        .collect()
}

/// `--case-timeout`: a positive number of seconds, or none.
fn timeout(seconds: Option<f64>) -> Result<Option<Duration>, ExitCode> {
    match seconds {
        Some(s) if !(s.is_finite() && s > 0.0) => Err(bad_input(format!(
            "--case-timeout takes a positive number of seconds, got {s}"
        ))),
        s => Ok(s.map(Duration::from_secs_f64)),
    }
}

/// Exit status 0 for a check that passed, 1 for one that did not.
fn verdict(passed: bool) -> ExitCode {
    if passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

/// `coordinator conform --dem`: the granular side's suite on `dem` as a process.
fn conform_dem(
    dem: &str,
    scene: Option<String>,
    set: &[String],
    out: Option<PathBuf>,
    layer_mass: Option<f64>,
    gap: f64,
    push: f64,
) -> ExitCode {
    let loaded = match &scene {
        Some(s) => Scene::load(s, set),
        // The dummy reads its layer from the [dummy] table of its own scene.
        None if dem == "dummy-layer" => Scene::load("dummy-oscillator", set),
        None => Scene::from_text("conform-dem", dem_solver::CONFORMANCE_SCENE, set),
    };
    let mut loaded = match loaded {
        Ok(s) => s,
        Err(e) => return bad_input(e),
    };
    // The DEM is the one under test, whatever the scene names.
    loaded.set_solver(registry::Role::Dem, dem);
    for (name, v) in [("--gap", gap), ("--push", push)] {
        if !(v.is_finite() && v > 0.0) {
            return bad_input(format!("{name} must be a positive length in m, got {v}"));
        }
    }
    if let Some(m) = layer_mass
        && !(m.is_finite() && m > 0.0)
    {
        return bad_input(format!(
            "--layer-mass must be a positive mass in kg, got {m}"
        ));
    }
    let mut case = match coordinator::conform::dem::case_for(&loaded, layer_mass) {
        Ok(c) => c,
        Err(e) => return bad_input(e),
    };
    case.gap = gap;
    case.push = push;
    launch::install_interrupt_handler();
    let dir = out.unwrap_or_else(|| {
        std::env::temp_dir().join(format!("gleb-conform-{}", std::process::id()))
    });
    println!(
        "conformance of granular side `{dem}` (docs/protocol.md), windows of {:e} s, {} boundary \
         vertices, layer mass {}",
        case.dt,
        case.boundary.len(),
        case.mass
            .map_or_else(|| "not known".to_string(), |m| format!("{m:.6e} kg"))
    );
    match coordinator::conform::dem::dem_process(dem, &loaded, &dir, &case) {
        Ok(report) => {
            println!("{report}");
            verdict(report.passed())
        }
        Err(e) => bad_input(e),
    }
}

/// Exit status 2, for input that cannot be used: the caller's to fix.
fn bad_input(e: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(2)
}

/// Load a scene and validate every table, the study's too; a bad one is exit status 2.
fn load(scene: &str, set: &[String]) -> Result<Scene, ExitCode> {
    let refuse = |e: interface::SceneError| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    };
    let loaded = Scene::load(scene, set).map_err(refuse)?;
    post::study_of(&loaded).map_err(refuse)?;
    Ok(loaded)
}

/// The study's figures into the run's summary, then the one-page report; a failure here must
/// not fail a finished run.
fn post_process(loaded: &Scene, out: &std::path::Path) {
    if let Err(e) = post::finish(loaded, out) {
        eprintln!("warning: no study figures: {e}");
    }
    match post::report::write_report(out) {
        Ok(path) => eprintln!("report: {}", path.display()),
        Err(e) => eprintln!("warning: no report: {e}"),
    }
}

/// Run a scene once, write its report and say where its results are.
fn run_once(loaded: &Scene, opts: &RunOptions) -> ExitCode {
    match coordinator::run(loaded, opts) {
        Ok(report) => {
            post_process(loaded, &report.out);
            let s = &report.summary;
            println!(
                "{} run of {} finished: {} coupling steps in {:.2} s wall; results in {}",
                s["mode"].as_str().unwrap_or("?"),
                loaded.source,
                s["steps"],
                s["wall_time_s"].as_f64().unwrap_or(0.0),
                report.out.display()
            );
            ExitCode::SUCCESS
        }
        Err(coordinator::RunError::Unstable(v)) => {
            // Stopped by the stability guard: the output so far, its summary and the report
            // (stability first) are there; exit status 3 says the result is not physical.
            eprintln!("error: {v}");
            post_process(loaded, &opts.out);
            ExitCode::from(3)
        }
        Err(e) => {
            eprintln!("error: {e}");
            // A bad scene, checkpoint or output folder is the caller's input, as for `check`:
            // status 2.
            if matches!(
                e,
                coordinator::RunError::Scene(_) | coordinator::RunError::Input(_)
            ) {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

/// The exit status of a study over many runs: 0 with its table written, 2 for settings it refuses
/// (bad input), 1 when it could not be carried out.
fn study_status(what: &str, result: Result<PathBuf, post::sweep::SweepError>) -> ExitCode {
    match result {
        Ok(path) => {
            println!("{what} written to {}", path.display());
            ExitCode::SUCCESS
        }
        Err(post::sweep::SweepError::Invalid(m)) => {
            eprintln!("error: {m}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if cli.no_cache {
        dem_solver::settle_cache::disable();
    }
    match cli.command {
        Command::Run {
            scene,
            mode,
            out,
            set,
            restart,
            quiet,
            allow_large,
        } => {
            coordinator::estimate::ALLOW_LARGE.store(allow_large, Ordering::Relaxed);
            let loaded = match load(&scene, &set) {
                Ok(s) => s,
                Err(status) => return status,
            };
            launch::install_interrupt_handler();
            launch::watch_study();
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(stem(&scene)));
            let one = |mode: Mode, out: PathBuf| {
                let opts = RunOptions {
                    mode,
                    out,
                    progress: !quiet,
                    restart: restart.clone(),
                };
                run_once(&loaded, &opts)
            };
            match mode {
                RunModeArg::Coupled => one(Mode::Coupled, out),
                RunModeArg::Monolithic => one(Mode::Monolithic, out),
                RunModeArg::Both => {
                    let (coupled, monolithic) = (out.join("coupled"), out.join("monolithic"));
                    for (mode, dir) in [
                        (Mode::Coupled, coupled.clone()),
                        (Mode::Monolithic, monolithic.clone()),
                    ] {
                        let status = one(mode, dir);
                        if status != ExitCode::SUCCESS {
                            return status;
                        }
                    }
                    let opts = compare::Options {
                        plots: true,
                        ..compare::Options::default()
                    };
                    match compare::compare(&monolithic, &coupled, &opts) {
                        Ok(c) => {
                            print!("\n{}", compare::render(&c));
                            if c.identical() {
                                println!("coupled and monolithic runs are identical to the bit");
                                ExitCode::SUCCESS
                            } else {
                                println!("coupled and monolithic runs DIFFER (see above)");
                                ExitCode::FAILURE
                            }
                        }
                        Err(e) => {
                            eprintln!("error: {e}");
                            ExitCode::from(2)
                        }
                    }
                }
            }
        }
        Command::Compare {
            a,
            b,
            tolerance,
            abs_tolerance,
            series,
            json,
            no_plots,
        } => {
            let opts = compare::Options {
                tolerance: compare::Tolerance {
                    rel: tolerance,
                    abs: abs_tolerance,
                },
                series,
                plots: !no_plots,
            };
            match compare::compare(&a, &b, &opts) {
                Ok(c) => {
                    if json {
                        let text = serde_json::to_string_pretty(&c).expect("JSON values serialize");
                        println!("{text}");
                    } else {
                        print!("{}", compare::render(&c));
                    }
                    verdict(c.passes())
                }
                Err(e) => bad_input(e),
            }
        }
        Command::Conform {
            dem: Some(dem),
            scene,
            set,
            out,
            layer_mass,
            gap,
            push,
            ..
        } => conform_dem(&dem, scene, &set, out, layer_mass, gap, push),
        Command::Conform {
            beam,
            scene,
            set,
            out,
            steps,
            force,
            velocity_tolerance,
            energy_tolerance,
            ..
        } => {
            let beam = beam.unwrap_or_default();
            let loaded = match &scene {
                Some(s) => Scene::load(s, &set),
                // The dummy reads its plate from the [dummy] table of its own scene.
                None if beam == "dummy-beam" => Scene::load("dummy-oscillator", &set),
                None => Scene::from_text(
                    "conform-beam",
                    coordinator::conform::DEFAULT_BEAM_SCENE,
                    &set,
                ),
            };
            let loaded = match loaded {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            launch::install_interrupt_handler();
            let dir = out.unwrap_or_else(|| {
                std::env::temp_dir().join(format!("gleb-conform-{}", std::process::id()))
            });
            let case = coordinator::conform::BeamCase {
                dt: loaded.coupling.dt,
                steps,
                force_per_sample: force,
                velocity_tolerance,
                energy_tolerance,
            };
            println!(
                "conformance of beam `{beam}` (docs/protocol.md), steps of {:e} s",
                case.dt
            );
            match coordinator::conform::beam_process(&beam, &loaded, &dir, &case) {
                Ok(report) => {
                    println!("{report}");
                    verdict(report.passed())
                }
                Err(e) => bad_input(e),
            }
        }
        Command::Scenes { print: None } => {
            for s in builtin::SCENES {
                println!("{:<24} {}", s.name, s.about);
            }
            ExitCode::SUCCESS
        }
        Command::Scenes { print: Some(name) } => match builtin::find(&name) {
            Some(text) => {
                print!("{text}");
                ExitCode::SUCCESS
            }
            None => {
                eprintln!("error: no built-in scene `{name}` (see `coordinator scenes`)");
                ExitCode::from(2)
            }
        },
        Command::Solvers => {
            for e in registry::ENTRIES {
                println!("{:<14} {:<5} {}", e.name, e.role.name(), e.about);
                // A solver whose build may lack its engine: what the one beside this program is.
                if let (Some(usable), Launch::Own(exe)) = (e.usable, e.launch) {
                    let state = launch::find_executable(exe).and_then(|p| usable(&p));
                    println!("{:<20} {}", "", state.unwrap_or_else(|e| e));
                }
            }
            println!(
                "(or the path of an executable that speaks the participant protocol, \
                 docs/protocol.md)"
            );
            ExitCode::SUCCESS
        }
        Command::Migrate { file } => {
            let refuse = |e: String| {
                eprintln!("error: {}: {e}", file.display());
                ExitCode::from(2)
            };
            let text = match std::fs::read_to_string(&file) {
                Ok(t) => t,
                Err(e) => return refuse(e.to_string()),
            };
            let table: toml::Table = match text.parse() {
                Ok(t) => t,
                Err(e) => return refuse(e.to_string()),
            };
            match coordinator::scene::layout::migrate(table) {
                Ok((new, notes)) => {
                    for n in &notes {
                        eprintln!("moved: {n}");
                    }
                    if notes.is_empty() {
                        eprintln!("nothing to move: the file is in the present layout");
                    }
                    print!(
                        "{}",
                        toml::to_string(&new).expect("a parsed TOML table serializes")
                    );
                    ExitCode::SUCCESS
                }
                Err(e) => refuse(e.to_string()),
            }
        }
        Command::Report { dir, refigure } => {
            if refigure {
                let scene = dir.join("scene.toml");
                let loaded = match load(&scene.display().to_string(), &[]) {
                    Ok(s) => s,
                    Err(status) => return status,
                };
                if let Err(e) = post::finish(&loaded, &dir) {
                    eprintln!("error: no study figures: {e}");
                    return ExitCode::FAILURE;
                }
            }
            match post::report::write_report(&dir) {
                Ok(path) => {
                    println!("report written to {}", path.display());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Command::Accuracy {
            scene,
            tolerance,
            params,
            figures,
            set,
            out,
            jobs,
            mode,
            case_timeout,
        } => {
            let loaded = match load(&scene, &set) {
                Ok(s) => s,
                Err(status) => return status,
            };
            let case_timeout = match timeout(case_timeout) {
                Ok(t) => t,
                Err(status) => return status,
            };
            let knobs = match parameters(&params) {
                Ok(p) => p
                    .into_iter()
                    .map(|(key, values)| post::accuracy::Knob::new(&key, values))
                    .collect(),
                Err(status) => return status,
            };
            let out = out
                .unwrap_or_else(|| PathBuf::from("out").join(format!("{}-accuracy", stem(&scene))));
            let opts = post::accuracy::AccuracyOptions {
                tolerance,
                knobs,
                figures,
                sets: set,
                run: post::sweep::SweepOptions {
                    jobs,
                    mode: match mode {
                        ModeArg::Coupled => "coupled",
                        ModeArg::Monolithic => "monolithic",
                    }
                    .to_string(),
                    case_timeout,
                },
            };
            study_status(
                "accuracy study",
                post::accuracy::accuracy(&scene, &loaded, &opts, &out),
            )
        }
        Command::Stability {
            scenes,
            schemes,
            set,
            out,
            jobs,
            mode,
            case_timeout,
        } => {
            let case_timeout = match timeout(case_timeout) {
                Ok(t) => t,
                Err(status) => return status,
            };
            let scenes = if scenes.is_empty() {
                coordinator::builtin::SCENES
                    .iter()
                    .filter(|b| b.name.starts_with("hard-"))
                    .map(|b| b.name.to_string())
                    .collect()
            } else {
                scenes
            };
            for scene in &scenes {
                if let Err(status) = load(scene, &set) {
                    return status;
                }
            }
            let schemes = if schemes.is_empty() {
                post::stability::SCHEMES
                    .iter()
                    .map(|s| s.to_string())
                    .collect()
            } else {
                schemes
            };
            let exe = match post::sweep::coordinator_executable() {
                Ok(e) => e,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::FAILURE;
                }
            };
            let out = out.unwrap_or_else(|| PathBuf::from("out").join("stability"));
            let opts = post::sweep::SweepOptions {
                jobs,
                mode: match mode {
                    ModeArg::Coupled => "coupled",
                    ModeArg::Monolithic => "monolithic",
                }
                .to_string(),
                case_timeout,
            };
            study_status(
                "stability table",
                post::stability::stability(&exe, &scenes, &schemes, &set, &out, &opts),
            )
        }
        Command::Sweep {
            scene,
            params,
            set,
            out,
            jobs,
            mode,
            case_timeout,
        } => {
            let case_timeout = match timeout(case_timeout) {
                Ok(t) => t,
                Err(status) => return status,
            };
            let parsed = match parameters(&params) {
                Ok(p) => p,
                Err(status) => return status,
            };
            let out =
                out.unwrap_or_else(|| PathBuf::from("out").join(format!("{}-sweep", stem(&scene))));
            let mode = match mode {
                ModeArg::Coupled => "coupled",
                ModeArg::Monolithic => "monolithic",
            };
            let opts = post::sweep::SweepOptions {
                jobs,
                mode: mode.to_string(),
                case_timeout,
            };
            let exe = match post::sweep::coordinator_executable() {
                Ok(exe) => exe,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::FAILURE;
                }
            };
            study_status(
                "sweep table",
                post::sweep::sweep(&exe, &scene, &parsed, &set, &out, &opts),
            )
        }
        Command::Check {
            scene,
            set,
            allow_large,
        } => {
            coordinator::estimate::ALLOW_LARGE.store(allow_large, Ordering::Relaxed);
            match load(&scene, &set).map(|s| coordinator::check::report(&s)) {
                Ok(Ok(text)) => {
                    print!("{text}");
                    ExitCode::SUCCESS
                }
                Ok(Err(e)) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
                Err(status) => status,
            }
        }
        Command::Participant {
            kind,
            scene,
            domain,
            name,
            out,
            spin_us,
            wait,
        } => {
            // Before any work: a participant outlives no coordinator, and one started by
            // anything else (without the run's secret) does not start.
            let domain = match Domain::of_participant(&domain) {
                Ok(d) => d,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            ipc::watch_coordinator(domain.clone(), name.clone());
            let spin = Duration::from_secs_f64(spin_us.max(0.0) * 1e-6);
            let Some(wait) = ipc::Wait::parse(&wait, spin) else {
                eprintln!("error: --wait takes `poll` or `spin`, got `{wait}`");
                return ExitCode::from(2);
            };
            let text = std::fs::read_to_string(&scene).unwrap_or_default();
            let mut loaded = match Scene::from_text(&scene.display().to_string(), &text, &[]) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            let Some(entry) = registry::find(&kind).filter(|e| e.launch == Launch::Coordinator)
            else {
                eprintln!(
                    "error: `{kind}` is not a participant this program runs (those are the \
                     solver dummies: dummy-beam, dummy-layer)"
                );
                return ExitCode::from(2);
            };
            loaded.set_solver(entry.role, entry.name);
            let p = match registry::build(entry.role, &loaded, out.as_deref()) {
                Ok(p) => p,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            // `[dummy] routes = false`: a dummy that cannot take routed inputs, as an outside
            // participant may be (the coordinator then routes through itself).
            let routes = loaded
                .table
                .get("dummy")
                .and_then(|d| d.get("routes"))
                .and_then(toml::Value::as_bool)
                .unwrap_or(true);
            let capabilities = if routes {
                interface::wire::CAPABILITY_ROUTES
            } else {
                0
            };
            match ipc::serve_with(p, &domain, &name, wait, capabilities) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: participant {name}: {e}");
                    ExitCode::FAILURE
                }
            }
        }
    }
}
