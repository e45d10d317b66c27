//! Starting participant processes, watching them, and leaving nothing behind.
//!
//! Each participant runs in its own process group, so a Ctrl-C at the terminal reaches only the
//! coordinator, which then stops the children itself. A [`Fleet`] owns the children and the run's
//! shared-memory domain: dropping it kills whatever still runs, reaps it, and removes every file of
//! the domain, on success and on every error path alike.

use std::cell::RefCell;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use interface::LinkError;
use interface::ipc::{CONNECT_TIMEOUT, Domain, IpcLink, Wait};
use interface::parent::watch_parent;

use crate::registry::{Launch, Role};

/// Set by the Ctrl-C handler; every wait checks it.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Install the Ctrl-C handler (once per process).
pub fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
}

/// The variable a study (`coordinator sweep`, `accuracy`, `stability`) gives each case's
/// `coordinator run`: the study's pid. A Ctrl-C reaches every case (they share the study's
/// process group), a SIGTERM or SIGKILL of the study alone does not; so a run that finds this
/// variable watches its parent and stops as on Ctrl-C once the study is gone (stopping its
/// participants and cleaning up), instead of running on, orphaned, to the case's end.
pub const STUDY_PID_ENV: &str = "GLEB_STUDY_PID";

/// How often a case's run looks for its study.
const STUDY_WATCH_PERIOD: std::time::Duration = std::time::Duration::from_millis(200);

/// Stop this run, as Ctrl-C does, within 0.2 s (`STUDY_WATCH_PERIOD`) of the study's death (the
/// process named by [`STUDY_PID_ENV`], the parent; once re-parented, `getppid` differs). Does
/// nothing without the variable.
pub fn watch_study() {
    let Some(study) = std::env::var(STUDY_PID_ENV)
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
    else {
        return;
    };
    watch_parent(study, STUDY_WATCH_PERIOD, "study-watch", move || {
        eprintln!("the study that started this run (pid {study}) is gone: stopping the run");
        INTERRUPTED.store(true, Ordering::SeqCst);
    });
}

/// Describe how a process ended.
pub fn describe(status: ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exited with status {code}"),
        (None, Some(9)) => "killed by signal 9 (SIGKILL)".into(),
        (None, Some(15)) => "killed by signal 15 (SIGTERM)".into(),
        (None, Some(sig)) => format!("killed by signal {sig}"),
        (None, None) => "ended".into(),
    }
}

/// Where the executable of a built-in solver lives: beside the running program, or one level up
/// (test binaries live in `target/<profile>/deps`), or in `$GLEB_BIN_DIR`.
pub fn find_executable(name: &str) -> Result<PathBuf, String> {
    let mut dirs = Vec::new();
    if let Ok(dir) = std::env::var("GLEB_BIN_DIR") {
        dirs.push(PathBuf::from(dir));
    }
    if let Ok(exe) = std::env::current_exe()
        && let Some(dir) = exe.parent()
    {
        dirs.push(dir.to_path_buf());
        if let Some(up) = dir.parent() {
            dirs.push(up.to_path_buf());
        }
    }
    dirs.iter()
        .map(|d| d.join(name))
        .find(|p| p.is_file())
        .ok_or_else(|| {
            format!(
                "cannot find the `{name}` executable beside this program (looked in {}); build \
                 the workspace binaries (cargo build --workspace) or set GLEB_BIN_DIR",
                dirs.iter()
                    .map(|d| d.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
}

/// The program and leading arguments that run `solver` as a participant: a registered solver
/// as its entry says, anything else as the executable it names.
fn participant_command(solver: &str) -> Result<(PathBuf, Vec<String>), String> {
    let entry = crate::registry::find(solver);
    match entry.map(|e| e.launch) {
        Some(Launch::Own(exe)) => {
            let path = find_executable(exe)?;
            if let Some(usable) = entry.and_then(|e| e.usable) {
                usable(&path)?;
            }
            Ok((path, vec!["participant".into()]))
        }
        Some(Launch::Coordinator) => Ok((
            find_executable("coordinator")?,
            vec!["participant".into(), "--kind".into(), solver.into()],
        )),
        None => {
            let p = PathBuf::from(solver);
            if p.is_file() {
                Ok((p, vec!["participant".into()]))
            } else {
                Err(format!("participant executable `{solver}` does not exist"))
            }
        }
    }
}

/// One participant process of a fleet.
struct Member {
    role: Role,
    /// The solver it runs (its name, or the executable's path for an outside one).
    solver: String,
    child: Child,
}

/// A participant process that ended without being told to: who, which executable, and how.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Death {
    /// Its role.
    pub role: Role,
    /// The solver it ran (`fem-solver`, `dummy-beam`, or an executable's path).
    pub solver: String,
    /// Its process id.
    pub pid: u32,
    /// How it ended, e.g. `was killed by SIGKILL (signal 9)` or `exited with status 2`.
    pub how: String,
}

impl std::fmt::Display for Death {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "participant `{}` ({}, pid {}) {}",
            self.role.name(),
            self.solver,
            self.pid,
            self.how
        )
    }
}

/// How a participant process ended, as a verb phrase: `was killed by SIGKILL (signal 9)`,
/// `exited with status 2`.
pub fn ended(status: ExitStatus) -> String {
    let name = |sig: i32| match sig {
        1 => "SIGHUP",
        2 => "SIGINT",
        3 => "SIGQUIT",
        4 => "SIGILL",
        6 => "SIGABRT",
        7 => "SIGBUS",
        8 => "SIGFPE",
        9 => "SIGKILL",
        11 => "SIGSEGV",
        13 => "SIGPIPE",
        15 => "SIGTERM",
        _ => "a signal",
    };
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exited with status {code}"),
        (None, Some(sig)) => format!("was killed by {} (signal {sig})", name(sig)),
        (None, None) => "ended".into(),
    }
}

type Members = Rc<RefCell<Vec<Member>>>;

/// The participant processes of one coupled run and their shared-memory domain.
///
/// Every link's liveness check looks at every member, so a participant that dies is noticed in
/// any phase, also while the coordinator waits for its partner (to connect, say, while the DEM
/// builds its packing); the first death is kept ([`Fleet::death`]) for the run's message.
pub struct Fleet {
    /// The run's isolated iceoryx2 namespace.
    pub domain: Domain,
    /// Ask the participants to report the progress of their set-up on stderr (a packing's
    /// building and settling).
    pub progress: bool,
    members: Members,
    death: Rc<RefCell<Option<Death>>>,
}

/// Look at every member for the link to `own` (`None`: for no link in particular); the first
/// that ended is recorded in `death` and returned as the link's error. A partner that exited
/// with status 0 was told to terminate (it has answered `Terminate`) and is no death.
fn check_members(
    members: &Members,
    death: &RefCell<Option<Death>>,
    own: Option<Role>,
) -> Result<(), LinkError> {
    if INTERRUPTED.load(Ordering::SeqCst) {
        return Err(LinkError::Interrupted);
    }
    if let Some(d) = death.borrow().as_ref() {
        return Err(LinkError::Died {
            status: d.to_string(),
        });
    }
    for m in members.borrow_mut().iter_mut() {
        match m.child.try_wait() {
            Ok(Some(status)) if status.success() && Some(m.role) != own => {}
            Ok(Some(status)) => {
                let d = Death {
                    role: m.role,
                    solver: m.solver.clone(),
                    pid: m.child.id(),
                    how: ended(status),
                };
                let error = LinkError::Died {
                    status: d.to_string(),
                };
                *death.borrow_mut() = Some(d);
                return Err(error);
            }
            Ok(None) => {}
            Err(e) => {
                return Err(LinkError::Transport(format!(
                    "cannot query the process of `{}`: {e}",
                    m.role.name()
                )));
            }
        }
    }
    Ok(())
}

impl Fleet {
    /// An empty fleet in a fresh domain (after removing the files of dead runs that nobody
    /// else can remove: [`interface::ipc::remove_dead_runs`]).
    pub fn new() -> Fleet {
        interface::ipc::remove_dead_runs();
        Fleet {
            domain: Domain::unique(),
            progress: false,
            members: Rc::new(RefCell::new(Vec::new())),
            death: Rc::new(RefCell::new(None)),
        }
    }

    /// Start the participant for `role` running `solver` on the resolved scene file, and return
    /// the connected link to it. The coordinator waits for its replies as `replies` says, the
    /// participant for commands as `commands` says.
    pub fn launch(
        &mut self,
        role: Role,
        solver: &str,
        scene_file: &Path,
        out: &Path,
        replies: Wait,
        commands: Wait,
    ) -> Result<IpcLink, LinkError> {
        let (program, mut args) = participant_command(solver).map_err(LinkError::Transport)?;
        // The services exist before the child starts, so it only has to open them.
        let mut link = IpcLink::create(&self.domain, role.name(), replies, Box::new(|| Ok(())))?;
        args.extend([
            "--scene".into(),
            scene_file.display().to_string(),
            "--domain".into(),
            self.domain.prefix.clone(),
            "--name".into(),
            role.name().into(),
            "--out".into(),
            out.display().to_string(),
            "--spin-us".into(),
            format!("{}", commands.spin().as_secs_f64() * 1e6),
            "--wait".into(),
            commands.name().into(),
        ]);
        let mut command = Command::new(&program);
        command.envs(dem_solver::settle_cache::child_env());
        let child = command
            .args(&args)
            .process_group(0)
            .env(
                interface::ipc::COORDINATOR_PID_ENV,
                std::process::id().to_string(),
            )
            // The run's secret, in the environment (readable by the run's user only), never on
            // the command line (which every user sees).
            .env(interface::ipc::RUN_SECRET_ENV, self.domain.secret_env())
            .env(
                dem_solver::packing::PROGRESS_ENV,
                if self.progress { "1" } else { "0" },
            )
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| {
                LinkError::Transport(format!("cannot start {}: {e}", program.display()))
            })?;
        let pid = child.id();
        self.members.borrow_mut().push(Member {
            role,
            solver: solver.to_string(),
            child,
        });
        let (members, death) = (self.members.clone(), self.death.clone());
        link.set_liveness(Box::new(move || {
            check_members(&members, &death, Some(role))
        }));
        link.connect_child(Some(pid), CONNECT_TIMEOUT)?;
        Ok(link)
    }

    /// The first participant that ended without being told to, if any has (seen by a link's
    /// liveness check or by [`Fleet::check`]).
    pub fn death(&self) -> Option<Death> {
        self.death.borrow().clone()
    }

    /// Look at every participant now: the first that ended, as [`Fleet::death`].
    pub fn check(&self) -> Option<Death> {
        let _ = check_members(&self.members, &self.death, None);
        self.death()
    }

    /// Process ids of the running children (for tests and messages).
    pub fn pids(&self) -> Vec<(Role, u32)> {
        self.members
            .borrow()
            .iter()
            .map(|m| (m.role, m.child.id()))
            .collect()
    }

    /// Wait up to `grace` for the children to exit by themselves (after `Terminate`), then kill
    /// any that remain. Returns how each ended.
    pub fn wait_all(&mut self, grace: Duration) -> Vec<(Role, ExitStatus)> {
        let deadline = std::time::Instant::now() + grace;
        let mut ended = Vec::new();
        for mut m in self.members.borrow_mut().drain(..) {
            let status = loop {
                match m.child.try_wait() {
                    Ok(Some(s)) => break Some(s),
                    Ok(None) if std::time::Instant::now() < deadline => {
                        std::thread::sleep(Duration::from_millis(2));
                    }
                    _ => {
                        let _ = m.child.kill();
                        break m.child.wait().ok();
                    }
                }
            };
            if let Some(s) = status {
                ended.push((m.role, s));
            }
        }
        ended
    }
}

impl Default for Fleet {
    fn default() -> Self {
        Fleet::new()
    }
}

impl Drop for Fleet {
    fn drop(&mut self) {
        for mut m in self.members.borrow_mut().drain(..) {
            let _ = m.child.kill();
            let _ = m.child.wait();
        }
        self.domain.remove_leftovers();
    }
}
