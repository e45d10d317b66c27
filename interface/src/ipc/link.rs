//! The coordinator's side of one participant: an [`IpcLink`] over its services.

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;

use super::{Domain, Ports, Services, Wait, node, services};
use crate::client::{Link, LinkError};
use crate::wire::Header;

/// How a waiting side decides its partner is gone.
pub type Liveness = Box<dyn FnMut() -> Result<(), LinkError>>;

/// The coordinator's end of the link to one participant process.
pub struct IpcLink {
    pub(super) ports: Ports,
    pub(super) _services: Services,
    pub(super) _node: Node<ipc::Service>,
    pub(super) alive: Liveness,
    pub(super) wait: Wait,
}

impl IpcLink {
    /// Create the services for participant `name` in `domain` (before its process starts).
    ///
    /// `alive` is called while waiting and returns an error once the participant is gone;
    /// `wait` is how the coordinator waits for this participant's replies.
    pub fn create(
        domain: &Domain,
        name: &str,
        wait: Wait,
        alive: Liveness,
    ) -> Result<IpcLink, LinkError> {
        let node = node(domain, &format!("coordinator-{name}"))?;
        let services = services(&node, name, true)?;
        let ports = Ports::new(&services, true, domain.secret)?;
        // The node-management segment and the folders iceoryx2 made readable by others: for
        // the run's user only (see `Domain::restrict`).
        domain.restrict().map_err(|e| {
            LinkError::Transport(format!(
                "cannot restrict the run's shared-memory files: {e}"
            ))
        })?;
        Ok(IpcLink {
            ports,
            _services: services,
            _node: node,
            alive,
            wait,
        })
    }

    /// Wait until the participant's ports exist (it has started and opened the services).
    pub fn connect(&mut self, timeout: Duration) -> Result<(), LinkError> {
        self.connect_child(None, timeout)
    }

    /// As [`IpcLink::connect`], for the participant process `child`: a port on the
    /// participant's services that belongs to another process (a stray of the same user that
    /// found the run's prefix; `child`'s descendants, such as the ranks of `mpirun -np K
    /// solver ...`, are the participant's) is refused at once, so it can neither take the participant's
    /// place nor swallow a command meant for it.
    pub fn connect_child(
        &mut self,
        child: Option<u32>,
        timeout: Duration,
    ) -> Result<(), LinkError> {
        let start = Instant::now();
        // iceoryx2 records the host's pid of a port's process (the first `NSpid`).
        let launched = child;
        let child = child.map(host_pid);
        loop {
            let mut strangers = Vec::new();
            let mut note = |pid: Option<i64>, what: &str| {
                if let (Some(child), Some(pid)) = (child, pid)
                    && pid != child
                    && pid != i64::from(std::process::id())
                    && !launched.is_some_and(|l| descends_from(pid, l))
                {
                    strangers.push(format!("pid {pid} opened `{what}`"));
                }
            };
            let name = |what: &str| format!("gleb/{}/{what}", self._services.participant);
            let command = &self._services.command.dynamic_config();
            let mut subs = 0;
            command.list_subscribers(|d| {
                subs += 1;
                note(
                    d.node_id
                        .pid::<ipc::Service>()
                        .ok()
                        .map(|p| i64::from(p.value())),
                    &name("command"),
                );
                CallbackProgression::Continue
            });
            let reply = &self._services.reply.dynamic_config();
            let mut pubs = 0;
            reply.list_publishers(|d| {
                pubs += 1;
                note(
                    d.node_id
                        .pid::<ipc::Service>()
                        .ok()
                        .map(|p| i64::from(p.value())),
                    &name("reply"),
                );
                CallbackProgression::Continue
            });
            if !strangers.is_empty() {
                return Err(LinkError::Transport(format!(
                    "a process outside the run joined its services ({}): refused",
                    strangers.join(", ")
                )));
            }
            if subs >= 1 && pubs >= 1 {
                return Ok(());
            }
            (self.alive)()?;
            if start.elapsed() > timeout {
                return Err(LinkError::Timeout {
                    waiting_for: "the participant to connect".into(),
                    after: timeout,
                });
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    pub(super) fn take_reply(
        &mut self,
        late: bool,
        header: &mut Header,
        data: &mut Vec<f64>,
    ) -> Result<(), LinkError> {
        let sample = self.ports.inbox.wait(self.wait, late, &mut self.alive)?;
        *header = *sample.user_header();
        data.clear();
        data.extend_from_slice(sample.payload());
        Ok(())
    }

    /// Replace the liveness check (e.g. once the child process handle exists).
    pub fn set_liveness(&mut self, alive: Liveness) {
        self.alive = alive;
    }
}

/// Whether the process of host pid `pid` is a descendant of `ancestor` (a pid of this
/// namespace): a participant started through a launcher (`mpirun -np K solver ...`, whose rank 0
/// opens the ports) is the launched process's descendant, and part of the run. Only a pid that
/// is the same process in this namespace is followed, up its parents.
fn descends_from(pid: i64, ancestor: u32) -> bool {
    let Ok(mut at) = u32::try_from(pid) else {
        return false;
    };
    if host_pid(at) != pid {
        return false;
    }
    for _ in 0..64 {
        let Some(parent) = std::fs::read_to_string(format!("/proc/{at}/stat"))
            .ok()
            .and_then(|s| {
                // `pid (comm) state ppid ...`: the name may hold spaces and parentheses.
                let rest = &s[s.rfind(')')? + 1..];
                rest.split_whitespace().nth(1)?.parse::<u32>().ok()
            })
        else {
            return false;
        };
        if parent == ancestor {
            return true;
        }
        if parent <= 1 {
            return false;
        }
        at = parent;
    }
    false
}

/// The pid of process `pid` as the host sees it (the first `NSpid` of its status; `pid` itself
/// outside a pid namespace), as iceoryx2 records it for the ports a process creates.
fn host_pid(pid: u32) -> i64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("NSpid:"))
                .and_then(|l| l.split_whitespace().next()?.parse().ok())
        })
        .unwrap_or(i64::from(pid))
}

impl Link for IpcLink {
    fn send(&mut self, header: &Header, data: &[f64]) -> Result<(), LinkError> {
        self.ports.publish(data.len(), |out, dst| {
            *out = *header;
            dst.copy_from_slice(data);
        })
    }

    fn receive(&mut self, header: &mut Header, data: &mut Vec<f64>) -> Result<(), LinkError> {
        self.take_reply(false, header, data)
    }

    fn receive_late(&mut self, header: &mut Header, data: &mut Vec<f64>) -> Result<(), LinkError> {
        self.take_reply(true, header, data)
    }
}
