//! Which CPUs the three processes of a coupled run use.
//!
//! A coupled run has three processes but, in the serial schemes, only one of them computes at
//! any moment: the others wait for a message, sleeping through most of the wait and polling
//! near its end (see `interface::ipc`). Left to itself the scheduler puts two of them on one
//! core and moves them about; when a poller lands beside the DEM, the DEM loses its core for
//! whole time slices and its reply is noticed late. Measured on the paper-size scene on 2 vCPUs
//! (`cargo bench -p coordinator --bench exchange -- paper`, three runs of seven interleaved
//! rounds): unplaced, the DEM's own compute time was 1.035-1.090 times the monolithic run's and
//! the coupling waited 0.16-0.18 s in 3000 steps; placed as below, 0.999-1.037 times and
//! 0.10-0.13 s; the wall time over the monolithic run of the same round fell from +9.0..+17.3 %
//! to +3.3..+7.9 % (medians).
//!
//! The plan, for the CPUs this process may use:
//! - three or more: one CPU each (coordinator, beam, DEM), so every poll is on an idle core;
//! - two, serial schemes, values routed directly between the participants (the default): the
//!   coordinator (off the critical path) with the beam (light), the DEM alone, polling without
//!   napping: its waits are the beam's short steps, and nothing else wants its core. Measured
//!   against the plan below on the paper-size scene, five interleaved rounds: +1.4..+24 % over
//!   the monolithic run (median +8.5 %) against +5.1..+42 % (median +10.6 %); the DEM computed
//!   at 0.98-1.20 times its monolithic speed, never alone when anything polls on the other
//!   vCPU (the host's cores seem to be shared). The coordinator collects replies late (see
//!   `scheme::Coupler`), so on this CPU only the beam polls when the DEM's reply is due;
//! - two, serial schemes, every value through the coordinator: the coordinator alone, the beam
//!   and the DEM together (they never compute at the same time, and the coordinator, which
//!   waits on both and is on the critical path, polls on its own core without napping); the two
//!   participants nap through most of a wait and poll at its end;
//! - two, parallel scheme: the coordinator with the beam (light), the DEM alone;
//! - one: nothing to place.

use std::time::Duration;

use interface::ipc::Wait;
use rustix::thread::{CpuSet, Pid, sched_getaffinity, sched_setaffinity};
use serde::Serialize;

use crate::registry::Role;
use crate::scene::{CouplingScheme, Routing};

/// How a participant waits for its commands under a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Waiting {
    /// Nap, then poll (it has a core to itself while it waits, mostly).
    Poll,
    /// Poll from the start (it has a core to itself all the time).
    Spin,
}

/// The CPUs of each process of a coupled run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Plan {
    /// CPUs of the coordinator's driving thread.
    pub coordinator: Vec<usize>,
    /// CPUs of the beam participant's process.
    pub beam: Vec<usize>,
    /// CPUs of the granular participant's process.
    pub dem: Vec<usize>,
    /// How the coordinator waits for replies.
    pub coordinator_waits: Waiting,
    /// How the beam participant waits.
    pub beam_waits: Waiting,
    /// How the granular participant waits.
    pub dem_waits: Waiting,
}

impl Plan {
    /// The CPUs of `role`'s process.
    pub fn cpus(&self, role: Role) -> &[usize] {
        match role {
            Role::Beam => &self.beam,
            Role::Dem => &self.dem,
        }
    }

    /// How `role` waits for commands, polling with `spin` where it polls.
    pub fn participant_wait(&self, role: Role, spin: Duration) -> Wait {
        match role {
            Role::Beam => self.beam_waits.with(spin),
            Role::Dem => self.dem_waits.with(spin),
        }
    }

    /// How the coordinator waits for replies, polling with `spin`.
    pub fn coordinator_wait(&self, spin: Duration) -> Wait {
        self.coordinator_waits.with(spin)
    }
}

impl Waiting {
    fn with(self, spin: Duration) -> Wait {
        match self {
            Waiting::Poll => Wait::Poll { spin },
            Waiting::Spin => Wait::Spin { spin },
        }
    }
}

/// The plan for `scheme` on the CPUs `available` (in increasing order), or `None` when there
/// is nothing to place (a single CPU).
pub fn plan(available: &[usize], scheme: CouplingScheme, routing: Routing) -> Option<Plan> {
    match (available, scheme) {
        ([], _) | ([_], _) => None,
        ([a, b], CouplingScheme::SerialBeamFirst | CouplingScheme::SerialDemFirst)
            if routing == Routing::Direct =>
        {
            Some(Plan {
                coordinator: vec![*a],
                beam: vec![*a],
                dem: vec![*b],
                coordinator_waits: Waiting::Poll,
                beam_waits: Waiting::Poll,
                dem_waits: Waiting::Spin,
            })
        }
        ([a, b], CouplingScheme::Parallel) => Some(Plan {
            coordinator: vec![*a],
            beam: vec![*a],
            dem: vec![*b],
            coordinator_waits: Waiting::Poll,
            beam_waits: Waiting::Poll,
            dem_waits: Waiting::Poll,
        }),
        ([a, b], _) => Some(Plan {
            coordinator: vec![*a],
            beam: vec![*b],
            dem: vec![*b],
            coordinator_waits: Waiting::Spin,
            beam_waits: Waiting::Poll,
            dem_waits: Waiting::Poll,
        }),
        ([a, b, c, ..], _) => Some(Plan {
            coordinator: vec![*a],
            beam: vec![*b],
            dem: vec![*c],
            coordinator_waits: Waiting::Spin,
            beam_waits: Waiting::Spin,
            dem_waits: Waiting::Spin,
        }),
    }
}

/// The CPUs the calling thread may run on.
pub fn available() -> Vec<usize> {
    match sched_getaffinity(None) {
        Ok(set) => (0..CpuSet::MAX_CPU).filter(|&c| set.is_set(c)).collect(),
        Err(_) => Vec::new(),
    }
}

fn cpu_set(cpus: &[usize]) -> CpuSet {
    let mut set = CpuSet::new();
    for &c in cpus {
        set.set(c);
    }
    set
}

/// Restrict process `pid` to `cpus`: every thread it has (`/proc/<pid>/task`; a participant may
/// have started worker threads before it is placed), and so the threads it starts later, which
/// inherit the set of the thread that starts them.
pub fn pin_process(pid: u32, cpus: &[usize]) -> std::io::Result<()> {
    let set = cpu_set(cpus);
    let pin = |id: u32| {
        let tid = i32::try_from(id)
            .ok()
            .and_then(Pid::from_raw)
            .ok_or_else(|| std::io::Error::other(format!("not a process id: {id}")))?;
        sched_setaffinity(Some(tid), &set).map_err(std::io::Error::from)
    };
    // The main thread first (its id is the process's), so a thread it starts meanwhile
    // inherits; then every thread listed.
    pin(pid)?;
    let tasks: Vec<u32> = std::fs::read_dir(format!("/proc/{pid}/task"))
        .map(|d| {
            d.filter_map(|e| e.ok()?.file_name().to_str()?.parse().ok())
                .collect()
        })
        .unwrap_or_default();
    for tid in tasks.into_iter().filter(|&t| t != pid) {
        // A thread that ended since the listing is no error.
        if let Err(e) = pin(tid)
            && e.raw_os_error() != Some(rustix::io::Errno::SRCH.raw_os_error())
        {
            return Err(e);
        }
    }
    Ok(())
}

/// Restricts the calling thread to some CPUs until dropped, then gives back its former set, so
/// a run inside a longer-lived process (a sweep, a test) leaves the thread as it found it.
#[derive(Debug)]
pub struct ThreadPin {
    before: Vec<usize>,
}

impl ThreadPin {
    /// Pin the calling thread to `cpus`.
    pub fn new(cpus: &[usize]) -> std::io::Result<ThreadPin> {
        let before = available();
        sched_setaffinity(None, &cpu_set(cpus)).map_err(std::io::Error::from)?;
        Ok(ThreadPin { before })
    }
}

impl Drop for ThreadPin {
    fn drop(&mut self) {
        if !self.before.is_empty() {
            let _ = sched_setaffinity(None, &cpu_set(&self.before));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CPUs thread `task` of this process may run on, from `/proc`.
    fn allowed(task: &str) -> String {
        let status = std::fs::read_to_string(format!("/proc/self/task/{task}/status")).unwrap();
        let line = status
            .lines()
            .find(|l| l.starts_with("Cpus_allowed_list:"))
            .unwrap();
        line.split_whitespace().nth(1).unwrap().to_string()
    }

    /// A process is pinned with all its threads, those started before the pinning too (a
    /// participant's worker pool is started before the coordinator places it).
    #[test]
    fn pinning_a_process_pins_every_thread_it_has() {
        let before = available();
        let first = before[0];
        let (tx, rx) = std::sync::mpsc::channel();
        let (stop_tx, stop_rx) = std::sync::mpsc::channel::<()>();
        let helper = std::thread::spawn(move || {
            // "<pid>/task/<tid>"
            let me = std::fs::read_link("/proc/thread-self").unwrap();
            tx.send(me.file_name().unwrap().to_string_lossy().into_owned())
                .unwrap();
            let _ = stop_rx.recv();
        });
        let tid = rx.recv().unwrap();
        pin_process(std::process::id(), &[first]).unwrap();
        let pinned = allowed(&tid);
        // Give the process back its CPUs before asserting, so a failure leaves nothing pinned.
        pin_process(std::process::id(), &before).unwrap();
        stop_tx.send(()).unwrap();
        helper.join().unwrap();
        assert_eq!(pinned, first.to_string(), "thread {tid}");
    }

    /// A plan as (coordinator, beam, DEM) CPUs and waits.
    fn shape(p: &Plan) -> ([&[usize]; 3], [Waiting; 3]) {
        (
            [&p.coordinator, &p.beam, &p.dem],
            [p.coordinator_waits, p.beam_waits, p.dem_waits],
        )
    }

    #[test]
    fn plans_follow_the_cpu_count_and_scheme() {
        use Waiting::{Poll, Spin};
        assert_eq!(
            plan(&[3], CouplingScheme::SerialBeamFirst, Routing::Coordinator),
            None
        );
        let serial = plan(
            &[0, 1],
            CouplingScheme::SerialBeamFirst,
            Routing::Coordinator,
        )
        .unwrap();
        assert_eq!(shape(&serial), ([&[0][..], &[1], &[1]], [Spin, Poll, Poll]));
        // Routed directly, the coordinator is off the critical path and joins the beam; the
        // DEM, whose waits are the beam's short steps, polls alone.
        let direct = plan(&[0, 1], CouplingScheme::SerialDemFirst, Routing::Direct).unwrap();
        assert_eq!(shape(&direct), ([&[0][..], &[0], &[1]], [Poll, Poll, Spin]));
        let parallel = plan(&[0, 1], CouplingScheme::Parallel, Routing::Direct).unwrap();
        assert_eq!(shape(&parallel).0, [&[0][..], &[0], &[1]]);
        let many = plan(
            &[2, 5, 7, 9],
            CouplingScheme::SerialDemFirst,
            Routing::Direct,
        )
        .unwrap();
        assert_eq!(shape(&many).0, [&[2][..], &[5], &[7]]);
    }

    #[test]
    fn a_thread_pin_is_given_back() {
        let before = available();
        assert!(!before.is_empty());
        {
            let _pin = ThreadPin::new(&before[..1]).unwrap();
            assert_eq!(available(), before[..1].to_vec());
        }
        assert_eq!(available(), before);
    }
}
